#!/usr/bin/python3
"""Richardson observed order of the /profiles/ of three runs refined by a constant ratio.

Usage: /usr/bin/python3 scripts/richardson_profiles.py COARSE.h5 MEDIUM.h5 FINE.h5 [--from T]

For each probe line the runs share (the cavity's u_vertical and v_horizontal centre lines), at the
common probe points strictly inside (0, 1) of the line coordinate (the end points are wall values):
  p = log(|f1 - f2| / |f2 - f3|) / log(r),  r = dx1 / dx2 = dx2 / dx3,
with |.| the RMS and the maximum over the points. It needs no reference solution. The profile of
a run is its last output, or with --from T the mean of its outputs at case times t >= T (smooths
the particle noise of a steady state; the window must hold the same times in every run).

Exit status: 0 done; 2 bad input (a missing or unreadable file, no /profiles, different probe points,
a ratio that is not constant to 1 %), with a message naming the file and the reason.
"""
import argparse
import sys

import h5py
import numpy as np


def fail(msg):
    print(f"richardson_profiles.py: error: {msg}", file=sys.stderr)
    sys.exit(2)


def load(path, t_from):
    try:
        h = h5py.File(path, "r")
    except OSError as e:
        fail(f"{path}: cannot read ({e})")
    with h:
        if "profiles" not in h or not len(h["profiles"]):
            fail(f"{path}: no /profiles (the case writes none)")
        keys = sorted(h["profiles"].keys())
        times = h["series/time"][:] / float(h.attrs.get("time_scale", 1.0))
        if len(times) != len(keys):
            fail(f"{path}: {len(keys)} profiles for {len(times)} outputs")
        sel = [keys[-1]] if t_from is None else [k for k, t in zip(keys, times) if t >= t_from - 1e-9]
        if not sel:
            fail(f"{path}: no output at t >= {t_from}")
        lines = {}
        for line in h[f"profiles/{keys[-1]}"]:
            c = h[f"profiles/{keys[-1]}/{line}/coordinate"][:]
            lines[line] = (c, np.mean([h[f"profiles/{k}/{line}/value"][:] for k in sel], axis=0))
        return float(h.attrs["dx"]), lines, len(sel)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs=3, metavar="RUN.h5", help="coarse, medium, fine")
    ap.add_argument("--from", dest="t_from", type=float, default=None,
                    help="average the profiles over the outputs at t >= T (case time units)")
    a = ap.parse_args()
    runs = [load(p, a.t_from) for p in a.runs]
    dx = [r[0] for r in runs]
    r12, r23 = dx[0] / dx[1], dx[1] / dx[2]
    if not (r12 > 1 and abs(r12 / r23 - 1) < 0.01):
        fail(f"the refinement ratio is not constant (dx {dx[0]:.4g}, {dx[1]:.4g}, {dx[2]:.4g})")
    print(f"refinement ratio {r12:.3f}; profiles: " +
          ("last output" if a.t_from is None else f"mean over t >= {a.t_from} ({runs[0][2]} outputs)"))
    print("| line | RMS \\|f1−f2\\| | RMS \\|f2−f3\\| | order (RMS) | max \\|f1−f2\\| | max \\|f2−f3\\| | order (max) | points |")
    print("|---|---|---|---|---|---|---|---|")
    for line in runs[0][1]:
        if any(line not in r[1] for r in runs):
            continue
        c = runs[0][1][line][0]
        for p, r in zip(a.runs, runs):
            if not np.array_equal(r[1][line][0], c):
                fail(f"{p}: the probe points of '{line}' differ from those of {a.runs[0]}")
        inner = (c > c.min()) & (c < c.max())
        f1, f2, f3 = (r[1][line][1][inner] for r in runs)
        d12, d23 = f1 - f2, f2 - f3
        rms12, rms23 = np.sqrt(np.mean(d12 ** 2)), np.sqrt(np.mean(d23 ** 2))
        mx12, mx23 = np.abs(d12).max(), np.abs(d23).max()
        order = lambda x, y: f"{np.log(x / y) / np.log(r12):.2f}" if x > 0 and y > 0 else "n/a"
        print(f"| {line} | {rms12:.4g} | {rms23:.4g} | {order(rms12, rms23)} | {mx12:.4g} | {mx23:.4g} | "
              f"{order(mx12, mx23)} | {inner.sum()} |")


if __name__ == "__main__":
    main()
