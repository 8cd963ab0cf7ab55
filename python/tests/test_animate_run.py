"""scripts/animate_run.py on a short cavity run (ctest label `python`).

ctest sets PYTHONPATH (build/python), FVPM_SOURCE_DIR and OMP_NUM_THREADS=1.
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from PIL import Image

import fvpm

SOURCE_DIR = Path(os.environ.get("FVPM_SOURCE_DIR", Path(__file__).resolve().parents[2]))
SCRIPT = SOURCE_DIR / "scripts" / "animate_run.py"


def animate(*args, env=None):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True,
                          env=env)


def gif_frames(path):
    """Every frame of a GIF as an (H, W, 3) uint8 array."""
    with Image.open(path) as im:
        out = []
        for k in range(im.n_frames):
            im.seek(k)
            out.append(np.asarray(im.convert("RGB")))
        return out


def plot_area(frame):
    """The middle of the frame: inside the axes (the title and the colour bar are outside)."""
    h, w = frame.shape[:2]
    return frame[h // 4: 3 * h // 4, w // 4: 5 * w // 8]


def dark_pixels(frame):
    return int(np.count_nonzero(np.all(plot_area(frame) < 50, axis=2)))


@pytest.fixture(scope="module")
def speed_gif(cavity_run):
    out = cavity_run.parent / "speed.gif"
    r = animate(cavity_run, "--field", "speed", "--out", out, "--fps", 5)
    assert r.returncode == 0, r.stderr
    assert "4 frames" in r.stdout
    return gif_frames(out)


def test_gif_has_one_frame_per_snapshot_not_blank_and_changing(cavity_run, speed_gif):
    with fvpm.open_run(cavity_run) as run:
        assert len(speed_gif) == len(run)
    for k, frame in enumerate(speed_gif):
        area = plot_area(frame)
        # Not blank: most of the plot area is covered by coloured discs (the discs of area V tile
        # the domain), in many colours at least after the start.
        non_white = np.count_nonzero(np.any(area < 240, axis=2)) / (area.shape[0] * area.shape[1])
        assert non_white > 0.5, (k, non_white)
    assert len(np.unique(plot_area(speed_gif[-1]).reshape(-1, 3), axis=0)) > 10
    # The cavity starts at rest (one colour) and is moving at the end: the plot areas differ.
    changed = np.any(plot_area(speed_gif[0]) != plot_area(speed_gif[-1]), axis=2).mean()
    assert changed > 0.05, changed


def test_walls_and_domain_box_are_drawn_when_the_file_has_them(cavity_run, speed_gif, tmp_path):
    # /walls/NNNNNN/{points, lines, wall} replaced by hand with the box and a line across the
    # middle of the cavity; and a domain attribute.
    copy = tmp_path / "walls.h5"
    shutil.copy(cavity_run, copy)
    with h5py.File(copy, "a") as f:
        del f["walls"]
        for g in f["snapshots"]:
            w = f.create_group(f"walls/{g}")
            w["points"] = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.2, 0.5], [0.8, 0.5]], dtype=np.float64)
            w["lines"] = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5]], dtype=np.int64)
            w["wall"] = np.array([0, 0, 0, 0, 1], dtype=np.int32)
        f.attrs["domain"] = np.array([0.0, 1.0, 0.0, 1.0])
    out = tmp_path / "walls.gif"
    r = animate(copy, "--field", "speed", "--out", out)
    assert r.returncode == 0, r.stderr
    frames = gif_frames(out)
    assert len(frames) == len(speed_gif)
    # The black line across the middle: at least a 1-pixel line over most of its 0.6 L length
    # (about 0.6 * 500 pixels at this frame size) more dark pixels than without walls.
    for with_walls, without in zip(frames, speed_gif):
        assert dark_pixels(with_walls) - dark_pixels(without) > 150


def test_default_output_is_a_pressure_gif_beside_the_run(cavity_run, tmp_path):
    run = tmp_path / "run.h5"
    shutil.copy(cavity_run, run)
    r = animate(run)
    assert r.returncode == 0, r.stderr
    assert len(gif_frames(tmp_path / "run_pressure.gif")) == 4
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5", "run_pressure.gif"]  # no temporary left


@pytest.mark.skipif(shutil.which("ffmpeg") is None or shutil.which("ffprobe") is None,
                    reason="ffmpeg not installed")
def test_mp4_has_one_frame_per_snapshot(cavity_run, tmp_path):
    out = tmp_path / "cavity.mp4"
    r = animate(cavity_run, "--field", "correction", "--out", out, "--fps", 4)
    assert r.returncode == 0, r.stderr
    probe = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
                            "-show_entries", "stream=nb_read_frames", "-of", "csv=p=0", str(out)],
                           capture_output=True, text=True, check=True)
    assert int(probe.stdout.strip()) == 4


def test_mp4_without_ffmpeg_is_a_clear_error_and_writes_nothing(cavity_run, tmp_path):
    env = dict(os.environ, PATH=str(tmp_path / "empty"))  # no ffmpeg on PATH
    out = tmp_path / "x.mp4"
    r = animate(cavity_run, "--out", out, env=env)
    assert r.returncode == 1
    assert "ffmpeg" in r.stderr
    assert not out.exists()


def test_bad_input_exits_2_naming_the_problem_and_writes_nothing(cavity_run, tmp_path):
    r = animate(tmp_path / "absent.h5", "--out", tmp_path / "a.gif")
    assert r.returncode == 2 and "absent.h5" in r.stderr and "not found" in r.stderr
    with h5py.File(tmp_path / "foreign.h5", "w") as f:
        f["x"] = [1.0]
    r = animate(tmp_path / "foreign.h5", "--out", tmp_path / "b.gif")
    assert r.returncode == 2 and "foreign.h5" in r.stderr and "not an fvpm run file" in r.stderr
    r = animate(cavity_run, "--fps", 0, "--out", tmp_path / "c.gif")
    assert r.returncode == 2 and "--fps" in r.stderr
    r = animate(cavity_run, "--out", tmp_path / "d.avi")
    assert r.returncode == 2 and ".gif or .mp4" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["foreign.h5"]
