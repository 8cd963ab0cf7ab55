#!/usr/bin/python3
"""Animate a run file: every snapshot drawn as particles coloured by a field.

Usage: /usr/bin/python3 scripts/animate_run.py RUN.h5 [--field pressure|speed|correction|volume]
                                               [--out FILE.gif|FILE.mp4] [--fps N]

Each snapshot is one frame (matplotlib, Agg): the particles as discs of their own area (radius
sqrt(V_i/pi)) coloured by the field (pressure p_i; speed |u_i|; correction |delta_i|, the
transport velocity correction; volume V_i), with ONE colour range for the whole run (the 1st and
99th percentiles of the field over every snapshot, so that a few extreme particles do not wash out
the rest; the colour bar says so), the walls when the file has them (/walls/NNNNNN/{points, lines,
wall}) or else the domain box when the root attributes give one (domain = [x0, x1, y0, y1], or
domain_min and domain_max), and the time in case units in the title. The axes are fixed over the
run. GIF through Pillow (python3-pil), MP4 through ffmpeg (Debian's ffmpeg) when it is installed.
The default output is RUN_<field>.gif beside the run file; the file appears only once complete.

Exit status: 0 done; 2 bad input (missing or unreadable run file, no snapshots, a field the file
lacks, bad --fps or output suffix), nothing written; 1 the encoder is missing or failed.
The fvpm module is taken from PYTHONPATH or, failing that, from the build tree (build/python
beside this script's folder).
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

from find_fvpm import import_fvpm  # noqa: E402  (scripts/find_fvpm.py, beside this file)

fvpm = import_fvpm("animate_run")

# field -> (datasets it needs, colour-bar label, colour map)
FIELDS = {
    "pressure": ("pressure", "pressure p", "coolwarm"),
    "speed": ("velocity", "speed |u|", "viridis"),
    "correction": ("correction_velocity", "transport velocity correction |δẋ|", "magma"),
    "volume": ("volume", "volume V", "cividis"),
}
PERCENTILES = (1.0, 99.0)
FRAME_PIXELS = (800, 640)  # even, as yuv420p MP4 needs
DPI = 100


class BadInput(Exception):
    """Bad input: exit status 2, nothing written."""


class EncoderError(Exception):
    """A missing or failing encoder: exit status 1, nothing written."""


def field_values(snap, field):
    """The field's per-particle values, (N,) float64."""
    dataset = FIELDS[field][0]
    if dataset not in snap:
        raise BadInput(f"{snap.name} has no dataset '{dataset}' (needed for --field {field})")
    a = np.asarray(snap[dataset], dtype=np.float64)
    return np.linalg.norm(a, axis=1) if a.ndim == 2 else a


def domain_box(attrs):
    """(x0, x1, y0, y1) from the root attributes, or None if the file gives none."""
    for key in ("domain", "domain_box"):
        if key in attrs:
            v = np.ravel(attrs[key]).astype(float)
            if v.size == 4:
                return tuple(v)
    if "domain_min" in attrs and "domain_max" in attrs:
        lo, hi = np.ravel(attrs["domain_min"]).astype(float), np.ravel(attrs["domain_max"]).astype(float)
        if lo.size == 2 and hi.size == 2:
            return (lo[0], hi[0], lo[1], hi[1])
    return None


def wall_segments(walls):
    """The wall lines as (K, 2, 2) end points."""
    pts, lines = np.asarray(walls["points"], dtype=float), np.asarray(walls["lines"], dtype=np.int64)
    if pts.ndim != 2 or pts.shape[1] != 2 or lines.ndim != 2 or lines.shape[1] != 2 or \
            (lines.size and (lines.min() < 0 or lines.max() >= len(pts))):
        raise BadInput("malformed /walls/ group (points (M, 2), lines (K, 2) indices into points)")
    return pts[lines]


