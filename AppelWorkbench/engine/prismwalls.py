"""Prism walls meshed along their rulings: every rim vertex of a wall gets a partner straight across.

A mesher discretizes each rim of a cylindrical (or any extruded) wall on its own. When the two rims
are parameterized differently (common for walls a STEP file carries as B-splines), the vertices of the
top rim stand at other angles than those of the bottom rim, and every triangle of the strip tilts by
up to the chord's sagitta over the height. Seen along the axis (a top view), such a wall is not edge-on
but a zig-zag of slivers facing alternately toward and away from the eye: every edge between them is a
contour line, and each line passing behind them changes its QI there. Likewise a pin in a hole of the
same radius: two polylines on one circle with their vertices at different angles cross each other
over and over in a top view, where the B-rep has one circle.

`align_walls` re-meshes such walls so that, seen along their axis, all rims on one circle are one and
the same polyline, bit for bit:
- Circular walls (rims on one circle, within a hundredth of the deflection) are grouped by circle and
  axis. The group's reference angles are its rims' end vertices (B-rep vertices, never slid) and, in
  each arc between two of them, the vertices of the rim with the most there. Every rim then moves each
  of its vertices to a reference angle (the nearest, in order, by dynamic programming) and gets a new
  point at each reference angle it has no vertex for. A moved vertex slides along its circle (at most
  about half a segment), so it stays on the B-rep edge and the faces across the rim keep their
  triangles; a new point splits the triangle across the rim into a fan.
- Prism walls of other profiles are left as meshed: telling a prism from a slightly tapered wall needs
  the B-rep surface, which this step does not see.
- The wall itself is rebuilt as quads between the columns, so each of its triangles contains the axis
  direction exactly: the two coordinates across the axis are copied, never computed.
Only walls along a coordinate axis are aligned: along any other axis the copy would be a rotation that
rounds. Pure numpy, no FreeCAD: the extraction calls it on each shape's mesh.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from .triangulate import triangulate_polygon

MAX_TILT = 0.1          # |normal . axis| of every wall triangle below this: a wall along the axis
CIRCLE_TOL = 0.01       # rims on one circle: within this share of the deflection of it


@dataclass
class WallReport:
    """What align_walls did: walls rebuilt, points inserted, vertices moved along their circle (by more
    than 1e-9 of the model's size; `snapped`: by less, to the last bits of a vertex on another rim),
    candidates left as meshed (by reason)."""

    aligned: int = 0
    inserted: int = 0
    moved: int = 0
    snapped: int = 0
    skipped: dict = field(default_factory=dict)

    def skip(self, reason, n=1):
        self.skipped[reason] = self.skipped.get(reason, 0) + n

    @staticmethod
    def merged(reports):
        out = WallReport()
        for r in reports:
            out.aligned += r.aligned
            out.inserted += r.inserted
            out.moved += r.moved
            out.snapped += r.snapped
            for k, n in r.skipped.items():
                out.skip(k, n)
        return out


@dataclass
class _Wall:
    face: int
    k: int                  # the axis (coordinate index)
    top: list               # rim vertex paths, top[0] and bot[0] at one end (a band: first repeated last)
    bot: list
    closed: bool
    tris: np.ndarray


@dataclass
class _Plan:
    """A group's re-mesh: rims as sequences of vertex refs (an int: an old vertex; a tuple: a new point
    (u, w, ref) on old rim edge u-w), moves of old vertices (id -> vertex whose cross-axis coordinates
    it takes), new points' coordinates."""

    walls: list
    center: tuple = (0.0, 0.0)                       # the circle's centre across the axis
    seqs: dict = field(default_factory=dict)         # (face, 0 top / 1 bottom) -> [ref]
    moves: dict = field(default_factory=dict)
    points: dict = field(default_factory=dict)       # new point key -> xyz


