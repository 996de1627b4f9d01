"""Cutting planes vs point-by-point: time against resolution (25..300 symbols per inch on an A3 sheet).

Appel (1968): "For comparable resolution the calculation time for shading by cutting planes is slightly
less than the square root of the time for shading by point by point methods." Point-by-point casts one
eye ray and one shadow ray per light for every spot (time ~ resolution^2); cutting planes do work per
row proportional to the faces each row plane meets (~ resolution^1), plus filling the spots' symbols.

Both methods run in the same process on the same roster, one thread each, outlines excluded (they are
the same code for both). The figure is the process CPU time (one thread, so it is the method's own
work; the shared machine's load inflates wall time several-fold), wall time is kept beside it. Timed: points = BVH build + eye rays + shadow rays + tone; cutting planes =
light grids + row planes + light planes + sites + tone. The share of spots both classify identically
(face id, lit per light) is reported at each resolution.

Usage: bin/appel bench sections [--quick] [--out bench/results/sections.json]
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
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from AppelWorkbench.engine import points, primitives, sections  # noqa: E402
from AppelWorkbench.engine.drawing import fit_transform  # noqa: E402
from AppelWorkbench.engine.raycast import RayScene  # noqa: E402
from AppelWorkbench.engine.render import RenderContext, RenderSettings, picture_range  # noqa: E402
from AppelWorkbench.engine.scene import Camera, Light, SceneObject  # noqa: E402
from AppelWorkbench.output.atomic import atomic_write  # noqa: E402

A3_FIT_MM = (410.0, 287.0)   # A3 landscape (420 x 297) less a 5 mm margin
RESOLUTIONS_SPI = (25, 50, 100, 200, 300)
from bench.models import MODELS  # noqa: E402


def as1_scene():
    """The as1 assembly from STEP, through FreeCAD (app.inputs)."""
    sys.path.append("/usr/lib/freecad-python3/lib")
    from AppelWorkbench.app.inputs import load_input

    return load_input(os.path.join(MODELS, "as1-oc-214.stp")).scene


def spheres_scene(n=12, n_lat=40, n_lon=100):
    """About 100k triangles: n smooth spheres standing on a floor sheet."""
    parts = []
    cols = 4
    for k in range(n):
        sph = primitives.uv_sphere((3.0 * (k % cols), 3.0 * (k // cols), 1.0), 1.0, n_lat, n_lon, name=f"S{k}")
        parts.append((sph.vertices, [[list(sph.face_loops(f)[0])] for f in range(sph.n_faces)], SceneObject(f"S{k}")))
    w, h = 3.0 * cols, 3.0 * ((n + cols - 1) // cols)
    fv, ff = primitives.quad_polygons([[-2, -2, 0], [w, -2, 0], [w, h, 0], [-2, h, 0]])
    parts.append((fv, ff, SceneObject("Floor", "sheet")))
    return primitives.combine(parts)


def context(scene, camera, lights, spi, threads):
    st = RenderSettings(method="cutting-planes", spacing_mm=25.4 / spi, fit_to_mm=A3_FIT_MM, threads=threads)
    pic_min, pic_max = picture_range(scene, camera)
    tr, _, _ = fit_transform(pic_min, pic_max, st.scale, st.margin_mm, st.fit_to_mm)
    return RenderContext(scene, camera, lights, st, pic_min, pic_max, st.spacing_mm / tr.scale, tr)


def time_points(scene, camera, lights, spi, threads):
    ctx = context(scene, camera, lights, spi, threads)
    c0, t0 = time.process_time(), time.perf_counter()
    rays = RayScene(scene, threads)
    ctx.timings["points_bvh"] = time.perf_counter() - t0
    sites = points.shade_roster(ctx, rays)
    ctx.timings["wall"] = time.perf_counter() - t0
    return time.process_time() - c0, sites, ctx.timings


def time_sections(scene, camera, lights, spi, threads):
    ctx = context(scene, camera, lights, spi, threads)
    c0, t0 = time.process_time(), time.perf_counter()
    sections.shade_rows(ctx)
    ctx.timings["wall"] = time.perf_counter() - t0
    return time.process_time() - c0, ctx.sites, ctx.intervals, ctx.timings


def slope(x, y):
    """Least-squares slope of log y against log x."""
    return float(np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)[0])


def run_case(name, scene, camera, lights, resolutions, threads, repeat):
    rows = []
    for spi in resolutions:
        reps = repeat if spi <= 100 else 1
        tp, sp, tim_p = None, None, None
        for _ in range(reps):
            sp = None
            t_p, sp, tim = time_points(scene, camera, lights, spi, threads)
            if tp is None or t_p < tp:
                tp, tim_p = t_p, tim
        ts, ss, ivs, tim_s = None, None, None, None
        for _ in range(reps):
            ss = ivs = None
            t_s, ss, ivs, tim = time_sections(scene, camera, lights, spi, threads)
            if ts is None or t_s < ts:
                ts, tim_s = t_s, tim
        assert np.array_equal(sp["xy"], ss["xy"]), "the two methods must use the same spots"
        same = (np.asarray(sp["face"]) == ss["face"]) & np.all(sp["lit"] == ss["lit"], axis=1)
        row = {"spi": spi, "spots": int(len(ss["h"])), "rows": int(len(np.unique(ss["xy"][:, 1]))),
               "intervals": int(len(ivs.face)), "points_s": tp, "sections_s": ts, "ratio": tp / ts,
               "agreement": float(same.mean()), "stats": ivs.stats,
               "points_parts_s": {k: round(v, 4) for k, v in tim_p.items()},
               "sections_parts_s": {k: round(v, 4) for k, v in tim_s.items()}}
        print(f"  {name:8s} {spi:4d} spi  {row['spots']:9d} spots  points {tp:8.3f} s  cutting planes {ts:8.3f} s (CPU)"
              f"  ratio {tp / ts:6.2f}  agree {row['agreement']:.4%}", flush=True)
        rows.append(row)
        del sp, ss, ivs
    res = [r["spi"] for r in rows]
    return {"scene": name, "faces": int(scene.n_faces), "triangles": int(len(scene.triangles)),
            "camera": camera.to_json(), "lights": [lt.to_json() for lt in lights], "runs": rows,
            "slope_points": slope(res, [r["points_s"] for r in rows]),
            "slope_sections": slope(res, [r["sections_s"] for r in rows]),
            "ratio_at_max": rows[-1]["ratio"]}


def plot(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    for case, mark, colour in zip(result["cases"], "os^", ("C0", "C3", "C2")):
        spi = [r["spi"] for r in case["runs"]]
        ax.loglog(spi, [r["points_s"] for r in case["runs"]], "-" + mark, color=colour,
                  label=f"{case['scene']}: points (slope {case['slope_points']:.2f})")
        ax.loglog(spi, [r["sections_s"] for r in case["runs"]], "--" + mark, color=colour, mfc="white",
                  label=f"{case['scene']}: cutting planes (slope {case['slope_sections']:.2f})")
    ax.set_xlabel("symbols per inch on an A3 sheet")
    ax.set_ylabel("CPU time, one thread (s)")
    ax.set_title("Point-by-point vs cutting planes (Appel 1968, Fig. 6 vs Fig. 9)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    atomic_write(path, buf.getvalue(), mode="wb")


def main(argv=()):
    ap = argparse.ArgumentParser(prog="bench sections")
    ap.add_argument("--quick", action="store_true", help="two low resolutions only (a smoke run)")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results", "sections.json"))
    ap.add_argument("--plot", default=os.path.join(ROOT, "docs", "img", "sections_scaling.png"))
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--scenes", default="as1,spheres")
    a = ap.parse_args(list(argv))
    resolutions = (25, 50) if a.quick else RESOLUTIONS_SPI
    lights = [Light(direction=(0.4, -0.25, 1.0))]
    cases = []
    for name in a.scenes.split(","):
        if name == "as1":
            scene, camera = as1_scene(), Camera.orthographic((1.0, -1.0, 0.5))
        else:
            scene, camera = spheres_scene(), Camera.perspective((-14.0, -22.0, 16.0), (4.5, 3.0, 0.5))
        print(f"{name}: {scene.n_faces} faces, {len(scene.triangles)} triangles", flush=True)
        cases.append(run_case(name, scene, camera, lights, resolutions, a.threads, a.repeat))
    result = {"benchmark": "sections", "what": __doc__.strip().splitlines()[0], "threads": a.threads,
              "sheet": "A3", "machine": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
              "cases": cases, "when": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    for c in cases:
        print(f"{c['scene']}: slope points {c['slope_points']:.2f}, cutting planes {c['slope_sections']:.2f}, "
              f"ratio at {c['runs'][-1]['spi']} spi {c['ratio_at_max']:.2f}")
    if not a.quick:
        atomic_write(a.out, json.dumps(result, indent=1) + "\n")
        plot(result, a.plot)
        print(f"wrote {a.out} and {a.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
