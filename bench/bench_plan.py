"""Render time with the effect planner against everything forced on, per scene and on as1-oc-214.stp.

Run: bin/appel bench plan [--quick] [--repeat N]   (or: python3 bench/bench_plan.py)
Writes bench/results/plan.json: per scene and method, the best-of-N render time with the plan and
with every effect forced on (alternating, same process), the saving, the planner's own time, what it
skipped, and the cost model's estimate against the measurement (the calibration of engine/effects.py).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
for p in (ROOT, os.path.join(ROOT, "tests", "engine")):
    if p not in sys.path:
        sys.path.insert(0, p)

from AppelWorkbench.engine.effects import COST, EFFECT_NAMES, method_cost  # noqa: E402
from AppelWorkbench.engine.plan import plan_effects  # noqa: E402
from AppelWorkbench.engine.render import METHODS, render  # noqa: E402
from AppelWorkbench.engine.scene import Camera, Light  # noqa: E402

RESULTS = os.path.join(ROOT, "bench", "results")
from bench.models import AS1  # noqa: E402
ISSUE_SCENES = ["one_box", "one_sphere", "box_on_plate", "two_boxes_along", "light_at_eye", "near_point_light",
                "far_point_light", "dominant_and_weak_light", "tones_all_ones", "l_prism"]


def bench_cases(quick):
    from plan_scenes import scenes

    sc = scenes()
    spacing = 2.0 if quick else 1.0
    out = [(n, sc[n].scene, sc[n].camera, sc[n].lights, sc[n].with_settings(spacing_mm=spacing).settings)
           for n in ISSUE_SCENES]
    if os.path.exists(AS1):
        from AppelWorkbench.app.inputs import load_input

        scene = load_input(AS1).scene
        cam = Camera.orthographic((1.0, 1.0, 1.0))
        lights = [Light(direction=(-0.4, 0.3, 1.0)), Light(direction=(1.0, -0.6, 0.5), intensity=0.003)]
        st = sc["one_box"].with_settings(spacing_mm=spacing).settings
        out.append(("as1-oc-214.stp", scene, cam, lights, st))
    return out


def timed_render(scene, cam, lights, st):
    """(wall s, CPU s of this process (all its threads), result). CPU time is less disturbed by the
    other jobs sharing this machine's 2 cores, so the savings are quoted on it."""
    c0, t0 = time.process_time(), time.perf_counter()
    r = render(scene, cam, lights, st)
    return time.perf_counter() - t0, time.process_time() - c0, r


