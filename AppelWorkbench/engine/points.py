"""Method "points": Appel's point-by-point shading (Fig. 6, steps 1-4) with eq. 1-6, outlines over the tone.

One eye ray per roster spot (staggered rows), the first plane pierced, one shadow ray per light from
the piercing point; the spot's symbol size from engine/shading.py. Perspective and orthographic.
"""

from __future__ import annotations

import numpy as np

from .drawing import LAYER_HIDDEN, LAYER_OUTLINE, LAYER_SHADOW
from .halftone import roster
from .raycast import RayScene
from .raylines import front_facing_edges, visible_edge_segments
from .shading import needs_shadow_rays, spot_lighting, spot_tone
from .wireframe import edge_segments

# Outline samples per symbol spacing along each drawn edge (eye-ray outline).
OUTLINE_SAMPLES_PER_SPACING = 4


def shade_roster(ctx, rays: RayScene):
    """Steps 2-4 for every spot of the roster; returns the sites dict (xy, h, face, lit, point)."""
    scene, camera, lights, st = ctx.scene, ctx.camera, ctx.lights, ctx.settings
    # Step 1 is the picture range (ctx.pic_min/pic_max); step 2: the roster of spots in staggered rows.
    with ctx.timed("points_roster"):
        uv, _rows = roster(ctx.pic_min, ctx.pic_max, ctx.spacing_model)
    # Step 3: the first plane each line of sight pierces; spots that meet no surface are P_np.
    with ctx.timed("points_eye_rays"):
        hits = rays.eye_hits(camera, uv)
    on = hits.hit
    faces = hits.face[on]
    pts = hits.point[on]
    # Step 4: is the piercing point hidden from each light, or is its face seen from its shadow side?
    with ctx.timed("points_shadow_rays"):
        lighting = spot_lighting(scene, camera, lights, faces, pts, ctx)
        need = lighting.lit_side.copy()
        for i in range(len(lights)):
            if not needs_shadow_rays(ctx, i):
                need[:, i] = False
        blocked = rays.blocked_to_lights(pts, faces, lights, p_error=hits.p_error[on], need=need)
    with ctx.timed("points_tone"):
        h_on, lit_on = spot_tone(scene, lights, faces, lighting, blocked, st.tone, ctx)
    S, L = len(uv), len(lights)
    h = np.zeros(S)
    lit = np.zeros((S, L), dtype=bool)
    h[on] = h_on
    lit[on] = lit_on
    ctx.notes.append(f"points: {S} eye rays ({int(on.sum())} on a surface), {int(need.sum())} shadow rays")
    return {"xy": uv, "h": h, "face": hits.face.astype(np.int64), "lit": lit}


def outline_lines(ctx, rays: RayScene):
    """Visible outline edges: the QI method's lines when present, else material lines from eye rays."""
    scene, camera, st = ctx.scene, ctx.camera, ctx.settings
    try:
        from .visibility import visible_lines
    except ImportError:
        visible_lines = None
    if visible_lines is not None and ctx.effect_on("hidden_lines"):
        from .visibility import layered_lines
        hidden = bool(st.hidden_lines) and ctx.effect_on("hidden_layer")
        layers, attrs, _ = layered_lines(scene, camera, hidden=hidden, tangent=st.tangent_edges,
                                         depth_tolerance=st.depth_tolerance)
        for name, seg in layers.items():
            if name == LAYER_OUTLINE or hidden:
                ctx.lines[name] = np.asarray(seg, float).reshape(-1, 4)
                ctx.line_attrs[name] = attrs[name]
        ctx.notes.append("outline: exact hidden lines (QI)")
        return
    ids = scene.drawn_edges(tangent=st.tangent_edges)
    if not ctx.effect_on("hidden_lines"):
        # The planner proved back-face culling exact (docs/effects.md): no eye ray along the edges.
        # Smooth edges that are contours in this view (a sphere's outline) are drawn as well.
        if visible_lines is not None:
            from .visibility import smooth_contour_edges
            ids = np.union1d(ids, smooth_contour_edges(scene, camera, st.tangent_edges))
        front = front_facing_edges(scene, camera, ids)
        seg, kept = edge_segments(scene, camera, front)
        ctx.lines[LAYER_OUTLINE] = seg
        ctx.line_attrs[LAYER_OUTLINE] = {"edge": kept}
        if st.hidden_lines and ctx.effect_on("hidden_layer"):
            # Culling exact: the other edges are hidden, behind exactly one front face (QI 1).
            seg_h, kept_h = edge_segments(scene, camera, np.setdiff1d(ids, front))
            ctx.lines[LAYER_HIDDEN] = seg_h
            ctx.line_attrs[LAYER_HIDDEN] = {"edge": kept_h}
        if visible_lines is not None:
            # Coincident edges (an edge-on face's, a hidden one under a visible one) are drawn once.
            from .visibility import drawn_once
            once = drawn_once({k: ctx.lines[k] for k in (LAYER_OUTLINE, LAYER_HIDDEN) if k in ctx.lines},
                              ctx.line_attrs, 1e-9 * max(1.0, 2.0 * scene.radius()))
            ctx.lines.update(once[0]), ctx.line_attrs.update(once[1])
        ctx.notes.append("outline: front-facing material lines (hidden-line removal skipped by the plan)")
        return
    step = ctx.spacing_model / OUTLINE_SAMPLES_PER_SPACING
    seg, eid = visible_edge_segments(scene, camera, rays, ids, step)
    ctx.lines[LAYER_OUTLINE] = seg
    ctx.line_attrs[LAYER_OUTLINE] = {"edge": eid}
    if st.hidden_lines and ctx.effect_on("hidden_lines") and ctx.effect_on("hidden_layer"):
        # Eye rays tell hidden from visible, not how deep (QI 1 and deeper share one layer here).
        seg_h, eid_h = visible_edge_segments(scene, camera, rays, ids, step, hidden=True)
        ctx.lines[LAYER_HIDDEN] = seg_h
        ctx.line_attrs[LAYER_HIDDEN] = {"edge": eid_h}
    ctx.notes.append(f"outline: visible material lines from eye rays, sampled every {step:.4g} model mm")


def shadow_outline_lines(ctx):
    """Outlines of cast shadows (Appel's Fig. 7) from engine/shadows.py when it is present."""
    st = ctx.settings
    if not st.shadow_outlines or not ctx.lights or not ctx.effect_on("shadow_outlines"):
        return
    try:
        from .shadows import shadow_outlines
    except ImportError:
        ctx.notes.append("shadow outlines: engine/shadows.py is not available; tone only")
        return
    lights = [L for i, L in enumerate(ctx.lights) if ctx.effect_on("shadow_outlines", i)]
    if lights:
        ctx.lines[LAYER_SHADOW] = shadow_outlines(ctx.scene, ctx.camera, lights, method=st.shadow_outlines,
                                                  segment_length=st.segment_length, notes=ctx.notes)


def run(ctx):
    rays = RayScene.for_scene(ctx.scene, ctx.settings.threads)
    if ctx.effect_on("tone"):
        ctx.sites = shade_roster(ctx, rays)
    with ctx.timed("points_outline"):
        outline_lines(ctx, rays)
    with ctx.timed("points_shadow_outlines"):
        shadow_outline_lines(ctx)
