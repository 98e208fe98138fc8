#!/usr/bin/env python3
"""Plots of gisfluid-validate's output folder: each case against its reference, and the
work-precision diagram (error against wall time, log-log, one line per method)."""
import csv
import glob
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MARTIN = ([0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51, 2.65, 2.83, 2.98, 3.11, 3.33],
          [1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00, 3.22, 3.44, 3.67, 3.89, 4.11])
KOSHIZUKA = ([0, 0.381, 0.769, 1.153, 1.537, 1.935, 2.323, 2.719, 3.096],
             [1.000, 1.111, 1.252, 1.505, 1.892, 2.241, 2.615, 3.003, 3.624])


STILL = 0.5  # m/s: the median speed above which a lake "at rest" is not


def read(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in r] for r in rows[1:]]


def hillshade(z, dx, az=315.0, alt=45.0):
    """Hillshade of a DEM (sun from the north-west), the terrain's own shading in the viewer."""
    import numpy as np
    gy, gx = np.gradient(np.nan_to_num(z, nan=np.nanmin(z)), dx)
    slope = np.arctan(np.hypot(gx, gy))
    aspect = np.arctan2(-gx, gy)
    a, e = np.radians(az), np.radians(alt)
    return np.sin(e) * np.cos(slope) + np.cos(e) * np.sin(slope) * np.cos(a - aspect)


def flood(out, rows):
    """The flood against ANUGA: the max-depth maps side by side over the hillshade (the finest
    run's), and IoU against wall time (the flood's work-precision)."""
    import numpy as np
    sel = [r for r in rows if r["case"] == "flood"]
    if not sel:
        return
    dem = np.loadtxt(os.path.join(out, "flood_dem.csv"), delimiter=",")
    ref = np.loadtxt(os.path.join(out, "flood_anuga_depth.csv"), delimiter=",")
    default_n = [r for r in sel if abs(r.get("manning_n", 0) - 0.03) < 1e-6] or sel
    finest = min(default_n, key=lambda r: r["particle_radius"])
    ours = np.loadtxt(os.path.join(out, finest["maps"]), delimiter=",")
    shade = hillshade(dem, 90.0)
    # the window around the flow (both footprints) plus a margin
    wet = (np.nan_to_num(ours) > 0.1) | (np.nan_to_num(ref) > 0.1)
    rr, cc = np.nonzero(wet)
    r0, r1 = max(rr.min() - 15, 0), min(rr.max() + 15, dem.shape[0])
    c0, c1 = max(cc.min() - 15, 0), min(cc.max() + 15, dem.shape[1])
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2), sharex=True, sharey=True)
    vmax = float(np.nanpercentile(ref[ref > 0.1], 98))
    for ax, depth, title in ((axes[0], ours, "gisfluid, r = %g m, n = %g: IoU %.2f, %.2f km$^2$"
                              % (finest["particle_radius"], finest.get("manning_n", 0), finest["iou_01"],
                                 finest["wet_area_km2_01"])),
                             (axes[1], ref, "ANUGA 3.1.9, n = 0.03 (90 m mesh): %.2f km$^2$"
                              % finest["ref_wet_area_km2_01"])):
        ext = [c0 * 0.09, c1 * 0.09, r1 * 0.09, r0 * 0.09]  # km from the DEM's north-west corner
        ax.imshow(shade[r0:r1, c0:c1], cmap="gray", vmin=-0.2, vmax=1.0, extent=ext)
        d = np.where(np.nan_to_num(depth) > 0.1, depth, np.nan)[r0:r1, c0:c1]
        im = ax.imshow(d, cmap="Blues", vmin=0, vmax=vmax, extent=ext, alpha=0.9)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("km east")
    axes[0].set_ylabel("km south (from the DEM's north edge)")
    fig.colorbar(im, ax=axes, label="maximum depth (m), > 0.1 m", shrink=0.8)
    fig.suptitle("Jacksboro flood, 20 000 m$^3$/s for 75 s, 300 s: maximum depth over the hillshade")
    fig.savefig(os.path.join(out, "flood_map.png"), dpi=110)
    # work-precision: IoU against wall time, a line per Manning's n
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for n in sorted({round(r.get("manning_n", 0), 4) for r in sel}):
        pts = sorted((r for r in sel if round(r.get("manning_n", 0), 4) == n), key=lambda r: r["wall_s"])
        ax.semilogx([r["wall_s"] for r in pts], [r["iou_01"] for r in pts], "o-", label="gisfluid, n = %g" % n)
        for r in pts:
            ax.annotate("r = %g m" % r["particle_radius"], (r["wall_s"], r["iou_01"]), fontsize=7,
                        textcoords="offset points", xytext=(4, -10))
    ax.axhline(0.78, color="k", ls="--", lw=1, label="ANUGA 45 m mesh vs 90 m (0.78)")
    ax.axhline(0.75, color="k", ls=":", lw=1, label="ANUGA n = 0 vs n = 0.03 (0.75)")
    ax.set_xlabel("wall time (s, 2 threads)")
    ax.set_ylabel("IoU of the footprint (max depth > 0.1 m) vs ANUGA")
    ax.set_ylim(0, 1)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Flood: footprint against run time")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "flood_work_precision.png"), dpi=110)