def align_walls(verts, face_tris, candidates, deflection):
    """(verts, face_tris, WallReport): the candidate faces that are prism walls along a coordinate axis
    re-meshed along it, the faces across their rims adjusted to match. verts (N,3) float64; face_tris:
    a list of (m,3) int arrays into verts, one per B-rep face, consistently oriented; candidates: the
    curved faces to try; deflection: the mesher's linear deflection. Faces not aligned come back
    untouched; new vertices are appended to verts, moved ones keep their index."""
    verts = np.asarray(verts, dtype=np.float64)
    report = WallReport()
    if not len(verts) or not len(candidates):
        return verts, face_tris, report
    scale = float(np.max(np.abs(verts))) + float(np.ptp(verts, axis=0).max())
    tol = 1e-9 * scale
    # The two coordinates across each axis, copied once (a slice per wall would copy all vertices).
    across = [np.ascontiguousarray(verts[:, [c for c in range(3) if c != k]]) for k in range(3)]
    walls = [w for w in (_wall(verts, across, face_tris[f], f, tol, report) for f in candidates) if w is not None]
    plans = _group_plans(verts, across, walls, deflection, tol, report)
    # A vertex on two circles (two groups meet there) would get two targets: both groups stay as meshed.
    owner, excluded = {}, set()
    for i, p in enumerate(plans):
        for v in p.moves:
            j = owner.setdefault(v, i)
            if j != i:
                excluded.update((i, j))
    for i in sorted(excluded):
        report.skip("a rim vertex on another circle too", len(plans[i].walls))
    while True:
        live = [p for i, p in enumerate(plans) if i not in excluded]
        if not live:
            return verts, face_tris, report
        result, bad = _apply(verts, face_tris, live)
        if not bad:
            break
        hit = [i for i, p in enumerate(plans) if i not in excluded and any(w.face in bad for w in p.walls)]
        for i in hit or [i for i in range(len(plans)) if i not in excluded]:
            excluded.add(i)
            report.skip("the faces across its rims could not take the new points", len(plans[i].walls))
    new_verts, out = result
    for p in live:
        report.aligned += len(p.walls)
        report.inserted += len(p.points)
        mv = np.fromiter(p.moves, np.int64, len(p.moves))
        shift = np.abs(new_verts[mv] - verts[mv]).max(axis=1) if len(mv) else np.zeros(0)
        report.moved += int(np.sum(shift > tol))
        report.snapped += int(np.sum((shift > 0) & (shift <= tol)))
    return new_verts, out, report


def _wall(verts, across, tris, f, tol, report):
    """The face as a prism wall (its axis, its two rims as paths from one end), or None with the reason
    in the report: not along a coordinate axis, rims not in two planes across it, vertices inside it."""
    tris = np.asarray(tris, np.int64).reshape(-1, 3)
    if len(tris) < 2:
        return None
    p = verts
    nrm = np.cross(p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]])
    length = np.linalg.norm(nrm, axis=1)
    if not np.all(length > 0):
        report.skip("a degenerate triangle")
        return None
    tilt = np.max(np.abs(nrm / length[:, None]), axis=0)
    k = int(np.argmin(tilt))
    if not tilt[k] < MAX_TILT:
        report.skip("not along a coordinate axis")
        return None
    vs = np.unique(tris)
    z = p[vs, k]
    z0, z1 = float(z.min()), float(z.max())
    low, high = np.abs(z - z0) <= tol, np.abs(z - z1) <= tol
    if not (z1 - z0 > 1e3 * tol and np.all(low | high)):
        report.skip("rims not in two planes across the axis")
        return None
    level = dict(zip(vs.tolist(), high.astype(int).tolist()))      # 0 bottom, 1 top
    lv = high.astype(int)[np.searchsorted(vs, tris)]
    if not np.all((lv.min(axis=1) == 0) & (lv.max(axis=1) == 1)):
        report.skip("a triangle on one rim only")
        return None
    es = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(es, axis=0, return_counts=True)
    boundary = uniq[count == 1]
    if len(np.unique(boundary)) != len(vs) or np.any(count > 2):
        report.skip("vertices inside the wall")
        return None
    rims, sides = [[], []], []
    for a, b in boundary.tolist():
        (rims[level[a]] if level[a] == level[b] else sides).append((a, b))
    paths = [_rim_path(r) for r in rims]
    if paths[0] is None or paths[1] is None or paths[0][1] != paths[1][1]:
        report.skip("a rim that is not one polyline")
        return None
    (bot, closed), (top, _) = paths
    xy = across[k]
    if closed:
        # A band: cut at its edge across the rims whose ends are closest across the axis (the seam),
        # both rims run counter-clockwise across the axis.
        seams = [(a, b) if level[a] else (b, a) for a, b in uniq[count == 2].tolist() if level[a] != level[b]]
        if not seams:
            return None
        a0, b0 = min(seams, key=lambda ab: float(np.sum((xy[ab[0]] - xy[ab[1]]) ** 2)))
        top, bot = _start_ccw(top, a0, xy), _start_ccw(bot, b0, xy)
        top, bot = top + top[:1], bot + bot[:1]
    else:
        ends = {tuple(sorted(s)) for s in sides}
        if tuple(sorted((top[0], bot[0]))) not in ends:
            bot = bot[::-1]
        if len(sides) != 2 or {tuple(sorted((top[0], bot[0]))), tuple(sorted((top[-1], bot[-1])))} != ends:
            report.skip("a rim that is not one polyline")
            return None
    return _Wall(f, k, top, bot, closed, tris)


