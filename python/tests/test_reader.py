"""fvpm.open_run (python/fvpm/_reader.py) against h5py on short real runs (ctest label `python`).

ctest sets PYTHONPATH (build/python), FVPM_SOURCE_DIR and OMP_NUM_THREADS=1.
"""
import os
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

import fvpm

SOURCE_DIR = Path(os.environ.get("FVPM_SOURCE_DIR", Path(__file__).resolve().parents[2]))
TG = str(SOURCE_DIR / "cases" / "taylor_green.toml")


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def test_root_attributes_status_and_case_text_agree_with_h5py(cavity_run):
    with fvpm.open_run(cavity_run) as run, h5py.File(cavity_run, "r") as f:
        assert run.status == text(f.attrs["status"]) == "completed"
        assert run.failure_reason == ""
        assert run.case_text == text(f.attrs["case_file"])
        assert "lid_driven_cavity" in run.case_text  # the resolved TOML
        assert run.case_type == text(f.attrs["case_type"]) == "lid_driven_cavity"
        assert run.correction_type == text(f.attrs["correction_type"])
        assert run.schema_version == int(text(f.attrs["schema_version"]))
        assert run.time_scale == float(f.attrs["time_scale"])
        assert set(run.attrs) == set(f.attrs)
        for k, v in f.attrs.items():
            assert run.attrs[k] == (text(v) if isinstance(v, (str, bytes)) else v), k
        assert run.path == str(cavity_run) and str(cavity_run) in repr(run)


def test_snapshots_times_and_every_field_agree_with_h5py(cavity_run):
    with fvpm.open_run(str(cavity_run)) as run, h5py.File(cavity_run, "r") as f:
        groups = sorted(f["snapshots"])
        # The schedule of 0 ... 0.3 by 0.1 gives 4 outputs.
        assert len(run) == run.snapshot_count == len(groups) == 4
        expected_times = np.array([f["snapshots"][g].attrs["time"] for g in groups])
        assert run.times.dtype == np.float64 and np.array_equal(run.times, expected_times)
        assert np.allclose(run.times, run.time_scale * np.array([0.0, 0.1, 0.2, 0.3]), rtol=0, atol=1e-12)
        field_names = sorted(name for name, _, _ in fvpm.snapshot_fields())
        for i, g in enumerate(groups):
            snap = run.snapshot(i)
            h = f["snapshots"][g]
            assert snap.index == int(g) and snap.name == f"/snapshots/{g}"
            assert snap.time == h.attrs["time"] and snap.step == int(h.attrs["step"])
            assert snap.attrs == {k: v.item() for k, v in h.attrs.items()}
            assert snap.names() == sorted(h) == field_names == list(snap)
            assert len(snap) == len(field_names)
            for name in field_names:
                a = snap[name]
                assert isinstance(a, np.ndarray)
                assert a.dtype == h[name].dtype and a.shape == h[name].shape, (g, name)
                assert np.array_equal(a, h[name][()]), (g, name)
            w, hw = snap.walls, f["walls"][g]  # schema 4: the walls at every snapshot
            assert set(w) == set(hw) == {"points", "lines", "wall"}
            for name in hw:
                assert w[name].dtype == hw[name].dtype and np.array_equal(w[name], hw[name][()]), (g, name)
        assert [s.index for s in run] == [int(g) for g in groups]
        # Negative indices count from the end; the C++ reader gives the same fields.
        last, cpp = run.snapshot(-1), fvpm.read_snapshot(str(cavity_run), -1)
        assert last.index == run.snapshot(len(run) - 1).index == cpp["index"]
        for name in field_names:
            assert np.array_equal(last[name], cpp["fields"][name]), name
        with pytest.raises(IndexError, match="out of range"):
            run.snapshot(len(run))
        with pytest.raises(IndexError):
            run.snapshot(-len(run) - 1)
        with pytest.raises(KeyError, match="no field 'no_such_field'"):
            run.snapshot(0)["no_such_field"]
        assert "pressure" in run.snapshot(0) and "no_such_field" not in run.snapshot(0)


