"""The accuracy-vs-time study: what each method's error costs in time, against exact references.

Run: bin/appel bench accuracy [--quick]   (or: python3 bench/accuracy.py [--quick])
Writes bench/results/accuracy.csv, bench/results/accuracy_*.png, resources/presets.json and
regenerates docs/accuracy.md from them. Every reference is independent of the swept parameter:
analytic shadow polygons (box on plate; light through an opening), the exact shadow outline,
OpenCASCADE's exact hidden lines, the B-rep's exact areas.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import time
import tracemalloc

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from AppelWorkbench.engine import primitives  # noqa: E402
from AppelWorkbench.engine.render import METHODS, RenderSettings, render  # noqa: E402
from AppelWorkbench.engine.scene import KIND_SHEET, Camera, Light, SceneObject  # noqa: E402
from bench.models import AS1, MODELS  # noqa: E402

RESULTS = os.path.join(ROOT, "bench", "results")
CSV_PATH = os.path.join(RESULTS, "accuracy.csv")
COLUMNS = ["study", "scene", "method", "parameter", "value", "error", "error_unit", "time_s", "memory_mb", "note"]
# The roster's lattice is anchored at the camera target: an irrational-looking offset keeps spots off
# the scenes' edges, so the study measures convergence and not the tie rule at lattice-aligned edges.
GENERIC_TARGET = (0.01234567, 0.03456789, 0.0)
# Rows at 0.3 rad to the scenes' edges: axis-aligned rectangles whose sides are multiples of the spacing
# would otherwise be counted exactly at every spacing and show no convergence at all.
GENERIC_UP = (float(np.sin(0.3)), float(np.cos(0.3)), 0.0)
# Tessellation sweeps: (linear deflection mm, angular deflection rad), both refined together.
TESS_QUICK = [(1.0, 0.8), (0.1, 0.3), (0.02, 0.1)]
TESS_FULL = [(1.0, 0.8), (0.3, 0.5), (0.1, 0.3), (0.05, 0.2), (0.02, 0.1), (0.01, 0.05)]
SHADING = [m for m in ("points", "cutting-planes") if m in METHODS]


def _measure(fn):
    """(result, seconds, peak MB of Python/numpy allocations) of one call."""
    tracemalloc.start()
    t0 = time.perf_counter()
    out = fn()
    dt = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1] / 2 ** 20
    tracemalloc.stop()
    return out, dt, peak


def _hull_area(pts):
    """Area of the convex hull of 2D points (monotone chain)."""
    p = sorted(map(tuple, np.round(np.asarray(pts, float), 15)))
    if len(p) < 3:
        return 0.0

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for q in p:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    for q in reversed(p):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    h = np.array(lower[:-1] + upper[:-1])
    x, y = h[:, 0], h[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)))


# ---- scenes with exact answers -------------------------------------------------------------------
def box_on_plate_case():
    """Unit box on a 6x6 plate seen from the top, one distant light: exact visible shadow area."""
    scene = primitives.box_on_plate()
    light = Light(direction=(1.0, 0.6, 1.5))
    l = np.asarray(light.direction)
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    shadow = corners[:, :2] - l[None, :2] * (corners[:, 2:3] / l[2])
    exact = _hull_area(shadow) - 1.0          # the footprint under the box is hidden from the top
    camera = Camera.orthographic((0, 0, 1), up=GENERIC_UP, target=GENERIC_TARGET)
    plate_faces = np.nonzero(scene.face_object == 1)[0]
    return scene, camera, [light], plate_faces, exact


def opening_case():
    """Fig. 14: a plate with a square opening above a floor; exact floor area in shadow seen from the top."""
    from AppelWorkbench.engine.scene import Scene
    v = [[0, 0, 2], [4, 0, 2], [4, 4, 2], [0, 4, 2], [1.5, 1.5, 2], [2.5, 1.5, 2], [2.5, 2.5, 2], [1.5, 2.5, 2],
         [-4, -4, 0], [8, -4, 0], [8, 8, 0], [-4, 8, 0]]
    faces = [[[0, 1, 2, 3], [4, 7, 6, 5]], [[8, 9, 10, 11]]]
    scene = Scene.from_polygons(np.array(v, float), faces, [0, 1], [0, 0],
                                (SceneObject("Plate", KIND_SHEET), SceneObject("Floor", KIND_SHEET)))
    light = Light(direction=(0.3, 0.2, 1.0))
    l = np.asarray(light.direction)
    sx, sy = -l[0] * 2 / l[2], -l[1] * 2 / l[2]
    # Floor shadow = plate shifted by (sx, sy) minus the shifted opening; visible = outside the plate
    # or inside the opening.
    through_lit = max(0, 1 - abs(sx)) * max(0, 1 - abs(sy))
    outside = 16.0 - max(0, 4 - abs(sx)) * max(0, 4 - abs(sy))
    exact = outside + (1.0 - through_lit)
    camera = Camera.orthographic((0, 0, 1), up=GENERIC_UP, target=GENERIC_TARGET)
    return scene, camera, [light], np.array([1]), exact


def shadow_area_estimate(result, faces):
    """Shadowed area on the given faces: exact row intervals x row pitch (cutting planes), else
    shadowed spots x spot area (one spot per spacing^2 in the staggered roster)."""
    ivs = getattr(result, "intervals", None)
    if ivs is not None and len(ivs.face):
        sel = np.isin(ivs.face, faces) & ~np.asarray(ivs.lit, bool).reshape(len(ivs.face), -1)[:, 0]
        return float((ivs.u[sel, 1] - ivs.u[sel, 0]).sum()) * ivs.spacing
    s = result.sites
    if s is None or len(s["h"]) == 0:
        return 0.0
    on = np.isin(np.asarray(s["face"]), faces)
    lit = np.asarray(s["lit"], bool).reshape(len(s["h"]), -1)[:, 0]
    return float(np.count_nonzero(on & ~lit)) * result.spacing_model ** 2


# ---- studies -------------------------------------------------------------------------------------
def study_shadow_area(rows, quick):
    spacings = [4.0, 2.0, 1.0, 0.5] if quick else [4.0, 2.0, 1.0, 0.5, 0.25, 0.125]
    for scene_name, case in (("box_on_plate", box_on_plate_case), ("opening", opening_case)):
        scene, camera, lights, faces, exact = case()
        for method in SHADING:
            for sp in spacings:
                st = RenderSettings(method=method, spacing_mm=sp, scale=20.0, shadow_outlines=None)
                res, dt, mem = _measure(lambda: render(scene, camera, lights, st))
                est = shadow_area_estimate(res, faces)
                rows.append(dict(study="shadow_area", scene=scene_name, method=method, parameter="spacing_mm",
                                 value=sp, error=abs(est - exact) / exact, error_unit="relative area",
                                 time_s=res.timings.get("method_total", dt), memory_mb=mem,
                                 note=f"exact {exact:.6f} model mm^2, estimate {est:.6f}"))


def study_threads(rows, quick):
    scene, camera, lights, faces, exact = box_on_plate_case()
    for method in SHADING:
        for th in (1, 2):
            st = RenderSettings(method=method, spacing_mm=0.5, scale=20.0, threads=th, shadow_outlines=None)
            res, dt, mem = _measure(lambda: render(scene, camera, lights, st))
            est = shadow_area_estimate(res, faces)
            rows.append(dict(study="threads", scene="box_on_plate", method=method, parameter="threads", value=th,
                             error=abs(est - exact) / exact, error_unit="relative area",
                             time_s=res.timings.get("method_total", dt), memory_mb=mem, note=""))


def step_case():
    """A unit box on a plate with a low step beside it: its shadow outline runs over the step's edges
    and part of it is hidden from the eye behind the box, so segments end mid-way."""
    from AppelWorkbench.engine.scene import KIND_SOLID
    bv, bf = primitives.box_polygons((0, 0, 0), (1, 1, 1))
    sv, sf = primitives.box_polygons((1.3, -0.5, 0), (1.6, 1.5, 0.3))
    pv, pf = primitives.quad_polygons([[-3, -3, 0], [3, -3, 0], [3, 3, 0], [-3, 3, 0]])
    scene = primitives.combine([(bv, bf, SceneObject("Box", KIND_SOLID)), (sv, sf, SceneObject("Step", KIND_SOLID)),
                                (pv, pf, SceneObject("Plate", KIND_SHEET))])
    camera = Camera.orthographic((1.0, -1.2, 0.9), up=(0, 0, 1), target=(0.5, 0.5, 0.3))
    return scene, camera, [Light(direction=(-1.0, 0.35, 1.2))]


def study_shadow_outlines(rows, quick):
    try:
        from AppelWorkbench.engine import shadows
    except ImportError:
        return
    for name, case in (("box_on_plate", lambda: box_on_plate_case()[:3]), ("step", step_case)):
        scene, camera, lights = case()
        ref, t_exact, mem_exact = _measure(lambda: shadows.shadow_outlines(scene, camera, lights, method="exact"))
        ref = np.asarray(ref, float).reshape(-1, 4)
        lengths = [0.2, 0.1, 0.05, 0.02] if quick else [0.2, 0.1, 0.05, 0.02, 0.01, 0.005]
        for L in lengths:
            seg, dt, mem = _measure(lambda: shadows.shadow_outlines(scene, camera, lights, method="segments",
                                                                    segment_length=L))
            rows.append(dict(study="shadow_outline", scene=name, method="segments",
                             parameter="segment_length", value=L, error=_hausdorff(seg, ref),
                             error_unit="model mm", time_s=dt, memory_mb=mem,
                             note=f"{len(np.asarray(seg).reshape(-1, 4))} segments"))
        rows.append(dict(study="shadow_outline", scene=name, method="exact", parameter="segment_length", value=0.0,
                         error=0.0, error_unit="model mm", time_s=t_exact, memory_mb=mem_exact,
                         note="the reference"))


def _sample(seg, step):
    """Points along segments every `step` (midpoints of equal pieces) and their end points."""
    seg = np.asarray(seg, float).reshape(-1, 4)
    return np.concatenate([_sample_weighted(seg, step)[0], seg[:, :2], seg[:, 2:]])


def _dist_to_segments(pts, seg):
    seg = np.asarray(seg, float).reshape(-1, 4)
    if len(seg) == 0 or len(pts) == 0:
        return np.full(len(pts), np.inf)
    best = np.full(len(pts), np.inf)
    for i in range(0, len(seg), 256):
        s = seg[i:i + 256]
        a, b = s[:, :2], s[:, 2:]
        d = b - a
        L2 = np.maximum((d * d).sum(1), 1e-300)
        t = np.clip(((pts[:, None, :] - a[None]) * d[None]).sum(2) / L2[None], 0, 1)
        q = a[None] + t[..., None] * d[None]
        best = np.minimum(best, np.sqrt(((pts[:, None, :] - q) ** 2).sum(2)).min(1))
    return best


def _hausdorff(a, b, step=0.002):
    pa, pb = _sample(a, step), _sample(b, step)
    if len(pa) == 0 or len(pb) == 0:
        return float("inf")
    return float(max(_dist_to_segments(pa, b).max(), _dist_to_segments(pb, a).max()))


def study_tone(rows, quick):
    """Ink coverage of the rasterized halftone on a lit face against its target darkness H = h (1 - cos L)."""
    from AppelWorkbench.output.raster import rasterize
    scene = primitives.box(lo=(0, 0, 0), hi=(10, 10, 1))
    camera = Camera.orthographic((0, 0, 1), up=(0, 1, 0), target=(5, 5, 0))
    dpi = 400 if quick else 600
    for method in SHADING:
        for symbol in ("plus", "square"):
            for sp in ([2.0, 1.0] if quick else [3.0, 2.0, 1.0, 0.5]):
                st = RenderSettings(method=method, spacing_mm=sp, scale=6.0, symbol=symbol, shadow_outlines=None)
                # The top face turned from the light carries the largest symbol Hs everywhere: coverage at H = 1.
                ref = render(scene, camera, [Light(direction=(1, 0, -0.2))], st)
                img1 = rasterize(ref.drawing, dpi=dpi, layers={"tone"})
                h, w = img1.shape
                win = (slice(h // 4, 3 * h // 4), slice(w // 4, 3 * w // 4))
                cov1 = float((img1[win] < 128).mean())
                errs, t = [], 0.0
                for cosl in (0.2, 0.5, 0.8):
                    light = Light(direction=(np.sqrt(1 - cosl ** 2), 0, cosl))
                    res, dt, _ = _measure(lambda: render(scene, camera, [light], st))
                    t += dt
                    img = rasterize(res.drawing, dpi=dpi, layers={"tone"})
                    cov = float((img[win] < 128).mean())
                    target = 0.8 * (1 - cosl)
                    errs.append(abs(cov / cov1 - target) if cov1 > 0 else 1.0)
                rows.append(dict(study="tone", scene="slab_top", method=method, parameter=f"spacing_mm ({symbol})",
                                 value=sp, error=float(np.mean(errs)), error_unit="coverage ratio vs H",
                                 time_s=t / 3, memory_mb=0.0,
                                 note=f"symbol {symbol}; {dpi} dpi; pen 0.18 mm; spacing/pen {sp / 0.18:.1f}"))


def study_tessellation(rows, quick):
    """Deflection of FreeCAD's mesher against the B-rep's exact area, and what it costs."""
    try:
        sys.path.append("/usr/lib/freecad-python3/lib")
        import FreeCAD  # noqa: F401  (must come before Part: importing Part first crashes 0.20.2)
        import Part  # noqa: F401
    except Exception as e:  # FreeCAD missing: the study says so
        rows.append(dict(study="tessellation", scene="-", method="-", parameter="-", value=0, error=float("nan"),
                         error_unit="-", time_s=0, memory_mb=0, note=f"skipped: {e}"))
        return
    import Part
    from AppelWorkbench.app.extract import ShapeItem, Tessellation, extract_shapes
    shape = Part.makeCylinder(10, 20).fuse(Part.makeSphere(8, __import__("FreeCAD").Vector(0, 0, 20)))
    exact = shape.Area
    for lin, ang in (TESS_QUICK if quick else TESS_FULL):
        scene, dt, mem = _measure(lambda: extract_shapes([ShapeItem("Part", shape.copy(), "Part")],
                                                         Tessellation(linear=lin, angular=ang)))
        err = abs(float(scene.face_areas().sum()) - exact) / exact
        rows.append(dict(study="tessellation", scene="cylinder+sphere", method="meshFromShape",
                         parameter="linear_deflection (angular)", value=f"{lin} ({ang})", error=err,
                         error_unit="relative area",
                         time_s=dt, memory_mb=mem, note=f"{len(scene.triangles)} triangles"))


def study_visible_lines(rows, quick):
    """Visible-line error of quantitative invisibility against OpenCASCADE's exact hidden lines, as the
    tessellation of a curved part gets finer (tangent edges drawn on both sides: OCCT's Rg1Line): the length of ours not within 0.05 mm of OCCT's visible
    edges plus the length of theirs not within 0.05 mm of ours, over OCCT's total visible length."""
    try:
        from AppelWorkbench.engine import visibility
        sys.path.append("/usr/lib/freecad-python3/lib")
        import FreeCAD  # noqa: F401  (must come before Part)
        import Part
        from AppelWorkbench.app.extract import ShapeItem, Tessellation, extract_shapes
    except Exception as e:
        rows.append(dict(study="visible_lines", scene="-", method="lines", parameter="-", value=0, error=float("nan"),
                         error_unit="-", time_s=0, memory_mb=0, note=f"skipped: {e}"))
        return
    path = os.path.join(MODELS, "face_recognition_sample_part.stp")
    if not os.path.exists(path):
        return
    shape = Part.Shape()
    shape.read(path)
    # Solids only: STEP files may carry free construction edges that reflectLines draws though they bound nothing.
    shape = Part.makeCompound(shape.Solids) if shape.Solids else shape
    view = (1.0, 1.0, 1.0)
    ref = []
    for et in ("Sharp", "OutLine", "Rg1Line"):
        r = shape.reflectLines(FreeCAD.Vector(*view), FreeCAD.Vector(0, 0, 0), FreeCAD.Vector(0, 0, 1),
                               EdgeType=et, Visible=True)
        for e in r.Edges:
            pts = np.array([[p.x, p.y] for p in e.discretize(Deflection=0.002)])
            if len(pts) >= 2:
                ref.append(np.concatenate([pts[:-1], pts[1:]], axis=1))
    ref = np.concatenate(ref)
    ref_len = float(np.hypot(ref[:, 2] - ref[:, 0], ref[:, 3] - ref[:, 1]).sum())
    camera = Camera.orthographic(view, up=(0, 0, 1), target=(0, 0, 0))
    tol = 0.05
    for lin, ang in (TESS_QUICK if quick else TESS_FULL):
        scene = extract_shapes([ShapeItem("Part", shape.copy(), "Part")], Tessellation(linear=lin, angular=ang))
        lines, dt, mem = _measure(lambda: visibility.visible_lines(scene, camera, hidden=False, tangent=True))
        ours = np.asarray(lines["outline"], float).reshape(-1, 4)
        pa, wa = _sample_weighted(ours, 0.01)
        pb, wb = _sample_weighted(ref, 0.01)
        miss = wa[_dist_to_segments(pa, ref) > tol].sum() + wb[_dist_to_segments(pb, ours) > tol].sum()
        rows.append(dict(study="visible_lines", scene="face_recognition_sample_part", method="lines",
                         parameter="linear_deflection (angular)", value=f"{lin} ({ang})", error=float(miss / ref_len),
                         error_unit="length fraction", time_s=dt, memory_mb=mem,
                         note=f"{len(scene.triangles)} triangles; tolerance {tol} mm; OCCT visible {ref_len:.1f} mm"))


def _sample_weighted(seg, step):
    seg = np.asarray(seg, float).reshape(-1, 4)
    L = np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1])
    n = np.maximum(1, np.ceil(L / step).astype(int))
    idx = np.repeat(np.arange(len(seg)), n)
    k = np.concatenate([(np.arange(m) + 0.5) / m for m in n]) if len(n) else np.zeros(0)
    pts = seg[idx, :2] + (seg[idx, 2:] - seg[idx, :2]) * k[:, None]
    return pts, (L / n)[idx]


