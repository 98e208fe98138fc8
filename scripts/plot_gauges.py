#!/usr/bin/env python3
"""The hydrographs of a run's gauges: --gauge-series CSV -> PNG, depth and speed against time,
a line a gauge (the way a flood study reads its gauges against measured ones).

usage: python3 scripts/plot_gauges.py GAUGES.csv OUT.png [TITLE]
The CSV is gisfluid's: time_s, then "NAME depth_m", "NAME level_m", "NAME speed_m_s" a gauge.
Exits 2 naming the file when it is not such a series."""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


SHALLOW = 0.1  # m


def fail(text):
    print("plot_gauges.py: " + text, file=sys.stderr)
    sys.exit(2)


def read(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        fail("%s: %s" % (path, e.strerror))
    if len(rows) < 2 or not rows[0] or rows[0][0] != "time_s" or (len(rows[0]) - 1) % 3 != 0:
        fail("%s: not a gauge series (time_s, then NAME depth_m, NAME level_m, NAME speed_m_s a gauge)" % path)
    head = rows[0]
    try:
        body = [[float(v) for v in r] for r in rows[1:] if r]
    except ValueError as e:
        fail("%s: %s" % (path, e))
    names = [head[1 + 3 * k][: -len(" depth_m")] for k in range((len(head) - 1) // 3)]
    return names, body


def main(argv):
    if len(argv) not in (3, 4):
        fail("usage: plot_gauges.py GAUGES.csv OUT.png [TITLE]")
    names, body = read(argv[1])
    t = [r[0] for r in body]
    fig, (ax_d, ax_v) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for k, name in enumerate(names):
        ax_d.plot(t, [r[1 + 3 * k] for r in body], label=name)
        # a cell's speed over a film of a few particles swings from frame to frame: drawn where
        # the water is deeper than SHALLOW, as flood hazard ratings read it
        ax_v.plot(t, [r[3 + 3 * k] if r[1 + 3 * k] >= SHALLOW else float("nan") for r in body], label=name)
    ax_d.set_ylabel("depth (m)")
    ax_v.set_ylabel("speed (m/s), depth >= %g m" % SHALLOW)
    ax_v.set_xlabel("time (s)")
    ax_d.legend(loc="upper right", fontsize="small")
    for ax in (ax_d, ax_v):
        ax.grid(True, alpha=0.3)
    if len(argv) == 4:
        ax_d.set_title(argv[3])
    fig.tight_layout()
    fig.savefig(argv[2], dpi=100)
    print("%s: %d gauges, %d rows" % (argv[2], len(names), len(body)))


if __name__ == "__main__":
    main(sys.argv)
