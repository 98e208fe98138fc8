#!/usr/bin/env python3
"""Markdown table of a validation.json (for docs/validation.md)."""
import json
import sys

rows = json.load(open(sys.argv[1]))
print("| case | method | particle radius (m) | particles | error | metric | wall (s) | steps | more |")
print("|---|---|---|---|---|---|---|---|---|")
std = {"case", "method", "particle_radius", "particles", "error", "error_metric", "wall_s", "steps"}
for r in rows:
    more = ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in r.items() if k not in std)
    print(f"| {r['case']} | {r['method']} | {r['particle_radius']:.4g} | {r['particles']} | {r['error']:.4g} | "
          f"{r['error_metric']} | {r['wall_s']:.2f} | {r['steps']} | {more} |")
