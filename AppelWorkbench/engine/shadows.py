"""Shadow outlines (Appel 1968, Fig. 7): where cast shadows begin, seen from the eye.

Two methods: "segments", the paper's (subdivide each shadow-casting line into segments, cast a ray
from the light through each midpoint to the next surface, project the segment onto it, keep it if that
side is lit and the eye sees it), and "exact" (project the shadow-casting lines the light sees onto the
receiving planes, split where the receiver changes, then keep what the eye sees, by QI).
"""

from __future__ import annotations

import numpy as np

from .core import core, f64
from .errors import InputError
from .scene import Camera, Scene
from .visibility import _tol, default_depth_tolerance, frame_arrays, mesh_arrays, raise_for_status

METHODS = ("exact", "segments")


def shadow_outline_pieces(scene: Scene, camera: Camera, light, method="exact", segment_length=0.005,
                          depth_tolerance=None, notes=None):
    """For one light: dict xy (M,4) picture frame, model (M,6), receiver (M,) face, stats.
    notes: a list that gets a line when the ray-engine segment method had to be used."""
    if method not in METHODS:
        raise InputError(f"unknown shadow-outline method {method!r}; use one of: {', '.join(METHODS)}")
    if not (np.isfinite(segment_length) and segment_length > 0):
        raise InputError("--segment-length must be a positive number of model units")
    from . import rayshadows
    why = rayshadows.exact_impossible(scene, camera, light)
    if method == "segments" or why:
        total = _contour_length_bound(scene)
        if total / segment_length > 5e7:
            raise InputError(f"segment length {segment_length} gives over 50 million shadow segments; use a larger one")
    if why:
        # No projection from that viewpoint exists: the paper's segment method on the ray engine.
        note = (f"shadow outlines: {why}, so they were traced segment by segment with rays from the light "
                f"(Appel Fig. 7), segment length {segment_length:g}")
        if notes is not None and note not in notes:
            notes.append(note)
        return rayshadows.shadow_outline_pieces(scene, camera, light, segment_length)
    frame, dist = frame_arrays(camera)
    vec = light.position if light.is_point else light.direction
    xy, model, recv, stats, status = core("shadow_outlines").shadow_outlines(
        *mesh_arrays(scene), frame, dist, f64(vec), bool(light.is_point), f64(scene.center()),
        method == "exact", float(segment_length), _tol(default_depth_tolerance(scene, depth_tolerance)))
    raise_for_status(status)
    return {"xy": xy, "model": model, "receiver": recv, "stats": stats}


def _contour_length_bound(scene):
    e = scene.edges
    if len(e) == 0:
        return 0.0
    return float(np.linalg.norm(scene.vertices[e[:, 0]] - scene.vertices[e[:, 1]], axis=1).sum())


def shadow_outlines(scene: Scene, camera: Camera, lights, method="exact", segment_length=0.005, depth_tolerance=None,
                    notes=None):
    """(M,4) picture-frame segments of the shadow outlines of all lights."""
    out = [shadow_outline_pieces(scene, camera, L, method, segment_length, depth_tolerance, notes)["xy"] for L in lights]
    return np.concatenate(out) if out else np.zeros((0, 4))
