"""Shadow outlines: the box-on-plate shadow polygon by hand, and the paper's segments vs the exact method."""

import numpy as np
import pytest

from AppelWorkbench.engine import primitives, shadows
from AppelWorkbench.engine.drawing import LAYER_SHADOW
from AppelWorkbench.engine.errors import InputError
from AppelWorkbench.engine.render import RenderSettings, render
from AppelWorkbench.engine.scene import Camera, Light


def hand_outline(light):
    """The unit box on the plate z = 0 under a distant light: the shadow's outline on the plate is
    the shadows of the two top edges and two vertical edges turned away from the light."""
    lx, ly, lz = np.asarray(light) / light[2]
    s = lambda x, y: (x - lx, y - ly)  # shadow of the top corner (x, y, 1) on z = 0
    return np.array([[*s(0, 0), *s(1, 0)],      # top edge y = 0
                     [*s(0, 0), *s(0, 1)],      # top edge x = 0
                     [1, 0, *s(1, 0)],          # vertical edge at (1, 0)
                     [0, 1, *s(0, 1)]])         # vertical edge at (0, 1)


def point_to_segments(p, segs):
    a, b = segs[:, :2], segs[:, 2:]
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, d) / np.einsum("ij,ij->i", d, d), 0, 1)
    return np.min(np.linalg.norm(a + t[:, None] * d - p, axis=1))


def hausdorff(a, b, step):
    """Symmetric Hausdorff distance between two segment sets (points sampled every `step`)."""
    def pts(s):
        out = []
        for x0, y0, x1, y1 in s:
            n = max(1, int(np.ceil(np.hypot(x1 - x0, y1 - y0) / step)))
            t = np.linspace(0, 1, n + 1)[:, None]
            out.append(np.array([x0, y0]) + t * np.array([x1 - x0, y1 - y0]))
        return np.concatenate(out)
    return max(max(point_to_segments(p, b) for p in pts(a)), max(point_to_segments(p, a) for p in pts(b)))


LIGHT = (1.0, 0.5, 2.0)
EYE = Camera.orthographic((-0.1, -0.15, 1), up=(0, 1, 0))


def test_box_on_plate_casts_the_hand_derived_shadow_outline():
    scene = primitives.box_on_plate()
    r = shadows.shadow_outline_pieces(scene, EYE, Light(direction=LIGHT), method="exact")
    model = r["model"]
    assert np.allclose(model[:, [2, 5]], 0.0, atol=1e-12)        # every outline lies on the plate
    expect = hand_outline(LIGHT)
    got = model[:, [0, 1, 3, 4]]
    assert hausdorff(got, expect, 0.01) < 1e-9
    length = np.hypot(got[:, 2] - got[:, 0], got[:, 3] - got[:, 1]).sum()
    assert length == pytest.approx(np.hypot(expect[:, 2] - expect[:, 0], expect[:, 3] - expect[:, 1]).sum(), abs=1e-9)


def test_segment_by_segment_outline_agrees_with_the_exact_one_within_the_segment_length():
    scene = primitives.box_on_plate()
    for light in (Light(direction=LIGHT), Light(position=(4.0, 2.0, 6.0))):
        for seg in (0.005, 0.05):
            ex = shadows.shadow_outline_pieces(scene, EYE, light, method="exact")["xy"]
            sg = shadows.shadow_outline_pieces(scene, EYE, light, method="segments", segment_length=seg)["xy"]
            assert len(sg) > 10
            assert hausdorff(sg, ex, seg) <= seg


def test_shadow_hidden_from_the_eye_is_not_drawn():
    scene = primitives.box_on_plate()
    # Seen low from the lit side, the box stands in front of part of its own shadow.
    low = Camera.orthographic((1, 0.6, 0.3), up=(0, 0, 1))
    full = shadows.shadow_outline_pieces(scene, EYE, Light(direction=LIGHT))["model"]
    part = shadows.shadow_outline_pieces(scene, low, Light(direction=LIGHT))["model"]
    L = lambda m: np.linalg.norm(m[:, 3:] - m[:, :3], axis=1).sum()
    assert 0 < L(part) < L(full) - 0.1


def test_lines_method_puts_shadow_outlines_on_their_layer():
    scene = primitives.box_on_plate()
    r = render(scene, EYE, [Light(direction=LIGHT)], RenderSettings(method="lines", shadow_outlines="segments",
                                                                    segment_length=0.01))
    assert len(r.lines[LAYER_SHADOW]) > 10
    assert len(r.lines_json()["shadow_outlines"]) == len(r.lines[LAYER_SHADOW])


def test_bad_shadow_method_or_segment_length_is_an_input_error():
    scene = primitives.box_on_plate()
    with pytest.raises(InputError, match="use one of"):
        shadows.shadow_outlines(scene, EYE, [Light(direction=LIGHT)], method="rays")
    with pytest.raises(InputError, match="positive"):
        shadows.shadow_outlines(scene, EYE, [Light(direction=LIGHT)], method="segments", segment_length=0)


def test_lamp_in_the_plane_of_a_box_face_keeps_the_shadow_line_along_it():
    """A point lamp at (-2, 1, 3) sees the box's +y face edge-on: the top edge y = 1 casts the plate
    line y = 1, x 1..2.5, with the light grazing the box's +x/+y edge. The exact method chose that
    grazed +x face (unlit) as the receiver and dropped the line; the receiver is now taken just
    outside the caster. Checked against the core's segments and the ray-engine segments."""
    from AppelWorkbench.engine import rayshadows

    scene = primitives.box_on_plate()
    lamp, seg = Light(position=(-2.0, 1.0, 3.0)), 0.01
    ex = shadows.shadow_outline_pieces(scene, EYE, lamp, method="exact")
    m = ex["model"]
    on_line = (np.abs(m[:, [1, 4]] - 1.0) < 1e-9).all(axis=1) & (np.abs(m[:, [2, 5]]) < 1e-9).all(axis=1)
    # From EYE the box hides x < 1.1 of that line (its +y top edge is in front of it there).
    assert np.abs(m[on_line][:, [0, 3]].max() - 2.5) < 1e-9 and m[on_line][:, [0, 3]].min() < 1.2
    cs = shadows.shadow_outline_pieces(scene, EYE, lamp, method="segments", segment_length=seg)["xy"]
    rs = rayshadows.shadow_outline_pieces(scene, EYE, lamp, seg)["xy"]
    assert hausdorff(ex["xy"], cs, seg) <= seg
    assert hausdorff(ex["xy"], rs, seg) <= seg
