#!/usr/bin/env python3
"""Markdown table of a validation.json (for docs/validation.md)."""
import json
import sys

rows = json.load(open(sys.argv[1]))
print("| case | method | particle radius (m) | particles | error | metric | wall (s) | steps | more |")
print("|---|---|---|---|---|---|---|---|---|")
std = {"case", "method", "particle_radius", "particles", "error", "error_metric", "wall_s", "steps"}


def show(k, v):
    if isinstance(v, float):
        return f"{k} {v:.4g}"
    if isinstance(v, list):  # wall_s_runs: every round's wall time
        return f"{k} " + " / ".join(f"{x:.2f}" for x in v)
    if isinstance(v, dict):  # stage_ms: the step's stages, in seconds here
        return f"{k.removesuffix('_ms')}_s " + " ".join(f"{n} {x / 1000:.2f}" for n, x in v.items() if x >= 5)
    return f"{k} {v}"


for r in rows:
    if r["case"] == "flood":  # its maps, arrivals and references have their own table (validation.md)
        continue
    more = ", ".join(show(k, v) for k, v in r.items() if k not in std)
    print(f"| {r['case']} | {r['method']} | {r['particle_radius']:.4g} | {r['particles']} | {r['error']:.4g} | "
          f"{r['error_metric']} | {r['wall_s']:.2f} | {r['steps']} | {more} |")
