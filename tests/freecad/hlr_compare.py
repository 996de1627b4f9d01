"""Test helper: our visible lines against OpenCASCADE's reflectLines on the same view, by length and distance."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

OCCT_TYPES = ("Sharp", "OutLine", "Rg1Line", "RgNLine")  # every edge type except isolines


def material_shape(shape):
    """The solids (and shells, faces) of a shape without its loose edges: STEP files may carry free
    construction edges that reflectLines draws although they bound no surface."""
    import Part

    parts = list(shape.Solids) or list(shape.Shells) or list(shape.Faces)
    return Part.makeCompound(parts)


def occt_visible_segments(shape, view_dir, up=(0, 0, 1), deflection=0.005, types=OCCT_TYPES):
    """Visible lines of shape.reflectLines (picture-frame segments (M,4)) and the edge type of each."""
    import FreeCAD

    segs, kinds = [], []
    for et in types:
        r = shape.reflectLines(FreeCAD.Vector(*view_dir), FreeCAD.Vector(0, 0, 0), FreeCAD.Vector(*up),
                               EdgeType=et, Visible=True)
        for e in r.Edges:
            pts = np.array([[p.x, p.y] for p in e.discretize(Deflection=deflection)])
            if len(pts) >= 2:
                segs.append(np.concatenate([pts[:-1], pts[1:]], axis=1))
                kinds.extend([et] * (len(pts) - 1))
    return (np.concatenate(segs) if segs else np.zeros((0, 4))), np.array(kinds)


def occt_visible_points_3d(shape, view_dir, up=(0, 0, 1), deflection=0.05, types=OCCT_TYPES):
    """Points on the visible lines of reflectLines(OnShape=True): where on the model OCCT says it sees."""
    import FreeCAD

    pts = []
    for et in types:
        r = shape.reflectLines(FreeCAD.Vector(*view_dir), FreeCAD.Vector(0, 0, 0), FreeCAD.Vector(*up),
                               EdgeType=et, Visible=True, OnShape=True)
        for e in r.Edges:
            pts.extend([[p.x, p.y, p.z] for p in e.discretize(Distance=deflection)])
    return np.asarray(pts, float).reshape(-1, 3)


def seg_length(s):
    return np.linalg.norm(s[:, 2:] - s[:, :2], axis=1)


def sample(segs, step):
    """Points every `step` along the segments, with the length each stands for and its segment index."""
    L = seg_length(segs)
    n = np.maximum(1, np.ceil(L / step).astype(int))
    idx = np.repeat(np.arange(len(segs)), n)
    k = np.concatenate([(np.arange(m) + 0.5) / m for m in n]) if len(n) else np.zeros(0)
    pts = segs[idx, :2] + (segs[idx, 2:] - segs[idx, :2]) * k[:, None]
    return pts, (L / n)[idx], idx


def ink_length(segs, cell):
    """Length of the drawn union: lines that coincide (a box's bottom edges under its top edges, seen
    from above; or OCCT's and our coincident edges) count once. Cells of `cell` mm crossed, times cell."""
    if len(segs) == 0:
        return 0.0
    pts, _, _ = sample(segs, cell / 3)
    keys = np.floor(pts / cell).astype(np.int64)
    return float(len(np.unique(keys, axis=0)) * cell)


def near_fraction(a, b, tol, step):
    """Fraction of the length of segments a lying within tol of segments b, and the far sample points."""
    if len(a) == 0:
        return 1.0, np.zeros((0, 2)), np.zeros(0, int)
    pa, wa, ia = sample(a, step)
    if len(b) == 0:
        return 0.0, pa, ia
    pb, _, _ = sample(b, step / 4)
    d, _ = cKDTree(pb).query(pa, distance_upper_bound=tol + step)
    far = d > tol + step / 8
    return float(wa[~far].sum() / wa.sum()), pa[far], ia[far]


def brep_ray_hidden(shape, point, toward_eye, offset):
    """Direct ray count on the exact B-rep (OpenCASCADE's intersector): True if a face lies between
    the point and the eye (orthographic), starting `offset` off the point to leave its own faces."""
    import FreeCAD
    import Part

    p = np.asarray(point, float)
    z = np.asarray(toward_eye, float)
    far = 10.0 * float(shape.BoundBox.DiagonalLength) + 1.0
    ray = Part.LineSegment(FreeCAD.Vector(*(p + z * offset)), FreeCAD.Vector(*(p + z * far))).toShape()
    return len(shape.section(ray).Vertexes) > 0


def compare_view(shape, scene, camera, up, deflection, pieces, step=0.05, max_decide=40):
    """Our visible lines (pieces from engine.visibility.hidden_line_pieces) vs reflectLines on the same
    view. Where they differ by more than 0.05 mm + deflection, sampled places are decided by a direct
    ray count on the exact B-rep; a place where the ray count sides with us is not held against us."""
    view = tuple(float(v) for v in camera.view_dir)
    shape = material_shape(shape)
    ours_all = pieces["xy"]
    vis = pieces["qi"] == 0
    from AppelWorkbench.engine.visibility import covered_once

    ours, kept = covered_once(ours_all[vis], 1e-9 * max(1.0, 2.0 * scene.radius()))
    piece_of_row = np.nonzero(vis)[0][kept]
    occ, kinds = occt_visible_segments(shape, view, up)
    tol = 0.05 + deflection
    f_ours, far_ours, _ = near_fraction(ours, occ, tol, step)
    f_occ, far_occ, _ = near_fraction(occ, ours, tol, step)
    o, x, y, z = camera.frame()
    # Locate each far place in 3D (on our line, or on OCCT's) and let the exact ray count decide.
    pa, _, ia = sample(ours, step / 2)
    tree = cKDTree(pa) if len(pa) else None
    result = {"len_ours": float(seg_length(ours).sum()), "len_occt": float(seg_length(occ).sum()),
              "ink_ours": ink_length(ours, tol), "ink_occt": ink_length(occ, tol),
              "near_ours": f_ours, "near_occt": f_occ, "tol": tol}
    for name, far, frac in (("ours", far_ours, f_ours), ("occt", far_occ, f_occ)):
        decided = {"ours_right": 0, "occt_right": 0, "unlocated": 0}
        places = []
        pick = np.linspace(0, len(far) - 1, min(max_decide, len(far))).astype(int) if len(far) else []
        if name == "occt" and len(pick):
            occ3 = occt_visible_points_3d(shape, view, up, deflection=step)
            tree3 = cKDTree(camera.project(occ3)) if len(occ3) else None
        for k in pick:
            if name == "occt":
                # A line OCCT sees and we do not: the exact ray count at OCCT's own 3D point decides.
                if tree3 is None:
                    decided["unlocated"] += 1
                    continue
                d3, j3 = tree3.query(far[k])
                if d3 > tol:
                    decided["unlocated"] += 1
                    continue
                P = occ3[j3]
                hidden = brep_ray_hidden(shape, P, z, 3 * deflection)
                right = "ours_right" if hidden else "occt_right"
            else:
                d, j = tree.query(far[k])
                pi = piece_of_row[ia[j]]
                e = pieces["edge"][pi]
                A, B = scene.vertices[scene.edges[e]]
                a2, b2 = camera.project(np.array([A, B]))
                ab = b2 - a2
                t = float(np.clip(np.dot(far[k] - a2, ab) / max(np.dot(ab, ab), 1e-300), 0, 1))
                P = A + t * (B - A)
                hidden = brep_ray_hidden(shape, P, z, 3 * deflection)
                right = "occt_right" if hidden else "ours_right"
            decided[right] += 1
            places.append((round(float(P[0]), 2), round(float(P[1]), 2), round(float(P[2]), 2), right))
        n = max(1, len(pick))
        share_ours_right = decided["ours_right"] / n
        result[f"far_{name}"] = decided
        result[f"far_{name}_places"] = places[:8]
        result[f"near_{name}_decided"] = frac + (1 - frac) * share_ours_right
    return result
