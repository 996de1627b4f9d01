"""The pipeline in one function: scene + camera + lights + settings -> plan -> method -> Drawing.

Each method (wireframe, lines, points, cutting-planes, light-rays) is one module with a `run(ctx)`
that fills picture-frame lines and symbol sites; this file places them on the page.
"""

from __future__ import annotations

import importlib
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .drawing import LAYER_OUTLINE, LAYER_TONE, Drawing, PageTransform, fit_transform, segments_to_layer
from .errors import InputError
from .halftone import SYMBOLS, symbol_polylines
from .optimize import Strokes, join_touching
from .scene import Camera, Light, Scene
from .tone import ToneSettings

# Method name -> module (relative to engine) holding run(ctx). Each issue adds its row.
METHODS = {
    "wireframe": ".wireframe",
    "points": ".points",
    "light-rays": ".lightrays",
    "cutting-planes": ".sections",
    "lines": ".visibility",
}


@dataclass(frozen=True)
class RenderSettings:
    method: str = "auto"                # the planner picks (engine/plan.py), as in the CLI and GUI
    spacing_mm: float = 2.0             # symbol spacing on the page
    scale: float | None = None          # page mm per model mm; None fits fit_to_mm
    fit_to_mm: tuple = (277.0, 190.0)   # area to fit when scale is None (A4 landscape less a margin)
    margin_mm: float = 5.0
    symbol: str = "plus"
    max_symbol: float = 0.9             # Hs as a fraction of the spacing
    tone: ToneSettings = ToneSettings()
    hidden_lines: bool = False          # draw the hidden-line layers
    tangent_edges: bool = False         # draw tangent edges (fillet meets plane)
    shadow_outlines: str | None = "exact"   # "exact", "segments" or None
    segment_length: float = 0.005       # Appel's outline segment, model units
    depth_tolerance: float | None = None  # hidden lines: how much nearer a surface must be to hide (mm)
    light_rays: int = 1000              # rays of the random light-ray experiment
    threads: int = 2
    force: tuple = ()
    skip: tuple = ()
    seed: int = 1968

    def validated(self):
        if self.method != "auto" and self.method not in METHODS:
            raise InputError(f"unknown method {self.method!r}; use one of: {', '.join(sorted(METHODS))}")
        if not (np.isfinite(self.spacing_mm) and self.spacing_mm > 0):
            raise InputError("--spacing must be a positive number of millimetres")
        if self.scale is not None and not (np.isfinite(self.scale) and self.scale > 0):
            raise InputError("--scale must be a positive number (page mm per model mm)")
        if self.symbol not in SYMBOLS:
            raise InputError(f"unknown symbol {self.symbol!r}; use one of: {', '.join(SYMBOLS)}")
        return self


@dataclass
class RenderContext:
    """What a method gets and fills. Lines are picture-frame segments (M,4) in model mm per layer."""

    scene: Scene
    camera: Camera
    lights: list
    settings: RenderSettings
    pic_min: np.ndarray
    pic_max: np.ndarray
    spacing_model: float
    transform: PageTransform
    lines: dict = field(default_factory=dict)
    line_attrs: dict = field(default_factory=dict)   # layer -> dict of per-segment arrays (edge id, qi)
    sites: dict | None = None   # xy (S,2), h (S,), face (S,), lit (S,L) bool, optional clip (S,2)
    timings: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    plan: object = None

    def timed(self, name):
        return _Timer(self.timings, name)

    def effect_on(self, name, light=None):
        """True unless the effect plan (engine/plan.py) skips this effect (for this light index).

        Names: hidden_lines, tone, cast_shadows, self_shadow, shadow_outlines, falloff,
        surface_tones, extra_lights, hidden_layer (docs/effects.md).
        """
        return True if self.plan is None else bool(self.plan.enabled(name, light))


class _Timer:
    def __init__(self, store, name):
        self.store, self.name = store, name

    def __enter__(self):
        self.t0 = time.perf_counter()
        return self

    def __exit__(self, *exc):
        self.store[self.name] = self.store.get(self.name, 0.0) + time.perf_counter() - self.t0


@dataclass
class RenderResult:
    scene: Scene
    camera: Camera
    lights: list
    settings: RenderSettings
    lines: dict
    line_attrs: dict
    sites: dict | None
    spacing_model: float
    transform: PageTransform
    drawing: Drawing
    timings: dict
    notes: list
    plan: object = None
    intervals: object = None   # exact row intervals of the cutting-plane method (engine/sections.RowIntervals)

    def lines_json(self):
        hidden = [self.lines[k] for k in self.lines if k.startswith("hidden")]
        return {
            "frame": self.camera.frame_json(),
            "visible": _seglist(self.lines.get(LAYER_OUTLINE)),
            "hidden": _seglist(np.concatenate(hidden) if hidden else None),
            "shadow_outlines": _seglist(self.lines.get("shadow_outline")),
            "timings_s": {k: round(v, 6) for k, v in self.timings.items()},
        }

    def symbols_json(self):
        out = {"spacing_model_mm": self.spacing_model, "frame": self.camera.frame_json(), "sites": []}
        s = self.sites
        if s is not None:
            lit = np.asarray(s["lit"], bool).reshape(len(s["h"]), -1)
            out["sites"] = [[float(x), float(y), float(h), int(f), [bool(v) for v in l]]
                            for (x, y), h, f, l in zip(s["xy"], s["h"], s["face"], lit)]
        return out


