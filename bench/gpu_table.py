#!/usr/bin/env python3
"""Prints the tables of a `gisfluid-bench --gpu-summary` JSON (bench/gpu.sh, bench/device_run.sh).

Every section may be missing or partial (a run cut short by its --gpu-budget-s or its time limit
keeps what it measured); what was skipped or failed is printed at the end.
    python3 bench/gpu_table.py SUMMARY.json
"""
import json
import sys


def by_size(d):
    return sorted(d, key=int)


def flood_table(fl, method):
    if fl:
        print(f"Jacksboro flood ({method}), r = 1 m, frames of 1/30 s with the surface (sparse lattice):")
        print("particles   frame ms (steps)   ns/particle-step   surface ms (triangles)   active bricks   "
              "real-time factor: alone, with surface   max speed m/s, non-finite, below terrain")
        for k in by_size(fl):
            e = fl[k]
            surf = "skipped" if e.get("surface_ms") is None else f"{e['surface_ms']:.1f} ({e['surface_triangles']})"
            rts = "-" if e.get("realtime_factor_with_surface") is None else f"{e['realtime_factor_with_surface']:.2f}"
            s = e.get("state", {})
            steps = max(1, e["frame_steps"])
            print(f"{e['particles']:>9}   {e['frame_ms']:>8.1f} ({steps:>3})   "
                  f"{e['frame_ms'] * 1e6 / (e['particles'] * steps):>16.2f}   {surf:>22}   {e['active_bricks']:>13}   "
                  f"{e['realtime_factor']:.2f}, {rts}   {s.get('max_speed_m_s', float('nan')):.2f}, "
                  f"{s.get('nonfinite')}, {s.get('below_terrain')}")


def side_by_side(runs, a, b, title, names, ratio, extra=lambda e: ""):
    """Two runs' ms a step (timeSideBySide in gisfluid_bench.cpp), per size: a, b and b / a."""
    if not runs:
        return
    print(title)
    print(f"particles   ms/step: {names}   ns/particle-step: {names}   {ratio}")
    for n in by_size(runs):
        e = runs[n]
        print(f"{int(n):>9}   {e[a]:>10.2f}, {e[b]:>6.2f}   {e[a] * 1e6 / int(n):>14.2f}, {e[b] * 1e6 / int(n):>6.2f}   "
              f"{e[b] / e[a]:>12.2f}{extra(e)}")


