"""The fvpm Python package for the user scripts beside this file (plot_dam_break.py, animate_run.py).

Installed (`cmake --install`, the Debian package) the package is on sys.path; in a source checkout
the scripts fall back to the build tree's build/python. Not found: exit with a message naming the tool.
"""
import os
import sys


def import_fvpm(tool):
    """The fvpm package, or sys.exit with a message starting with `tool`."""
    try:
        import fvpm
        return fvpm
    except ImportError:
        sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build", "python"))
    try:
        import fvpm
        return fvpm
    except ImportError as e:
        sys.exit(f"{tool}: error: the fvpm Python module was not found ({e}); build the project "
                 "(scripts/setup.sh) or set PYTHONPATH to the build tree's python/ folder")
