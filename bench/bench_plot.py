"""Pen-path optimization against vpype's linesort on the same drawings; 200,000 strokes for speed.

Run: make bench-venv && .venv/bin/python bench/bench_plot.py [--quick]
Drawings: halftones (method "points", else "cutting-planes") of the demo's Fig. 1 console and of
as1-oc-214.stp (1 mm spacing), plus synthetic plus-sign halftones of 20,000 and 200,000 strokes. For each, the
pen-up travel between consecutive strokes (vpype's own measure, LineCollection.pen_up_length) before and
after: ours (dedupe + join + grid nearest neighbour + 2-opt, engine/optimize.py) and vpype 1.15 in
.venv-bench (`linesort`; `linemerge linesort` up to 50,000 strokes; `linesort --two-opt` up to 5,000).
Times are CPU seconds of the process (one core; both are single-threaded), medians of 3 runs for ours,
one run for vpype; wall times are kept too. The machine is shared: read the ratios.
Writes bench/results/plot.json.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from AppelWorkbench.engine.halftone import plus_signs_in_one_stroke, roster, symbol_strokes  # noqa: E402
from AppelWorkbench.engine.optimize import (OptimizeSettings, PathStats, Strokes, optimize, path_stats,  # noqa: E402
                                            plot_time_s)
from AppelWorkbench.output.devices import load_device  # noqa: E402

BENCH_PY = os.path.join(ROOT, ".venv-bench", "bin", "python")
RESULTS = os.path.join(ROOT, "bench", "results", "plot.json")
from bench.models import MODELS  # noqa: E402


def synthetic(n_strokes, seed=1968):
    """Plus signs of random size on Appel's staggered roster over an A4 page, shuffled: n_strokes strokes."""
    rng = np.random.default_rng(seed)
    spacing = np.sqrt(267 * 180 / (n_strokes / 2))
    sites, _ = roster((5, 5), (272, 185), spacing)
    polys = []
    for c in sites:
        polys += symbol_strokes(c, rng.uniform(0.15, 0.9) * spacing)
    polys = polys[:n_strokes]
    order = rng.permutation(len(polys))
    return [polys[i] for i in order]


def rendered(kind):
    """Polylines of every layer of a shaded rendering (needs FreeCAD); None when it cannot be made here."""
    from AppelWorkbench.engine.render import METHODS, RenderSettings, render
    from AppelWorkbench.engine.scene import Camera
    method = next((m for m in ("points", "cutting-planes") if m in METHODS), None)
    if method is None:
        return None, "no shading method on main"
    from AppelWorkbench.app.freecad_env import load_freecad
    FreeCAD = load_freecad()
    if kind == "demo":
        from AppelWorkbench.app.examples import console_scene
        doc = FreeCAD.newDocument("BenchPlot")
        try:
            _, scene, camera, lights = console_scene(doc)
            d = render(scene, camera, lights, RenderSettings(method=method, spacing_mm=1.0)).drawing
        finally:
            FreeCAD.closeDocument(doc.Name)
    else:
        from AppelWorkbench.app.inputs import load_input
        from AppelWorkbench.app.job import default_lights
        loaded = load_input(os.path.join(MODELS, "as1-oc-214.stp"))
        camera = loaded.camera or Camera.orthographic((1.0, -1.0, 0.8), (0, 0, 1))
        d = render(loaded.scene, camera, default_lights(camera), RenderSettings(method=method, spacing_mm=1.0)).drawing
    return [p for layer in d.layers.values() for p in layer.polylines], method


def ours(polys, settings):
    """Median time of 3 runs and the result of the last."""
    times, cpu = [], []
    for _ in range(3):
        t0, c0 = time.perf_counter(), time.process_time()
        res = optimize(polys, settings)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    after = path_stats(Strokes.from_polylines(res.polylines), from_start=False)
    return {"seconds": statistics.median(times), "cpu_seconds": statistics.median(cpu), "pen_up": after.pen_up_mm,
            "strokes": after.strokes, "pen_lifts": after.pen_lifts, "pen_down": after.pen_down_mm,
            "stages_s": {k: round(v, 4) for k, v in res.seconds.items()}}


