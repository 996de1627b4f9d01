"""Extraction speed: FreeCAD shape -> Scene on the real models, against FreeCAD's own mesher alone.

Run: bin/appel bench extract [--quick]   (or: /usr/bin/python3 bench/extract.py [--quick])
Writes bench/results/extract.json. Peers measured in the same run: MeshPart.meshFromShape alone (the
floor: our extraction calls it once), Part's shape.tessellate (the naive route), and OpenCASCADE's
exact hidden-line removal TechDraw.projectEx along (1,1,1) (the models README's figure to beat for
a whole drawing). Times are medians; the machine is shared, so read the ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from AppelWorkbench.app.extract import ShapeItem, Tessellation, extract_shapes  # noqa: E402
from AppelWorkbench.app.freecad_env import load_freecad  # noqa: E402
from bench.models import MODELS  # noqa: E402

NAMES = ["face_recognition_sample_part.stp", "as1-oc-214.stp", "as1_pe_203.stp", "splinecage.stp"]
RESULTS = os.path.join(ROOT, "bench", "results", "extract.json")


def _median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def run(repeats):
    load_freecad()
    import FreeCAD
    import MeshPart
    import Part
    import TechDraw

    from AppelWorkbench.engine.render import RenderSettings, render
    from AppelWorkbench.engine.scene import Camera

    rows = []
    for name in NAMES:
        path = os.path.join(MODELS, name)
        t_read, shape = _median_time(lambda: _read(Part, path), repeats)
        linear = max(1e-4, 1e-3 * shape.BoundBox.DiagonalLength)
        tess = Tessellation(linear=linear)
        t_ext, scene = _median_time(lambda: extract_shapes([ShapeItem("M", shape)], tess), repeats)
        keep = Tessellation(linear=linear, align_walls=False)
        t_keep, plain = _median_time(lambda: extract_shapes([ShapeItem("M", shape)], keep), repeats)
        t_mesh, mesh = _median_time(lambda: MeshPart.meshFromShape(
            Shape=shape.copy(), LinearDeflection=linear, AngularDeflection=tess.angular, Relative=False,
            Segments=True), repeats)
        t_tess, _ = _median_time(lambda: shape.copy().tessellate(linear), repeats)
        cam = Camera.orthographic((1, 1, 1), (0, 0, 1))
        t_wire, _ = _median_time(lambda: render(scene, cam, [], RenderSettings(method="wireframe")), repeats)
        t_hlr, _ = _median_time(lambda: TechDraw.projectEx(shape, FreeCAD.Vector(1, 1, 1)), repeats)
        rows.append({
            "model": name, "brep_faces": len(shape.Faces), "scene_faces": scene.n_faces,
            "triangles": int(len(scene.triangles)), "edges": scene.n_edges, "linear_deflection": linear,
            "read_s": t_read, "extract_s": t_ext, "meshFromShape_s": t_mesh, "tessellate_s": t_tess,
            "extract_keep_mesh_walls_s": t_keep, "triangles_keep_mesh_walls": int(len(plain.triangles)),
            "walls_aligned": scene.walls.aligned, "wall_points_inserted": scene.walls.inserted,
            "wireframe_render_s": t_wire, "occ_projectEx_s": t_hlr,
            "extract_over_mesher": t_ext / t_mesh, "extract_over_projectEx": t_ext / t_hlr,
        })
    return rows


def _read(Part, path):
    s = Part.Shape()
    s.read(path)
    return s


def main(argv=None):
    ap = argparse.ArgumentParser(prog="appel bench extract")
    ap.add_argument("--quick", action="store_true", help="one repeat instead of five")
    args = ap.parse_args(argv)
    rows = run(1 if args.quick else 5)
    os.makedirs(os.path.dirname(RESULTS), exist_ok=True)
    with open(RESULTS, "w", encoding="utf-8") as fh:
        json.dump({"repeats": 1 if args.quick else 5, "cpus": os.cpu_count(), "rows": rows}, fh, indent=1)
    print(f"{'model':34s} {'faces':>5s} {'tris':>6s} {'read':>6s} {'extract':>7s} {'mesher':>6s} "
          f"{'tessel':>6s} {'wire':>6s} {'projEx':>6s} {'ext/mesh':>8s} {'no-align':>8s} {'walls':>5s}")
    for r in rows:
        print(f"{r['model']:34s} {r['brep_faces']:5d} {r['triangles']:6d} {r['read_s']:6.3f} {r['extract_s']:7.3f} "
              f"{r['meshFromShape_s']:6.3f} {r['tessellate_s']:6.3f} {r['wireframe_render_s']:6.3f} "
              f"{r['occ_projectEx_s']:6.3f} {r['extract_over_mesher']:8.2f} {r['extract_keep_mesh_walls_s']:8.3f} "
              f"{r['walls_aligned']:5d}")
    print(f"wrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