def _circle(xy):
    """(cx, cy, r, max distance of the points from that circle) through the first, middle and last point."""
    a, b, c = xy[0], xy[len(xy) // 2], xy[-1]
    if len(xy) < 3 or (len(xy) > 3 and np.array_equal(a, c)):
        a, b, c = xy[0], xy[len(xy) // 3], xy[(2 * len(xy)) // 3]
    d = 2.0 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
    if d == 0 or len(xy) < 3:
        return None
    aa, bb, cc = a @ a, b @ b, c @ c
    ux = (aa * (b[1] - c[1]) + bb * (c[1] - a[1]) + cc * (a[1] - b[1])) / d
    uy = (aa * (c[0] - b[0]) + bb * (a[0] - c[0]) + cc * (b[0] - a[0])) / d
    r = float(np.hypot(a[0] - ux, a[1] - uy))
    return float(ux), float(uy), r, float(np.max(np.abs(np.hypot(xy[:, 0] - ux, xy[:, 1] - uy) - r)))


def _group_plans(verts, across, walls, deflection, tol, report):
    """One plan per group of walls whose rims are all on one circle across one axis."""
    close = CIRCLE_TOL * deflection + tol
    groups, plans = [], []
    cells = defaultdict(list)      # (axis, centre and radius in cells of 4 x close) -> group indices
    for w in walls:
        xy = across[w.k]
        fits = [_circle(xy[w.top]), _circle(xy[w.bot])]
        if not (all(f is not None and f[3] <= close for f in fits) and
                max(abs(fits[0][i] - fits[1][i]) for i in range(3)) <= close and fits[0][2] > 10 * close):
            report.skip("its rims are not on one circle")
            continue
        key = tuple(int(np.floor(x / (4 * close))) for x in fits[0][:3])
        near = [g for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dr in (-1, 0, 1)
                for g in cells.get((w.k, key[0] + dx, key[1] + dy, key[2] + dr), ())]
        for g in near:
            if max(abs(groups[g][1][i] - fits[0][i]) for i in range(3)) <= close:
                groups[g][2].append(w)
                break
        else:
            cells[(w.k, *key)].append(len(groups))
            groups.append((w.k, fits[0][:3], [w]))
    for k, circle, ws in groups:
        # Walls meshed along the axis already (each top vertex straight above a bottom one) are edge-on
        # seen along it; re-sampling their circle would only trade one sampling for another.
        xy = across[k]
        if all({tuple(q) for q in xy[w.top].tolist()} == {tuple(q) for q in xy[w.bot].tolist()} for w in ws):
            report.skip("already meshed along its axis", len(ws))
            continue
        plan = _plan_circle(verts, across[k], k, circle, ws, tol)
        if plan is None:
            report.skip("its circle's rims could not be matched", len(ws))
        else:
            plans.append(plan)
    return plans


def _plan_circle(verts, xy, k, circle, walls, tol):
    """The rims of the walls on one circle moved and filled to one set of reference angles."""
    other = [c for c in range(3) if c != k]
    cx, cy, r = circle
    turn = 2.0 * np.pi

    def angles(path):
        return np.unwrap(np.arctan2(xy[path, 1] - cy, xy[path, 0] - cx))

    # Each rim as (wall, which, path) running counter-clockwise, with unwrapped angles along it.
    rims = []
    for w in walls:
        t = angles(w.top[:3])
        if t[-1] < t[0]:                     # the wall's rims run clockwise: turn both round
            w.top, w.bot = w.top[::-1], w.bot[::-1]
        for which, path in ((0, w.top), (1, w.bot)):
            a = angles(path)
            if w.closed:
                a[-1] = a[0] + turn
            if not np.all(np.diff(a) > 0) or a[-1] - a[0] > turn + 1e-9:
                return None
            rims.append((w, which, path, a))
    # Reference angles: the open rims' ends, then in each arc between two of them the vertices of the
    # rim with the most inside it (their cross-axis coordinates are what the others copy).
    refs = []                                            # (angle in [0, 2pi), source vertex)
    for w, which, path, a in rims:
        if not w.closed:
            for v, t in ((path[0], a[0]), (path[-1], a[-1])):
                if not any(_adist(t, s) <= 1e-12 + tol / r for s, _ in refs):
                    refs.append((t % turn, v))
    if not refs:                                         # only bands: the densest one's vertices
        w, which, path, a = max(rims, key=lambda x: len(x[2]))
        refs.append((a[0] % turn, path[0]))
    cuts = sorted(s for s, _ in refs)
    for i, lo in enumerate(cuts):
        hi = cuts[(i + 1) % len(cuts)] + (turn if i + 1 == len(cuts) else 0.0)
        best = []
        for w, which, path, a in rims:
            rel = (a - lo) % turn
            sel = np.nonzero((rel > tol / r) & (rel < (hi - lo) - tol / r))[0]
            if len(sel) > len(best):
                best = [(float(a[j]), path[j]) for j in sel.tolist()]
        refs.extend((t % turn, v) for t, v in best)
    refs.sort()
    ref_ang = np.array([s for s, _ in refs])
    plan = _Plan(walls, (cx, cy))
    slots = {}
    for w, which, path, a in rims:
        # The references this rim spans, in order from its first vertex (a band: from the reference
        # nearest its first vertex, all the way round).
        base = a[0]
        if w.closed:
            base = float(ref_ang[int(np.argmin([_adist(t, a[0]) for t in ref_ang]))])
        eps = tol / r + 1e-12
        rel = (ref_ang - base + eps) % turn - eps
        order = np.argsort(rel, kind="stable")
        mine = [int(j) for j in order if rel[j] <= a[-1] - a[0] + eps]
        if w.closed:
            mine = mine + mine[:1]
        if len(mine) < len(path):
            return None
        target = base + np.asarray([rel[j] for j in mine])
        if w.closed:
            target[-1] = base + turn
        match = _assign(a, target, w.closed)
        if match is None:
            return None
        seq, last = [], 0
        owner = {m: i for i, m in enumerate(match)}
        for i, j in enumerate(mine):
            if i in owner:
                v = path[owner[i]]
                src = refs[j][1]
                if plan.moves.get(v, src) != src:
                    return None                      # one vertex, two targets
                plan.moves[v] = src
                seq.append(v)
                last = owner[i]
            else:
                u, x = path[last], path[last + 1]
                key = (min(u, x), max(u, x), j)
                q = verts[u].copy()
                q[other] = xy[refs[j][1]]
                plan.points[key] = q
                seq.append(key)
        plan.seqs[(w.face, which)] = seq
        slots[(w.face, which)] = mine
    if any(slots[(w.face, 0)] != slots[(w.face, 1)] for w in walls):
        return None                                  # a wall's two rims must meet the same references
    return plan


def _assign(a, target, closed):
    """match[i] = index of the target angle rim vertex i goes to: first to first, last to last, the
    others in order, each to a distinct target, least total angle moved (dynamic programming); None
    when there are more vertices than targets or an end does not sit on its reference."""
    m, n = len(a), len(target)
    if not closed and (abs(a[0] - target[0]) > 1e-6 or abs(a[-1] - target[-1]) > 1e-6):
        return None
    inner, slots = a[1:-1], target[1:-1]
    p, q = len(inner), len(slots)
    if p > q:
        return None
    if p == 0:
        return [0, n - 1]
    if p == q:                                   # as many vertices as references: each to its own
        return list(range(n))
    # cost[i][j]: inner vertices 0..i placed, vertex i at slot j (j >= i, leaving room for the rest).
    inf = float("inf")
    cost = np.full((p, q), inf)
    back = np.zeros((p, q), np.int64)
    d = np.abs(inner[:, None] - slots[None, :])
    cost[0] = d[0]
    cols = np.arange(q)
    for i in range(1, p):
        prev = cost[i - 1]
        run = np.minimum.accumulate(prev)
        arg = np.maximum.accumulate(np.where(prev == run, cols, 0))
        cost[i, 1:] = run[:-1] + d[i, 1:]
        back[i, 1:] = arg[:-1]
    j = int(np.argmin(cost[p - 1]))
    if not np.isfinite(cost[p - 1][j]):
        return None
    out = [0] * p
    for i in range(p - 1, -1, -1):
        out[i] = j
        j = int(back[i][j])
    return [0] + [1 + x for x in out] + [n - 1]


def _apply(verts, face_tris, plans):
    """((verts, face_tris), set of faces whose new triangles would fold): the plans carried out."""
    n = len(verts)
    out_v = verts.copy()
    wall_faces = {w.face for p in plans for w in p.walls}
    new_id, coords = {}, []
    for p in plans:
        other = [c for c in range(3) if c != p.walls[0].k]
        if p.moves:
            v = np.fromiter(p.moves.keys(), np.int64, len(p.moves))
            src = np.fromiter(p.moves.values(), np.int64, len(p.moves))
            out_v[np.ix_(v, other)] = verts[np.ix_(src, other)]
        for key, q in p.points.items():
            if key not in new_id:
                new_id[key] = n + len(coords)
                coords.append(q)
    out_v = np.concatenate([out_v, np.asarray(coords, np.float64).reshape(-1, 3)])
    rid = lambda x: x if isinstance(x, int) else new_id[x]  # noqa: E731
    out = list(face_tris)
    bad = set()
    split = {}                             # old rim edge (lo, hi) -> (u, w, new points in order from u to w)
    new_walls, old_walls = [], []          # (wall face, triangles): rebuilt and as they were
    for p in plans:
        for w in p.walls:
            top = [rid(x) for x in p.seqs[(w.face, 0)]]
            bot = [rid(x) for x in p.seqs[(w.face, 1)]]
            # Orientation: the wall's old triangle on its first top rim edge runs top[0] -> top[1] or back.
            row = w.tris[_with_edge(w.tris, w.top[0], w.top[1])[0]].tolist()
            forward = row[(row.index(w.top[0]) + 1) % 3] == w.top[1]
            t0, t1, b0, b1 = (np.asarray(x, np.int64) for x in (top[:-1], top[1:], bot[:-1], bot[1:]))
            if forward:
                new = np.stack([np.stack([t0, t1, b1], 1), np.stack([t0, b1, b0], 1)], 1).reshape(-1, 3)
            else:
                new = np.stack([np.stack([t1, t0, b0], 1), np.stack([b1, t1, b0], 1)], 1).reshape(-1, 3)
            out[w.face] = new
            new_walls.append((w.face, p.center, p.walls[0].k, new))
            old_walls.append(w.tris)
            for seq in (p.seqs[(w.face, 0)], p.seqs[(w.face, 1)]):
                prev, pending = None, []
                for x in seq:
                    if isinstance(x, tuple):
                        pending.append(new_id[x])
                        continue
                    if pending:
                        split[(min(prev, x), max(prev, x))] = (prev, x, pending)
                    prev, pending = x, []
    bad.update(_walls_that_turn(verts, out_v, new_walls, old_walls))
    at = defaultdict(set)
    for p in plans:
        for w in p.walls:
            for v in w.top + w.bot:
                at[v].add(w.face)
    # Faces across the rims, all at once: triangles on an edge that got points become fans, triangles
    # at a moved vertex keep their shape; each must face as the triangle it comes from did.
    others = [g for g in range(len(face_tris)) if g not in wall_faces and len(face_tris[g])]
    if not others:
        return (out_v, out), bad
    tris = np.concatenate([np.asarray(face_tris[g], np.int64).reshape(-1, 3) for g in others])
    face = np.concatenate([np.full(len(face_tris[g]), g, np.int64) for g in others])
    row = np.concatenate([np.arange(len(face_tris[g]), dtype=np.int64) for g in others])
    moved = np.nonzero(np.any(out_v[:n] != verts, axis=1))[0]
    touched = np.isin(tris, moved).any(axis=1)
    nv = len(out_v)
    split_keys = np.fromiter((lo * nv + hi for lo, hi in split), np.int64, len(split))
    e0, e1 = tris, np.roll(tris, -1, axis=1)
    on_split = np.isin(np.minimum(e0, e1) * nv + np.maximum(e0, e1), split_keys).any(axis=1)
    check_new, check_old = [tris[touched & ~on_split]], [tris[touched & ~on_split]]
    fans = defaultdict(list)               # face -> [(row, fan)]
    for i in np.nonzero(on_split)[0].tolist():
        tri = tris[i].tolist()
        edges = {}
        for k in range(3):
            a, b = tri[k], tri[(k + 1) % 3]
            sp = split.get((min(a, b), max(a, b)))
            if sp is not None:
                edges[(a, b)] = sp[2] if sp[0] == a else sp[2][::-1]
        fan = _fan(out_v, tri, edges)
        if fan is None:
            bad.update(_walls_at(at, tri))
            fan = [tri]
        fans[int(face[i])].append((int(row[i]), fan))
        check_new.append(np.asarray(fan, np.int64).reshape(-1, 3))
        check_old.append(np.repeat(tris[i:i + 1], len(fan), axis=0))
    new, old = np.concatenate(check_new), np.concatenate(check_old)
    if len(new):
        n_new = np.cross(out_v[new[:, 1]] - out_v[new[:, 0]], out_v[new[:, 2]] - out_v[new[:, 0]])
        n_old = np.cross(verts[old[:, 1]] - verts[old[:, 0]], verts[old[:, 2]] - verts[old[:, 0]])
        for i in np.nonzero(np.einsum("ij,ij->i", n_new, n_old) <= 0)[0].tolist():
            bad.update(_walls_at(at, old[i].tolist()))
    for g, items in fans.items():
        t = np.asarray(face_tris[g], np.int64)
        keep = np.ones(len(t), bool)
        keep[[r for r, _ in items]] = False
        out[g] = np.concatenate([t[keep], np.asarray([x for _, fan in items for x in fan], np.int64).reshape(-1, 3)])
    return (out_v, out), bad


def _walls_that_turn(verts, out_v, new_walls, old_walls):
    """Faces of rebuilt walls with a triangle of zero area or facing the other way round the axis than
    the wall faced (outward for a post, inward for a bore: one sign over a whole circular wall)."""
    if not new_walls:
        return set()
    wid_new = np.concatenate([np.full(len(t), i) for i, (_, _, _, t) in enumerate(new_walls)])
    wid_old = np.concatenate([np.full(len(t), i) for i, t in enumerate(old_walls)])
    axis_of = np.array([k for _, _, k, _ in new_walls])
    centre_of = np.array([cc for _, cc, _, _ in new_walls])            # (x, y) of the circle across the axis
    radial = []
    for P, tr, wid in ((out_v, np.concatenate([t for _, _, _, t in new_walls]), wid_new),
                       (verts, np.concatenate(old_walls), wid_old)):
        nrm = np.cross(P[tr[:, 1]] - P[tr[:, 0]], P[tr[:, 2]] - P[tr[:, 0]])
        c = P[tr].mean(axis=1)
        ks, cen = axis_of[wid], centre_of[wid]
        rad = c.copy()
        for k in range(3):
            sel = ks == k
            other = [j for j in range(3) if j != k]
            rad[sel, k] = 0.0
            rad[np.ix_(sel, other)] = c[np.ix_(sel, other)] - cen[sel]
        radial.append((np.einsum("ij,ij->i", nrm, rad), np.linalg.norm(nrm, axis=1)))
    (d_new, len_new), (d_old, _) = radial
    sign_old = np.sign(np.bincount(wid_old, weights=d_old, minlength=len(new_walls)))
    turned = (np.sign(d_new) != sign_old[wid_new]) | (len_new == 0)
    return {new_walls[i][0] for i in np.unique(wid_new[turned]).tolist()}


def _walls_at(at, tri):
    """The walls with a rim vertex among the triangle's vertices (at: vertex -> wall faces)."""
    return {f for v in tri for f in at.get(v, ())}


def _with_edge(tris, u, w):
    return np.nonzero(((tris == u).any(axis=1)) & ((tris == w).any(axis=1)))[0].tolist()


def _fan(verts, tri, edges):
    """Triangles covering a triangle with points inserted on its edges, or None: a fan from the corner
    opposite the one edge with points (the caller checks each faces the triangle's way), else ear
    clipping (triangulate_polygon) in the triangle's plane."""
    if len(edges) == 1:
        (u, w), pts = next(iter(edges.items()))
        c = next(v for v in tri if v not in (u, w))
        chain = [u, *pts, w]
        return [[c, a, b] for a, b in zip(chain[:-1], chain[1:])]
    poly = []
    for i in range(3):
        u, w = tri[i], tri[(i + 1) % 3]
        poly.append(u)
        poly.extend(edges.get((u, w), ()))
    n = np.cross(verts[tri[1]] - verts[tri[0]], verts[tri[2]] - verts[tri[0]])
    ax = int(np.argmax(np.abs(n)))
    uv = verts[poly][:, [c for c in range(3) if c != ax]]
    if (n[ax] > 0) == (ax == 1):          # mirrored, so the polygon runs counter-clockwise in 2D
        uv[:, 0] = -uv[:, 0]              # ((x, z) is left-handed across y)
    out = triangulate_polygon(uv, [list(range(len(poly)))], strict=True)
    return None if out is None or len(out) != len(poly) - 2 else [[poly[a], poly[b], poly[c]] for a, b, c in out]


def _rim_path(edges):
    """(vertex path, closed) of one rim's edges, or None when they are not one path or one cycle."""
    if not edges:
        return None
    nb = defaultdict(list)
    for a, b in edges:
        nb[a].append(b)
        nb[b].append(a)
    if any(len(v) > 2 for v in nb.values()):
        return None
    ends = [v for v, w in nb.items() if len(w) == 1]
    if len(ends) not in (0, 2):
        return None
    closed = not ends
    start = ends[0] if ends else next(iter(nb))
    path, prev = [start], None
    while len(path) <= len(nb):
        nxt = [w for w in nb[path[-1]] if w != prev]
        if not nxt or (closed and nxt[0] == start):
            break
        prev = path[-1]
        path.append(nxt[0])
    if len(path) != len(nb):
        return None
    return path, closed


def _start_ccw(cycle, start, xy):
    """The cycle from start, turned counter-clockwise across the axis (positive signed area)."""
    q = xy[cycle]
    if float(np.sum(q[:, 0] * np.roll(q[:, 1], -1) - np.roll(q[:, 0], -1) * q[:, 1])) < 0:
        cycle = cycle[::-1]
    i = cycle.index(start)
    return cycle[i:] + cycle[:i]


def _adist(a, b):
    d = abs(a - b) % (2.0 * np.pi)
    return min(d, 2.0 * np.pi - d)