def _seglist(a):
    if a is None or len(a) == 0:
        return []
    return np.asarray(a, float).reshape(-1, 4).tolist()


def picture_range(scene: Scene, camera: Camera):
    """Range of the projected vertices (Appel's step 1). With part of the model at or behind a
    perspective eye, the range of what lies inside its field of view (nearclip.field_of_view_range)."""
    used = np.unique(scene.loop_verts) if len(scene.loop_verts) else np.zeros(0, int)
    if len(used) == 0:
        raise InputError("the scene is empty: no faces to draw; select or export some solids")
    from . import nearclip   # late import: nearclip uses this function for its frustum
    near = nearclip.near_depth(scene, camera)
    if near is not None:
        return nearclip.field_of_view_range(scene, camera, near)
    p = camera.project(scene.vertices[used])
    p = p[np.all(np.isfinite(p), axis=1)]
    if len(p) == 0:
        raise InputError("every vertex is behind the eye; move --eye so the model is in front of it")
    return p.min(axis=0), p.max(axis=0)


def render(scene: Scene, camera: Camera, lights=(), settings: RenderSettings = RenderSettings(), plan=None):
    """Render a scene: the one readable pipeline (scene -> plan -> core -> drawing)."""
    settings = settings.validated()
    lights = list(lights)
    for L in lights:
        if not isinstance(L, Light):
            raise InputError("lights must be Light objects")
    t0 = time.perf_counter()
    if plan is None:
        # Simulate only the effects the scene calls for (engine/plan.py, docs/effects.md).
        from .plan import plan_effects
        plan = plan_effects(scene, camera, lights, settings)
    if settings.method == "auto":
        settings = replace(settings, method=plan.method)
    pic_min, pic_max = picture_range(scene, camera)
    transform, w, h = fit_transform(pic_min, pic_max, settings.scale, settings.margin_mm, settings.fit_to_mm)
    ctx = RenderContext(scene, camera, lights, settings, pic_min, pic_max,
                        spacing_model=settings.spacing_mm / transform.scale, transform=transform, plan=plan)
    ctx.timings["plan"] = getattr(plan, "time_s", 0.0)
    ctx.notes.extend(getattr(plan, "notes", ()))
    module = importlib.import_module(METHODS[settings.method], __package__)
    with ctx.timed("method_total"):
        module.run(ctx)
    with ctx.timed("drawing"):
        drawing = build_drawing(ctx, w, h)
    ctx.timings["total"] = time.perf_counter() - t0
    return RenderResult(scene, camera, lights, settings, ctx.lines, ctx.line_attrs, ctx.sites, ctx.spacing_model,
                        transform, drawing, ctx.timings, ctx.notes, ctx.plan, getattr(ctx, "intervals", None))


def build_drawing(ctx: RenderContext, width_mm, height_mm):
    """Place picture-frame lines and symbol sites on the page (symbols first, lines over them)."""
    st = ctx.settings
    d = Drawing(width_mm, height_mm, meta={"method": st.method, "scale": ctx.transform.scale,
                                           "spacing_mm": st.spacing_mm})
    tr = ctx.transform
    if ctx.sites is not None and len(ctx.sites["h"]):
        xy = tr.apply(ctx.sites["xy"])
        size = np.asarray(ctx.sites["h"], float) * st.max_symbol * st.spacing_mm
        face = np.asarray(ctx.sites["face"])
        clip = ctx.sites.get("clip")
        layer_of = ctx.sites.get("layer")
        ok = (face >= 0) & (size > 0)
        if clip is not None:
            c = np.asarray(clip, float).reshape(-1, 2)
            clip = c * tr.scale + tr.offset[0]   # picture x -> page x
        names = np.full(len(size), LAYER_TONE, dtype=object) if layer_of is None else np.asarray(layer_of, dtype=object)
        for name in dict.fromkeys(names[ok]):
            sel = ok & (names == name)
            polys = symbol_polylines(xy[sel], size[sel], st.symbol, None if clip is None else clip[sel])
            d.layer(name).polylines.extend(list(polys))
    for name, seg in ctx.lines.items():
        if seg is not None and len(seg):
            layer = d.layer(name)
            segments_to_layer(layer, tr.apply_segments(seg))
            # Lines as chains through their vertices, not a polyline per segment: a dash pattern restarts
            # at each polyline (a hidden circle of 2 mm segments drawn piece by piece read as solid), and
            # an SVG of connected paths is what an editor (Inkscape, TechDraw) expects.
            layer.polylines = join_touching(Strokes.from_polylines(layer.polylines), straight=True)[0].polylines()
    return d


def with_method(settings: RenderSettings, method: str) -> RenderSettings:
    return replace(settings, method=method)
