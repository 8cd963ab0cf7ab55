"""Tests of the fvpm Python module (ctest label `python`).

ctest sets PYTHONPATH (build/python), FVPM_BINARY (the fvpm executable), FVPM_SOURCE_DIR and
OMP_NUM_THREADS=1.
"""
import os
import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest

import fvpm

SOURCE_DIR = Path(os.environ.get("FVPM_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BINARY = os.environ.get("FVPM_BINARY", str(SOURCE_DIR / "build" / "fvpm"))
TG = str(SOURCE_DIR / "cases" / "taylor_green.toml")
TG_SMALL = ["discretisation.nx=16", "time.end=0.05", "time.output_interval=0.05"]
COMPARED = ["error_L1", "error_L2", "kinetic_energy", "total_mass"]


def run_cli(tmp_path, case_file, overrides, name):
    """`fvpm run` of a case file with overrides; the completed run's h5py.File (read-only)."""
    out = tmp_path / name
    cmd = [BINARY, "run", case_file, "--out", str(out), "--quiet"]
    for o in overrides:
        cmd += ["--set", o]
    subprocess.run(cmd, check=True, capture_output=True)
    f = h5py.File(out, "r")
    assert f.attrs["status"] == "completed"
    return f


def cli_series(tmp_path, overrides, name="cli.h5"):
    """Run Taylor-Green with the executable and return /series/ as a dict of arrays."""
    with run_cli(tmp_path, TG, overrides, name) as f:
        return {k: f["series"][k][()] for k in f["series"]}


def test_taylor_green_matches_cli(tmp_path):
    cli = cli_series(tmp_path, TG_SMALL)
    sim = fvpm.Simulation(TG, overrides=TG_SMALL)
    r = sim.run()
    assert r["ok"], r["reason"]
    assert r["time"] == pytest.approx(sim.end_time, rel=1e-12)
    py = sim.series()
    assert py["step"] == cli["step"][-1]
    for k in COMPARED:
        assert py[k] == pytest.approx(cli[k][-1], rel=1e-12, abs=0.0), k


def test_run_follows_cli_output_schedule(tmp_path):
    # Several outputs: run() clips steps at the output times and refreshes there, like the CLI.
    overrides = ["discretisation.nx=16", "time.end=0.05", "time.output_interval=0.02"]
    cli = cli_series(tmp_path, overrides)
    sim = fvpm.Simulation(TG, overrides=overrides)
    assert sim.run(until=0.04)["ok"]  # stopping at an output time does not change the trajectory
    assert sim.time == pytest.approx(0.04, rel=1e-12)
    assert sim.run()["ok"]
    py = sim.series()
    assert py["step"] == cli["step"][-1]
    for k in COMPARED:
        assert py[k] == pytest.approx(cli[k][-1], rel=1e-12, abs=0.0), k


def cli_final_state(tmp_path, case_file, overrides, name):
    """Run the executable; the last snapshot's position, velocity and step, and the series rows."""
    with run_cli(tmp_path, case_file, overrides, name) as f:
        last = f["snapshots"][sorted(f["snapshots"])[-1]]
        rows = len(f["series/time"])
        return last["position"][()], last["velocity"][()], last.attrs["step"], rows


# Cases whose /series/ rows fall between outputs (sensors, gauges): the CLI ends steps at the series
# times and refreshes there, so Simulation.run() must too (the same run driver) to follow it.
PARITY_CASES = {
    "oscillating_tank": ("oscillating_tank.toml",
                         ["discretisation.nx=20", "correction.type=oger", "time.end=1.0",
                          "time.output_interval=0.5", "time.series_interval=0.05"]),
    "dam_break": ("dam_break.toml",
                  ["discretisation.nx=10", "tank.height=2.2", "correction.type=lind", "time.end=0.05",
                   "time.output_interval=0.025", "time.series_interval=0.005"]),
}


@pytest.mark.parametrize("case", sorted(PARITY_CASES))
def test_run_is_bit_identical_to_cli_with_series_between_outputs(tmp_path, case):
    toml, overrides = PARITY_CASES[case]
    case_file = str(SOURCE_DIR / "cases" / toml)
    x_cli, u_cli, step_cli, rows = cli_final_state(tmp_path, case_file, overrides, case + ".h5")
    sim = fvpm.Simulation(case_file, overrides=overrides)
    assert rows > 2 * (sim.end_time / sim.output_interval) + 1  # series rows between the outputs
    r = sim.run()
    assert r["ok"], r["reason"]
    assert sim.steps == step_cli
    assert np.array_equal(sim.position, x_cli), case
    assert np.array_equal(sim.velocity, u_cli), case


def test_fields_and_invariants():
    sim = fvpm.Simulation(TG, overrides=TG_SMALL)
    n = sim.size
    assert n == 16 * 16
    assert sim.case_type == "taylor_green"
    assert sim.correction_type == "none"
    assert sim.time == 0.0 and sim.steps == 0
    ok, reason = sim.step()
    assert ok, reason
    assert sim.steps == 1 and sim.time > 0.0
    for name in ["position", "velocity", "transport_velocity", "correction_velocity"]:
        a = getattr(sim, name)
        assert isinstance(a, np.ndarray) and a.shape == (n, 2) and a.dtype == np.float64, name
        assert np.all(np.isfinite(a)), name
    for name in ["pressure", "density", "volume", "mass"]:
        a = getattr(sim, name)
        assert isinstance(a, np.ndarray) and a.shape == (n,) and a.dtype == np.float64, name
        assert np.all(np.isfinite(a)), name
    assert sim.volume.sum() == pytest.approx(1.0, rel=0, abs=1e-12)  # periodic unit box (GCL volumes)
    assert np.all(sim.mass > 0.0)
    assert np.all((sim.position >= 0.0) & (sim.position <= 1.0))
    # Arrays are copies: changing one does not touch the solver.
    x = sim.position
    x[:] = -1.0
    assert np.all(sim.position >= 0.0)
    # No correction: the transport velocity is the fluid velocity after a refresh.
    sim.refresh()
    assert np.array_equal(sim.transport_velocity, sim.velocity)
    assert np.all(sim.correction_velocity == 0.0)


def test_from_string():
    sim = fvpm.Simulation.from_string('[case]\ntype = "taylor_green"\n', overrides=["discretisation.nx=12"])
    assert sim.size == 144
    series = sim.series()
    assert series["total_volume"] == pytest.approx(1.0, abs=1e-12)
    assert series["error_L2"] == pytest.approx(0.0, abs=1e-12)  # the exact initial field


def test_bad_input_raises_config_error():
    with pytest.raises(fvpm.ConfigError, match="discretisation.nx") as info:
        fvpm.Simulation(TG, overrides=["discretisation.nx=0"])
    e = info.value
    assert isinstance(e, ValueError)
    assert e.key == "discretisation.nx"
    assert e.file == TG
    assert e.reason and e.reason in str(e)
    with pytest.raises(fvpm.ConfigError, match="no_such_key"):
        fvpm.Simulation(TG, overrides=["time.no_such_key=1"])
    with pytest.raises(fvpm.ConfigError, match="text.toml"):
        fvpm.Simulation.from_string("[case\n", name="text.toml")
    with pytest.raises(fvpm.ConfigError):
        fvpm.Simulation(str(SOURCE_DIR / "cases" / "does_not_exist.toml"))


def test_flow_errors_known_answer():
    rng = np.random.default_rng(1)
    ue = rng.normal(size=(50, 2))
    pe = rng.normal(size=50)
    e = fvpm.flow_errors(1.1 * ue, ue, pe + 3.0, pe, np.abs(ue).max())
    assert set(e) == {"L1", "L2", "Linf", "decay", "pressure_L2"}
    assert e["L1"] == pytest.approx(0.1, rel=1e-12)
    assert e["L2"] == pytest.approx(0.1, rel=1e-12)
    assert e["Linf"] == pytest.approx(0.1, rel=1e-12)
    assert e["pressure_L2"] == pytest.approx(0.0, abs=1e-12)  # means are removed
    amp = np.linalg.norm(ue, axis=1).max()
    assert fvpm.flow_errors(ue, ue, pe, pe, amp)["decay"] == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError):
        fvpm.flow_errors(ue[:, 0], ue, pe, pe, 1.0)
    with pytest.raises(ValueError):
        fvpm.flow_errors(ue, ue[:10], pe, pe, 1.0)


def test_registries():
    assert {"none", "oger", "lind", "nestor"} <= set(fvpm.methods())
    assert "taylor_green" in fvpm.cases()


def test_run_and_open_run(tmp_path):
    out = tmp_path / "tg.h5"
    assert fvpm.run(TG, overrides=TG_SMALL, out=str(out)) == 0
    with fvpm.open_run(str(out)) as run:
        assert run.status == "completed"
        assert run.case_type == "taylor_green"
        assert run.snapshot(0)["position"].shape == (256, 2)
        assert run.file["snapshots/000000/position"].shape == (256, 2)
    assert fvpm.run(TG, overrides=["discretisation.nx=0"], out=str(tmp_path / "bad.h5")) == 2
    assert not (tmp_path / "bad.h5").exists()
    # Continued to twice the end time, in the same file.
    assert fvpm.resume(str(out), end=0.1) == 0
    with fvpm.open_run(str(out)) as run:
        assert run.status == "completed" and run.attrs["resumes"] == 1
        assert abs(run.series["time"][-1] - 0.1) < 1e-12 and len(run.series["time"]) == 3
    assert fvpm.resume(str(out), end=0.1) == 2  # already there


def test_readers_follow_the_field_table(tmp_path):
    out = tmp_path / "tg.h5"
    assert fvpm.run(TG, overrides=TG_SMALL, out=str(out)) == 0
    sim = fvpm.Simulation(TG, overrides=TG_SMALL)
    assert sim.run()["ok"]
    run = fvpm.read_run(str(out))
    assert run["schema_version"] == 4
    assert run["attributes"]["status"] == "completed" and run["attributes"]["particles"] == 256
    with h5py.File(out, "r") as f:
        assert np.array_equal(run["series"]["kinetic_energy"], f["series/kinetic_energy"][()])
    snap = fvpm.read_snapshot(str(out))
    assert snap["index"] == 1 and snap["attributes"]["time"] == pytest.approx(0.05, rel=1e-12)
    names = [name for name, _, _ in fvpm.snapshot_fields()]
    assert sorted(snap["fields"]) == sorted(names)
    for name, shape, doc in fvpm.snapshot_fields():
        # dataset name = Simulation property = the name in the docstrings
        stored, live = snap["fields"][name], getattr(sim, name)
        assert stored.dtype == live.dtype and stored.shape == live.shape, name
        assert np.array_equal(stored, live), name
        assert shape == ("(N, 2)" if live.ndim == 2 else "(N,)")
        assert f"    {name} {shape}: {doc}" in fvpm.__doc__, name
        assert getattr(fvpm.Simulation, name).__doc__.startswith(doc), name
    assert np.array_equal(sim.id, np.arange(sim.size)) and sim.id.dtype == np.int64
    assert np.array_equal(fvpm.read_snapshot(str(out), 0)["fields"]["id"], sim.id)


def test_unreadable_run_files_raise_run_file_error(tmp_path):
    text = tmp_path / "notes.h5"
    text.write_text("not HDF5\n")
    with pytest.raises(fvpm.RunFileError, match="not an HDF5 file") as info:
        fvpm.read_run(str(text))
    assert isinstance(info.value, OSError) and str(text) in str(info.value)
    with pytest.raises(fvpm.RunFileError, match="no such file"):
        fvpm.read_snapshot(str(tmp_path / "absent.h5"))
    with h5py.File(tmp_path / "foreign.h5", "w") as f:
        f["x"] = [1.0]
    with pytest.raises(fvpm.RunFileError, match="not an fvpm run file"):
        fvpm.read_snapshot(str(tmp_path / "foreign.h5"))


def test_compare_series_and_arrival_time_known_answers():
    # A straight-line reference (linear interpolation is exact) and the line plus alternating +-0.2.
    ref_t = np.arange(11.0)
    t = 0.05 + 0.1 * np.arange(100)
    v = 2 * t + np.where(np.arange(100) % 2, -0.2, 0.2)
    c = fvpm.compare_series(t, v, ref_t, 2 * ref_t, 2.0, 5.0)
    assert c["samples"] == 30
    assert abs(c["rms"] - 0.2) < 1e-12 and abs(c["max"] - 0.2) < 1e-12
    assert abs(c["ref_peak"] - 10.0) < 1e-12 and abs(c["ref_peak_time"] - 5.0) < 1e-12
    b = fvpm.compare_series(t, 2 * t, ref_t, 2 * ref_t, band_lo=(ref_t, 2 * ref_t - 0.1),
                            band_hi=(ref_t, 2 * ref_t + 0.1))
    assert b["band_fraction"] == 1.0
    assert abs(fvpm.arrival_time([0, 1, 2, 3], [0, 0, 1, 1], 0.5) - 1.5) < 1e-12
    assert np.isnan(fvpm.arrival_time([0, 1], [0, 0], 0.5))
    with pytest.raises(ValueError, match="strictly increasing"):
        fvpm.compare_series([0, 1, 1], [0, 0, 0], ref_t, ref_t)
    with pytest.raises(ValueError, match="both band_lo and band_hi"):
        fvpm.compare_series(t, v, ref_t, ref_t, band_lo=(ref_t, ref_t))