def main(out):
    rows = json.load(open(os.path.join(out, "validation.json")))
    flood(out, rows)
    if not any(r["case"] in ("dam_break", "hydrostatic", "lake_at_rest") for r in rows):
        print("plots in", out)
        return
    # dam break
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(*MARTIN, "ko", label="Martin & Moyce 1952")
    ax.plot(*KOSHIZUKA, "ks", mfc="none", label="Koshizuka & Oka 1996")
    def across_of(path):
        return int(os.path.basename(path).rsplit("_", 1)[1][:-4])
    paths = sorted(glob.glob(os.path.join(out, "dam_break_*.csv")), key=lambda p: (p.split("_")[-2], across_of(p)))
    # one colour map per method, darker with resolution (grey stays the reference solver's)
    maps = {"dfsph": plt.cm.Blues, "wcsph": plt.cm.Oranges, "paper": plt.cm.Greens}
    for path in paths:
        _, data = read(path)
        name = os.path.basename(path)[len("dam_break_"):-4]
        method = name.rsplit("_", 1)[0]
        same = [p for p in paths if os.path.basename(p).startswith("dam_break_" + method + "_")]
        shade = 0.35 + 0.6 * same.index(path) / max(1, len(same) - 1)
        ax.plot([d[0] for d in data], [d[1] for d in data], "-", lw=1, color=maps.get(method, plt.cm.Purples)(shade),
                label=name.replace("_", ", a/2r = "))
    # the trusted solver's front at the same setup (SPlisHSPlasH DFSPH, 2-D, CFL factor 1):
    # validation/reference/splishsplash-dam-break
    peer = os.path.join(os.path.dirname(os.path.abspath(__file__)), "reference", "splishsplash-dam-break")
    tscale = (0.05 / (2 * 9.81)) ** 0.5
    for n, style in ((16, ":"), (24, "-.")):
        path = os.path.join(peer, "front2d_dfsph_%d.csv" % n)
        if os.path.exists(path):
            with open(path) as f:
                pts = [(float(r["t"]) / tscale, float(r["front_rho05_m"]) / 0.05) for r in csv.DictReader(f)]
            pts = [p for p in pts if p[1] > 0]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], style, color="gray", lw=1.5,
                    label="SPlisHSPlasH dfsph 2-D, a/2r = %d (reference solver)" % n)
    # the diagnosis: the finest dfsph front delayed by the delay that fits the experiment best
    # (a dashed line, labelled as such: it is not the reported error)
    dam = [r for r in rows if r["case"] == "dam_break" and r["method"] == "dfsph"
           and "diagnosis_best_delay_T" in r]
    if dam:
        finest = min(dam, key=lambda r: r["particle_radius"])
        # its curve: the dfsph CSV of the most particles across the column (a/2r in the name)
        names = glob.glob(os.path.join(out, "dam_break_dfsph_*.csv"))
        across = max((int(os.path.basename(n)[len("dam_break_dfsph_"):-4]) for n in names), default=0)
        path = os.path.join(out, "dam_break_dfsph_%d.csv" % across)
        if names:
            _, data = read(path)
            dt = finest["diagnosis_best_delay_T"]
            ax.plot([d[0] + dt for d in data], [d[1] for d in data], "k--", lw=0.8,
                    label="dfsph, a/2r = %d, delayed by dT = %.2f (diagnosis)" % (across, dt))
    ax.set_xlabel("T = t sqrt(2g/a)")
    ax.set_ylabel("front Z / a")
    ax.set_xlim(0, 3.4)
    ax.set_ylim(1, 6)
    ax.legend(fontsize=7)
    ax.set_title("Dam break: surge front")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "dam_break.png"), dpi=110)
    # hydrostatic
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ref_drawn = False
    for path in sorted(glob.glob(os.path.join(out, "hydrostatic_*.csv"))):
        _, data = read(path)
        name = os.path.basename(path)[len("hydrostatic_"):-4]
        ax.plot([d[1] for d in data], [d[0] for d in data], ".-", label=name.replace("_", ", H/2r = "))
        if not ref_drawn:
            ax.plot([d[2] for d in data], [d[0] for d in data], "k--", label="weight above: rho0 g (H - y)")
            ref_drawn = True
    ax.set_xlabel("pressure (Pa)")
    ax.set_ylabel("height y (m)")
    ax.legend(fontsize=7)
    ax.set_title("Hydrostatic column: pressure on the axis")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "hydrostatic.png"), dpi=110)
    # work-precision
    metric = {"dam_break": "RMS front", "hydrostatic": "L2 pressure", "lake_at_rest": "level, of the depth"}
    cases = [c for c in metric if any(r["case"] == c for r in rows)]
    fig, axes = plt.subplots(1, len(cases), figsize=(5 * len(cases), 4.2), squeeze=False)
    for ax, case in zip(axes[0], cases):
        for method in sorted({r["method"] for r in rows}):
            sel = sorted((r for r in rows if r["case"] == case and r["method"] == method), key=lambda r: r["wall_s"])
            if not sel:
                continue
            line, = ax.loglog([r["wall_s"] for r in sel], [r["error"] for r in sel], "-", label=method)
            # the dam break's self-convergence: each run's front against the finest run's
            # (an error that needs no experiment), dashed in the method's colour
            selfc = [r for r in sel if "self_convergence_error" in r]
            if case == "dam_break" and selfc:
                ax.loglog([r["wall_s"] for r in selfc], [r["self_convergence_error"] for r in selfc], "--^",
                          color=line.get_color(), ms=4, label="%s vs its finest run (order %.2f)"
                          % (method, selfc[0].get("self_convergence_order", float("nan"))))
            # a lake that is not at rest (median speed over STILL m/s) has a level but is no
            # lake at rest: its points are drawn hollow
            for r in sel:
                moving = case == "lake_at_rest" and r.get("speed_p50", 0.0) > STILL
                ax.loglog([r["wall_s"]], [r["error"]], "o", color=line.get_color(),
                          mfc="none" if moving else line.get_color())
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("error (" + metric[case] + ")")
        if case == "lake_at_rest":
            ax.set_title("lake at rest (hollow: not at rest, median speed > %g m/s)" % STILL, fontsize=9)
        else:
            ax.set_title(case.replace("_", " "))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.suptitle("Work-precision: error against run time")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "work_precision.png"), dpi=110)
    print("plots in", out)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/validation")
