"""The cost of re-meshing cylinder walls along their axis (engine/prismwalls.py) as the wall count grows.

Grids of closed cylinders whose rims are sampled at other angles (as a mesher samples B-spline walls),
two half walls each; align_walls timed alone (median of 3), beside the same grid's hidden lines seen
along the axis with and without the alignment (QI, single-threaded, median of 3), so the one-time
cost is read against what it saves per view. Writes bench/results/walls.json, and the figure
docs/img/walls_top_view_hidden.png: the hidden-line layer of as1-oc-214 seen from the top around a
bolt, the mesher's walls beside the aligned ones (needs FreeCAD and ../shared/models).

    /usr/bin/python3 bench/bench_walls.py [--quick]
"""

import argparse
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
for p in (ROOT, os.path.join(ROOT, "tests", "engine")):
    if p not in sys.path:
        sys.path.insert(0, p)

import numpy as np  # noqa: E402

from AppelWorkbench.engine import visibility  # noqa: E402
from AppelWorkbench.engine.prismwalls import align_walls  # noqa: E402
from AppelWorkbench.engine.scene import Camera  # noqa: E402
from bench.timing import median_time  # noqa: E402
from wall_meshes import Mesh, cylinder, scene_of  # noqa: E402

RESULTS = os.path.join(ROOT, "bench", "results", "walls.json")
FIGURE = os.path.join(ROOT, "docs", "img", "walls_top_view_hidden.png")
AS1 = os.path.join(ROOT, "..", "shared", "models", "as1-oc-214.stp")


def grid(n):
    m, walls = Mesh(), []
    g = int(np.ceil(np.sqrt(n)))
    for i in range(n):
        walls += cylinder(m, c=(12.0 * (i % g), 12.0 * (i // g)), n_top=(27, 26), n_bot=(26, 27), phase=(0.5, 0.0))
    return m, walls


def figure(path):
    """as1-oc-214 from (0,0,1), hidden-line layers only, around the bolt left of the shaft: the mesher's
    walls (left) and the aligned ones (right); and the polylines on each layer of the whole page."""
    from AppelWorkbench.app.inputs import load_input
    from AppelWorkbench.app.extract import Tessellation
    from AppelWorkbench.engine.render import RenderSettings, render
    from AppelWorkbench.output.atomic import atomic_write
    from AppelWorkbench.output.raster import png_bytes, rasterize

    cam = Camera.orthographic((0, 0, 1), up=(0, 1, 0))
    crops, counts = [], {}
    for align in (False, True):
        scene = load_input(AS1, tessellation=Tessellation(align_walls=align)).scene
        d = render(scene, cam, [], RenderSettings(method="lines", hidden_lines=True)).drawing
        counts["aligned" if align else "kept"] = {k: len(v.polylines) for k, v in d.layers.items()}
        for layer in d.layers.values():
            layer.dash = None   # solid, so the figure shows each polyline's course (the page dashes them)
        img = rasterize(d, dpi=600, layers=[k for k in d.layers if k.startswith("hidden")])
        h, w = img.shape[:2]
        cx, cy, half = int(0.296 * w), int(0.417 * h), int(0.05 * w)
        crops.append(img[cy - half:cy + half, cx - half:cx + half])
    gap = np.zeros((crops[0].shape[0], 12), crops[0].dtype)
    atomic_write(path, png_bytes(np.concatenate([crops[0], gap, crops[1]], axis=1)), mode="wb")
    return counts


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller grids, no figure")
    ap.add_argument("--figure", default=FIGURE, help="where the as1-oc-214 figure goes")
    args = ap.parse_args(argv)
    sizes = [10, 100] if args.quick else [10, 100, 300, 1000]
    cam = Camera.orthographic((0, 0, 1), up=(0, 1, 0))
    rows = []
    for n in sizes:
        m, walls = grid(n)
        t_align, (v, f, rep) = median_time(lambda: align_walls(m.verts, list(m.faces), walls, deflection=0.2), 3)
        row = {"cylinders": n, "walls": len(walls), "triangles": int(sum(len(t) for t in m.faces)),
               "triangles_aligned": int(sum(len(t) for t in f)), "align_s": t_align, "aligned": rep.aligned}
        if n <= 300:
            for tag, (vv, ff) in (("kept", (m.verts, m.faces)), ("aligned", (v, f))):
                sc = scene_of(vv, ff)
                t_qi, p = median_time(lambda: visibility.hidden_line_pieces(sc, cam), 3)
                row[f"qi_top_view_{tag}_s"] = t_qi
                row[f"contours_{tag}"] = int(p["stats"]["contours"])
        row["align_us_per_wall"] = 1e6 * t_align / len(walls)
        rows.append(row)
        print(json.dumps(row), flush=True)
    out = {"rows": rows, "loadavg": list(os.getloadavg())}
    if not args.quick and os.path.exists(AS1):
        out["as1_top_view_polylines_per_layer"] = figure(args.figure)
        print(f"wrote {args.figure}: polylines per layer {out['as1_top_view_polylines_per_layer']}")
    os.makedirs(os.path.dirname(RESULTS), exist_ok=True)
    with open(RESULTS, "w") as fh:
        json.dump(out, fh, indent=1)
    print(f"wrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
