"""The table of effects: one row per effect a method may simulate, with its test and its cost.

Each row: name, per light or not, how a skip is justified ("exact": the drawing is the same; "bound":
every symbol changes by less than the stated tone step; "judgement": the paper's own rule, the
drawing loses what the row draws), a test `need(facts, light) -> Verdict` and a cost estimate
`cost(facts, light) -> seconds`. The planner (engine/plan.py), the CLI (`appel plan`), the task
panel and docs/effects.md list this same table: adding an effect is adding a row.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .facts import FUSION_SPACING_MM, LEGIBLE_SPACINGS, SHADING_METHODS, SceneFacts

# ---- the cost model (seconds per unit of work), stated until measured -----------------------------
# Calibrated from bench/bench_plan.py (bench/results/plan.json: the stage timings of the all-on
# renders, wall time on the shared 2-core machine, 2026-12-12 18:15 UTC, after the array-based drawing).
COST = {
    "eye_ray_s": 1.3e-6,          # points: one roster spot's eye ray, hit point and bookkeeping
    "shadow_ray_s": 1.4e-6,       # one shadow ray toward one light, with the lit-side test
    "shade_spot_s": 3.0e-7,       # tone laws per spot and light (numpy, eq. 1-5)
    "tone_spot_s": 2.0e-8,        # eq. 6 per spot
    "falloff_spot_s": 3.0e-8,     # (D_ref/D)^2 per spot and point light
    "symbol_s": 1.4e-6,           # one symbol placed on the page (Python)
    "clipped_symbol_s": 1.0e-6,   # one clipped symbol (cutting planes)
    "outline_sample_s": 2.0e-6,   # one eye ray along a drawn edge (outline by eye rays)
    "edge_qi_s": 2.0e-5,          # hidden-line removal per drawn edge (QI)
    "outline_edge_s": 3.0e-5,     # shadow outline per drawn edge and light
    "hidden_seg_s": 2.0e-6,       # one hidden segment placed on a layer
    "plane_face_s": 5.0e-7,       # cutting planes: one row plane against one face
    "interval_spot_s": 5.0e-7,    # cutting planes: one roster spot from the row's intervals
}


@dataclass(frozen=True)
class Verdict:
    """Whether the scene needs the effect, and why in one sentence. `applicable` False means the
    method or the settings do not draw it at all (then --force cannot turn it on)."""

    needed: bool
    reason: str
    applicable: bool = True


@dataclass(frozen=True)
class Effect:
    name: str
    per_light: bool
    skip_kind: str                                   # "exact", "bound" or "judgement"
    summary: str
    need: Callable[[SceneFacts, int | None], Verdict]
    cost: Callable[[SceneFacts, int | None], float]


def _na_no_tone(f: SceneFacts):
    return Verdict(False, f"the {f.method} method draws no tone", applicable=False)


def _light(i):
    return f"light {i}"


def _no_symbols(f: SceneFacts):
    return Verdict(False, "eq. 6 gives no symbol anywhere (see tone), so nothing it changes is drawn")


def _dropped(f: SceneFacts, i):
    return Verdict(False, f"{_light(i)} is dropped (see extra_lights)", applicable=False)


# ---- the tests: does this scene need the effect? --------------------------------------------------
def need_hidden_lines(f: SceneFacts, _):
    if f.line_only:
        return Verdict(False, f"the {f.method} method draws every edge (Appel's Fig. 1)", applicable=False)
    if f.method == "lines":
        return Verdict(True, "the lines method is hidden-line removal itself (quantitative invisibility)")
    if f.self_hiders:
        return Verdict(True, f"{f.name(f.self_hiders[0])} is not convex, so it can hide its own edges")
    if f.eye_pairs is None or f.eye_pairs:
        if f.eye_pairs:
            a, b = f.eye_pairs[0]
            return Verdict(True, f"{f.name(a)} and {f.name(b)} overlap as seen from the eye")
        return Verdict(True, "some object is behind the eye's horizon")
    if f.eye_grazed:
        return Verdict(True, f"face {f.eye_grazed[0]} is seen edge-on, so back-face culling has no sound sign")
    what = (f"{f.name(0)} is a single convex solid" if len(f.scene.objects) == 1
            else "no two objects overlap as seen from the eye and each is convex or flat")
    return Verdict(False, f"{what}: back-face culling is exact")


def need_tone(f: SceneFacts, _):
    if not f.draws_tone:
        return _na_no_tone(f)
    if f.all_symbols_zero:
        ts = f.settings.tone
        return Verdict(False, f"eq. 6 with FLIGHT={ts.flight:g}, FTONE={ts.ftone:g} and these tones gives "
                              "no symbol anywhere")
    return Verdict(True, "the visible faces are shaded by eq. 1 (symbol size from the light)")


def _shadow_verdict(f: SceneFacts, i):
    """The reasons shared by both shadow effects to skip light i, or None when the scene decides."""
    if f.light_off(i):
        return _dropped(f, i)
    if not f.draws_tone:
        return _na_no_tone(f)
    if f.all_symbols_zero:
        return _no_symbols(f)
    if f.light_at_eye(i):
        return Verdict(False, f"{_light(i)} is at the eye (Wylie et al.): every spot the eye sees sees the light")
    return None


def need_cast_shadows(f: SceneFacts, i):
    early = _shadow_verdict(f, i)
    if early is not None:
        return early
    if len(f.scene.objects) < 2:
        return Verdict(False, "one object: there is no other object to cast a shadow on it")
    pairs = f.light_pairs(i)
    if pairs is None:
        return Verdict(True, f"some object is behind {_light(i)}'s horizon, so any may shadow another")
    if pairs:
        a, b = pairs[0]
        return Verdict(True, f"{f.name(a)} and {f.name(b)} overlap as seen from {_light(i)}, "
                             "so one may shadow the other")
    return Verdict(False, f"no two objects overlap as seen from {_light(i)} (all in front of its horizon), "
                          "so none can shadow another")


def need_self_shadow(f: SceneFacts, i):
    early = _shadow_verdict(f, i)
    if early is not None:
        return early
    if f.self_hiders:
        return Verdict(True, f"{f.name(f.self_hiders[0])} is not convex, so it may shadow itself")
    g = f.light_grazed(i)
    if g:
        return Verdict(True, f"{_light(i)} grazes face {g[0]}, so the facing test has no sound sign there")
    return Verdict(False, f"every object is a convex solid or a flat sheet, so a face turned to {_light(i)} "
                          "cannot be shadowed by its own object")


def need_shadow_outlines(f: SceneFacts, i):
    if f.light_off(i):
        return _dropped(f, i)
    if f.line_only:
        return Verdict(False, f"the {f.method} method draws no shadows", applicable=False)
    if f.settings.shadow_outlines is None:
        return Verdict(False, "not requested (shadow outlines set to none)", applicable=False)
    if f.shadow_free(i):
        return Verdict(False, f"no shadow from {_light(i)} can fall on a visible face, so there is no outline")
    # Appel: "if symbol density could be large outlining the shadows could be dispensed with".
    # Every object may cast (the planner looks for one overlap only): the smallest decides.
    smallest = min((f.object_page_size(o) for o in range(len(f.scene.objects))), default=float("inf"))
    sp = f.settings.spacing_mm
    if sp <= FUSION_SPACING_MM and smallest >= LEGIBLE_SPACINGS * sp:
        return Verdict(False, f"spacing {sp:g} mm is dense (>= 70 symbols per inch) and every caster spans "
                              f">= {LEGIBLE_SPACINGS:g} spacings, so tone alone shows the shadows (Appel)")
    return Verdict(True, f"spacing {sp:g} mm is coarse (rule: dense means <= {FUSION_SPACING_MM:.3f} mm and "
                         f"casters >= {LEGIBLE_SPACINGS:g} spacings; smallest caster {smallest:.3g} mm), "
                         "so shadows are outlined")


def need_falloff(f: SceneFacts, i):
    if f.light_off(i):
        return _dropped(f, i)
    if not f.lights[i].is_point:
        return Verdict(False, f"{_light(i)} is a distant light: no 1/D^2", applicable=False)
    if not f.draws_tone:
        return _na_no_tone(f)
    if f.all_symbols_zero:
        return _no_symbols(f)
    d_min, d_max, d_ref, dev = f.falloff_range(i)
    bound = f.falloff_bounds[i]
    half = 0.5 * f.tone_step
    if bound < half:
        return Verdict(False, f"{_light(i)} is far: 1/D^2 varies by {100 * dev:.2g}% across the scene, changing "
                              f"symbols by <= {bound:.2g} Hs, below half a tone step ({half:.2g}); "
                              "treated as a direction")
    return Verdict(True, f"{_light(i)} is near: 1/D^2 varies by {100 * min(dev, 1e4):.3g}% across the scene "
                         f"(symbols by up to {min(bound, 1.0):.2g} Hs, half a tone step is {half:.2g})")


def need_surface_tones(f: SceneFacts, _):
    if not f.draws_tone:
        return _na_no_tone(f)
    ts = f.settings.tone
    if ts.flight == 1.0 and ts.ftone == 0.0 and bool((f.tones == 1.0).all()):
        return Verdict(False, "every tone is 1 with FLIGHT=1 and FTONE=0, so eq. 6 is the identity")
    return Verdict(True, f"tones and FLIGHT={ts.flight:g}, FTONE={ts.ftone:g} change the symbols (eq. 6)")


def need_extra_lights(f: SceneFacts, i):
    if f.line_only:
        return Verdict(False, f"the {f.method} method uses no light", applicable=False)
    if f.draws_tone and f.all_symbols_zero and not f.lights_draw_lines:
        return _no_symbols(f)
    s = f.shares[i]
    if i in f.dropped_lights:
        return Verdict(False, f"{_light(i)} carries {100 * s:.2g}% of the light, below one tone step "
                              f"({100 * f.tone_step:.2g}%); dropped (eq. 3-4 over the others)")
    if len(f.lights) == 1:
        return Verdict(True, f"{_light(i)} is the only light (eq. 1)")
    return Verdict(True, f"{_light(i)} carries {100 * s:.3g}% of the light (eq. 2-5)")


def need_hidden_layer(f: SceneFacts, _):
    if f.line_only:
        return Verdict(False, f"the {f.method} method draws no hidden-line layer", applicable=False)
    if not f.settings.hidden_lines:
        return Verdict(False, "not requested (hidden lines are drawn only when asked)", applicable=False)
    if f.nothing_hidden_from_eye:
        return Verdict(False, "every object is a flat sheet and none overlaps another as seen from the eye, "
                              "so no line is hidden")
    return Verdict(True, "requested: hidden lines drawn dashed (QI 1) and finer (QI >= 2)")


# ---- the cost estimates (seconds) -----------------------------------------------------------------
def _lit_spots(f, i):
    return f.n_hit * (1.0 if i is None else 0.5)


def cost_hidden_lines(f, _):
    # The outline by eye rays along every drawn edge (the QI pass, when present, is cheaper).
    return max(f.n_outline_samples * COST["outline_sample_s"], f.n_drawn_edges * COST["edge_qi_s"])


def cost_tone(f, _):
    if f.method == "cutting-planes":
        return method_cost(f, "cutting-planes")
    return f.n_roster * COST["eye_ray_s"] + f.n_hit * COST["symbol_s"]


def cost_shadow_rays(f, i):
    return _lit_spots(f, i) * COST["shadow_ray_s"]


def cost_shadow_outlines(f, i):
    return f.n_drawn_edges * COST["outline_edge_s"]


def cost_falloff(f, i):
    return f.n_hit * COST["falloff_spot_s"] if f.lights[i].is_point else 0.0


def cost_surface_tones(f, _):
    return f.n_hit * COST["tone_spot_s"]


def cost_extra_light(f, i):
    return f.n_hit * COST["shade_spot_s"] + cost_shadow_rays(f, i)


def cost_hidden_layer(f, _):
    return 0.5 * f.n_drawn_edges * COST["hidden_seg_s"]


EFFECTS = (
    Effect("hidden_lines", False, "exact", "hidden-line removal of the outline (QI, Appel 1967)",
           need_hidden_lines, cost_hidden_lines),
    Effect("tone", False, "exact", "symbols sized by darkness (eq. 1a/1b)", need_tone, cost_tone),
    Effect("cast_shadows", True, "exact", "shadows one object casts on another (step 4)",
           need_cast_shadows, cost_shadow_rays),
    Effect("self_shadow", True, "exact", "shadows an object casts on itself (step 4)",
           need_self_shadow, cost_shadow_rays),
    Effect("shadow_outlines", True, "judgement", "outlines of cast shadows (Fig. 7)",
           need_shadow_outlines, cost_shadow_outlines),
    Effect("falloff", True, "bound", "distance falloff of a point light (I = S cos L / D^2)",
           need_falloff, cost_falloff),
    Effect("surface_tones", False, "exact", "surface tones (eq. 6)", need_surface_tones, cost_surface_tones),
    Effect("extra_lights", True, "bound", "a light's share in the sums of eq. 2-5",
           need_extra_lights, cost_extra_light),
    Effect("hidden_layer", False, "exact", "the dashed hidden-line layers (QI 1, QI >= 2)",
           need_hidden_layer, cost_hidden_layer),
)
EFFECT_NAMES = tuple(e.name for e in EFFECTS)
BY_NAME = {e.name: e for e in EFFECTS}


# ---- the method choice: points or cutting planes, by the cost model --------------------------------
def method_cost(f: SceneFacts, method):
    """Estimated time of a shading method with every effect on (seconds), drawing included."""
    L = max(len(f.lights), 1)
    outline = cost_hidden_lines(f, None)
    if method == "points":
        return (f.n_roster * COST["eye_ray_s"] + f.n_hit * L * (COST["shadow_ray_s"] + COST["shade_spot_s"])
                + f.n_hit * COST["symbol_s"] + outline)
    if method == "cutting-planes":
        rows = (f.pic_max[1] - f.pic_min[1]) / f.spacing_model + 1
        return (rows * f.scene.n_faces * COST["plane_face_s"] * (1 + 0.5 * (L - 1))
                + f.n_roster * COST["interval_spot_s"] + f.n_hit * L * COST["shade_spot_s"]
                + f.n_hit * COST["clipped_symbol_s"] + outline)
    return 0.0


METHOD_CANDIDATES = SHADING_METHODS
