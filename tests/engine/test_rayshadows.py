"""Shadow outlines segment by segment on the ray engine (engine/rayshadows.py): against the exact
method on ordinary scenes, and where no exact projection exists (a lamp in a room, an eye inside)."""

import numpy as np
import pytest

from AppelWorkbench.engine import primitives, rayshadows, shadows
from AppelWorkbench.engine.render import RenderSettings, render
from AppelWorkbench.engine.scene import KIND_SHEET, Camera, Light, Scene, SceneObject
from test_shadows import hausdorff

SEG = 0.02
EYES = [Camera.orthographic((-0.1, -0.15, 1), up=(0, 1, 0)), Camera.perspective((5.0, -6.0, 7.0), (0.5, 0.5, 0.0))]
LIGHTS = [Light(direction=(1.0, 0.5, 2.0)), Light(direction=(-1.0, -2.0, 1.5)), Light(position=(4.0, 2.0, 6.0)),
          Light(position=(-2.0, 1.7, 3.0))]   # (none in a face's plane: there exact leaves out a real line)


@pytest.mark.parametrize("eye", range(len(EYES)))
@pytest.mark.parametrize("light", range(len(LIGHTS)))
def test_ray_segments_agree_with_the_exact_outline_within_the_segment_length(eye, light):
    scene, cam, L = primitives.box_on_plate(), EYES[eye], LIGHTS[light]
    ex = shadows.shadow_outline_pieces(scene, cam, L, method="exact")["xy"]
    r = rayshadows.shadow_outline_pieces(scene, cam, L, SEG)
    assert len(ex) and len(r["xy"]) > 10
    assert np.all(np.isfinite(r["xy"]))
    # Picture distances: the perspective enlarges model lengths by at most d / nearest depth here.
    gain = 1.0 if not cam.is_perspective else cam.distance / np.min(cam.distance - cam.to_view(scene.vertices)[:, 2])
    assert hausdorff(r["xy"], ex, SEG) <= SEG * gain
    assert np.allclose(r["model"][:, [2, 5]], 0.0, atol=1e-9)   # every outline lies on the plate


def lamp_room(walls=True):
    """The box on a 6 x 6 floor, with four 5-high wall sheets around it (a room, open at the top)."""
    bv, bf = primitives.box_polygons((0, 0, 0), (1, 1, 1))
    parts = [(bv, bf, SceneObject("Box", "solid"))]
    fv, ff = primitives.quad_polygons([[-3, -3, 0], [3, -3, 0], [3, 3, 0], [-3, 3, 0]])
    parts.append((fv, ff, SceneObject("Floor", KIND_SHEET)))
    if walls:
        c = [(-3, -3), (3, -3), (3, 3), (-3, 3)]
        for i in range(4):
            (x0, y0), (x1, y1) = c[i], c[(i + 1) % 4]
            wv, wf = primitives.quad_polygons([[x0, y0, 0], [x1, y1, 0], [x1, y1, 5], [x0, y0, 5]])
            parts.append((wv, wf, SceneObject(f"Wall{i}", KIND_SHEET)))
    return primitives.combine(parts)


def test_a_lamp_in_a_room_outlines_the_shadow_the_exact_method_finds_without_the_walls():
    lamp = Light(position=(1.2, 0.9, 4.0))
    cam = EYES[0]
    room = lamp_room()
    assert rayshadows.exact_impossible(room, cam, lamp) == "the point light has part of the model around it"
    notes = []
    got = shadows.shadow_outline_pieces(room, cam, lamp, method="exact", segment_length=SEG, notes=notes)
    assert notes and "segment by segment" in notes[0]
    bare = lamp_room(walls=False)
    assert rayshadows.exact_impossible(bare, cam, lamp) is None
    ex = shadows.shadow_outline_pieces(bare, cam, lamp, method="exact")["xy"]
    assert len(got["xy"]) > 10 and hausdorff(got["xy"], ex, SEG) <= SEG


def test_eye_inside_the_room_renders_shadow_outlines_and_says_why_segments_were_used():
    room = lamp_room()
    cam = Camera.perspective((-2.0, -2.5, 1.5), (0.5, 0.5, 0.3))
    far = Camera.perspective((-12.0, -14.0, 9.0), (0.5, 0.5, 0.3))
    sun = Light(direction=(0.3, 0.2, 2.0))   # high: the walls' own shadows stay near the walls
    assert rayshadows.exact_impossible(room, cam, sun) == "part of the model is at or behind the perspective eye"
    r = render(room, cam, [sun], RenderSettings(method="lines", shadow_outlines="exact", segment_length=SEG))
    assert any("segment by segment" in n for n in r.notes)
    seg = np.asarray(r.lines["shadow_outline"], float)
    assert len(seg) > 10 and np.all(np.isfinite(seg))
    # On the floor around the box (away from the walls' own shadows), the shadow points are the ones
    # the exact method finds for the box alone from an eye outside the room.
    inside = rayshadows.shadow_outline_pieces(room, cam, sun, SEG)["model"]
    outside = shadows.shadow_outline_pieces(lamp_room(walls=False), far, sun, method="exact")["model"]
    pts = np.concatenate([inside[:, :3], inside[:, 3:]])
    near_box = (np.abs(pts[:, 2]) < 1e-9) & np.all((pts[:, :2] > -1.0) & (pts[:, :2] < 1.4), axis=1)
    assert near_box.sum() > 20
    from test_shadows import point_to_segments
    assert max(point_to_segments(p[:2], outside[:, [0, 1, 3, 4]]) for p in pts[near_box]) <= SEG


@pytest.mark.parametrize("size", [1e-4, 1e5])
def test_ray_segments_scale_with_the_model(size):
    # The same box on a plate and lights, scaled: the outline scales with it (relative offsets only).
    base = primitives.box_on_plate()
    scene = Scene.from_polygons(base.vertices * size, [[list(l) for l in base.face_loops(f)] for f in range(base.n_faces)],
                                base.face_object, base.face_patch, base.objects)
    cam, L = EYES[0], Light(position=(4.0 * size, 2.0 * size, 6.0 * size))
    ref = rayshadows.shadow_outline_pieces(base, cam, Light(position=(4.0, 2.0, 6.0)), SEG)["xy"]
    got = rayshadows.shadow_outline_pieces(scene, cam, L, SEG * size)["xy"]
    assert len(got) == len(ref) and np.allclose(got / size, ref, rtol=0, atol=1e-9)
