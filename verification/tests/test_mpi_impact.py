#!/usr/bin/python3
"""The Lobovsky dam break at H/dx = 15 (lifted gate) on 3 MPI ranks through the front's impact on
the downstream wall (t = 0.53 s) to 0.6 s, against the serial run: every dataset and series equal
within 1e-12 by verification/compare_runs.py (ctest mpi_dam_break_impact_np3, labels mpi and long;
docs/parallel.md, "The free-surface grid"). Before the local sets painted the serial run's
occupancy-grid cells, the runs parted at t = 0.532 s (the local grids' cells shifted against the
serial one classified a rim particle otherwise; mass then drifted by 3e-6).
Usage: test_mpi_impact.py MPIEXEC [MPIEXEC_PREFLAGS...]; FVPM_BINARY and FVPM_SOURCE_DIR from the
environment."""
import sys
import tempfile

from test_mpi_run import BINARY, SOURCE, serial_against_mpi


def main():
    mpi = [*sys.argv[1:2], "-np", "3", "--oversubscribe", *sys.argv[2:], BINARY]
    dam = [str(SOURCE / "cases" / "dam_break.toml"), "--set", "discretisation.nx=15", "--set", "time.end=0.6",
           "--set", "time.output_interval=0.1", "--quiet"]
    with tempfile.TemporaryDirectory() as tmp:
        failures = serial_against_mpi("dam break impact", dam, mpi, "3", tmp)
    for f in failures:
        print("FAIL: " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
