"""Shading semantics shared by every shading method: lit side, cos, falloff and H per spot (Appel eq. 1-6).

A spot on face f is lit by light i when the face is seen from its lit side for that light and no other
surface blocks the segment to the light (Appel's step 4). For a solid face the lit side is the outer
side: n.l > 0 and the eye sees the outer side. A sheet is two-sided: the side the eye sees decides,
and the spot is on its lit side when the light is on that same side. cos theta_i = |n.l| on the seen
side. Point lights: l and D per spot, falloff (D_ref/D)^2 with D_ref between the light's
nearest and farthest surface point (reference_distance, engine/tone.py). H = light_term (eq. 1a/1b, 2-5), then surface_tone (eq. 6).

Effects (ctx.effect_on, docs/effects.md) handled here:
- falloff (per light): off -> factor 1 (the point light acts as a direction for its intensity);
- surface_tones: off -> eq. 6 not applied (H as from the light terms);
- extra_lights (per light): off -> the light is dropped from the sums (its share is given to the
  others, eq. 3-4 over the kept lights) and reported unlit; the planner never drops them all;
- cast_shadows / self_shadow (per light): both off -> no shadow ray is needed (`needs_shadow_rays`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .tone import ToneSettings, light_term, shadow_shares, surface_tone


def _effect(ctx, name, light=None):
    return True if ctx is None else bool(ctx.effect_on(name, light=light))


def kept_lights(lights, ctx=None):
    """(L,) bool: lights that take part (extra_lights may drop any but the strongest light, with a
    planner note; the planner never drops them all)."""
    keep = np.ones(len(lights), dtype=bool)
    for i in range(len(lights)):
        keep[i] = _effect(ctx, "extra_lights", i)
    if len(lights) and not keep.any():
        keep[:] = True
    return keep


def needs_shadow_rays(ctx, light_index):
    """True when spots must be tested for occlusion toward this light (cast or self shadows)."""
    return _effect(ctx, "cast_shadows", light_index) or _effect(ctx, "self_shadow", light_index)


def eye_vectors(camera, points):
    """(S,3) unit vectors from each point toward the eye (orthographic: the view direction)."""
    p = np.asarray(points, float).reshape(-1, 3)
    if not camera.is_perspective:
        return np.broadcast_to(np.asarray(camera.view_dir, float), p.shape).copy()
    v = camera.eye[None, :] - p
    n = np.linalg.norm(v, axis=1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def light_vectors(light, points):
    """(unit (S,3) vectors toward the light, distances (S,)): inf distance for a distant light."""
    p = np.asarray(points, float).reshape(-1, 3)
    if not light.is_point:
        return np.broadcast_to(np.asarray(light.direction, float), p.shape).copy(), np.full(len(p), np.inf)
    v = np.asarray(light.position, float)[None, :] - p
    d = np.linalg.norm(v, axis=1)
    return v / np.where(d > 0, d, 1.0)[:, None], d


def distance_range(scene, point):
    """(nearest, farthest) distance from `point` to the scene's surface, both exact: the farthest point of
    a polygon is a vertex; the nearest is on a triangle's interior, an edge or a vertex. A rigid motion of
    scene and point changes neither. Kept on the scene per point (the planner and every shading pass of
    a render ask for the same lights), as the ray engine is (engine/raycast.py)."""
    key = tuple(float(x) for x in point)
    cache = scene.__dict__.setdefault("_distance_ranges", {})
    if key not in cache:
        cache[key] = _distance_range(scene, np.asarray(key))
    return cache[key]


def _distance_range(scene, p):
    v, t = scene.vertices, scene.triangles
    if len(t) == 0:
        return 0.0, 0.0
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    far = float(np.sqrt(max(((x - p) ** 2).sum(axis=1).max() for x in (a, b, c))))

    def to_segment(u, w):
        d = w - u
        dd = (d * d).sum(axis=1)
        s = np.clip(((p - u) * d).sum(axis=1) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
        return np.linalg.norm(u + s[:, None] * d - p, axis=1)

    near = np.minimum(np.minimum(to_segment(a, b), to_segment(b, c)), to_segment(c, a))
    n = np.cross(b - a, c - a)
    nn = (n * n).sum(axis=1)
    h = ((p - a) * n).sum(axis=1) / np.where(nn > 0, nn, 1.0)
    q = p - h[:, None] * n                        # the point's foot on each triangle's plane
    inside = nn > 0
    for u, w in ((a, b), (b, c), (c, a)):
        inside &= (np.cross(w - u, q - u) * n).sum(axis=1) >= 0
    plane = np.abs(h) * np.sqrt(nn)
    near = np.where(inside, np.minimum(near, plane), near)
    return float(near.min()), far


def reference_distance(scene, light):
    """D_ref of a point light: where its falloff factor (D_ref/D)^2 is 1, chosen so that the factor at the
    surface's nearest and farthest point averages 1: D_ref^2 = 2 / (1/Dn^2 + 1/Df^2) (the factor then
    deviates from 1 by the same amount at both). Depends on distances only: rigid motions change nothing."""
    return reference_from_range(*distance_range(scene, light.position))


def reference_from_range(near, far):
    """D_ref from the surface's nearest and farthest distance (reference_distance)."""
    if not far > 0:
        return 1.0
    near = max(near, 1e-9 * far)   # a light on the surface: the factor stays finite away from it
    return float(np.sqrt(2.0 / (1.0 / near ** 2 + 1.0 / far ** 2)))


