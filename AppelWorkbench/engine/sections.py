"""The method of cutting planes (Appel 1968, Fig. 9): exact visible and lit intervals per row, then symbols.

One cutting plane per row of the staggered roster passes through the eye (an orthographic view: it
contains the view direction) and meets the picture plane in the row line ICP. The core cuts every face
with it (the material lines ICJ), finds their visible parts by an exact sweep along the row and, on
faces turned toward a light, the parts no surface hides from that light (planes through the light and
each ICJ). The result per row is a list of exact intervals (x0, x1, face, lit per light). Symbols sit at
the same spots as point-by-point (engine/halftone.roster), sized by the shared shading semantics
(engine/shading.py), each clipped to the interval it lies in, so tone stops exactly at face and shadow
boundaries along a row. The tie rule for planes through vertices and edges is in cpp/include/appel/section.h.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .core import core, f64, i32
from .errors import InputError
from .halftone import row_sites, row_values
from .shading import kept_lights, needs_shadow_rays, spot_lighting, spot_tone

MAX_LIGHTS = 32   # lit state per light travels as one 32-bit mask per interval


@dataclass
class RowIntervals:
    """Exact intervals of every row: row index k (row at y = k * spacing), picture x from u[:,0] to
    u[:,1], the face seen there and whether each light reaches it (sorted by row, then x)."""

    row: np.ndarray      # (M,) int64
    u: np.ndarray        # (M, 2) float64, picture-frame model mm
    face: np.ndarray     # (M,) int32
    lit: np.ndarray      # (M, L) bool
    mask: np.ndarray     # (M,) uint32: bit i = lit by light i
    spacing: float
    stats: dict

    def of_row(self, k):
        """(u (m,2), face (m,), lit (m,L)) of row k."""
        a, b = np.searchsorted(self.row, [k, k + 1])
        return self.u[a:b], self.face[a:b], self.lit[a:b]


def view_geometry(scene, camera):
    """Vertices and face normals in the camera's view frame (x, y picture plane, z toward the eye)."""
    _, x, y, z = camera.frame()
    basis = np.stack([x, y, z], axis=1)
    return f64(camera.to_view(scene.vertices), 3), f64(scene.face_normal @ basis, 3)


def face_points(scene):
    """(F,3) one point on each face's plane (centroid of its outer loop's vertices)."""
    idx = scene.face_loop_start[:-1]
    start, end = scene.loop_start[idx], scene.loop_start[idx + 1]
    sums = np.add.reduceat(scene.vertices[scene.loop_verts], start, axis=0) if len(start) else np.zeros((0, 3))
    cnt = np.maximum(end - start, 1)
    return sums / cnt[:, None]


def facing_table(scene, camera, lights, ctx=None):
    """(F, L) bool: the side of each face the eye sees is turned toward light i (engine/shading.py)."""
    F = scene.n_faces
    if F == 0 or not lights:
        return np.zeros((F, len(lights)), bool)
    lighting = spot_lighting(scene, camera, lights, np.arange(F), face_points(scene), ctx)
    facing = lighting.lit_side.copy()
    facing[:, ~kept_lights(lights, ctx)] = False
    return facing


def cut_rows(scene, camera, lights, spacing, row_first, row_last, ctx=None, threads=2, facing=None):
    """Run the cutting planes for rows row_first..row_last (y = k * spacing): exact RowIntervals."""
    if len(lights) > MAX_LIGHTS:
        raise InputError(f"the cutting-plane method takes at most {MAX_LIGHTS} lights, got {len(lights)}; "
                         "drop some --light/--point-light options or use --method points")
    verts, normals = view_geometry(scene, camera)
    if facing is None:
        facing = facing_table(scene, camera, lights, ctx)
    _, x, y, z = camera.frame()
    keep = kept_lights(lights, ctx)
    table = np.zeros((len(lights), 8))
    for i, light in enumerate(lights):
        if light.is_point:
            table[i, 0] = 1.0
            table[i, 1:4] = camera.to_view(np.asarray(light.position, float)[None, :])[0]
        else:
            d = np.asarray(light.direction, float)
            table[i, 4:7] = [d @ x, d @ y, d @ z]
        table[i, 7] = 1.0 if (keep[i] and needs_shadow_rays(ctx, i)) else 0.0
    mod = core("cut_sections")
    row, u, face, mask, stats = mod.cut_sections(
        verts, i32(scene.loop_verts), np.ascontiguousarray(scene.loop_start, np.int64),
        np.ascontiguousarray(scene.face_loop_start, np.int64), normals,
        np.ascontiguousarray(facing, np.uint8).reshape(-1), f64(table, 8),
        bool(camera.is_perspective), float(camera.distance or 0.0), float(spacing), int(row_first), int(row_last),
        float(scene.radius() or 1.0), int(threads))
    lit = ((mask[:, None] >> np.arange(len(lights), dtype=np.uint32)[None, :]) & 1).astype(bool)
    return RowIntervals(row, u, face, lit, mask, float(spacing), dict(stats))


