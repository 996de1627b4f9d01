"""Hidden-line removal speed: our QI core beside OpenCASCADE's exact and polygonal HLR, same views.

Run: /usr/bin/python3 bench/bench_hlr.py [--quick]      writes bench/results/hlr.json (and prints the load average)
Peers in the same run, same view: TechDraw.projectEx (exact HLRBRep) and Part.HLRBRep.PolyAlgo
(polygonal, on the shape's own triangulation). Tessellation is timed separately (ours: extract_shapes;
PolyAlgo's: shape.tessellate). Ours is single-threaded (the core uses one thread). Also: shadow
outlines, exact vs segment by segment, and a scaling curve (time vs triangle count, 1k..1M) on a grid
of spheres. Times are medians, with the first call of each view (ours and projectEx) beside them; the
machine is shared by several jobs, so read the ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from AppelWorkbench.engine import primitives, shadows, visibility  # noqa: E402
from AppelWorkbench.engine.scene import Camera, Light, Scene, SceneObject  # noqa: E402
from bench.timing import first_and_median_time, median_time  # noqa: E402

MODELS = os.path.join(os.path.dirname(ROOT), "shared", "models")
if not os.path.isdir(MODELS):
    MODELS = "/work/shared/models"
RESULTS = os.path.join(ROOT, "bench", "results", "hlr.json")
VIEWS = [((1, 1, 1), (0, 0, 1)), ((1, -1, 0.5), (0, 0, 1)), ((0, 0, 1), (0, 1, 0)), ((-1, -2, 0.7), (0, 0, 1))]


def view_aligned(FreeCAD, shape, camera, lin, apart=False):
    """A copy of the shape turned so the camera's frame is the world frame (Part.HLRBRep.PolyAlgo's
    setProjector fails for any argument in FreeCAD 0.20.2, so it keeps its default projector along z),
    meshed at the deflection. Returns (shape, tessellation seconds).

    apart: the assembly rebuilt as a compound of a copy of each solid. PolyAlgo throws "Unknown C++
    exception" on as1_pe_203 as read (its STEP instances share sub-shapes under other locations) and
    runs on the same solids copied apart (each solid alone runs too): the same geometry."""
    import Part

    o, x, y, z = camera.frame()
    m = FreeCAD.Matrix(*x, 0, *y, 0, *z, 0, 0, 0, 0, 1)
    turned = Part.makeCompound([s.copy() for s in shape.Solids]) if apart else shape.copy()
    turned.transformShape(m)
    t0 = time.perf_counter()
    turned.tessellate(lin)
    return turned, time.perf_counter() - t0


def occt_poly(Part, turned):
    pa = Part.HLRBRep.PolyAlgo()
    pa.load(turned)
    pa.setProjector()
    pa.update()
    h = Part.HLRBRep.PolyHLRToShape()
    h.update(pa)
    return h.vCompound()


def wrong_share(p, ref):
    """Share of the drawn (projected) length of result p whose QI differs from result ref's on the same
    edge at the piece midpoint."""
    by_edge = {}
    for e, t, q in zip(ref["edge"], ref["t"], ref["qi"]):
        by_edge.setdefault(int(e), []).append((float(t[0]), float(t[1]), int(q)))
    L = np.linalg.norm(p["xy"][:, 2:] - p["xy"][:, :2], axis=1)
    bad = 0.0
    for k, (e, t, q) in enumerate(zip(p["edge"], p["t"], p["qi"])):
        tm = 0.5 * (t[0] + t[1])
        want = next((r for t0, t1, r in by_edge.get(int(e), []) if t0 <= tm <= t1), None)
        if want != int(q):
            bad += L[k]
    return float(bad / max(L.sum(), 1e-300))


def bench_models(names, repeats, align_walls=True):
    from AppelWorkbench.app.extract import ShapeItem, Tessellation, extract_shapes
    from AppelWorkbench.app.freecad_env import load_freecad
    from AppelWorkbench.app.inputs import read_cad_shape

    load_freecad()
    import FreeCAD
    import Part
    import TechDraw

    rows = []
    for name in names:
        shape = read_cad_shape(os.path.join(MODELS, name))
        lin = 1e-3 * float(shape.BoundBox.DiagonalLength)
        tess = Tessellation(linear=lin, align_walls=align_walls)
        t_extract, scene = median_time(lambda: extract_shapes([ShapeItem("M", shape, "M")], tess), repeats)
        for view, up in VIEWS:
            cam = Camera.orthographic(view, up=up)
            t_first, t_ours, p = first_and_median_time(lambda: visibility.hidden_line_pieces(scene, cam, tangent=True,
                                                                                             depth_tolerance=lin), 3 * repeats)
            t_nocheck, p0 = median_time(lambda: visibility.hidden_line_pieces(scene, cam, tangent=True, check_every=0,
                                                                              depth_tolerance=lin), 3 * repeats)
            t_all, p1 = median_time(lambda: visibility.hidden_line_pieces(scene, cam, tangent=True, check_every=1,
                                                                          depth_tolerance=lin), 3 * repeats)
            t_exact_first, t_exact, _ = first_and_median_time(lambda: TechDraw.projectEx(shape, FreeCAD.Vector(*view)),
                                                              repeats)
            turned, t_tess = view_aligned(FreeCAD, shape, cam, lin)
            poly_input = "as read"
            try:
                t_poly, vis = median_time(lambda: occt_poly(Part, turned), repeats)
            except Exception:  # PolyAlgo throws "Unknown C++ exception" on as1_pe_203 as read
                poly_input = "solids copied apart"
                turned, t_tess = view_aligned(FreeCAD, shape, cam, lin, apart=True)
                try:
                    t_poly, vis = median_time(lambda: occt_poly(Part, turned), repeats)
                except Exception as e:
                    t_poly, vis, poly_input = float("nan"), None, f"failed both ways: {e}"
            poly_len = float(sum(e.Length for e in vis.Edges)) if vis is not None else float("nan")
            w = scene.walls
            row = {"model": name, "view": list(view), "triangles": int(len(scene.triangles)),
                   "walls": {"aligned": w.aligned, "inserted": w.inserted, "moved": w.moved, "snapped": w.snapped,
                             "skipped": w.skipped},
                   "material_lines": int(p["stats"]["lines"]), "pieces": int(p["stats"]["pieces"]),
                   "contours": int(p["stats"]["contours"]), "disagreements_reseeded": int(p["stats"]["disagreements"]),
                   "tolerance_lines": int(p["stats"].get("tolerance_lines", 0)),
                   "check_every_default": visibility.CHECK_EVERY,
                   "stats_default": {k: int(v) for k, v in p["stats"].items()},
                   "stats_check_all": {k: int(v) for k, v in p1["stats"].items()},
                   "stats_no_check": {k: int(v) for k, v in p0["stats"].items()},
                   # Share of the drawn length whose QI differs from the every-piece-checked result.
                   "wrong_length_share_default": wrong_share(p, p1), "wrong_length_share_no_check": wrong_share(p0, p1),
                   # First call of this view (before the median's calls; the model's first view also pays the
                   # process's one-time imports), ours and OCCT exact alike.
                   "ours_qi_first_call_s": t_first, "occt_exact_first_call_s": t_exact_first,
                   "ours_over_exact_first_calls": t_first / t_exact_first,
                   "ours_qi_s": t_ours, "ours_qi_without_recheck_s": t_nocheck, "ours_qi_check_all_s": t_all,
                   "occt_exact_projectEx_s": t_exact, "occt_polyalgo_s": t_poly,
                   "ours_over_exact": t_ours / t_exact, "ours_over_polyalgo": t_ours / t_poly,
                   "tessellation_ours_extract_s": t_extract, "tessellation_occt_tessellate_s": t_tess,
                   "occt_polyalgo_visible_length": poly_len, "occt_polyalgo_input": poly_input,
                   "loadavg_1min": os.getloadavg()[0]}
            rows.append(row)
            print(f"{name:34s} {str(view):18s} tris {row['triangles']:6d} ours {t_ours:7.4f}s (no recheck {t_nocheck:.4f}s, "
                  f"check all {t_all:.4f}s) exact {t_exact:7.3f}s poly {t_poly:7.3f}s  ours/exact {row['ours_over_exact']:.4f} "
                  f"ours/poly {row['ours_over_polyalgo']:.4f} first calls: ours {t_first:.4f}s exact {t_exact_first:.3f}s load {row['loadavg_1min']:.2f}  stats {row['stats_default']} "
                  f"wrong share default {row['wrong_length_share_default']:.2e} no check {row['wrong_length_share_no_check']:.2e}",
                  flush=True)
    return rows


def sphere_grid(n_spheres_side, n_lat, n_lon):
    """n^3 UV spheres on a grid (spacing 1.6 diameters, so they hide one another), one object each."""
    th = np.pi * np.arange(1, n_lat) / n_lat
    ph = 2 * np.pi * np.arange(n_lon) / n_lon
    ring = np.stack([np.sin(th)[:, None] * np.cos(ph), np.sin(th)[:, None] * np.sin(ph),
                     np.cos(th)[:, None] * np.ones_like(ph)], axis=-1).reshape(-1, 3)
    unit = np.concatenate([[[0, 0, 1]], ring, [[0, 0, -1]]])
    nv = len(unit)
    r = lambda i, j: 1 + (i - 1) * n_lon + (j % n_lon)
    tris = []
    for j in range(n_lon):
        tris.append((0, r(1, j), r(1, j + 1)))
        tris.append((nv - 1, r(n_lat - 1, j + 1), r(n_lat - 1, j)))
    for i in range(1, n_lat - 1):
        for j in range(n_lon):
            tris.append((r(i, j), r(i + 1, j), r(i + 1, j + 1)))
            tris.append((r(i, j), r(i + 1, j + 1), r(i, j + 1)))
    tris = np.asarray(tris)
    verts, faces, fobj, objs = [], [], [], []
    k = 0
    for a in range(n_spheres_side):
        for b in range(n_spheres_side):
            for c in range(n_spheres_side):
                verts.append(unit + 3.2 * np.array([a, b, c]))
                faces.extend([[list(t + k * nv)] for t in tris])
                fobj.extend([k] * len(tris))
                objs.append(SceneObject(f"S{k}"))
                k += 1
    patch = np.zeros(len(faces), np.int32)  # one smooth patch per sphere: inner edges are smooth
    return Scene.from_polygons(np.concatenate(verts), faces, fobj, patch, objs)


def bench_scaling(quick):
    sizes = [(1, 16, 32), (2, 16, 32), (2, 32, 64), (3, 32, 64), (3, 48, 96), (4, 64, 128)]
    if quick:
        sizes = sizes[:4]
    rows = []
    for n, lat, lon in sizes:
        t0 = time.perf_counter()
        scene = sphere_grid(n, lat, lon)
        t_build = time.perf_counter() - t0
        cam = Camera.orthographic((1, 0.8, 0.6))
        t, p = median_time(lambda: visibility.hidden_line_pieces(scene, cam), 3 if len(scene.triangles) < 3e5 else 1)
        rows.append({"triangles": int(len(scene.triangles)), "edges": int(scene.n_edges),
                     "contours": int(p["stats"]["contours"]), "pieces": int(p["stats"]["pieces"]),
                     "qi_s": t, "scene_build_s": t_build, "us_per_triangle": 1e6 * t / len(scene.triangles)})
        print(f"scaling: {rows[-1]}", flush=True)
    return rows


def hausdorff(a, b):
    from scipy.spatial import cKDTree

    def pts(s, step):
        out = []
        for x0, y0, x1, y1 in s:
            m = max(1, int(np.ceil(np.hypot(x1 - x0, y1 - y0) / step)))
            t = np.linspace(0, 1, m + 1)[:, None]
            out.append(np.array([x0, y0]) + t * np.array([x1 - x0, y1 - y0]))
        return np.concatenate(out)
    pa, pb = pts(a, 0.001), pts(b, 0.001)
    return float(max(cKDTree(pb).query(pa)[0].max(), cKDTree(pa).query(pb)[0].max()))


def bench_shadows(repeats):
    rows = []
    scene = primitives.box_on_plate()
    cam = Camera.orthographic((-0.1, -0.15, 1), up=(0, 1, 0))
    light = Light(direction=(1, 0.5, 2))
    for seg in (0.005, 0.05):
        t_ex, ex = median_time(lambda: shadows.shadow_outlines(scene, cam, [light], "exact"), repeats)
        t_sg, sg = median_time(lambda: shadows.shadow_outlines(scene, cam, [light], "segments", seg), repeats)
        rows.append({"scene": "box_on_plate", "segment_length": seg, "exact_s": t_ex, "segments_s": t_sg,
                     "segments": int(len(sg)), "hausdorff": hausdorff(ex, sg)})
        print(f"shadows: {rows[-1]}", flush=True)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one model, fewer repeats, smaller scaling curve")
    ap.add_argument("--keep-mesh-walls", dest="align_walls", action="store_false",
                    help="our scene with the mesher's cylinder walls as they are (no re-meshing along the axis)")
    ap.add_argument("--output", default=RESULTS, help=f"results file (default {os.path.relpath(RESULTS, ROOT)})")
    args = ap.parse_args(argv)
    repeats = 1 if args.quick else 3
    names = ["as1-oc-214.stp"] if args.quick else ["as1-oc-214.stp", "as1_pe_203.stp"]
    load_before = os.getloadavg()
    out = {"machine": f"{os.cpu_count()} cores (shared)", "threads_ours": 1, "loadavg_before": list(load_before),
           "align_walls": args.align_walls,
           "models": bench_models(names, repeats, args.align_walls), "shadows": bench_shadows(repeats),
           "scaling": bench_scaling(args.quick)}
    out["loadavg_after"] = list(os.getloadavg())
    print(f"load average before {load_before}, after {out['loadavg_after']}", flush=True)
    m = out["models"]
    def med(key, n):
        v = [r[key] for r in m if r["model"] == n and r[key] == r[key]]
        return statistics.median(v) if v else None
    out["summary"] = {n: {"ours_over_exact_median": med("ours_over_exact", n),
                          "ours_over_exact_first_calls_median": med("ours_over_exact_first_calls", n),
                          "ours_over_polyalgo_median": med("ours_over_polyalgo", n),
                          "ours_without_recheck_over_polyalgo_median": statistics.median(
                              [r["ours_qi_without_recheck_s"] / r["occt_polyalgo_s"] for r in m
                               if r["model"] == n and r["occt_polyalgo_s"] == r["occt_polyalgo_s"]] or [float("nan")])}
                      for n in names}
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    with open(args.output, "w") as fh:
        json.dump(out, fh, indent=1)
    print(json.dumps(out["summary"], indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
