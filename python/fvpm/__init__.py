"""fvpm: the finite volume particle method solver of fvpm-lab, from Python.

Build-tree use:  PYTHONPATH=build/python /usr/bin/python3 -c "import fvpm; help(fvpm)"

The solver, the case loader, the error norms and the commands come from the compiled extension
fvpm._core (described below); the run-file reader is Python (fvpm._reader):

open_run(path) -> Run      a finished or running run file, read-only, as a context manager:
    with fvpm.open_run("tg.h5") as run:
        run.status, run.case_text, run.times, len(run)       # len: the snapshot count
        p = run.snapshot(-1)["pressure"]                      # a field of the last snapshot
        run.snapshot(0).names()                               # its datasets
        run.series["time"], run.series["kinetic_energy"]      # /series/ as NumPy arrays
        run.file                                              # the h5py.File itself
    help(fvpm.Run), help(fvpm.Snapshot) for everything they hold.
"""
from . import _core
from ._core import (
    ConfigError,
    RunFileError,
    Simulation,
    arrival_time,
    cases,
    compare_series,
    flow_errors,
    methods,
    read_run,
    read_snapshot,
    resume,
    run,
    snapshot_fields,
)
from ._core import __version__ as __version__
from ._reader import Run, Snapshot, open_run

__all__ = [
    "ConfigError",
    "Run",
    "RunFileError",
    "Simulation",
    "Snapshot",
    "arrival_time",
    "cases",
    "compare_series",
    "flow_errors",
    "methods",
    "open_run",
    "read_run",
    "read_snapshot",
    "resume",
    "run",
    "snapshot_fields",
]

# The classes are used as fvpm.X (tracebacks, repr): name them so.
for _cls in (ConfigError, RunFileError, Simulation, Run, Snapshot):
    _cls.__module__ = __name__
del _cls

# help(fvpm) shows the reader's summary above and the extension's full description (its particle
# field lines are generated from the schema's field table).
__doc__ = (__doc__ or "") + "\n" + (_core.__doc__ or "")