def test_series_agree_with_h5py_and_the_cpp_reader(cavity_run):
    cpp = fvpm.read_run(str(cavity_run))
    with fvpm.open_run(cavity_run) as run, h5py.File(cavity_run, "r") as f:
        assert set(run.series) == set(f["series"]) == set(cpp["series"])
        for k in f["series"]:
            assert isinstance(run.series[k], np.ndarray)
            assert np.array_equal(run.series[k], f["series"][k][()], equal_nan=True), k
            assert np.array_equal(run.series[k], cpp["series"][k], equal_nan=True), k
        assert np.array_equal(run.series["time"], run.times)  # series_interval = output_interval here


def test_context_manager_closes_the_file_and_file_stays_reachable(cavity_run):
    with fvpm.open_run(cavity_run) as run:
        assert isinstance(run.file, h5py.File) and run.file.mode == "r"
        assert run.file["snapshots/000000/position"].shape == run.snapshot(0)["position"].shape
        assert not run.closed
    assert run.closed and not run.file.id.valid
    assert "closed" in repr(run)
    assert len(run.series["time"]) == 4  # the series were read at open
    run2 = fvpm.open_run(cavity_run)
    run2.close()
    assert run2.closed


def test_positional_index_differs_from_output_index_without_intermediate_snapshots(tmp_path):
    # output.snapshots = false keeps only the first and the last output: positions 0, 1 are outputs 0, 4.
    out = tmp_path / "tg.h5"
    overrides = ["discretisation.nx=12", "time.end=0.04", "time.output_interval=0.01", "output.snapshots=false"]
    assert fvpm.run(TG, overrides=overrides, out=str(out)) == 0
    with fvpm.open_run(out) as run, h5py.File(out, "r") as f:
        assert len(run) == len(f["snapshots"]) == 2
        assert [s.index for s in run] == [int(g) for g in sorted(f["snapshots"])] == [0, 4]
        assert run.snapshot(-1).time == pytest.approx(0.04 * run.time_scale, rel=1e-12)
        assert len(run.series["time"]) == 5  # the series keep every output


def test_walls_are_read_when_the_file_has_them(cavity_run, tmp_path):
    # The /walls/NNNNNN/{points, lines, wall} layout, only beside snapshot 000002 (the run's own
    # walls removed first: as in a schema-3 file continued by a schema-4 resume).
    copy = tmp_path / "with_walls.h5"
    shutil.copy(cavity_run, copy)
    points = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    lines = np.array([[0, 1], [1, 2], [2, 3], [3, 0]], dtype=np.int64)
    wall = np.array([0, 0, 0, 1], dtype=np.int32)
    with h5py.File(copy, "a") as f:
        del f["walls"]
        g = f.create_group("walls/000002")
        g["points"], g["lines"], g["wall"] = points, lines, wall
    with fvpm.open_run(copy) as run:
        assert run.snapshot(0).walls is None
        w = run.snapshot(2).walls
        assert set(w) == {"points", "lines", "wall"}
        assert np.array_equal(w["points"], points) and np.array_equal(w["lines"], lines)
        assert np.array_equal(w["wall"], wall) and w["wall"].dtype == np.int32


def test_unreadable_files_raise_run_file_error_naming_them(tmp_path):
    with pytest.raises(fvpm.RunFileError, match="no such file") as info:
        fvpm.open_run(tmp_path / "absent.h5")
    assert isinstance(info.value, OSError) and "absent.h5" in str(info.value)
    notes = tmp_path / "notes.h5"
    notes.write_text("not HDF5\n")
    with pytest.raises(fvpm.RunFileError, match="not an HDF5 file") as info:
        fvpm.open_run(notes)
    assert str(notes) in str(info.value)
    with h5py.File(tmp_path / "foreign.h5", "w") as f:
        f["x"] = [1.0]
    with pytest.raises(fvpm.RunFileError, match="not an fvpm run file"):
        fvpm.open_run(tmp_path / "foreign.h5")


def test_code_written_for_the_bare_h5py_file_keeps_working(cavity_run):
    # open_run returned an h5py.File before: root attributes, paths and `in` behave as there.
    with fvpm.open_run(str(cavity_run)) as f, h5py.File(cavity_run, "r") as h:
        assert f.attrs["status"] == "completed" and f.attrs["case_type"] == "lid_driven_cavity"
        assert np.array_equal(f["series/time"][()], h["series/time"][()])
        assert f["snapshots/000000/position"].shape == h["snapshots/000000/position"].shape
        assert "series" in f and "no_such_group" not in f
