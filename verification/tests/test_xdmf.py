"""RUN.xdmf opened with the VTK XDMF readers ParaView uses (ctest xdmf_paraview, label python).

ctest sets FVPM_BINARY, FVPM_SOURCE_DIR and OMP_NUM_THREADS=1. Short runs of the lid-driven
cavity, the oscillating tank and the dam break (its gate moves) are read back with VTK's XDMF 2
reader (ParaView's "XDMF Reader") and its Xdmf3 reader, and everything the readers return is
checked against the HDF5 file read with h5py: times, point counts and coordinates, array names and
values, the wall line cells. `fvpm export` is checked on a file of the previous schema (particles
only) and on a moved pair. A second test renders one frame with pvbatch under an Xvfb server it
starts itself (skipped, with the reason, when no X server can be started).
"""
import os
import re
import shutil
import signal
import subprocess
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pytest

vtk_xdmf2 = pytest.importorskip("vtkmodules.vtkIOXdmf2", reason="python3-paraview (VTK's XDMF readers) not installed")
vtk_xdmf3 = pytest.importorskip("vtkmodules.vtkIOXdmf3")
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402
from vtkmodules.vtkCommonDataModel import VTK_POLY_LINE, VTK_POLY_VERTEX, vtkCompositeDataSet  # noqa: E402
from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline  # noqa: E402