def main(argv=None):
    ap = argparse.ArgumentParser(prog="bench_plan", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarser spacing, one repeat")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    repeat = 1 if args.quick else max(1, args.repeat)
    methods = [m for m in ("points", "cutting-planes") if m in METHODS]
    rows = []
    for name, scene, cam, lights, st0 in bench_cases(args.quick):
        for method in methods:
            st = st0.__class__(**{**st0.__dict__, "method": method})
            forced = st.__class__(**{**st.__dict__, "force": EFFECT_NAMES})
            plan = plan_effects(scene, cam, lights, st)
            timed_render(scene, cam, lights, st)            # warm: BVH and caches built once per scene
            t_plan, t_all, m_plan, m_all, c_plan, c_all = [], [], [], [], [], []
            for _ in range(repeat):                          # alternate, so drift hits both alike
                t, c, r_plan = timed_render(scene, cam, lights, st)
                t_plan.append(t)
                c_plan.append(c)
                m_plan.append(r_plan.timings.get("method_total", 0.0))
                t, c, r_all = timed_render(scene, cam, lights, forced)
                t_all.append(t)
                c_all.append(c)
                m_all.append(r_all.timings.get("method_total", 0.0))
            a, b = min(c_plan), min(c_all)
            sites = r_all.sites
            n_hit = int(np.sum(np.asarray(sites["face"]) >= 0)) if sites is not None else 0
            row = {
                "scene": name, "method": method, "triangles": int(len(scene.triangles)),
                "spacing_mm": st.spacing_mm, "lights": len(lights),
                "with_plan_s": round(a, 5), "all_forced_s": round(b, 5),      # CPU seconds, best of N
                "wall_with_plan_s": round(min(t_plan), 5), "wall_all_forced_s": round(min(t_all), 5),
                "saving_s": round(b - a, 5), "saving_pct": round(100.0 * (b - a) / b, 1) if b > 0 else 0.0,
                "speedup": round(b / a, 3) if a > 0 else None,
                "method_with_plan_s": round(min(m_plan), 5), "method_all_forced_s": round(min(m_all), 5),
                "method_speedup": round(min(m_all) / min(m_plan), 3) if min(m_plan) > 0 else None,
                "plan_s": round(plan.time_s, 5),
                "auto_method": plan_effects(scene, cam, lights, st.__class__(**{**st.__dict__, "method": "auto"})).method,
                "skipped": [d.name if d.light is None else f"{d.name}:{d.light}" for d in plan.decisions
                            if not d.enabled and d.planned is False],
                "estimated_saving_s": round(plan.estimated_saving_s(), 5),
                "model_all_forced_s": round(method_cost(plan.facts, method), 5),
                "roster": plan.facts.n_roster, "model_hits": round(plan.facts.n_hit), "hits": n_hit,
                "timings_all_forced": {k: round(v, 5) for k, v in r_all.timings.items()},
            }
            rows.append(row)
            print(f"{name:26s} {method:15s} plan {a:8.4f} s  all on {b:8.4f} s  saving {row['saving_pct']:5.1f}%  "
                  f"method x{row['method_speedup']} (planner {plan.time_s * 1e3:.1f} ms; model {row['model_all_forced_s']:.4f} s) "
                  f"skipped {','.join(row['skipped']) or '-'}")
    choice = []
    for name in dict.fromkeys(r["scene"] for r in rows):
        mine = {r["method"]: r for r in rows if r["scene"] == name}
        if len(mine) == 2:
            r0 = next(iter(mine.values()))
            measured = min(mine, key=lambda m: mine[m]["with_plan_s"])
            choice.append({"scene": name, "auto_picks": r0["auto_method"], "measured_faster_cpu": measured,
                           "cpu_s": {m: mine[m]["with_plan_s"] for m in mine}})
    ratios = {m: [r["wall_all_forced_s"] / r["model_all_forced_s"] for r in rows
                  if r["method"] == m and r["model_all_forced_s"] > 0] for m in methods}
    out = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "node": platform.node()},
        "when_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
        "command": "bin/appel bench plan" + (" --quick" if args.quick else ""),
        "repeat": repeat,
        "rows": rows,
        "method_choice": choice,
        "calibration": {"cost_model": COST,
                        "measured_over_model_median": {m: round(float(np.median(v)), 3) for m, v in ratios.items() if v}},
    }
    os.makedirs(RESULTS, exist_ok=True)
    from AppelWorkbench.output.atomic import atomic_write
    atomic_write(os.path.join(RESULTS, "plan.json"), json.dumps(out, indent=1), "w")
    print("measured/model (median):", out["calibration"]["measured_over_model_median"])
    table = markdown_table(rows) + "\n| scene | `--method auto` picks | faster by CPU time (s) |\n|---|---|---|\n" + "".join(
        f"| {c['scene']} | {c['auto_picks']} | {c['measured_faster_cpu']} "
        f"({', '.join(f'{m} {v:.3f}' for m, v in c['cpu_s'].items())}) |\n" for c in choice)
    atomic_write(os.path.join(RESULTS, "plan.md"), table, "w")
    return 0


def markdown_table(rows):
    """The table quoted in docs/performance.md ("Effect planner")."""
    out = ["| scene | method | CPU with plan (s) | CPU all forced on (s) | saving | wall: plan / all on (s) | "
           "method stage: all on / plan | planner (ms) | skipped by the plan |",
           "|---|---|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        out.append(f"| {r['scene']} | {r['method']} | {r['with_plan_s']:.3f} | {r['all_forced_s']:.3f} | "
                   f"{r['saving_pct']:+.0f}% | {r['wall_with_plan_s']:.3f} / {r['wall_all_forced_s']:.3f} | "
                   f"{r['method_speedup']:.2f}x | {1e3 * r['plan_s']:.0f} | "
                   f"{', '.join(r['skipped']) or '-'} |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    sys.exit(main())
