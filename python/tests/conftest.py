"""Shared fixtures of the Python-module tests (ctest `python_module`: one pytest process over this folder).

ctest sets PYTHONPATH (build/python), FVPM_SOURCE_DIR and OMP_NUM_THREADS=1.
"""
import os
from pathlib import Path

import pytest

import fvpm

SOURCE_DIR = Path(os.environ.get("FVPM_SOURCE_DIR", Path(__file__).resolve().parents[2]))
CAVITY = str(SOURCE_DIR / "cases" / "lid_driven_cavity.toml")
# 16 x 16 cavity (walls, the oger correction) started from rest to t = 0.3, an output every 0.1:
# 4 snapshots, < 1 s.
CAVITY_SHORT = ["discretisation.nx=16", "time.end=0.3", "time.output_interval=0.1"]


@pytest.fixture(scope="session")
def cavity_run(tmp_path_factory):
    """One short cavity run, shared by the reader and the animation tests (read only)."""
    out = tmp_path_factory.mktemp("cavity") / "cavity.h5"
    assert fvpm.run(CAVITY, overrides=CAVITY_SHORT, out=str(out)) == 0
    with fvpm.open_run(out) as run:
        assert len(run) == 4
    return out
