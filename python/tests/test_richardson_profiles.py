"""scripts/richardson_profiles.py on synthetic run files (ctest label `python`, well under 1 s)."""
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np

SOURCE_DIR = Path(os.environ.get("FVPM_SOURCE_DIR", Path(__file__).resolve().parents[2]))
SCRIPT = SOURCE_DIR / "scripts" / "richardson_profiles.py"
C = np.linspace(0.0, 1.0, 41)


def write_run(path, dx, order, times=(0.0, 1.0, 2.0)):
    """Profiles f = sin(pi c) + (dx/0.1)^order cos(3c) (+ a noise alternating in time that --from averages out)."""
    with h5py.File(path, "w") as h:
        h.attrs["dx"] = dx
        h.attrs["time_scale"] = 1.0
        h["series/time"] = np.array(times)
        for k, t in enumerate(times):
            for line, shift in (("u_vertical", 0.0), ("v_horizontal", 0.3)):
                v = np.sin(np.pi * C + shift) + (dx / 0.1) ** order * np.cos(3 * C)
                v = v + (0.05 * (-1) ** k if t >= 1.0 else 0.0)
                h[f"profiles/{k:06d}/{line}/coordinate"] = C
                h[f"profiles/{k:06d}/{line}/value"] = v


def run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True)


def orders(out):
    rows = [l.split("|") for l in out.splitlines() if l.startswith("| u_vertical") or l.startswith("| v_horizontal")]
    return {r[1].strip(): (float(r[4]), float(r[7])) for r in rows}


def test_the_order_of_a_known_error_is_recovered(tmp_path):
    files = [tmp_path / f"r{k}.h5" for k in range(3)]
    for f, dx in zip(files, (0.1, 0.05, 0.025)):
        write_run(f, dx, 2.0, times=(0.0, 1.0))  # a single noise-free last output
    r = run(*files)
    assert r.returncode == 0, r.stderr
    got = orders(r.stdout)
    assert set(got) == {"u_vertical", "v_horizontal"}
    for rms, mx in got.values():  # the error is exactly C dx^2: p = 2 to the printed digits
        assert abs(rms - 2.0) < 0.006 and abs(mx - 2.0) < 0.006
    assert "refinement ratio 2.000" in r.stdout


def test_the_time_mean_removes_the_output_noise(tmp_path):
    files = [tmp_path / f"r{k}.h5" for k in range(3)]
    for f, dx in zip(files, (0.1, 0.05, 0.025)):
        write_run(f, dx, 1.0, times=(0.0, 1.0, 2.0))  # outputs 1 and 2 carry -0.05 and +0.05
    r = run(*files, "--from", 1.0)
    assert r.returncode == 0, r.stderr
    for rms, mx in orders(r.stdout).values():
        assert abs(rms - 1.0) < 0.006 and abs(mx - 1.0) < 0.006
    assert "mean over t >= 1.0 (2 outputs)" in r.stdout


def test_bad_input_exits_2_naming_the_file(tmp_path):
    a, b, c = (tmp_path / f"r{k}.h5" for k in range(3))
    write_run(a, 0.1, 2.0)
    write_run(b, 0.05, 2.0)
    write_run(c, 0.04, 2.0)  # ratios 2 and 1.25
    r = run(a, b, c)
    assert r.returncode == 2 and "refinement ratio is not constant" in r.stderr
    r = run(a, b, tmp_path / "nope.h5")
    assert r.returncode == 2 and "nope.h5" in r.stderr
    with h5py.File(tmp_path / "empty.h5", "w") as h:
        h.attrs["dx"] = 0.025
    r = run(a, b, tmp_path / "empty.h5")
    assert r.returncode == 2 and "empty.h5" in r.stderr and "no /profiles" in r.stderr
