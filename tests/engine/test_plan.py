"""The effect planner: its decisions on the issue's scenes, and a proof for every skip it makes.

A skip is proven safe when forcing the effect on gives the same drawing: every symbol size equal
within 1e-9 and the same lines ("exact" rows); every symbol within the stated bound ("bound" rows:
half a tone step for falloff, one tone step for dropped lights); the same symbols and lines but for
the skipped layer ("judgement" rows: shadow outlines at dense spacing). For a scene where the planner
keeps an effect, skipping it must change the drawing (else the method ignores the switch and the
proof above would be vacuous). The proofs run the real "points" method and the compiled core.
"""

import json
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from plan_scenes import l_prism, scenes, two_boxes  # noqa: E402

from AppelWorkbench.engine import primitives as P  # noqa: E402
from AppelWorkbench.engine.effects import BY_NAME, EFFECT_NAMES, EFFECTS  # noqa: E402
from AppelWorkbench.engine.errors import InputError  # noqa: E402
from AppelWorkbench.engine.plan import plan_effects  # noqa: E402
from AppelWorkbench.engine.render import METHODS, RenderSettings, render  # noqa: E402
from AppelWorkbench.engine.scene import Camera, Light, SceneObject  # noqa: E402
from AppelWorkbench.engine.unobstructed import (Viewpoint, closed_objects, convex_hull_2d,  # noqa: E402
                                                overlapping_pairs, self_hiding_free)

SCENES = scenes()


def plan_of(name, **kw):
    s = SCENES[name]
    return plan_effects(s.scene, s.camera, s.lights, s.settings if not kw else s.with_settings(**kw).settings)


def state(plan, name, light=None):
    rows = plan.decision(name, light)
    assert rows, (name, light)
    return all(d.enabled for d in rows)


# ---- the exact facts -----------------------------------------------------------------------------
def test_convexity_is_exact_for_a_box_up_to_rounding_for_a_sphere_and_false_for_an_l_prism():
    assert self_hiding_free(P.box(), 0)[0] == "exact"
    assert self_hiding_free(P.uv_sphere(n_lat=12, n_lon=24), 0)[0] in ("exact", "rounding")
    assert self_hiding_free(l_prism(), 0)[0] is None
    plate = P.box_on_plate()
    assert [self_hiding_free(plate, o)[0] for o in range(2)] == ["exact", "exact"]


def test_a_box_with_one_corner_pushed_in_by_a_tenth_is_not_convex():
    v, f = P.box_polygons((0, 0, 0), (1, 1, 1))
    v = v.copy()
    v[7] = [0.9, 0.9, 0.9]          # the +x+y+z corner pushed inward: the three faces there fold in
    s = P.combine([(v, [[[0, 4, 6, 2]], [[1, 3, 5]], [[3, 7, 5]], [[0, 1, 5, 4]], [[2, 6, 7]], [[2, 7, 3]],
                        [[0, 2, 3, 1]], [[4, 5, 7]], [[4, 7, 6]]], SceneObject("Dent"))])
    assert closed_objects(s)[0]
    assert self_hiding_free(s, 0)[0] is None


def test_an_open_box_is_not_a_closed_solid():
    v, f = P.box_polygons((0, 0, 0), (1, 1, 1))
    s = P.combine([(v, f[:-1], SceneObject("Open"))])
    assert not closed_objects(s)[0]
    assert self_hiding_free(s, 0)[0] is None


def test_outlines_seen_from_a_light_overlap_only_along_the_boxes_line():
    s = two_boxes()
    assert overlapping_pairs(s, Viewpoint(direction=(1, 0, 0))) == [(0, 1)]
    assert overlapping_pairs(s, Viewpoint(direction=(0, 0, 1))) == []
    assert overlapping_pairs(s, Viewpoint(point=(1.5, 0.5, 10))) == []
    assert overlapping_pairs(s, Viewpoint(point=(10, 0.5, 0.5))) == [(0, 1)]
    # A point light between the boxes: they are not all in front of its horizon.
    assert overlapping_pairs(s, Viewpoint(point=(1.5, 0.5, 0.5))) is None


def test_convex_hull_of_a_square_grid_is_its_four_corners():
    g = np.array([(x, y) for x in range(10) for y in range(10)], float)
    h = convex_hull_2d(g)
    assert sorted(map(tuple, h)) == [(0, 0), (0, 9), (9, 0), (9, 9)]


