#!/usr/bin/env python3
"""Checks a `gisfluid-bench --gpu-summary` JSON before any of its speeds is believed.

    python3 bench/gpu_summary_check.py SUMMARY.json [--context egl] [--sections a,b,...]

- no size failed (`errors` empty), and each named section is there and not empty;
- for every size the CPU ran beside the GPU (the column after the same 4 frames of 1/30 s,
  `cpu_frame_state` for wcsph and `cpu_dfsph_frame_state` for dfsph, on the step's neighbour
  list and walking the grid), the GPU's state is this
  solver's: the same simulated time, the step count within max(2, 2 %) (a step's length comes
  from its largest speed and acceleration: single-precision sums in another order move it a
  little, another computation moves it by whole steps), the mean height within 1 % of the
  column's and no non-finite particle;
- every run's state (the frames, the floods) has no non-finite particle, and the floods none
  below the terrain;
- the reorder's two runs of the shuffled column (every 16 steps and never, `gpu_reorder_state`)
  are one computation: the same steps and simulated time, the mean height within 0.1 %.
Prints one line per check and exits 1 when one fails (each failure named), 2 for a bad file.
The largest speed is printed, not held: a settling column's fastest particle is a
single-particle figure that float order moves by tens of percent.
"""
import json
import sys


def main(argv):
    if len(argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    path, context, sections = argv[1], None, []
    i = 2
    while i < len(argv):
        if argv[i] == "--context" and i + 1 < len(argv):
            context = argv[i + 1]
        elif argv[i] == "--sections" and i + 1 < len(argv):
            sections = [s for s in argv[i + 1].split(",") if s]
        else:
            print(f"gpu_summary_check.py: unknown argument '{argv[i]}'", file=sys.stderr)
            return 2
        i += 2
    try:
        d = json.load(open(path))
    except (OSError, ValueError) as e:
        print(f"gpu_summary_check.py: {path}: {e}", file=sys.stderr)
        return 2
    failures = []

    def check(ok, what):
        print(("ok    " if ok else "FAIL  ") + what)
        if not ok:
            failures.append(what)

    m = d.get("machine", {})
    print(f"{path}: {m.get('gpu_renderer')} ({m.get('gpu_context')})")
    if context:
        check(m.get("gpu_context") == context, f"the context is {context} (it is {m.get('gpu_context')})")
    check(not d.get("errors"), f"no size failed: {d.get('errors')}")
    for s in sections:
        check(bool(d.get(s)), f"section {s} present")
    for gk, ck, method in (("gpu_frame_state", "cpu_frame_state", "wcsph"),
                           ("gpu_dfsph_frame_state", "cpu_dfsph_frame_state", "dfsph"),
                           ("gpu_dfsph_walk_frame_state", "cpu_dfsph_frame_state", "dfsph walking the grid")):
        if gk not in d and gk == "gpu_dfsph_walk_frame_state":
            continue  # a summary from before the neighbour list
        for n, cpu in sorted(d.get(ck, {}).items(), key=lambda kv: int(kv[0])):
            gpu = d.get(gk, {}).get(n)
            if gpu is None:
                check(False, f"{method} n={n}: the GPU's state beside the CPU's")
                continue
            tag = f"{method} n={n} after 4 frames, gpu against cpu:"
            check(abs(gpu["sim_time_s"] - cpu["sim_time_s"]) < 1e-6,
                  f"{tag} simulated time {gpu['sim_time_s']:.6f} s, {cpu['sim_time_s']:.6f} s")
            tol = max(2, 0.02 * cpu["steps"])
            check(abs(gpu["steps"] - cpu["steps"]) <= tol,
                  f"{tag} steps {gpu['steps']}, {cpu['steps']} (within {tol:g})")
            rel = abs(gpu["mean_height_m"] - cpu["mean_height_m"]) / max(1e-9, abs(cpu["mean_height_m"]))
            check(rel <= 0.01, f"{tag} mean height {gpu['mean_height_m']:.4f}, {cpu['mean_height_m']:.4f} m "
                               f"({100 * rel:.2f} %, within 1 %)")
            check(gpu["nonfinite"] == 0, f"{tag} non-finite particles {gpu['nonfinite']}")
            print(f"      {tag} largest speed {gpu['max_speed_m_s']:.3f}, {cpu['max_speed_m_s']:.3f} m/s")
    for key in ("gpu_frame_state", "gpu_dfsph_frame_state"):
        for n, st in d.get(key, {}).items():
            check(st.get("nonfinite") == 0, f"{key} n={n}: non-finite particles {st.get('nonfinite')}")
    for key in ("gpu_jacksboro_flood", "gpu_jacksboro_flood_dfsph"):
        for n, f in d.get(key, {}).items():
            st = f.get("state", {})
            check(st.get("nonfinite") == 0 and st.get("below_terrain") == 0,
                  f"{key} n={n}: non-finite {st.get('nonfinite')}, below terrain {st.get('below_terrain')}")
    for section, na, nb, what in (("reorder", "reorder_every_16", "never", "every 16 steps against never"),
                                  ("list", "list", "walks", "the neighbour list against the walks")):
        for n, both in sorted(d.get(f"gpu_{section}_state", {}).items(), key=lambda kv: int(kv[0])):
            a, b = both.get(na, {}), both.get(nb, {})
            tag = f"{section} n={n}, {what}:"
            check(a.get("steps") == b.get("steps") and abs(a.get("sim_time_s", 0) - b.get("sim_time_s", 1)) < 1e-6,
                  f"{tag} steps {a.get('steps')}, {b.get('steps')}; simulated time {a.get('sim_time_s')}, "
                  f"{b.get('sim_time_s')} s")
            rel = abs(a.get("mean_height_m", 0) - b.get("mean_height_m", 1)) / max(1e-9, abs(b.get("mean_height_m", 1)))
            check(rel <= 0.001 and a.get("nonfinite") == 0 and b.get("nonfinite") == 0,
                  f"{tag} mean height {a.get('mean_height_m')}, {b.get('mean_height_m')} m ({100 * rel:.3f} %, "
                  f"within 0.1 %), non-finite {a.get('nonfinite')}, {b.get('nonfinite')}")
    print(f"gpu_summary_check.py: {len(failures)} failed" if failures else "gpu_summary_check.py: all held")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
