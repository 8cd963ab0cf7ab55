#!/usr/bin/python3
"""`fvpm run` under mpirun (ctest mpi_run_np2, mpi_run_np3; docs/parallel.md): Taylor-Green 50^2
oger to t* = 0.05 with outputs at 0.025, serially and on NP ranks; every snapshot field and series
of the two files equal within 1e-12 after matching by id, mass and momentum conserved to 1e-14
(verification/compare_runs.py); the narrow halo (fvpm run's default without a free surface), on 2
ranks also the wide one (FVPM_HALO=wide). On 3 ranks also the lid-driven cavity 40^2 oger and the
complex cavity 50^2 to t = 0.05 (narrow halo). On 3 ranks, a breakdown: exit 3 on every rank with the serial message and outputs, and
`fvpm export` refused (exit 2). On both, the Lobovsky dam break at H/dx = 15 to 0.2 s (free
surface, gravity, the lifted gate; the wide halo even with FVPM_HALO=narrow, named in the run
summary). Subdomains thinner than the (wide) halo: Taylor-Green 20^2 on 2 ranks, the dam break at
H/dx = 10 (instantaneous release, 0.1 s) on 3. fvpm resume on ranks (Taylor-Green 2 -> 2 on 2;
Taylor-Green and the dam break at 15, 1 -> 3, on 3), against the uninterrupted serial run. On 2
ranks, the refusals (exit 2, rank 0's message, nothing written) of a (wide) halo wider than the
period, of a bad FVPM_HALO and of a resume with another key than time.end.
Usage: test_mpi_run.py NP MPIEXEC [MPIEXEC_PREFLAGS...]; FVPM_BINARY and FVPM_SOURCE_DIR from the
environment."""
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py

HERE = Path(__file__).resolve().parent
SOURCE = Path(os.environ.get("FVPM_SOURCE_DIR", HERE.parents[1]))
BINARY = os.environ["FVPM_BINARY"]
COMPARE = HERE.parent / "compare_runs.py"
TG_BASE = ["--set", "discretisation.nx=50", "--set", "correction.type=oger", "--set", "time.output_interval=0.025"]
TG = [*TG_BASE, "--set", "time.end=0.05"]


def run(cmd, cwd, halo=None):
    """halo: FVPM_HALO for the run (None: the default, narrow where possible)."""
    env = dict(os.environ)
    env.pop("FVPM_HALO", None)
    if halo is not None:
        env["FVPM_HALO"] = halo
    p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=120, env=env)
    return p.returncode, p.stdout + p.stderr


def serial_against_mpi(label, args, mpi, np_, tmp, halo=None, expect_halo=None):
    """Run `fvpm run ARGS` serially and under mpi; the failures (exit statuses, the halo the run
    summary names if expect_halo is given, or the files not equal within 1e-12 by
    verification/compare_runs.py)."""
    a, b = f"{label.replace(' ', '_')}_serial.h5", f"{label.replace(' ', '_')}_mpi.h5"
    rs, outs = run([BINARY, "run", *args, "--out", a], tmp)
    rm, outm = run([*mpi, "run", *[x for x in args if x != "--quiet"], "--out", b], tmp, halo)
    if rs != 0 or rm != 0:
        return [f"{label}: serial exit {rs}, mpi exit {rm}\n{outs}\n{outm}"]
    if expect_halo is not None and f"fvpm: {expect_halo} halo" not in outm:
        return [f"{label}: the run summary does not name the {expect_halo} halo\n{outm}"]
    rc, out = run(["/usr/bin/python3", str(COMPARE), a, b, "--tol", "1e-12"], tmp)
    print(out)
    return [f"{label}: {np_} ranks differ from the serial run"] if rc != 0 else []


def resumed_against(label, args, ends, first, second, reference, tmp, compare=()):
    """`fvpm run ARGS` to ends[0] by the command prefix `first` (serial or mpirun), then `fvpm resume
    --set time.end=ends[1]` by `second`; the failures (exit statuses, or the file not equal to the
    uninterrupted run's `reference` within 1e-12 by verification/compare_runs.py)."""
    name = f"{label.replace(' ', '_')}_resumed.h5"
    r1, out1 = run([*first, "run", *args, "--set", f"time.end={ends[0]}", "--out", name, "--quiet"], tmp)
    r2, out2 = run([*second, "resume", name, "--set", f"time.end={ends[1]}"], tmp)
    if r1 != 0 or r2 != 0 or "fvpm: resuming" not in out2:
        return [f"{label}: run exit {r1}, resume exit {r2}\n{out1}\n{out2}"]
    rc, out = run(["/usr/bin/python3", str(COMPARE), reference, name, "--tol", "1e-12", *compare], tmp)
    print(f"{label}:\n{out}")
    with h5py.File(Path(tmp) / name, "r") as f:
        ranks, resumes = f.attrs.get("ranks"), f.attrs.get("resumes")
    expect = 1 if second == [BINARY] else int(second[second.index("-np") + 1])
    failures = [f"{label}: the resumed file differs from the uninterrupted run"] if rc != 0 else []
    if ranks != expect or resumes != 1:
        failures.append(f"{label}: root attributes ranks = {ranks}, resumes = {resumes}; expected {expect} and 1")
    return failures