@dataclass
class SpotLighting:
    """Per spot and light: on the lit side, cos theta = |n.l|, falloff factor; seen side sign per spot."""

    seen_sign: np.ndarray   # (S,) +1 eye sees the outer (normal) side, -1 the inner, 0 edge-on
    lit_side: np.ndarray    # (S, L) bool: the seen side of the face is the side lit by light i
    cos: np.ndarray         # (S, L) |n.l|
    falloff: np.ndarray     # (S, L) (D_ref/D)^2, 1 for distant lights or when falloff is skipped
    distance: np.ndarray    # (S, L) distance to the light (inf for distant lights)


def spot_lighting(scene, camera, lights, faces, points, ctx=None) -> SpotLighting:
    """Facing and cos for spots (points on faces). faces (S,) ints (>= 0), points (S,3)."""
    faces = np.asarray(faces, dtype=np.int64).reshape(-1)
    p = np.asarray(points, float).reshape(-1, 3)
    n = scene.face_normal[faces]
    two_sided = scene.face_two_sided()[faces] if len(faces) else np.zeros(0, bool)
    off = scene.face_offset[faces]
    # Which side of its plane a perspective eye or a point light lies on is one decision per face,
    # taken against the face's plane (n.e - offset), not against each rounded hit point: a light or
    # eye exactly in the plane is then edge-on for every spot alike (corpus: point_light_in_face_plane).
    if camera.is_perspective:
        seen = np.sign(n @ np.asarray(camera.eye, float) - off)
    else:
        seen = np.sign(np.einsum("ij,ij->i", n, eye_vectors(camera, p)))
    S, L = len(faces), len(lights)
    lit_side = np.zeros((S, L), bool)
    cos = np.zeros((S, L))
    fall = np.ones((S, L))
    dist = np.full((S, L), np.inf)
    for i, light in enumerate(lights):
        l, d = light_vectors(light, p)
        nl = np.einsum("ij,ij->i", n, l)
        side = np.sign(n @ np.asarray(light.position, float) - off) if light.is_point else np.sign(nl)
        # Solid: outer side lit and seen; sheet: light on the side the eye sees (Appel's step 4).
        lit_side[:, i] = np.where(two_sided, (side == seen) & (seen != 0), (side > 0) & (seen > 0))
        cos[:, i] = np.abs(nl)
        dist[:, i] = d
        if light.is_point and _effect(ctx, "falloff", i):
            with np.errstate(divide="ignore"):
                fall[:, i] = (reference_distance(scene, light) / d) ** 2
    return SpotLighting(seen, lit_side, cos, fall, dist)


def spot_tone(scene, lights, faces, lighting: SpotLighting, blocked, tone: ToneSettings = ToneSettings(), ctx=None):
    """(H (S,) relative to Hs, lit (S,L) bool) from the lighting and the occlusion per light.

    blocked (S,L) bool: a surface lies between the spot and light i (None: nothing blocks).
    """
    faces = np.asarray(faces, dtype=np.int64).reshape(-1)
    S, L = lighting.cos.shape
    lit = lighting.lit_side.copy()
    if blocked is not None:
        lit &= ~np.asarray(blocked, bool).reshape(S, L)
    keep = kept_lights(lights, ctx)
    lit[:, ~keep] = False
    if S == 0 or L == 0:
        return np.ones(S), lit
    intens = np.array([lt.intensity for lt in lights], float)[keep]
    h = light_term(lighting.cos[:, keep], lit[:, keep], shadow_shares(intens), tone.contrast_h,
                   lighting.falloff[:, keep])
    if _effect(ctx, "surface_tones"):
        h = surface_tone(h, scene.face_tone[faces], tone)
    else:
        h = np.clip(h, 0.0, 1.0)
    return h, lit


def shade_spots(scene, camera, lights, faces, points, blocked=None, tone: ToneSettings = ToneSettings(), ctx=None):
    """Convenience: spot_lighting then spot_tone; returns (H (S,), lit (S,L), SpotLighting)."""
    lighting = spot_lighting(scene, camera, lights, faces, points, ctx)
    h, lit = spot_tone(scene, lights, faces, lighting, blocked, tone, ctx)
    return h, lit, lighting