def vpype_runs(polys, merge, two_opt):
    s = Strokes.from_polylines(polys)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "strokes.npz")
        np.savez(path, pts=s.pts, off=s.off)
        args = [BENCH_PY, os.path.join(ROOT, "bench", "vpype_linesort.py"), path] + (["--merge"] if merge else []) + \
            (["--two-opt"] if two_opt else [])
        p = subprocess.run(args, capture_output=True, text=True, timeout=3600)
    if p.returncode != 0:
        raise SystemExit(f"vpype run failed: {p.stderr.strip().splitlines()[-1] if p.stderr else p.returncode}")
    return json.loads(p.stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="small drawings only, no 200,000-stroke vpype run")
    args = ap.parse_args()
    if not os.path.exists(BENCH_PY):
        raise SystemExit("no .venv-bench: run make bench-venv first")
    drawings = []
    for kind in ("demo", "as1-oc-214"):
        try:
            polys, how = rendered(kind)
        except Exception as e:                     # FreeCAD missing or the model fails: say so in the results
            polys, how = None, f"not rendered: {type(e).__name__}: {e}"
        drawings.append((f"{kind} halftone", polys, how))
    drawings.append(("synthetic 2k", synthetic(2_000), "plus signs, staggered roster"))
    drawings.append(("synthetic 20k", synthetic(20_000), "plus signs, staggered roster"))
    if not args.quick:
        drawings.append(("synthetic 200k", synthetic(200_000), "plus signs, staggered roster"))
    out = {"load_average": os.getloadavg(), "machine": os.uname().nodename, "cpu_count": os.cpu_count(), "when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
           "drawings": []}
    for name, polys, how in drawings:
        if not polys:
            out["drawings"].append({"name": name, "skipped": how})
            print(f"{name}: skipped ({how})")
            continue
        before = path_stats(Strokes.from_polylines(polys), from_start=False)
        row = {"name": name, "source": how, "strokes": len(polys), "pen_up_before": before.pen_up_mm,
               "ours_greedy": ours(polys, OptimizeSettings(two_opt_passes=0)),
               "ours_default": ours(polys, OptimizeSettings()),
               "ours_2opt": ours(polys, OptimizeSettings(two_opt_max_strokes=None)),
               # What the HPGL export plots by default: each plus sign in one stroke (output/hpgl.py).
               "ours_one_stroke_plus": ours(plus_signs_in_one_stroke(polys), OptimizeSettings())}
        vp = vpype_runs(polys, merge=len(polys) <= 50_000, two_opt=len(polys) <= 5_000)
        row["vpype_version"] = vp["vpype"]
        for r in vp["runs"]:
            row["vpype " + r["pipeline"].replace("--tolerance 0.001 ", "").replace(" --passes 250", "")] = r
        ls = row["vpype linesort"]
        row["ratio_pen_up_ours_default_vs_linesort"] = row["ours_default"]["pen_up"] / ls["pen_up"]
        row["cpu_speedup_ours_default_vs_linesort"] = ls["cpu_seconds"] / row["ours_default"]["cpu_seconds"]
        # Plot time on the HP 7475A profile's speeds, as the HPGL export estimates it: vpype's linesort
        # keeps a stroke per arm (a lift per arm) and the drawing's pen-down length.
        dev = load_device("hp7475a")
        t = lambda lifts, down, up: plot_time_s(PathStats(pen_lifts=lifts, pen_down_mm=down, pen_up_mm=up),
                                                10.0 * dev.pen_down_cm_s, 10.0 * dev.pen_up_cm_s, dev.pen_lift_s)
        row["plot_time_s_hp7475a"] = {"vpype linesort": t(ls["strokes"], before.pen_down_mm, ls["pen_up"])}
        for k in ("ours_default", "ours_one_stroke_plus"):
            row["plot_time_s_hp7475a"][k] = t(row[k]["pen_lifts"], row[k]["pen_down"], row[k]["pen_up"])
        out["drawings"].append(row)
        print(f"{name}: {len(polys)} strokes, pen-up {before.pen_up_mm:.0f} -> ours default {row['ours_default']['pen_up']:.0f} "
              f"({row['ours_default']['cpu_seconds']:.2f} s CPU), with 2-opt {row['ours_2opt']['pen_up']:.0f} "
              f"({row['ours_2opt']['cpu_seconds']:.2f} s CPU; greedy {row['ours_greedy']['pen_up']:.0f} in "
              f"{row['ours_greedy']['cpu_seconds']:.2f} s) vs vpype linesort {ls['pen_up']:.0f} "
              f"({ls['cpu_seconds']:.2f} s CPU)"
              + "".join(f"; {k} {v['pen_up']:.0f} ({v['cpu_seconds']:.2f} s CPU)" for k, v in row.items()
                        if k.startswith("vpype ") and k != "vpype linesort" and isinstance(v, dict))
              + f"; one-stroke plus: {row['ours_one_stroke_plus']['pen_lifts']} lifts (default "
              f"{row['ours_default']['pen_lifts']}, vpype {ls['strokes']}), plot time on the HP 7475A "
              + ", ".join(f"{k} {v / 60:.1f} min" for k, v in row["plot_time_s_hp7475a"].items()))
    os.makedirs(os.path.dirname(RESULTS), exist_ok=True)
    from AppelWorkbench.output.atomic import atomic_write
    atomic_write(RESULTS, json.dumps(out, indent=1) + "\n")
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