def main():
    np_, mpiexec = sys.argv[1], sys.argv[2:]
    mpi = [*mpiexec[:1], "-np", np_, "--oversubscribe", *mpiexec[1:], BINARY]
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        case = str(SOURCE / "cases" / "taylor_green.toml")
        rc, out = run([BINARY, "run", case, *TG, "--out", "serial.h5", "--quiet"], tmp)
        if rc != 0:
            failures.append(f"serial run: exit {rc}\n{out}")
        rc, out = run([*mpi, "run", case, *TG, "--out", "mpi.h5"], tmp)
        if rc != 0 or "fvpm: narrow halo" not in out:
            failures.append(f"mpirun -np {np_}: exit {rc}, or the summary does not name the narrow halo\n{out}")
        if not failures:
            rc, out = run(["/usr/bin/python3", str(COMPARE), "serial.h5", "mpi.h5",
                           "--period", "1", "--tol", "1e-12", "--momentum"], tmp)
            print(out)
            if rc != 0:
                failures.append(f"{np_} ranks differ from the serial run")

        # A free surface, gravity and the lifted gate (moving, then removed at 0.14 s): the Lobovsky
        # dam break at H/dx = 15 to 0.2 s (~150 steps), every dataset and series equal by id.
        # The wide halo there (the narrow one does not classify free surfaces), named in the summary.
        dam_base = [str(SOURCE / "cases" / "dam_break.toml"), "--set", "discretisation.nx=15", "--set",
                    "time.output_interval=0.1"]
        dam = [*dam_base, "--set", "time.end=0.2", "--quiet"]
        failures += serial_against_mpi("dam break", dam, mpi, np_, tmp, halo="narrow", expect_halo="wide")

        # fvpm resume on ranks: a run stopped at the first output and resumed to the end equals the
        # uninterrupted serial run bit for bit, on the same rank count (Taylor-Green 2 -> 2) and on
        # another (Taylor-Green and the dam break 1 -> 3): the restored state is distributed afresh,
        # the layout depends only on it.
        if np_ == "2":
            failures += resumed_against("Taylor-Green 2 -> 2", [case, *TG_BASE], (0.025, 0.05), mpi, mpi, "serial.h5",
                                        tmp, ["--period", "1", "--momentum"])
        else:
            failures += resumed_against("Taylor-Green 1 -> 3", [case, *TG_BASE], (0.025, 0.05), [BINARY], mpi,
                                        "serial.h5", tmp, ["--period", "1", "--momentum"])
            failures += resumed_against("dam break 1 -> 3", dam_base, (0.1, 0.2), [BINARY], mpi, "dam_break_serial.h5",
                                        tmp)

        if np_ != "2":  # on 3 ranks (2 ranks check the refusals below): each test stays short
            # Walls: the lid-driven cavity 40^2 oger to t = 0.05 (~45 steps; walls kept whole on
            # every rank, the wall diagnostics reduced). Mass conserved, momentum not (the walls).
            cavity = [str(SOURCE / "cases" / "lid_driven_cavity.toml"), "--set", "discretisation.nx=40", "--set",
                      "correction.type=oger", "--set", "time.end=0.05", "--set", "time.output_interval=0.025", "--quiet"]
            failures += serial_against_mpi("cavity", cavity, mpi, np_, tmp, expect_halo="narrow")
            # Walls with corners and bumps: the complex cavity at 50^2 to t = 0.05 (narrow halo).
            complex_cavity = [str(SOURCE / "cases" / "lid_driven_cavity_complex.toml"), "--set",
                              "discretisation.nx=50", "--set", "time.end=0.05", "--set", "time.output_interval=0.025",
                              "--quiet"]
            failures += serial_against_mpi("complex cavity", complex_cavity, mpi, np_, tmp, expect_halo="narrow")
        elif not failures:
            # The wide halo through fvpm run (FVPM_HALO=wide): Taylor-Green as above, against the
            # serial file above, bit for bit; the summary names the halo.
            rc, out = run([*mpi, "run", case, *TG, "--out", "wide.h5"], tmp, "wide")
            if rc != 0 or "fvpm: wide halo" not in out:
                failures.append(f"FVPM_HALO=wide: exit {rc}, or the summary does not name the wide halo\n{out}")
            else:
                rc, out = run(["/usr/bin/python3", str(COMPARE), "serial.h5", "wide.h5",
                               "--period", "1", "--tol", "1e-12", "--momentum"], tmp)
                print(out)
                if rc != 0:
                    failures.append(f"wide halo: {np_} ranks differ from the serial run")
            # A breakdown (the smallest spacing of the jittered start, 0.604 dx, below the stop): exit 3
            # on every rank at step 0 with the serial message (from the rank holding the pair), the
            # outputs kept and equal to the serial run's.
            stop = ["--set", "discretisation.jitter=0.2", "--set", "numerics.min_spacing_stop=0.62", "--quiet"]
            rs, outs = run([BINARY, "run", case, *TG, *stop, "--out", "stop_serial.h5"], tmp)
            rm, outm = run([*mpi, "run", case, *TG, *stop, "--out", "stop_mpi.h5"], tmp)
            reason = [l for l in outs.splitlines() if l.startswith("fvpm: run stopped")]
            if rs != 3 or rm != 3 or not reason or [l for l in outm.splitlines() if l.startswith("fvpm: run stopped")] != reason:
                failures.append(f"breakdown: serial exit {rs}, mpi exit {rm}, expected 3 and the same message\n{outs}\n{outm}")
            else:
                rc, out = run(["/usr/bin/python3", str(COMPARE), "stop_serial.h5", "stop_mpi.h5", "--period", "1"], tmp)
                if rc != 0:
                    failures.append(f"breakdown outputs differ\n{out}")
                print("breakdown on every rank: " + reason[0])
            # Commands that are not distributed are refused: exit 2, one message, no XDMF written.
            (Path(tmp) / "serial.xdmf").unlink(missing_ok=True)  # (the run wrote one)
            rc, out = run([*mpi, "export", "serial.h5"], tmp)
            if rc != 2 or out.count("fvpm: error:") != 1 or "not distributed" not in out or (Path(tmp) / "serial.xdmf").exists():
                failures.append(f"fvpm export under mpirun: exit {rc}, expected 2 with one message\n{out}")

        # Subdomains thinner than the halo (10.4 dx) are not refused: the halo reaches every
        # subdomain within its width, not only the adjacent ones. On 3 ranks the Lobovsky dam break
        # at H/dx = 10 with instantaneous release to 0.1 s (400 steps): the 20 x 10 dx column cut
        # 1 : 2 into slabs of 6.7 dx, thinner than its halo of 7.8 dx. On 2 ranks Taylor-Green 20^2
        # to 0.05: slabs of 10 dx, the halo (0.52) wider than half the period.
        if np_ == "2":
            thin = [case, "--set", "discretisation.nx=20", "--set", "time.end=0.05", "--quiet"]
            failures += serial_against_mpi("thin Taylor-Green", thin, mpi, np_, tmp, halo="wide")
        else:
            thin = [str(SOURCE / "cases" / "dam_break.toml"), "--set", "discretisation.nx=10", "--set", "gate.type=none",
                    "--set", "time.end=0.1", "--set", "time.output_interval=0.05", "--quiet"]
            failures += serial_against_mpi("thin dam break", thin, mpi, np_, tmp)

        # Refusals (on 2 ranks only: the same code on any count): exit 2 with rank 0's message
        # (once), nothing written. The wide halo is 10.4 dx: at 10^2 it is wider than the period (the
        # narrow one, 4 dx, fits there). A bad FVPM_HALO: exit 2.
        refusals = [] if np_ != "2" else [
            ("a halo wider than the period", [*mpi, "run", case, "--set", "discretisation.nx=10", "--out", "period.h5",
                                              "--quiet"], "the halo width 1.04 exceeds the periodic length 1 in x", "wide"),
            ("a bad FVPM_HALO", [*mpi, "run", case, "--set", "discretisation.nx=20", "--out", "bad.h5",
                                 "--quiet"], "FVPM_HALO: 'thin' is not a halo (wide or narrow)", "thin"),
        ]
        for what, cmd, expect, halo in refusals:
            rc, out = run(cmd, tmp, halo)
            name = cmd[cmd.index("--out") + 1]
            if rc != 2 or out.count("fvpm: error:") != 1 or expect not in out or (Path(tmp) / name).exists():
                failures.append(f"refusal of {what}: exit {rc}, expected 2 with one message containing "
                                f"'{expect}' and no {name}\n{out}")
            else:
                print(f"refused ({what}): " + next(l for l in out.splitlines() if "fvpm: error:" in l))
        if np_ == "2":  # a resume under mpirun refused as serially: exit 2, one message, the file untouched
            before = (Path(tmp) / "serial.h5").stat().st_mtime_ns
            rc, out = run([*mpi, "resume", "serial.h5", "--set", "time.end=0.1", "--set", "discretisation.nx=20"], tmp)
            if (rc != 2 or out.count("fvpm: error:") != 1 or "resume can only change time.end" not in out
                    or (Path(tmp) / "serial.h5").stat().st_mtime_ns != before):
                failures.append(f"refused resume under mpirun: exit {rc}, expected 2 with one message\n{out}")
            else:
                print("refused (resume): " + next(l for l in out.splitlines() if "fvpm: error:" in l))
    for f in failures:
        print("FAIL: " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