# ---- the decisions on the scenes ---------------------------------------------------------
EXPECTED = {
    # scene: {effect or (effect, light): enabled}
    "one_box": {"hidden_lines": False, "cast_shadows": False, "self_shadow": False, "shadow_outlines": False,
                "surface_tones": False, "tone": True},
    "one_sphere": {"hidden_lines": False, "cast_shadows": False, "self_shadow": False, "shadow_outlines": False},
    "box_on_plate": {"cast_shadows": True, "self_shadow": False, "shadow_outlines": True, "hidden_lines": True},
    "two_boxes_along": {"cast_shadows": True, "self_shadow": False, "hidden_lines": False},
    "two_boxes_above": {"cast_shadows": False, "self_shadow": False, "shadow_outlines": False},
    "light_at_eye": {"cast_shadows": False, "self_shadow": False, "shadow_outlines": False},
    "light_at_eye_perspective": {"cast_shadows": False, "self_shadow": False, "falloff": True},
    "near_point_light": {"falloff": True, "cast_shadows": True},
    "far_point_light": {"falloff": False, "cast_shadows": True},
    "dominant_and_weak_light": {("extra_lights", 0): True, ("extra_lights", 1): False,
                                ("cast_shadows", 1): False, ("shadow_outlines", 1): False},
    "two_strong_lights": {("extra_lights", 0): True, ("extra_lights", 1): True},
    "tones_all_ones": {"surface_tones": False, "hidden_lines": True},
    "tones_mixed": {"surface_tones": True},
    "l_prism": {"self_shadow": True, "cast_shadows": False, "hidden_lines": True},
    "no_light_influence": {"tone": False, "surface_tones": True, "cast_shadows": False},
    "dense_box_on_plate": {"shadow_outlines": False, "cast_shadows": True},
    "box_on_plate_hidden": {"hidden_layer": True},
    "plate_alone_hidden": {"hidden_layer": False, "hidden_lines": False},
    "one_box_hidden": {"hidden_layer": True, "hidden_lines": False},
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_planner_decides_each_scene_as_the_rules_say(name):
    plan = plan_of(name)
    for key, want in EXPECTED[name].items():
        eff, light = key if isinstance(key, tuple) else (key, None)
        assert state(plan, eff, light) == want, (name, key, [d.reason for d in plan.decision(eff, light)])


def test_every_effect_of_the_table_has_one_row_per_light_and_a_one_sentence_reason():
    plan = plan_of("dominant_and_weak_light")
    for eff in EFFECTS:
        rows = plan.decision(eff.name)
        assert len(rows) == (2 if eff.per_light else 1)
        for d in rows:
            assert d.reason and "\n" not in d.reason and d.cost_s >= 0


def test_a_dropped_light_is_noted():
    plan = plan_of("dominant_and_weak_light")
    assert plan.dropped_lights == [1]
    assert any(n.startswith("light 1 dropped") for n in plan.notes)


def test_force_and_skip_override_per_effect_and_per_light():
    plan = plan_of("dominant_and_weak_light", force=("extra_lights:1",), skip=("cast_shadows",))
    assert state(plan, "extra_lights", 1) and plan.decision("extra_lights", 1)[0].override == "force"
    assert not state(plan, "cast_shadows", 0) and "--skip" in plan.decision("cast_shadows", 0)[0].reason
    assert plan.dropped_lights == []


def test_bad_overrides_are_one_line_input_errors():
    for kw, text in [({"force": ("bogus",)}, "unknown effect"), ({"skip": ("tone:1",)}, "not a per-light"),
                     ({"force": ("falloff:7",)}, "no light 7"), ({"force": ("tone",), "skip": ("tone",)}, "both"),
                     ({"skip": ("extra_lights",)}, "every light")]:
        with pytest.raises(InputError, match=text):
            plan_of("one_box", **kw)


def test_force_of_an_effect_the_method_does_not_draw_is_reported_not_applied():
    plan = plan_of("one_box", force=("falloff",))
    assert not state(plan, "falloff", 0)
    assert any("--force falloff has no effect" in n for n in plan.notes)


def test_json_form_is_the_documented_schema():
    plan = plan_of("near_point_light")
    d = json.loads(json.dumps(plan.to_json()))
    assert set(d) == {"effects", "method", "method_reason", "method_cost_s", "notes"}
    assert {e["name"] for e in d["effects"]} == set(EFFECT_NAMES)
    for e in d["effects"]:
        assert set(e) == {"name", "light", "enabled", "reason", "cost_s"}
        assert (e["light"] is None) == (not BY_NAME[e["name"]].per_light)
    assert d["method"] == "points"


def test_summary_lines_list_every_decision():
    plan = plan_of("box_on_plate")
    lines = plan.summary_lines()
    assert lines[0].startswith("method: points")
    assert len([ln for ln in lines if ln.strip().startswith(("on ", "off "))]) == len(plan.decisions)


def test_auto_method_picks_an_installed_shading_method_by_the_cost_model():
    plan = plan_of("box_on_plate", method="auto")
    candidates = [m for m in ("points", "cutting-planes") if m in METHODS]
    if candidates:
        assert plan.method == min(candidates, key=plan.method_costs.get)
    else:
        assert plan.method == "wireframe"


def test_render_computes_applies_and_returns_the_plan():
    """The engine's default method is "auto", as in the CLI and the GUI: the planner's choice is drawn."""
    cam, lights = Camera.orthographic((1, -2, 1.5)), [Light(direction=(0.3, -0.5, 1))]
    r = render(P.box(), cam, lights, RenderSettings())
    assert r.plan is not None and r.plan.method in ("points", "cutting-planes")
    assert r.settings.method == r.drawing.meta["method"] == r.plan.method
    assert "plan" in r.timings
    forced = render(P.box(), cam, lights, RenderSettings(method="wireframe"))
    assert forced.plan.method == forced.settings.method == "wireframe"


def test_a_rotated_scene_gets_the_same_plan():
    """Invariance: rotating the scene, camera and light together changes no decision."""
    s = SCENES["box_on_plate"]
    R = np.array([[0.36, 0.48, -0.8], [-0.8, 0.6, 0.0], [0.48, 0.64, 0.6]])
    v = s.scene.vertices @ R.T
    faces = [s.scene.face_loops(f) for f in range(s.scene.n_faces)]
    from AppelWorkbench.engine.scene import Scene
    rs = Scene.from_polygons(v, faces, s.scene.face_object, s.scene.face_patch, s.scene.objects)
    cam = Camera.orthographic(R @ np.array(s.camera.view_dir), up=R @ np.array([0, 0, 1.0]))
    lights = [Light(direction=R @ np.array(s.lights[0].direction))]
    a = plan_effects(s.scene, s.camera, s.lights, s.settings)
    b = plan_effects(rs, cam, lights, s.settings)
    assert [(d.name, d.light, d.enabled) for d in a.decisions] == [(d.name, d.light, d.enabled) for d in b.decisions]


# ---- the proofs: render with the planner against forced / skipped effects -------------------------
needs_points = pytest.mark.skipif("points" not in METHODS, reason="the points method has not landed yet")
# The proofs run on both shading methods where installed (two ways to the same answer).
PROOF_METHODS = [m for m in ("points", "cutting-planes", "lines") if m in METHODS] or ["points"]
_RENDERS = {}


def render_scene(name, force=(), skip=(), method="points"):
    key = (name, tuple(force), tuple(skip), method)
    if key not in _RENDERS:
        s = SCENES[name]
        st = s.with_settings(force=tuple(force), skip=tuple(skip), method=method).settings
        _RENDERS[key] = render(s.scene, s.camera, s.lights, st)
    return _RENDERS[key]


def _canon(seg):
    seg = np.asarray(seg, float).reshape(-1, 4)
    swap = (seg[:, 0] > seg[:, 2]) | ((seg[:, 0] == seg[:, 2]) & (seg[:, 1] > seg[:, 3]))
    seg = np.where(swap[:, None], seg[:, [2, 3, 0, 1]], seg)
    key = np.round(seg, 9)  # order by rounded ends: two computations of one line differ in the last bit
    return seg[np.lexsort(key.T[::-1])]


def drawing_difference(a, b, ignore_layers=(), compare_clip=True):
    """(largest symbol-size difference relative to Hs, list of layers whose lines differ)."""
    sa, sb = a.sites, b.sites
    ha = np.zeros(0) if sa is None else np.where(np.asarray(sa["face"]) >= 0, sa["h"], 0.0)
    hb = np.zeros(0) if sb is None else np.where(np.asarray(sb["face"]) >= 0, sb["h"], 0.0)
    if len(ha) == 0 and len(hb) == 0:
        dh = 0.0
    elif len(ha) != len(hb) or (len(ha) and not np.array_equal(sa["xy"], sb["xy"])):
        dh = float(max(np.max(ha, initial=0.0), np.max(hb, initial=0.0)))   # one side has no symbols
    else:
        dh = float(np.max(np.abs(ha - hb), initial=0.0))
        ca, cb = sa.get("clip"), sb.get("clip")
        if not compare_clip:
            pass
        elif (ca is None) != (cb is None) or (ca is not None and not np.allclose(ca, cb, rtol=0, atol=1e-9)):
            dh = max(dh, 1.0)   # the symbols are clipped differently (cutting planes)
    layers = []
    for name in sorted(set(a.lines) | set(b.lines)):
        if name in ignore_layers:
            continue
        la = _canon(a.lines.get(name, np.zeros((0, 4))))
        lb = _canon(b.lines.get(name, np.zeros((0, 4))))
        if la.shape != lb.shape or not np.allclose(la, lb, rtol=0, atol=1e-9):
            layers.append(name)
    return dh, layers


def _skips():
    """(method, scene, effect, light) of every skip the planner makes that the method would draw."""
    out = []
    for method in PROOF_METHODS:
        for name in sorted(SCENES):
            plan = plan_of(name, method=method)
            for d in plan.decisions:
                if not d.enabled and BY_NAME[d.name].need(plan.facts, d.light).applicable:
                    out.append((method, name, d.name, d.light))
    return out


SKIPS = _skips()


@needs_points
@pytest.mark.parametrize("method,name,effect,light", SKIPS, ids=[f"{n}-{e}-{l}-{m}" for m, n, e, l in SKIPS])
def test_forcing_a_skipped_effect_on_gives_the_same_drawing(method, name, effect, light):
    base = render_scene(name, method=method)
    who = effect if light is None else f"{effect}:{light}"
    forced = render_scene(name, force=(who,), method=method)
    assert forced.plan.enabled(effect, light)
    kind = BY_NAME[effect].skip_kind
    step = base.plan.facts.tone_step
    if kind == "exact":
        dh, layers = drawing_difference(base, forced)
        assert dh <= 1e-9 and layers == [], (dh, layers)
    elif kind == "bound":
        # Cutting planes clip symbol arms at every interval end; a dropped light's shadow edges are no
        # longer interval ends, so only the sizes are bounded there (docs/effects.md). A light forced
        # on also brings its own shadow outlines (drawn once engine/shadows.py landed).
        ignore = ("shadow_outline",) if effect == "extra_lights" else ()
        dh, layers = drawing_difference(base, forced, compare_clip=effect != "extra_lights", ignore_layers=ignore)
        bound = 0.5 * step if effect == "falloff" else step
        assert dh < bound and layers == [], (dh, bound, layers)
    else:   # judgement: shadow outlines dispensed at dense spacing; only their layer may differ
        dh, layers = drawing_difference(base, forced, ignore_layers=("shadow_outline",))
        assert dh <= 1e-9 and layers == [], (dh, layers)


# The scene where the planner keeps each effect, and skipping it must change the drawing.
KEEPS = [
    ("hidden_lines", None, "tones_all_ones"),
    ("tone", None, "one_box"),
    ("cast_shadows", 0, "box_on_plate"),
    ("cast_shadows", 0, "two_boxes_along"),
    ("self_shadow", 0, "l_prism"),
    ("shadow_outlines", 0, "box_on_plate"),
    ("falloff", 0, "near_point_light"),
    ("surface_tones", None, "tones_mixed"),
    ("extra_lights", 1, "two_strong_lights"),
    ("hidden_layer", None, "box_on_plate_hidden"),
    ("hidden_layer", None, "one_box_hidden"),
]


# What the "lines" method draws of the table (it is hidden-line removal itself, and has no tone).
LINES_EFFECTS = ("shadow_outlines", "hidden_layer", "extra_lights")


def _method_draws(effect):
    """Layers that need a helper module which may not have landed yet."""
    import importlib.util
    if effect == "shadow_outlines":
        return importlib.util.find_spec("AppelWorkbench.engine.shadows") is not None
    return True


@needs_points
@pytest.mark.parametrize("method", PROOF_METHODS)
@pytest.mark.parametrize("effect,light,name", KEEPS, ids=[f"{n}-{e}" for e, _, n in KEEPS])
def test_skipping_a_kept_effect_changes_the_drawing(effect, light, name, method):
    if not _method_draws(effect):
        pytest.skip(f"the module that draws {effect} has not landed yet")
    if method == "lines" and effect not in LINES_EFFECTS:
        pytest.skip(f"the lines method draws no {effect} (not applicable)")
    base = render_scene(name, method=method)
    assert base.plan.enabled(effect, light), base.plan.decision(effect, light)
    who = effect if light is None else f"{effect}:{light}"
    skipped = render_scene(name, skip=(who,), method=method)
    dh, layers = drawing_difference(base, skipped)
    assert dh > 1e-6 or layers, f"skipping {who} on {name} left the drawing unchanged"