def scan(run, field):
    """One pass over the run: the colour range and the axis limits, fixed for every frame."""
    values, lo, hi, r_max = [], np.array([np.inf, np.inf]), np.array([-np.inf, -np.inf]), 0.0
    for snap in run:
        v = field_values(snap, field)
        values.append(v[np.isfinite(v)])
        x = np.asarray(snap["position"], dtype=float)
        vol = np.asarray(snap["volume"], dtype=float)
        if len(x):
            lo, hi = np.minimum(lo, x.min(axis=0)), np.maximum(hi, x.max(axis=0))
            r_max = max(r_max, float(np.sqrt(np.nanmax(np.abs(vol)) / np.pi)))
        w = snap.walls
        if w is not None and "points" in w and len(w["points"]):
            p = np.asarray(w["points"], dtype=float)
            lo, hi = np.minimum(lo, p.min(axis=0)), np.maximum(hi, p.max(axis=0))
    box = domain_box(run.attrs)
    if box is not None:
        lo, hi = np.minimum(lo, [box[0], box[2]]), np.maximum(hi, [box[1], box[3]])
    if not np.all(np.isfinite(lo)):
        raise BadInput("the snapshots hold no particles")
    all_values = np.concatenate(values)
    if all_values.size == 0:
        vmin, vmax = 0.0, 1.0
    else:
        vmin, vmax = (float(x) for x in np.percentile(all_values, PERCENTILES))
    if not vmax > vmin:  # a uniform field: a range around it, so that the colour is defined
        pad = max(abs(vmin) * 1e-6, 1e-12)
        vmin, vmax = vmin - pad, vmax + pad
    margin = r_max + 0.02 * float(np.max(hi - lo))
    return (vmin, vmax), (lo - margin, hi + margin)


def frames(run, field, title):
    """Yields every snapshot's frame as an (H, W, 4) uint8 RGBA array."""
    # matplotlib (the slowest import) only once the input has been checked: bad input fails fast.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection, LineCollection
    from matplotlib.colors import Normalize
    from matplotlib.patches import Rectangle

    (vmin, vmax), (lo, hi) = scan(run, field)
    label, cmap = FIELDS[field][1], FIELDS[field][2]
    fig = plt.figure(figsize=(FRAME_PIXELS[0] / DPI, FRAME_PIXELS[1] / DPI), dpi=DPI)
    ax = fig.add_axes([0.08, 0.08, 0.72, 0.82])
    cax = fig.add_axes([0.84, 0.08, 0.03, 0.82])
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="box")
    ax.apply_aspect()  # the colour bar as tall as the (equal-aspect) plot
    pos = ax.get_position()
    cax.set_position([pos.x1 + 0.03, pos.y0, 0.03, pos.height])
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    norm = Normalize(vmin, vmax)
    discs = EllipseCollection([], [], [], units="xy", offsets=np.zeros((0, 2)),
                              offset_transform=ax.transData, cmap=cmap, norm=norm, linewidths=0)
    ax.add_collection(discs)
    cb = fig.colorbar(discs, cax=cax)
    cb.set_label(label)
    fig.text(0.02, 0.02, f"colour range fixed over the run: the {PERCENTILES[0]:g}-{PERCENTILES[1]:g} percentile "
             f"of {field} over every snapshot; discs of the particles' areas", fontsize=8, color="0.3")
    walls = LineCollection([], colors="black", linewidths=1.5, zorder=3)
    ax.add_collection(walls)
    box = domain_box(run.attrs)
    if box is not None:
        ax.add_patch(Rectangle((box[0], box[2]), box[1] - box[0], box[3] - box[2], fill=False,
                               edgecolor="0.3", linestyle="--", linewidth=1.0, zorder=2))
    heading = ax.set_title("")
    n = len(run)
    for k, snap in enumerate(run):
        x = np.asarray(snap["position"], dtype=float)
        d = 2.0 * np.sqrt(np.abs(np.asarray(snap["volume"], dtype=float)) / np.pi)  # disc of area V
        # EllipseCollection keeps its sizes from construction: replace it each frame.
        discs.remove()
        discs = EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=x, offset_transform=ax.transData,
                                  cmap=cmap, norm=norm, linewidths=0)
        discs.set_array(field_values(snap, field))
        ax.add_collection(discs)
        w = snap.walls
        walls.set_segments(wall_segments(w) if w is not None and "lines" in w else [])
        heading.set_text(f"{title}   t = {snap.time / run.time_scale:.4g} (case time units)   "
                         f"snapshot {k + 1}/{n}")
        fig.canvas.draw()
        yield np.asarray(fig.canvas.buffer_rgba()).copy()
    plt.close(fig)