def _class_areas(result, n_lights):
    """Picture area (model mm^2) per (face, lit-mask) class: exact intervals x row pitch for cutting
    planes, spots x spacing^2 otherwise."""
    out = {}
    ivs = getattr(result, "intervals", None)
    if ivs is not None and len(ivs.face):
        lit = np.asarray(ivs.lit, bool).reshape(len(ivs.face), -1)
        for f, m, L in zip(ivs.face, (lit * (1 << np.arange(lit.shape[1]))).sum(1), ivs.u[:, 1] - ivs.u[:, 0]):
            if f >= 0:
                out[(int(f), int(m))] = out.get((int(f), int(m)), 0.0) + float(L) * ivs.spacing
        return out
    s = result.sites
    lit = np.asarray(s["lit"], bool).reshape(len(s["h"]), -1)
    masks = (lit * (1 << np.arange(lit.shape[1]))).sum(1)
    a = result.spacing_model ** 2
    for f, m in zip(np.asarray(s["face"]), masks):
        if f >= 0:
            out[(int(f), int(m))] = out.get((int(f), int(m)), 0.0) + a
    return out


def study_real_models(rows, quick):
    """Tone-area error on real models (the demo console, as1-oc-214): the picture area each face shows
    lit or in shadow, against cutting planes' exact intervals at a very fine spacing."""
    if "cutting-planes" not in METHODS:
        return
    try:
        sys.path.append("/usr/lib/freecad-python3/lib")
        import FreeCAD  # noqa: F401
        from AppelWorkbench.app.inputs import load_input
        from AppelWorkbench.app.extract import Tessellation, extract_objects
        sys.path.insert(0, os.path.join(ROOT, "resources", "examples"))
        import console
    except Exception as e:
        rows.append(dict(study="real_models", scene="-", method="-", parameter="-", value=0, error=float("nan"),
                         error_unit="-", time_s=0, memory_mb=0, note=f"skipped: {e}"))
        return
    cases = []
    doc = FreeCAD.newDocument("AccuracyConsole")
    cases.append(("demo console", extract_objects(console.build(doc), Tessellation()), console.VIEWS["fig1"]["view_dir"],
                  [Light(direction=tuple(L["direction"])) for L in console.LIGHTS]))
    FreeCAD.closeDocument(doc.Name)
    as1 = AS1
    if os.path.exists(as1):
        cases.append(("as1-oc-214", load_input(as1).scene, (1.0, 1.0, 1.0), [Light(direction=(1.0, -0.5, 1.2))]))
    ref_spacing = 0.5 if quick else 0.2
    spacings = [4.0, 2.0, 1.0] if quick else [4.0, 2.0, 1.0, 0.5]
    for name, scene, view, lights in cases:
        camera = Camera.orthographic(view, up=(0, 0, 1), target=tuple(scene.center()))
        ref = render(scene, camera, lights, RenderSettings(method="cutting-planes", spacing_mm=ref_spacing,
                                                           shadow_outlines=None))
        ref_areas = _class_areas(ref, len(lights))
        total = sum(ref_areas.values())
        for method in SHADING:
            for sp in spacings:
                st = RenderSettings(method=method, spacing_mm=sp, shadow_outlines=None)
                res, dt, mem = _measure(lambda: render(scene, camera, lights, st))
                est = _class_areas(res, len(lights))
                keys = set(ref_areas) | set(est)
                err = 0.5 * sum(abs(est.get(k, 0.0) - ref_areas.get(k, 0.0)) for k in keys) / total
                rows.append(dict(study="real_models", scene=name, method=method, parameter="spacing_mm", value=sp,
                                 error=err, error_unit="misclassified area fraction",
                                 time_s=res.timings.get("method_total", dt), memory_mb=mem,
                                 note=f"reference: cutting planes at {ref_spacing} mm"))


STUDIES = [study_shadow_area, study_real_models, study_visible_lines, study_threads, study_shadow_outlines, study_tone, study_tessellation]


def pareto(points):
    """Indices of (time, error) points not dominated by another (cheaper and at least as accurate)."""
    idx = []
    for i, (t, e) in enumerate(points):
        if not any((t2 <= t and e2 <= e) and (t2 < t or e2 < e) for j, (t2, e2) in enumerate(points) if j != i):
            idx.append(i)
    return idx


def run(quick=False, out=sys.stdout, studies=None, csv_path=CSV_PATH):
    rows = []
    for study in studies or STUDIES:
        t0 = time.perf_counter()
        study(rows, quick)
        print(f"{study.__name__}: {time.perf_counter() - t0:.1f} s", file=out)
    from AppelWorkbench.output.atomic import atomic_write
    import io
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS)
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in COLUMNS})
    atomic_write(csv_path, buf.getvalue())
    print(f"wrote {csv_path} ({len(rows)} rows)", file=out)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a reduced sweep that finishes in under 2 minutes")
    args = ap.parse_args(argv)
    rows = run(args.quick)
    from bench import accuracy_report
    accuracy_report.write_report(rows, quick=args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