SOURCE_DIR = Path(os.environ.get("FVPM_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BINARY = os.environ.get("FVPM_BINARY", str(SOURCE_DIR / "build" / "fvpm"))

# Coarse, short runs with three outputs each (t = 0, one interval, the end).
RUNS = {
    "cavity": ("lid_driven_cavity.toml", ["discretisation.nx=16", "time.end=0.2", "time.output_interval=0.1"]),
    "tank": ("oscillating_tank.toml", ["discretisation.nx=16", "time.end=0.2", "time.output_interval=0.1"]),
    "dam": ("dam_break.toml", ["discretisation.nx=16", "time.end=0.02", "time.output_interval=0.01"]),
}
# Values pass through the XDMF readers unchanged (HDF5 doubles into VTK doubles): exact equality,
# except the support radius, which the XDMF 2 reader evaluates as 0 * field + R in double.
EXACT = 0.0


def fvpm(*args):
    return subprocess.run([BINARY, *args], capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("xdmf")
    files = {}
    for name, (case, sets) in RUNS.items():
        h5 = out / f"{name}.h5"
        args = ["run", str(SOURCE_DIR / "cases" / case), "--quiet", "--out", str(h5)]
        for s in sets:
            args += ["--set", s]
        r = fvpm(*args)
        assert r.returncode == 0, r.stderr
        files[name] = h5
    return files


def snapshots(h5):
    """[(group name, h5py group)] of the file's snapshots in index order."""
    return sorted(h5["snapshots"].items())


def reader_output(cls, xdmf):
    """{time: {block name: dataset}} as the reader delivers every time step (deep copies)."""
    r = cls()
    r.SetFileName(str(xdmf))
    r.UpdateInformation()
    times = r.GetOutputInformation(0).Get(vtkStreamingDemandDrivenPipeline.TIME_STEPS())
    out = {}
    for t in times:
        r.UpdateTimeStep(t)
        mb = r.GetOutputDataObject(0)
        blocks = {}
        for b in range(mb.GetNumberOfBlocks()):
            name = re.sub(r"\[\d+\]$", "", mb.GetMetaData(b).Get(vtkCompositeDataSet.NAME()))
            copy = mb.GetBlock(b).NewInstance()
            copy.DeepCopy(mb.GetBlock(b))
            blocks[name] = copy
        out[t] = blocks
    return out


def point_arrays(ds):
    pd = ds.GetPointData()
    return {pd.GetArrayName(k): vtk_to_numpy(pd.GetArray(k)) for k in range(pd.GetNumberOfArrays())}


def check_particles(ds, group, support_radius):
    """The particles block against /snapshots/NNNNNN: points, every dataset as a point array."""
    x = group["position"][()]
    n = x.shape[0]
    assert ds.GetNumberOfPoints() == n
    pts = vtk_to_numpy(ds.GetPoints().GetData())
    assert np.array_equal(pts[:, :2], x) and not pts[:, 2].any()
    arrays = point_arrays(ds)
    expected = {k for k in group if k != "position"}
    if support_radius is not None:
        expected.add("support_radius")
    assert set(arrays) == expected
    for name in expected - {"support_radius"}:
        ref = group[name][()]
        got = arrays[name]
        if ref.ndim == 2:  # 2-component vectors: the XDMF 2 reader pads them to 3 with zeros
            assert got.shape[1] in (2, 3), name
            assert not got[:, 2:].any(), name
            got = got[:, :2]
        assert got.shape == ref.shape, name
        assert np.abs(got - ref).max(initial=0.0) <= EXACT, name
    if support_radius is not None:
        assert np.allclose(arrays["support_radius"], support_radius, rtol=1e-15, atol=0)
    return arrays


def check_walls(ds, walls):
    """The walls block against /walls/NNNNNN: points, one two-node cell per segment, the wall index."""
    points, lines, wall = walls["points"][()], walls["lines"][()], walls["wall"][()]
    assert ds.GetNumberOfPoints() == points.shape[0]
    assert np.array_equal(vtk_to_numpy(ds.GetPoints().GetData())[:, :2], points)
    assert ds.GetNumberOfCells() == lines.shape[0]
    for c in range(ds.GetNumberOfCells()):
        # XDMF Polyline cells arrive as VTK poly-lines; with two nodes each, every one is a segment.
        assert ds.GetCellType(c) == VTK_POLY_LINE
        ids = ds.GetCell(c).GetPointIds()
        assert [ids.GetId(k) for k in range(ids.GetNumberOfIds())] == lines[c].tolist()
    cd = ds.GetCellData()
    assert np.array_equal(vtk_to_numpy(cd.GetArray("wall")), wall)


@pytest.mark.parametrize("name", RUNS)
def test_xdmf2_reader_sees_every_snapshot_and_the_walls(runs, name):
    h5path = runs[name]
    xdmf = h5path.with_suffix(".xdmf")
    assert xdmf.exists() and not Path(str(xdmf) + ".tmp").exists()
    out = reader_output(vtk_xdmf2.vtkXdmfReader, xdmf)
    with h5py.File(h5path, "r") as f:
        assert f.attrs["schema_version"] == "4"
        R = f.attrs["support_radius"]
        assert R == pytest.approx(2 * 0.8 * f.attrs["dx"] if name != "dam" else 2 * 0.6 * f.attrs["dx"], rel=1e-12)
        snaps = snapshots(f)
        assert len(snaps) == 3
        times = [g.attrs["time"] / f.attrs["time_scale"] for _, g in snaps]
        assert list(out) == pytest.approx(times, rel=1e-15, abs=0)
        for (index, group), t in zip(snaps, out):
            blocks = out[t]
            assert set(blocks) == {"particles", "walls"}
            particles = blocks["particles"]
            assert particles.GetNumberOfCells() == group["position"].shape[0]
            for c in range(particles.GetNumberOfCells()):  # one (poly)vertex cell per particle, in row order
                assert particles.GetCellType(c) == VTK_POLY_VERTEX
                assert particles.GetCell(c).GetPointIds().GetNumberOfIds() == 1
                assert particles.GetCell(c).GetPointIds().GetId(0) == c
            check_particles(particles, group, R)
            check_walls(blocks["walls"], f["walls"][index])


def test_the_walls_are_those_of_the_snapshot_time(runs):
    # The dam-break gate (wall 1) is lifted at gate.speed from t = 0; the tank (wall 0) stays.
    with h5py.File(runs["dam"], "r") as f:
        speed = tomllib.loads(f.attrs["case_file"])["gate"]["speed"]
        walls0 = f["walls/000000"]
        gate = walls0["wall"][()] == 1
        gate_points = np.unique(walls0["lines"][()][gate].ravel())
        for index, group in snapshots(f):
            t = group.attrs["time"]
            assert t > 0 or index == "000000"
            w = f["walls"][index]
            assert np.array_equal(w["lines"][()], walls0["lines"][()])
            shift = w["points"][()] - walls0["points"][()]
            moved = np.zeros(len(shift), bool)
            moved[gate_points] = True
            assert not shift[~moved].any()
            assert np.allclose(shift[moved], [0.0, speed * t], rtol=0, atol=1e-12)
    # The reader delivers the moved gate at the last time.
    out = reader_output(vtk_xdmf2.vtkXdmfReader, runs["dam"].with_suffix(".xdmf"))
    last = out[max(out)]["walls"]
    with h5py.File(runs["dam"], "r") as f:
        check_walls(last, f["walls/000002"])


@pytest.mark.parametrize("name", ["cavity", "tank"])
def test_xdmf3_reader_sees_the_same_arrays(runs, name):
    # The Xdmf3 readers (ParaView's Xdmf3ReaderS/T) need the absolute path (with a bare file name
    # they look for "RUN.xdmfRUN.h5"), give Polyvertex topologies without a connectivity no cells,
    # keep 2-component vectors at 2 and skip the support_radius Function.
    xdmf = runs[name].with_suffix(".xdmf").resolve()
    out = reader_output(vtk_xdmf3.vtkXdmf3Reader, xdmf)
    with h5py.File(runs[name], "r") as f:
        snaps = snapshots(f)
        assert list(out) == pytest.approx([g.attrs["time"] / f.attrs["time_scale"] for _, g in snaps], rel=1e-15)
        for (index, group), t in zip(snaps, out):
            check_particles(out[t]["particles"], group, None)
            check_walls(out[t]["walls"], f["walls"][index])


def test_export_of_a_previous_schema_file_and_a_moved_pair(runs, tmp_path):
    old = tmp_path / "old.h5"
    shutil.copy(runs["cavity"], old)
    with h5py.File(old, "r+") as f:  # as schema 3 wrote it: no walls, no support radius
        del f["walls"]
        del f.attrs["support_radius"]
        f.attrs["schema_version"] = "3"
        n = len(f["snapshots"])
    assert not old.with_suffix(".xdmf").exists()
    r = fvpm("export", str(old))
    assert r.returncode == 0, r.stderr
    assert f"({n} snapshots" in r.stdout
    out = reader_output(vtk_xdmf2.vtkXdmfReader, old.with_suffix(".xdmf"))
    assert len(out) == n
    with h5py.File(old, "r") as f:
        for (_, group), t in zip(snapshots(f), out):
            assert set(out[t]) == {"particles"}
            check_particles(out[t]["particles"], group, None)

    # The pair moved together to another folder still opens (the reference is relative).
    moved = tmp_path / "elsewhere"
    moved.mkdir()
    for p in (runs["tank"], runs["tank"].with_suffix(".xdmf")):
        shutil.copy(p, moved / p.name)
    out = reader_output(vtk_xdmf2.vtkXdmfReader, moved / "tank.xdmf")
    with h5py.File(moved / "tank.h5", "r") as f:
        _, last = snapshots(f)[-1]
        check_particles(out[max(out)]["particles"], last, f.attrs["support_radius"])

    # Not a run file: exit 2, nothing written.
    bogus = tmp_path / "bogus.h5"
    with h5py.File(bogus, "w") as f:
        f["x"] = np.zeros(3)
    for path, reason in ((tmp_path / "absent.h5", "absent.h5"), (bogus, "not an fvpm run file")):
        r = fvpm("export", str(path))
        assert r.returncode == 2 and reason in r.stderr, r.stderr
        assert not path.with_suffix(".xdmf").exists()


def test_a_resumed_run_describes_every_snapshot(runs, tmp_path):
    # `fvpm resume` continues the file and its XDMF: the old snapshots and the new one.
    h5 = tmp_path / "cavity.h5"
    shutil.copy(runs["cavity"], h5)
    r = fvpm("resume", str(h5), "--set", "time.end=0.3", "--quiet")
    assert r.returncode == 0, r.stderr
    out = reader_output(vtk_xdmf2.vtkXdmfReader, h5.with_suffix(".xdmf"))
    with h5py.File(h5, "r") as f:
        snaps = snapshots(f)
        assert len(snaps) == 4 == len(out)
        for (index, group), t in zip(snaps, out):
            assert t == pytest.approx(group.attrs["time"] / f.attrs["time_scale"], rel=1e-15)
            check_particles(out[t]["particles"], group, f.attrs["support_radius"])
            check_walls(out[t]["walls"], f["walls"][index])


class Xvfb:
    """An Xvfb server on a free display (the server picks it and reports it through -displayfd)."""

    def __init__(self):
        self.proc = None
        self.display = None
        self.reason = ""
        xvfb = shutil.which("Xvfb")
        if xvfb is None:
            self.reason = "Xvfb not installed (Debian package xvfb)"
            return
        read_fd, write_fd = os.pipe()
        try:
            self.proc = subprocess.Popen([xvfb, "-displayfd", str(write_fd), "-nolisten", "tcp", "-screen", "0",
                                          "640x480x24"], pass_fds=(write_fd,), stdout=subprocess.DEVNULL,
                                         stderr=subprocess.PIPE, start_new_session=True)
        finally:
            os.close(write_fd)
        with os.fdopen(read_fd) as r:  # the display number and a newline once the server is ready
            number = r.readline().strip()
        if not number.isdigit():
            err = self.proc.stderr.read(2000).decode(errors="replace") if self.proc.poll() is not None else ""
            self.reason = f"Xvfb did not start: {err.strip() or 'no display number reported'}"
            self.stop()
            return
        self.display = f":{number}"
        probe = shutil.which("xdpyinfo")
        if probe is None:
            self.reason = "xdpyinfo not installed (Debian package x11-utils)"
        else:
            r = subprocess.run([probe, "-display", self.display], capture_output=True, text=True, timeout=30)
            if r.returncode != 0:
                self.reason = f"X server {self.display} not reachable: {r.stderr.strip()}"
        if self.reason:
            self.stop()

    def stop(self):
        if self.proc is not None and self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self.proc = None


RENDER = """
import sys
from paraview.simple import *
reader = XDMFReader(FileNames=[sys.argv[1]])
reader.UpdatePipeline(max(reader.TimestepValues))
# The XDMF 2 reader names the blocks of the k-th time "particles[k]", "walls[k]" (selector names
# without the brackets): find them in the data hierarchy.
tree = reader.GetDataInformation().DataInformation.GetHierarchy()
names = [tree.GetNodeName(n) for n in tree.GetChildNodes(0)]
block = lambda stem: ["/Root/" + next(n for n in names if n.startswith(stem))]
particles = ExtractBlock(Input=reader, Selectors=block("particles"))
view = CreateView("RenderView")
view.ViewSize = [400, 300]
view.ViewTime = max(reader.TimestepValues)
d = Show(particles, view)
d.SetRepresentationType("Point Gaussian")
d.GaussianRadius = float(sys.argv[3])
ColorBy(d, ("POINTS", "pressure"))
d.RescaleTransferFunctionToDataRange(True)
walls = ExtractBlock(Input=reader, Selectors=block("walls"))
w = Show(walls, view)
w.ColorArrayName = ["CELLS", ""]
w.AmbientColor = w.DiffuseColor = [0.0, 0.0, 0.0]
w.LineWidth = 2.0
view.ResetCamera()
SaveScreenshot(sys.argv[2], view, ImageResolution=[400, 300])
"""


def test_pvbatch_renders_a_frame(runs, tmp_path):
    pvbatch = shutil.which("pvbatch")
    if pvbatch is None:
        pytest.skip("pvbatch not installed (Debian package paraview)")
    server = Xvfb()
    if server.display is None:
        pytest.skip(server.reason)
    try:
        script = tmp_path / "render.py"
        script.write_text(RENDER)
        png = tmp_path / "frame.png"
        with h5py.File(runs["cavity"], "r") as f:
            radius = 0.5 * f.attrs["dx"]
        env = dict(os.environ, DISPLAY=server.display)
        # --disable-xdisplay-test: Debian's pvbatch 5.11 aborts in its start-up X display test
        # (SIGABRT in vtkXOpenGLRenderWindow::CreateAWindow, no message) although xdpyinfo reaches
        # the server; without the test the frame renders on the same Xvfb display.
        r = subprocess.run([pvbatch, "--disable-xdisplay-test", str(script), str(runs["cavity"].with_suffix(".xdmf").resolve()), str(png),
                            str(radius)], capture_output=True, text=True, timeout=180, env=env)
        assert r.returncode == 0, r.stdout + r.stderr
    finally:
        server.stop()
    import matplotlib.image

    img = matplotlib.image.imread(png)
    assert img.shape[:2] == (300, 400)
    colours = np.unique((img[..., :3] * 255).round().astype(np.uint8).reshape(-1, 3), axis=0)
    # Background, wall lines and a pressure colour map over 256 particles: many colours (a blank or
    # one-colour frame has 1 or 2).
    assert len(colours) >= 10, len(colours)
