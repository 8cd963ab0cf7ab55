"""Runs killed (SIGKILL) at seeded random moments, many inside output writes (issue 19 item 4).

A short Taylor-Green run with an output every 0.001 (51 outputs in about 0.4 s, most of it spent
writing) is killed at a random moment; then the killed file must open with h5py, `fvpm resume`
must continue it, and the resumed run's last snapshot (every dataset and attribute) and its
/series/ must equal an uninterrupted run's bit for bit. A kill before the first snapshot leaves
either no file or one that resume refuses with exit 2 ("no snapshot"), and a kill while the
process exits finds a completed file (checked against the uninterrupted run too); such kills are
counted but do not count towards the required number.

ctest `kills` (verification/tests/CMakeLists.txt) runs it with pytest. As a script it measures
another executable (e.g. a build of an older commit) without asserting:
    /usr/bin/python3 test_kills.py --binary OLD/fvpm --kills 200 --seed 7
"""
import argparse
import collections
import os
import random
import signal
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

KILLS = int(os.environ.get("FVPM_KILLS", "24"))  # kills that land after the first snapshot
SEED = int(os.environ.get("FVPM_KILL_SEED", "19"))
ARGS = ["--set", "discretisation.nx=16", "--set", "correction.type=oger", "--set", "time.end=0.05",
        "--set", "time.output_interval=0.001", "--quiet"]


def source_dir():
    return os.environ.get("FVPM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))


def case_file():
    return os.path.join(source_dir(), "cases", "taylor_green.toml")


def datasets(path, group):
    """Every dataset under group (name -> bytes, dtype, shape) and every attribute of group."""
    out = {}
    with h5py.File(path, "r") as f:
        g = f[group]
        for k, v in g.attrs.items():
            out["@" + k] = np.asarray(v).tobytes()

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                a = obj[()]
                out[name] = (a.dtype.str, a.shape, a.tobytes())
        g.visititems(visit)
    return out


def last_snapshot(path):
    with h5py.File(path, "r") as f:
        names = sorted(f["/snapshots"].keys())
    return "/snapshots/" + names[-1] if names else None


def kill_once(binary, out, delay):
    """Starts a run, SIGKILLs it after delay seconds; False if it finished first."""
    p = subprocess.Popen([binary, "run", case_file(), *ARGS, "--out", out],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(delay)
    if p.poll() is not None:
        return False
    p.send_signal(signal.SIGKILL)
    p.wait()
    return True


COMPLETED = "completed before the kill (killed while exiting)"
NOT_LANDED = ("no file (killed before it was created)", "before the first snapshot", COMPLETED)


def classify(binary, killed, whole_snap, whole_series, ref_last):
    """Outcome of one killed file: 'survived' or the first thing that went wrong."""
    if not os.path.exists(killed):
        return "no file (killed before it was created)"
    try:
        with h5py.File(killed, "r") as f:
            n_snap = len(f["/snapshots"])
            status = f.attrs["status"]
    except Exception as e:  # noqa: BLE001 (any failure to read is the outcome measured)
        return "h5py cannot read it (%s)" % type(e).__name__
    if status == "completed":  # killed while exiting, after the run had recorded its end
        same = last_snapshot(killed) == ref_last and datasets(killed, ref_last) == whole_snap \
            and datasets(killed, "/series") == whole_series
        return COMPLETED if same else "completed before the kill, but differs"
    r = subprocess.run([binary, "resume", killed, "--quiet"], capture_output=True, text=True)
    if n_snap == 0:
        return "before the first snapshot" if r.returncode == 2 and "no snapshot" in r.stderr \
            else "no snapshot, resume exit %d: %s" % (r.returncode, r.stderr.strip()[-200:])
    if r.returncode != 0:
        return "resume failed (exit %d: %s)" % (r.returncode, r.stderr.strip()[-200:])
    if last_snapshot(killed) != ref_last:
        return "resumed run ends at another snapshot"
    if datasets(killed, ref_last) != whole_snap:
        return "last snapshot differs"
    if datasets(killed, "/series") != whole_series:
        return "series differ"
    return "survived"


def measure(binary, kills, seed, folder):
    whole = os.path.join(folder, "whole.h5")
    duration = float("inf")
    for _ in range(2):  # the first run is slower (cold caches): the kill window is the faster one
        t0 = time.monotonic()
        subprocess.run([binary, "run", case_file(), *ARGS, "--out", whole], check=True)
        duration = min(duration, time.monotonic() - t0)
    ref_last = last_snapshot(whole)
    whole_snap, whole_series = datasets(whole, ref_last), datasets(whole, "/series")
    rng = random.Random(seed)
    outcomes = collections.Counter()
    landed, attempts = 0, 0
    while landed < kills and attempts < 4 * kills:
        attempts += 1
        killed = os.path.join(folder, "killed.h5")
        for leftover in os.listdir(folder):
            if leftover.startswith("killed.h5"):
                os.remove(os.path.join(folder, leftover))
        if not kill_once(binary, killed, rng.uniform(0.0, duration)):
            outcomes["finished before the kill"] += 1
            continue
        outcome = classify(binary, killed, whole_snap, whole_series, ref_last)
        outcomes[outcome] += 1
        if outcome not in NOT_LANDED:
            landed += 1
    return outcomes, landed, duration


def report(outcomes, landed, duration):
    print("uninterrupted run %.2f s; %d kills after the first snapshot" % (duration, landed))
    for k, n in sorted(outcomes.items(), key=lambda kv: -kv[1]):
        print("  %4d  %s" % (n, k))


def test_killed_runs_open_and_resume_bit_for_bit():
    binary = os.environ["FVPM_BINARY"]
    with tempfile.TemporaryDirectory(prefix="fvpm_kills_") as folder:
        outcomes, landed, duration = measure(binary, KILLS, SEED, folder)
    report(outcomes, landed, duration)
    assert landed >= KILLS, outcomes
    bad = {k: n for k, n in outcomes.items() if k not in ("survived", "finished before the kill") + NOT_LANDED}
    assert not bad, outcomes
    assert outcomes["survived"] == landed


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", default=os.environ.get("FVPM_BINARY"))
    ap.add_argument("--kills", type=int, default=KILLS)
    ap.add_argument("--seed", type=int, default=SEED)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="fvpm_kills_") as d:
        report(*measure(a.binary, a.kills, a.seed, d))
    sys.exit(0)
