#!/usr/bin/python3
"""Plot a dam-break run (cases/dam_break.toml) against Lobovsky et al. (2014).

Usage: /usr/bin/python3 scripts/plot_dam_break.py RUN.h5 [--out DIR] [--reference DIR]

Reads the run's /series/ (time, sensor_p1..p4, gauge_h1..h4) and its root attributes
(reference_length H, gravity g, density rho0) with fvpm.read_run (the code's own run-file reader), and the experimental data in
verification/reference/dam_break/ (provenance in verification/reference/README.md). Writes, in DIR
(default: the current directory):
  dam_break_pressure_p1.png .. _p4.png   p/(rho g H) vs t sqrt(g/H): simulation, the measured event
                                          ("peak event 5"), and for sensor 2 the median and the
                                          2.5-97.5 % band of the repeated experiments
  dam_break_water_levels.png              h/H at the gauges H1-H4 vs t sqrt(g/H)
and prints a summary table: peak pressure and its time per sensor against the experiment and the
RMS difference from it, the fraction of the sensor-2 curve inside the band over t sqrt(g/H) in
[2.4, 7] (the part of that window the run covers), and the arrival time (h/H >= 0.01) per gauge.
The metrics are the project's own (fvpm.compare_series, fvpm.arrival_time:
verification/series_compare.hpp); the fvpm module is taken from PYTHONPATH or, failing that, from
the build tree (build/python beside this script's folder).
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
from find_fvpm import import_fvpm  # noqa: E402  (scripts/find_fvpm.py, beside this file)

fvpm = import_fvpm("plot_dam_break")

SENSORS = ["p1", "p2", "p3", "p4"]
GAUGES = ["h1", "h2", "h3", "h4"]
# Columns of the experimental water-level file used per gauge (TNL-SPH's choice, verification/reference/README.md).
GAUGE_COLUMNS = {"h1": "H1_ETSIN01_h_over_H", "h2": "H2_ETSIN02_h_over_H", "h3": "H3_ETSIN02_h_over_H",
                 "h4": "H4_ETSIN02_h_over_H"}
BAND_WINDOW = (2.4, 7.0)


def read_csv(path):
    if not os.path.isfile(path):
        sys.exit(f"plot_dam_break: error: reference file '{path}' not found")
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, k] for k, name in enumerate(header)}


def read_run(path):
    """The run's sensors and gauges in units of rho g H and H, through fvpm's run-file reader."""
    if not os.path.isfile(path):
        sys.exit(f"plot_dam_break: error: run file '{path}' not found")
    try:
        f = fvpm.read_run(path)
    except fvpm.RunFileError as e:  # not HDF5, damaged, or not an fvpm run file: the message names it
        sys.exit(f"plot_dam_break: error: {e}")
    attrs, s = f["attributes"], f["series"]
    for key in ("reference_length", "gravity", "density"):
        if key not in attrs:
            sys.exit(f"plot_dam_break: error: '{path}': attribute '{key}' missing (not a dam-break run?)")
    if "time" not in s:
        sys.exit(f"plot_dam_break: error: '{path}': no /series/time")
    H, g, rho = float(attrs["reference_length"]), float(attrs["gravity"]), float(attrs["density"])
    run = {"t": s["time"] * np.sqrt(g / H), "status": attrs.get("status", "?")}
    for name in SENSORS:
        if "sensor_" + name in s:
            run[name] = s["sensor_" + name] / (rho * g * H)
    for name in GAUGES:
        if "gauge_" + name in s:
            run[name] = s["gauge_" + name] / H
    return run


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("--out", default=".")
    ap.add_argument("--reference", default=os.path.join(HERE, "..", "verification", "reference", "dam_break"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    run = read_run(args.run)
    event = read_csv(os.path.join(args.reference, "lobovsky2014_H300_pressure_event5.csv"))
    band = read_csv(os.path.join(args.reference, "lobovsky2014_H300_sensor2_percentiles.csv"))
    levels = read_csv(os.path.join(args.reference, "lobovsky2014_H300_water_levels.csv"))
    t = run["t"]

    print(f"run {args.run} (status {run['status']}), t sqrt(g/H) up to {t[-1]:.3f}")
    print(f"{'sensor':8s} {'peak sim':>9s} {'t sim':>7s} {'peak exp':>9s} {'t exp':>7s} {'rms diff':>9s}")
    written = []
    for name in SENSORS:
        if name not in run:
            continue
        fig, ax = plt.subplots(figsize=(7, 3.5))
        te, pe = event["t_nd"], event[name + "_nd"]
        if name == "p2":
            ax.fill_between(band["t_nd"], band["p2_nd_p2.5"], band["p2_nd_p97.5"], color="0.8",
                            label="experiment 2.5-97.5 %")
            ax.plot(band["t_nd"], band["p2_nd_median"], color="0.4", lw=1, label="experiment median")
        ax.plot(te, pe, color="tab:blue", lw=0.6, alpha=0.7, label="experiment (event 5)")
        ax.plot(t, run[name], color="tab:red", lw=1.2, label="fvpm")
        ax.set_xlabel(r"$t\sqrt{g/H}$")
        ax.set_ylabel(r"$p/(\rho g H)$")
        ax.set_xlim(0, max(t[-1], 1.0))
        ax.set_title(f"pressure sensor {name}")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = os.path.join(args.out, f"dam_break_pressure_{name}.png")
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)
        c = fvpm.compare_series(t, run[name], te, pe)
        print(f"{name:8s} {c['peak']:9.3f} {c['peak_time']:7.3f} {c['ref_peak']:9.3f} {c['ref_peak_time']:7.3f} "
              f"{c['rms']:9.3f}")

    if "p2" in run:
        bt = band["t_nd"]
        c = fvpm.compare_series(t, run["p2"], bt, band["p2_nd_median"], BAND_WINDOW[0], BAND_WINDOW[1],
                                band_lo=(bt, band["p2_nd_p2.5"]), band_hi=(bt, band["p2_nd_p97.5"]))
        if c["samples"] > 0:
            print(f"sensor p2 inside the experimental 2.5-97.5 % band: {100 * c['band_fraction']:.1f} % of "
                  f"t sqrt(g/H) in [{c['t_begin']:g}, {c['t_end']:.3g}]; rms from the median {c['rms']:.3f}")
        else:
            print(f"sensor p2: the run does not reach the band window t sqrt(g/H) >= {BAND_WINDOW[0]:g}")

    fig, axes = plt.subplots(2, 2, figsize=(9, 6), sharex=True)
    print(f"{'gauge':8s} {'arrival sim':>12s} {'arrival exp':>12s}")
    for ax, name in zip(axes.flat, GAUGES):
        col = GAUGE_COLUMNS[name]
        ax.plot(levels["t_nd"], levels[col], color="tab:blue", lw=1, label="experiment")
        if name in run:
            ax.plot(t, run[name], color="tab:red", lw=1.2, label="fvpm")
        ax.set_title(f"water level {name.upper()}")
        ax.set_ylabel("h/H")
        ax.legend(fontsize=8)

        if name in run and name != "h1":
            sim, exp = fvpm.arrival_time(t, run[name], 0.01), fvpm.arrival_time(levels["t_nd"], levels[col], 0.01)
            print(f"{name:8s} {sim:12.3f} {exp:12.3f}")
    for ax in axes[1]:
        ax.set_xlabel(r"$t\sqrt{g/H}$")
    fig.tight_layout()
    path = os.path.join(args.out, "dam_break_water_levels.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    written.append(path)
    for p in written:
        print("wrote", p)


if __name__ == "__main__":
    main()
