"""Eye inside a real assembly: hidden lines on the frustum-clipped scene and shadow outlines by rays.

Run: .venv/bin/python bench/bench_nearclip.py   (writes bench/results/nearclip.json)
On as1-oc-214: hidden lines with the eye inside the assembly (engine/nearclip.py: clip + core QI)
against the same view direction from outside (the core alone, no clip), the clip step alone, and the
shadow outlines by Appel's segment method on the ray engine (engine/rayshadows.py) against the core's
exact and segment methods from an eye outside (time, and the directed distances between the two
outlines in the picture: exact_to_ray says whether everything exact finds is found). Times are
medians of 3; the machine is shared, so read the ratios.
"""

from __future__ import annotations

import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from bench.models import AS1  # noqa: E402
from bench.timing import median_time  # noqa: E402

RESULTS = os.path.join(ROOT, "bench", "results", "nearclip.json")


def directed(a, b):
    """Largest distance from a piece midpoint of a to the segments of b (picture units)."""
    if not len(a) or not len(b):
        return float("nan")
    sys.path.insert(0, os.path.join(ROOT, "tests", "engine"))
    from test_shadows import point_to_segments
    return float(max(point_to_segments(p, b) for p in 0.5 * (a[:, :2] + a[:, 2:])))


def main():
    from AppelWorkbench.app.extract import ShapeItem, Tessellation, extract_shapes
    from AppelWorkbench.app.freecad_env import load_freecad
    from AppelWorkbench.app.inputs import read_cad_shape

    load_freecad()
    from AppelWorkbench.engine import nearclip, rayshadows, shadows, visibility
    from AppelWorkbench.engine.render import picture_range
    from AppelWorkbench.engine.scene import Camera, Light

    shape = read_cad_shape(AS1)
    lin = 1e-3 * float(shape.BoundBox.DiagonalLength)
    scene = extract_shapes([ShapeItem("M", shape, "M")], Tessellation(linear=lin))
    lo, hi = scene.bounds()
    c, r = scene.center(), scene.radius()
    out = {"model": os.path.basename(AS1), "triangles": int(len(scene.triangles)), "edges": int(scene.n_edges),
           "views": [], "shadows": []}
    for k, (d, up) in enumerate((((1.0, 0.8, 0.6), (0, 0, 1)), ((-0.3, 1.0, 0.4), (0, 0, 1)))):
        d = np.asarray(d) / np.linalg.norm(d)
        inside = Camera.perspective(c + 0.15 * r * d, c - r * d, up=up)
        outside = Camera.perspective(c + 3.0 * r * d, c - r * d, up=up)
        near = nearclip.near_depth(scene, inside)
        assert near is not None and nearclip.near_depth(scene, outside) is None
        t_in, p_in = median_time(lambda: visibility.hidden_line_pieces(scene, inside, depth_tolerance=lin))
        t_out, p_out = median_time(lambda: visibility.hidden_line_pieces(scene, outside, depth_tolerance=lin))
        pmin, pmax = picture_range(scene, inside)
        t_clip, cm = median_time(lambda: nearclip.clip_scene(scene, inside, near, pmin, pmax))
        row = {"view": k, "inside_s": t_in, "outside_s": t_out, "inside_over_outside": t_in / t_out,
               "clip_s": t_clip, "clipped_triangles": int(len(cm.triangles)), "clipped_edges": int(len(cm.edges)),
               "pieces_inside": int(len(p_in["edge"])), "pieces_outside": int(len(p_out["edge"])),
               "disagreements_inside": int(p_in["stats"].get("disagreements", 0))}
        out["views"].append(row)
        print(row, flush=True)
        light = Light(direction=(0.4, -0.3, 1.0))
        seg = 2e-3 * r
        t_ex, ex = median_time(lambda: shadows.shadow_outline_pieces(scene, outside, light, "exact", seg, lin)["xy"])
        t_cs, cs = median_time(lambda: shadows.shadow_outline_pieces(scene, outside, light, "segments", seg, lin)["xy"])
        t_rs, rs = median_time(lambda: rayshadows.shadow_outline_pieces(scene, outside, light, seg)["xy"])
        t_ri, ri = median_time(lambda: shadows.shadow_outline_pieces(scene, inside, light, "exact", seg, lin)["xy"])
        srow = {"view": k, "segment_length": seg, "exact_s": t_ex, "core_segments_s": t_cs, "ray_segments_s": t_rs,
                "ray_over_core_segments": t_rs / t_cs, "ray_over_exact": t_rs / t_ex,
                "exact_to_ray": directed(ex, rs), "ray_to_exact": directed(rs, ex), "pieces_exact": int(len(ex)),
                "pieces_ray": int(len(rs)), "eye_inside_ray_s": t_ri, "pieces_eye_inside": int(len(ri))}
        out["shadows"].append(srow)
        print(srow, flush=True)
    os.makedirs(os.path.dirname(RESULTS), exist_ok=True)
    with open(RESULTS, "w") as fh:
        json.dump(out, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