def points_on_faces(scene, camera, xy, faces):
    """(S,3) model points where the eye rays through picture points xy meet the planes of faces."""
    o, d = camera.eye_rays(np.asarray(xy, float).reshape(-1, 2), scene.radius())
    n = scene.face_normal[faces]
    den = np.einsum("ij,ij->i", n, d)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (scene.face_offset[faces] - np.einsum("ij,ij->i", n, o)) / den
    return o + d * np.where(np.isfinite(t), t, 0.0)[:, None]


def interval_tone(scene, camera, lights, ivs: RowIntervals, tone, ctx=None):
    """H (relative to Hs) of each interval at its midpoint (exact for distant lights: H is constant)."""
    M = len(ivs.face)
    if M == 0:
        return np.zeros(0)
    mid = np.stack([ivs.u.mean(axis=1), ivs.row * ivs.spacing], axis=1)
    if not lights:
        return np.ones(M)
    pts = points_on_faces(scene, camera, mid, ivs.face)
    lighting = spot_lighting(scene, camera, lights, ivs.face, pts, ctx)
    h, _ = spot_tone(scene, lights, ivs.face, lighting, ~ivs.lit, tone, ctx)
    return h


def roster_rows(pic_min, pic_max, spacing):
    """Row indices and the x positions of the sites of even and odd rows (engine/halftone.roster)."""
    ks, _ = row_values(pic_min[1], pic_max[1], spacing)
    return ks, row_sites(0, pic_min[0], pic_max[0], spacing), row_sites(1, pic_min[0], pic_max[0], spacing)


def sites_from_intervals(scene, camera, lights, ivs: RowIntervals, ks, xs_even, xs_odd, tone, ctx=None):
    """The roster's sites (same positions as point-by-point) with face, lit, H and clip from the intervals."""
    point_lights = any(lt.is_point for lt in lights)
    h_iv = np.zeros(len(ivs.face)) if point_lights else interval_tone(scene, camera, lights, ivs, tone, ctx)
    xy, h, face, lit, clip = core("section_sites").section_sites(
        ivs.row, f64(ivs.u, 2), i32(ivs.face), np.ascontiguousarray(ivs.mask, np.uint32), f64(h_iv), len(lights),
        np.ascontiguousarray(ks, np.int64), f64(xs_even), f64(xs_odd), float(ivs.spacing))
    lit = lit.view(bool)
    if point_lights:
        # Point lights: cos and falloff vary along an interval; evaluate at each site.
        sel = np.nonzero(face >= 0)[0]
        pts = points_on_faces(scene, camera, xy[sel], face[sel])
        lighting = spot_lighting(scene, camera, lights, face[sel], pts, ctx)
        h[sel], _ = spot_tone(scene, lights, face[sel], lighting, ~lit[sel], tone, ctx)
    return {"xy": xy, "h": h, "face": face, "lit": lit, "clip": clip}


def _outlines(ctx):
    """Visible outlines and shadow outlines over the tone, as point-by-point draws them (the QI method's
    exact lines when engine/visibility.py is present, else visible material lines from eye rays)."""
    from .points import outline_lines, shadow_outline_lines
    from .raycast import RayScene

    try:
        from . import visibility  # noqa: F401
        exact = ctx.effect_on("hidden_lines")
    except ImportError:
        exact = False
    with ctx.timed("outlines"):
        outline_lines(ctx, None if exact else RayScene.for_scene(ctx.scene, ctx.settings.threads))
    with ctx.timed("shadow_outlines"):
        shadow_outline_lines(ctx)


def run(ctx):
    """Method "cutting-planes": exact intervals per row, symbols at the roster's spots, outlines."""
    if ctx.effect_on("tone"):
        shade_rows(ctx)
    _outlines(ctx)


def shade_rows(ctx):
    """The cutting planes and the symbol sites (ctx.sites, with clip) for the roster of ctx."""
    st = ctx.settings
    spacing = ctx.spacing_model
    ks, xs_even, xs_odd = roster_rows(ctx.pic_min, ctx.pic_max, spacing)
    if len(ks) == 0:
        ctx.sites = {"xy": np.zeros((0, 2)), "h": np.zeros(0), "face": np.zeros(0, np.int32),
                     "lit": np.zeros((0, len(ctx.lights)), bool), "clip": np.zeros((0, 2))}
        return
    with ctx.timed("cutting_planes"):
        ivs = cut_rows(ctx.scene, ctx.camera, ctx.lights, spacing, int(ks[0]), int(ks[-1]), ctx, st.threads)
    with ctx.timed("cutting_planes_sites"):
        ctx.sites = sites_from_intervals(ctx.scene, ctx.camera, ctx.lights, ivs, ks, xs_even, xs_odd, st.tone, ctx)
    ctx.notes.append(f"cutting-planes: {len(ks)} rows, {len(ivs.face)} intervals, "
                     f"{ivs.stats['shadow_queries']} light planes")
    ctx.intervals = ivs
