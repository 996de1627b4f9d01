"""Facade over the core's ray engine: a RayScene built once from a Scene and shared by every method.

Point-by-point shading, QI seeding, segment-by-segment shadow outlines and the planner all cast rays
through one RayScene (`RayScene.for_scene(scene)` caches it on the scene). Arrays are checked here;
the core does the work with the GIL released.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .core import core, f64, i32
from .errors import InputError

_EMPTY_F = np.zeros(0, dtype=np.float64)
_EMPTY_I = np.zeros(0, dtype=np.int32)


@dataclass
class Hits:
    """First hits: face id (-1 = the ray meets no surface), input triangle, t along the (unnormalised)
    direction, the hit point and its conservative rounding-error bound per axis."""

    face: np.ndarray
    tri: np.ndarray
    t: np.ndarray
    point: np.ndarray
    p_error: np.ndarray

    @property
    def hit(self):
        return self.face >= 0


class RayScene:
    """The scene's triangles (with face ids) in the core's double-precision BVH."""

    def __init__(self, scene, threads=2):
        if len(scene.triangles) == 0:
            raise InputError("the scene has no triangles to cast rays at; select or export some solids")
        self.scene = scene
        self.threads = max(1, int(threads))
        self._core = core("ray_scene").ray_scene(f64(scene.vertices, 3), i32(scene.triangles, 3), i32(scene.tri_face))
        self._key = _scene_key(scene)

    @staticmethod
    def for_scene(scene, threads=2):
        """The RayScene of this scene, built on first use and kept with the scene."""
        rs = scene.__dict__.get("_ray_scene")
        if rs is None or rs._key != _scene_key(scene):
            rs = RayScene(scene, threads)
            scene.__dict__["_ray_scene"] = rs
        rs.threads = max(1, int(threads))
        return rs

    @property
    def triangle_count(self):
        return self._core.triangle_count

    @property
    def bvh_depth(self):
        return self._core.bvh_depth

    @property
    def traversal(self):
        """Query path: "packet" (coherent rays traced together through the 4-wide BVH, the default),
        "wide" (4-wide BVH ray by ray) or "binary" (the reference); same answers."""
        return self._core.traversal

    @traversal.setter
    def traversal(self, name):
        self._core.traversal = name

    @property
    def light_grid(self):
        """Shadow rays toward a distant light (one direction for the whole batch): "auto" (a
        light-space grid built for the call on the packet path when the batch has at least four rays
        a triangle, the default), "off" (the BVH) or "always"; same answers."""
        return self._core.light_grid

    @light_grid.setter
    def light_grid(self, name):
        self._core.light_grid = name

    @property
    def used_light_grid(self):
        """Whether the last occluded() call went through the light-space grid (tests, benchmarks)."""
        return self._core.last_batch_used_light_grid

    @property
    def isa(self):
        """Kernel instruction set: "avx2" where the CPU has it (default) or "sse2" (the baseline; also
        forced for new scenes by the environment variable APPEL_RAY_ISA=sse2); same answers."""
        return self._core.isa

    @isa.setter
    def isa(self, name):
        self._core.isa = name

    def _threads(self, threads):
        return self.threads if threads is None else max(1, int(threads))

    def first_hit(self, origins, directions, tmax=None, threads=None) -> Hits:
        """The first surface each ray pierces (Appel's step 3)."""
        o, d = f64(origins, 3), f64(directions, 3)
        tm = _EMPTY_F if tmax is None else f64(np.broadcast_to(np.asarray(tmax, float), (len(o),)))
        face, tri, t, p, e = self._core.intersect(o, d, tm, self._threads(threads))
        return Hits(face, tri, t, p, e)

    def occluded(self, origins, directions=None, targets=None, exclude=None, p_error=None, threads=None):
        """(R,) bool: a surface lies on the ray from each origin (Appel's step 4 shadow test).

        Give directions (to infinity: distant lights, orthographic eyes) or targets (the segment to a
        point light or a perspective eye). exclude: (R,) or (R,2) face ids the ray starts on (-1 none);
        the origin is moved off the first by its rounding-error bound p_error (R,3) (default: the
        bound of a point represented with a few roundings, gamma(7)|p|).
        """
        if (directions is None) == (targets is None):
            raise ValueError("give exactly one of directions or targets")
        o = f64(origins, 3)
        v = f64(np.broadcast_to(np.asarray(directions if targets is None else targets, float), o.shape), 3)
        ex = _EMPTY_I if exclude is None else i32(exclude)
        if ex.size and ex.ndim == 2 and ex.shape[1] == 1:
            ex = i32(ex[:, 0])
        pe = _EMPTY_F if p_error is None else f64(p_error, 3)
        out = self._core.occluded(o, v, targets is not None, ex, pe, self._threads(threads))
        return out.view(bool)

    def count_hits(self, origins, directions, tmax=None, threads=None):
        """(R,) int32: how many surfaces each ray crosses before tmax (each shared edge or vertex once)."""
        o, d = f64(origins, 3), f64(directions, 3)
        tm = _EMPTY_F if tmax is None else f64(np.broadcast_to(np.asarray(tmax, float), (len(o),)))
        return self._core.count_hits(o, d, tm, self._threads(threads))

    # ---- the two questions every shading method asks ------------------------------------------------
    def eye_hits(self, camera, uv, threads=None) -> Hits:
        """First hits of the lines of sight through picture points uv (N,2) (Appel's steps 2-3)."""
        o, d = camera.eye_rays(uv, self.scene.radius())
        return self.first_hit(o, d, threads=threads)

    def blocked_to_lights(self, points, faces, lights, p_error=None, need=None, threads=None):
        """(S,L) bool: another surface lies between each spot (on face faces[s]) and light i.

        need (S,L) bool restricts the rays cast (e.g. to spots on the lit side); others stay False.
        """
        p = f64(points, 3)
        faces = i32(faces)
        out = np.zeros((len(p), len(lights)), dtype=bool)
        for i, light in enumerate(lights):
            m = np.ones(len(p), bool) if need is None else np.asarray(need[:, i], bool)
            if not m.any():
                continue
            pe = None if p_error is None else np.asarray(p_error)[m]
            if light.is_point:
                out[m, i] = self.occluded(p[m], targets=np.asarray(light.position, float), exclude=faces[m],
                                          p_error=pe, threads=threads)
            else:
                out[m, i] = self.occluded(p[m], directions=np.asarray(light.direction, float), exclude=faces[m],
                                          p_error=pe, threads=threads)
        return out

    def hidden_from_eye(self, camera, points, exclude, threads=None):
        """(S,) bool: a surface other than the excluded faces lies between each point and the eye."""
        p = f64(points, 3)
        if camera.is_perspective:
            return self.occluded(p, targets=camera.eye, exclude=exclude, threads=threads)
        return self.occluded(p, directions=np.asarray(camera.view_dir, float), exclude=exclude, threads=threads)


def _scene_key(scene):
    return (id(scene.vertices), id(scene.triangles), id(scene.tri_face), len(scene.triangles))
