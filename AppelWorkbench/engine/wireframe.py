"""The wire-frame drawing (Appel's Fig. 1): every material edge projected, no hidden-line removal."""

import numpy as np

from .drawing import LAYER_OUTLINE


def edge_segments(scene, camera, edge_ids):
    """Picture-frame segments (M,4) of the given edges and the ids kept (edges crossing behind a
    perspective eye are dropped)."""
    e = scene.edges[edge_ids]
    a = camera.project(scene.vertices[e[:, 0]])
    b = camera.project(scene.vertices[e[:, 1]])
    seg = np.concatenate([a, b], axis=1)
    ok = np.all(np.isfinite(seg), axis=1)
    return seg[ok], np.asarray(edge_ids)[ok]


def run(ctx):
    with ctx.timed("wireframe"):
        ids = ctx.scene.drawn_edges(tangent=ctx.settings.tangent_edges)
        seg, kept = edge_segments(ctx.scene, ctx.camera, ids)
        if len(kept) < len(ids):
            ctx.notes.append(f"{len(ids) - len(kept)} edges pass behind the eye and were left out")
        ctx.lines[LAYER_OUTLINE] = seg
        ctx.line_attrs[LAYER_OUTLINE] = {"edge": kept}