def write_gif(images, path, fps):
    try:
        from PIL import Image
    except ImportError as e:
        raise EncoderError(f"GIF output needs Pillow (Debian package python3-pil): {e}") from None
    pictures = [Image.fromarray(a, "RGBA").convert("RGB").quantize(colors=256) for a in images]
    # disposal 1 and no optimisation: every snapshot stays one full frame
    pictures[0].save(path, format="GIF", save_all=True, append_images=pictures[1:],
                     duration=max(1, round(1000 / fps)), loop=0, optimize=False, disposal=1)


def write_mp4(images, path, fps, ffmpeg):
    it = iter(images)
    first = next(it)
    h, w = first.shape[:2]
    cmd = [ffmpeg, "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgba", "-s", f"{w}x{h}",
           "-r", str(fps), "-i", "-", "-an", "-pix_fmt", "yuv420p", "-f", "mp4", path]
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        for a in [first, *it]:
            proc.stdin.write(a.tobytes())
        proc.stdin.close()
    except BrokenPipeError:
        pass
    err = proc.stderr.read().decode(errors="replace")
    if proc.wait() != 0:
        raise EncoderError(f"ffmpeg failed (status {proc.returncode}): {err.strip()}")


def animate(args):
    if not os.path.isfile(args.run):
        raise BadInput(f"run file '{args.run}' not found")
    if not args.fps > 0:
        raise BadInput(f"--fps must be positive (got {args.fps:g})")
    out = args.out or os.path.splitext(args.run)[0] + f"_{args.field}.gif"
    kind = os.path.splitext(out)[1].lower()
    if kind not in (".gif", ".mp4"):
        raise BadInput(f"--out '{out}': the suffix must be .gif or .mp4")
    if not os.path.isdir(os.path.dirname(os.path.abspath(out))):
        raise BadInput(f"--out '{out}': folder '{os.path.dirname(os.path.abspath(out))}' does not exist")
    ffmpeg = shutil.which("ffmpeg") if kind == ".mp4" else None
    if kind == ".mp4" and ffmpeg is None:
        raise EncoderError("MP4 output needs ffmpeg (Debian package ffmpeg), which is not on PATH; "
                           "write a GIF instead (--out FILE.gif)")
    try:
        run = fvpm.open_run(args.run)
    except fvpm.RunFileError as e:  # not HDF5, damaged, or not an fvpm run file: the message names it
        raise BadInput(str(e)) from None
    with run:
        if len(run) == 0:
            raise BadInput(f"{args.run}: no snapshots")
        for snap in (run.snapshot(0), run.snapshot(-1)):
            for dataset in ("position", "volume", FIELDS[args.field][0]):
                if dataset not in snap:
                    raise BadInput(f"{args.run}: {snap.name} has no dataset '{dataset}'")
        title = f"{run.case_type} ({run.correction_type}): {args.field}"
        # Into a temporary file beside the output, renamed when complete.
        fd, tmp = tempfile.mkstemp(suffix=kind, prefix=".animate_run.", dir=os.path.dirname(os.path.abspath(out)))
        os.close(fd)
        try:
            try:
                images = frames(run, args.field, title)
                if kind == ".gif":
                    write_gif(list(images), tmp, args.fps)
                else:
                    write_mp4(images, tmp, args.fps, ffmpeg)
            except BadInput as e:
                raise BadInput(f"{args.run}: {e}") from None
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)  # mkstemp made it private
            os.replace(tmp, out)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
    return out, len(run)


def main():
    p = argparse.ArgumentParser(prog="animate_run", description=__doc__.split("\n\n")[0])
    p.add_argument("run", help="run file (HDF5) written by fvpm run")
    p.add_argument("--field", choices=sorted(FIELDS), default="pressure", help="colour (default: pressure)")
    p.add_argument("--out", help="output .gif or .mp4 (default: RUN_<field>.gif beside the run file)")
    p.add_argument("--fps", type=float, default=10.0, help="frames (snapshots) per second (default: 10)")
    args = p.parse_args()
    try:
        out, n = animate(args)
    except BadInput as e:
        print(f"animate_run: error: {e}", file=sys.stderr)
        return 2
    except EncoderError as e:
        print(f"animate_run: error: {e}", file=sys.stderr)
        return 1
    print(f"animate_run: wrote {out} ({n} frames, {args.fps:g} per second)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