def main(path):
    d = json.load(open(path))
    m = d.get("machine", {})
    print(f"renderer: {m.get('gpu_renderer')} ({m.get('gpu_context')}), {m.get('gpu_version')}; "
          f"cpu: {m.get('cpu')} x {m.get('threads')}; load {m.get('load1_start')} -> {m.get('load1_end')}; "
          f"{m.get('summary_seconds', 0):.0f} s")
    if "llvmpipe" in str(m.get("gpu_renderer")):
        print("NOTE: llvmpipe is Mesa's CPU renderer, not a GPU: these are not GPU figures")
    f, st = d.get("gpu_frame_ms", {}), d.get("gpu_frame_steps", {})
    su, t = d.get("gpu_surface_ms", {}), d.get("gpu_surface_triangles", {})
    state = d.get("gpu_frame_state", {})
    iso = d.get("gpu_surface_isotropic_ms", {})
    if f:
        print("wcsph column settling, frames of 1/30 s; the surface with the anisotropic kernels (the app's default), "
              "the isotropic one beside it:")
        print("particles   frame ms (steps)   ns/particle-step   steps/s   surface ms (triangles)   "
              "frame with surface ms   isotropic surface ms   max speed m/s, non-finite")
        for n in by_size(f):
            steps = max(1, st.get(n, 1))
            surf = "skipped (lattice cap)" if su.get(n) is None else f"{su[n]:.1f} ({t.get(n)})"
            both = "-" if su.get(n) is None else f"{f[n] + su[n]:.1f}"
            s = state.get(n, {})
            isos = "-" if iso.get(n) is None else f"{iso[n]:.1f}"
            print(f"{int(n):>9}   {f[n]:>8.1f} ({steps:>3})   {f[n] * 1e6 / (int(n) * steps):>16.2f}   "
                  f"{steps * 1e3 / f[n]:>7.0f}   {surf:>22}   {both:>21}   {isos:>20}   "
                  f"{s.get('max_speed_m_s', float('nan')):.2f}, {s.get('nonfinite')}")
    for key, method in (("gpu_jacksboro_flood", "wcsph"), ("gpu_jacksboro_flood_dfsph", "dfsph")):
        flood_table(d.get(key, {}), method)
    g = d.get("gpu_wcsph_accelerations_ns_per_particle", {})
    c = d.get("cpu_wcsph_accelerations_ns_per_particle", {})
    if g:
        print("wcsph accelerations (grid + density + EOS + forces, no boundary):")
        print("particles   gpu ns/particle   cpu ns/particle   cpu/gpu")
        for n in by_size(g):
            cn = c.get(n)
            print(f"{int(n):>9}   {g[n]:>15.2f}   {cn if cn is None else round(cn, 2)!s:>15}   "
                  f"{'-' if cn is None else f'{cn / g[n]:.1f}'}")
    df = d.get("gpu_dfsph_frame_ms", {})
    dst = d.get("gpu_dfsph_frame_steps", {})
    dit = d.get("gpu_dfsph_density_iterations_per_step", {})
    dw = d.get("gpu_dfsph_walk_frame_ms", {})
    if df:
        print("dfsph column settling, frames of 1/30 s (the solves on the step's neighbour list; beside it, walking the grid):")
        print("particles   frame ms (steps)   density iterations/step   ns/particle-step   walking the grid: frame ms, ratio")
        for n in by_size(df):
            steps = max(1, dst.get(n, 1))
            walk = "-" if dw.get(n) is None else f"{dw[n]:.1f}, {dw[n] / df[n]:.2f}"
            print(f"{int(n):>9}   {df[n]:>8.1f} ({steps:>3})   {dit.get(n, float('nan')):>23.2f}   "
                  f"{df[n] * 1e6 / (int(n) * steps):>16.2f}   {walk:>30}")
    side_by_side(d.get("gpu_reorder_step_ms", {}), "reorder_every_16", "never",
                 "wcsph steps of a column added in a random order: reordered into cell order every 16 steps, and never:",
                 "every 16, never", "never / every 16")
    side_by_side(d.get("gpu_list_step_ms", {}), "list", "walks",
                 "wcsph steps of the settling column: on the neighbour list (h + skin, kept while it holds), "
                 "and sorted and walked every step:", "list, walks", "walks / list",
                 lambda e: f"   {e.get('list_builds')} list builds in {e.get('list_steps')} steps")
    for gk, ck, what in (("gpu_frame_state", "cpu_frame_state", "wcsph"),
                         ("gpu_dfsph_frame_state", "cpu_dfsph_frame_state", "dfsph")):
        g, c = d.get(gk, {}), d.get(ck, {})
        if c:
            print(f"{what} column after 4 frames, this GPU against the CPU (the same scene and frames):")
            print("particles   mean height m: gpu, cpu   max speed m/s: gpu, cpu   steps: gpu, cpu   non-finite gpu")
            for n in by_size(c):
                a, b = g.get(n, {}), c[n]
                print(f"{int(n):>9}   {a.get('mean_height_m', float('nan')):>10.4f}, {b['mean_height_m']:.4f}   "
                      f"{a.get('max_speed_m_s', float('nan')):>12.3f}, {b['max_speed_m_s']:.3f}   "
                      f"{a.get('steps')!s:>9}, {b['steps']}   {a.get('nonfinite')}")
    for p in d.get("gpu_pass_profiles", []):
        print(f"GPU pass times of one {p.get('what')} (n = {p.get('particles')}, {p.get('steps')} steps; "
              f"passes {p.get('passes_ms', 0):.1f} of {p.get('wall_ms', 0):.1f} ms wall"
              f"{', each pass waited for' if p.get('waits_for_each_pass') else ''}):")
        for row in sorted(p.get("passes", []), key=lambda r: -r["ms"]):
            print(f"  {row['name']:<32} {row['ms']:>10.2f} ms  {row['calls']:>7} calls")
    for what in ("skipped", "errors"):
        for line in d.get(what, []):
            print(f"{what}: {line}")


if __name__ == "__main__":
    main(sys.argv[1])
