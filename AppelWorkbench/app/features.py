"""ShadedView: the parametric document object (FeaturePython) that renders its sources onto a TechDraw page.

Every setting is a property, so the drawing is saved with the .FCStd and recomputes headless. The
object owns its page views: each owned DrawViewSymbol (and optional DrawViewPart) carries a dynamic
link `AppelShadedView` back to it, so views recompute after it and no link cycle arises
(page -> view -> ShadedView -> sources). Do not move this module or rename the class: saved files
name them.
"""

from __future__ import annotations

import contextlib

import FreeCAD

from ..engine.errors import AppelError, CoreMissingError, InputError
from ..engine import presets
from ..engine.halftone import SYMBOLS
from ..engine.scene import Camera, Light
from . import techdraw
from .page_views import (add_part_view, own_view, owned_views, page_of, page_point, remove_shaded_view,  # noqa: F401
                         symbol_view, update_owned_views)

SCHEMA = 3          # bump when properties change; setup() migrates older objects on restore
ACCURACY = list(presets.NAMES)   # the accuracy study's presets, the same as the CLI's --preset
SHADOW_OUTLINES = ["exact", "segments", "none"]
PART_VIEW = ["none", "under"]
LIGHT_KINDS = ("distant", "point")
RESULT_PROPS = ("Status", "Notes", "RenderScale", "PictureOffset", "DrawingSize", "SymbolCount", "Timings")


def _methods():
    from ..engine.render import METHODS
    return sorted(METHODS)


def _default_method(methods):
    for m in ("cutting-planes", "points", "lines", "wireframe"):   # as the demo: best first
        if m in methods:
            return m
    return methods[0]


# (name, type, group, tooltip, default) in the order the property editor shows them.
PROPERTIES = [
    ("Sources", "App::PropertyLinkList", "Scene", "Solids and sheets to draw", None),
    ("Tones", "App::PropertyFloatList", "Scene", "Surface tone TONE_k per source, in source order (Appel eq. 6); "
                                                 "missing entries are 1.0", None),
    ("Accuracy", "App::PropertyEnumeration", "Scene",
     "Accuracy preset (docs/accuracy.md): tessellation of curved faces; choosing one also sets Spacing and "
     "Method to the study's cheapest settings for it", ACCURACY),
    ("AlignWalls", "App::PropertyBool", "Scene", "Re-mesh cylinder walls along a coordinate axis so all rims on one "
     "circle match (clean top views, docs/hidden-lines.md); off: the mesher's walls as they are", True),
    ("ViewDirection", "App::PropertyVector", "Camera", "Direction from the target toward the eye", (1, -1, 1)),
    ("UpVector", "App::PropertyVector", "Camera", "Up direction of the picture", (0, 0, 1)),
    ("AutoTarget", "App::PropertyBool", "Camera", "Aim at the centre of the sources' bounding box", True),
    ("Target", "App::PropertyVector", "Camera", "Point the camera looks at (AutoTarget off)", (0, 0, 0)),
    ("Perspective", "App::PropertyBool", "Camera", "Perspective view from an eye at EyeDistance", False),
    ("EyeDistance", "App::PropertyLength", "Camera", "Eye distance from the target (perspective)", 1000.0),
    ("LightKinds", "App::PropertyStringList", "Lights", "Per light: distant or point", ["distant"]),
    ("LightVectors", "App::PropertyVectorList", "Lights",
     "Per light: direction toward a distant light, or the position of a point light", [(-0.4, -0.9, 1.4)]),
    ("LightIntensities", "App::PropertyFloatList", "Lights", "Per light: intensity S (Appel eq. 3)", [1.0]),
    ("Method", "App::PropertyEnumeration", "Shading", "Rendering method (engine.render.METHODS)", "methods"),
    ("Symbol", "App::PropertyEnumeration", "Shading", "Halftone symbol", list(SYMBOLS)),
    ("Spacing", "App::PropertyLength", "Shading", "Symbol spacing on the page", 2.0),
    ("MaxSymbol", "App::PropertyFloat", "Shading", "Largest symbol Hs as a fraction of the spacing", 0.9),
    ("ContrastH", "App::PropertyFloat", "Shading", "Contrast factor h (Appel eq. 1a)", 0.8),
    ("FLight", "App::PropertyFloat", "Shading", "FLIGHT: influence of light (Appel eq. 6)", 1.0),
    ("FTone", "App::PropertyFloat", "Shading", "FTONE: influence of surface tone (Appel eq. 6)", 0.0),
    ("HiddenLines", "App::PropertyBool", "Lines", "Draw hidden lines (dashed, by quantitative invisibility)", False),
    ("TangentEdges", "App::PropertyBool", "Lines", "Draw edges where faces meet tangentially", False),
    ("ShadowOutlines", "App::PropertyEnumeration", "Lines", "Outline cast shadows", SHADOW_OUTLINES),
    ("SegmentLength", "App::PropertyFloat", "Lines", "Appel's shadow-outline segment (model units)", 0.005),
    ("Scale", "App::PropertyFloat", "Page", "Page mm per model mm; 0 fits the sheet's drawing area", 0.0),
    ("PartView", "App::PropertyEnumeration", "Page",
     "Also a TechDraw part view of the same projection under the shaded view, for dimensions", PART_VIEW),
    ("Status", "App::PropertyString", "Result", "Last render: ok, or what to change", ""),
    ("Notes", "App::PropertyStringList", "Result", "Notes of the last render", []),
    ("RenderScale", "App::PropertyFloat", "Result", "Page mm per model mm of the last render", 0.0),
    ("PictureOffset", "App::PropertyVector", "Result", "pageFromPicture offset inside the drawing (mm)", (0, 0, 0)),
    ("DrawingSize", "App::PropertyVector", "Result", "Width and height of the drawing (page mm)", (0, 0, 0)),
    ("SymbolCount", "App::PropertyInteger", "Result", "Number of halftone symbol sites drawn", 0),
    ("Timings", "App::PropertyString", "Result", "Seconds per step of the last render", ""),
    ("SchemaVersion", "App::PropertyInteger", "Base", "Property schema of this object", 0),
]


class ShadedView:
    """Proxy of an App::FeaturePython named ShadedView."""

    def __init__(self, obj):
        obj.Proxy = self
        self.setup(obj)
        self.result = None
        self.pending = None   # a result rendered beforehand (GUI worker thread), used by the next execute

    # ---- properties: idempotent setup, re-run on restore so old files migrate -----------------------
    @contextlib.contextmanager
    def quietly(self):
        """Property changes inside are not a user's choice of preset (onChanged leaves Spacing/Method)."""
        self.quiet = True
        try:
            yield
        finally:
            self.quiet = False

    def setup(self, obj):
        with self.quietly():   # creating or migrating properties
            self._setup(obj)

    def _setup(self, obj):
        methods = _methods()
        have = set(obj.PropertiesList)
        for name, typ, group, tip, default in PROPERTIES:
            if name in have:
                continue
            obj.addProperty(typ, name, group, tip)
            if typ == "App::PropertyEnumeration":
                setattr(obj, name, methods if default == "methods" else default)
                if default == "methods":
                    obj.Method = _default_method(methods)
            elif default is not None:
                setattr(obj, name, _fc(default))
        # The method list grows as methods land: keep the enumeration current, keep the choice.
        current = obj.Method if obj.Method in methods else _default_method(methods)
        if list(obj.getEnumerationsOfProperty("Method")) != methods:
            obj.Method = methods
            obj.Method = current
        # Schema 1 offered three tessellation presets; keep the choice, offer all the study's presets.
        if list(obj.getEnumerationsOfProperty("Accuracy")) != ACCURACY:
            chosen = obj.Accuracy if obj.Accuracy in ACCURACY else "normal"
            obj.Accuracy = ACCURACY
            obj.Accuracy = chosen
        for name in RESULT_PROPS:
            obj.setEditorMode(name, 1)
        obj.setEditorMode("SchemaVersion", 2)
        if obj.SchemaVersion != SCHEMA:   # only a real migration touches the object
            obj.SchemaVersion = SCHEMA

    def onDocumentRestored(self, obj):
        self.result = self.pending = None
        self.setup(obj)
        if FreeCAD.GuiUp and obj.ViewObject is not None and obj.ViewObject.Proxy is None:
            from ..gui import viewproviders   # a file saved by freecadcmd gets its icon and panel
            viewproviders.ViewProviderShadedView(obj.ViewObject)

    def __getstate__(self):
        return None

    def __setstate__(self, state):
        self.result = self.pending = None
        self.quiet = False

    dumps, loads = __getstate__, __setstate__

    def onChanged(self, obj, prop):
        """PartView on/off adds or removes the owned part view; a new Accuracy preset sets Spacing and
        Method as the CLI's --preset does (never while a file is being restored or set up)."""
        if "Restoring" in obj.State or getattr(self, "quiet", False) or not hasattr(obj, "SchemaVersion"):
            return
        if prop == "Accuracy":
            apply_preset(obj)
            return
        if prop != "PartView":
            return
        parts = [v for v in owned_views(obj) if v.isDerivedFrom("TechDraw::DrawViewPart")]
        page = page_of(obj)
        if obj.PartView == "under" and not parts and page is not None:
            add_part_view(obj, page)
        elif obj.PartView == "none":
            for v in parts:
                if page is not None:
                    page.removeView(v)
                obj.Document.removeObject(v.Name)

    # ---- recompute ------------------------------------------------------------------------------------
    def execute(self, obj):
        try:
            result, self.pending = getattr(self, "pending", None) or render_view(obj), None
        except CoreMissingError:
            from .core_setup import missing_message
            obj.Status = missing_message()     # the exact command, never an import error
            FreeCAD.Console.PrintError(f"{obj.Label}: {obj.Status}\n")
            return
        except AppelError as e:
            obj.Status = str(e)
            FreeCAD.Console.PrintError(f"{obj.Label}: {e}\n")
            return
        # Keep the drawing and sites, not the ray engine cached on the scene (its BVH can be large,
        # and a core object alive at exit makes nanobind report leaks).
        result.scene.__dict__.pop("_ray_scene", None)
        self.result = result
        tr = result.transform
        obj.RenderScale = float(tr.scale)
        obj.PictureOffset = FreeCAD.Vector(float(tr.offset[0]), float(tr.offset[1]), 0)
        obj.DrawingSize = FreeCAD.Vector(result.drawing.width_mm, result.drawing.height_mm, 0)
        obj.SymbolCount = 0 if result.sites is None else int((result.sites["h"] > 0).sum())
        plan = result.plan.summary_lines() if result.plan is not None else []
        obj.Notes = [str(n) for n in result.notes] + [str(w) for w in result.scene.warnings[:20]] + plan
        obj.Timings = ", ".join(f"{k} {v:.3f}" for k, v in sorted(result.timings.items()))
        obj.Status = "ok"
        update_owned_views(obj, result)


def apply_preset(obj):
    """The study's spacing and method for obj.Accuracy (docs/accuracy.md); the user may edit them after."""
    p = presets.preset(obj.Accuracy)
    if abs(float(obj.Spacing.Value) - p["spacing_mm"]) > 1e-9:
        obj.Spacing = p["spacing_mm"]
    method = p.get("method")
    if method in obj.getEnumerationsOfProperty("Method") and obj.Method != method:
        obj.Method = method


def _fc(v):
    if isinstance(v, tuple) and len(v) == 3:
        return FreeCAD.Vector(*v)
    if isinstance(v, list) and v and isinstance(v[0], tuple):
        return [FreeCAD.Vector(*t) for t in v]
    return v


def _vec(v):
    return (float(v.x), float(v.y), float(v.z))


# ---- properties -> engine objects ---------------------------------------------------------------------
def lights_of(obj):
    kinds, vecs, ints = list(obj.LightKinds), list(obj.LightVectors), list(obj.LightIntensities)
    if not vecs:
        raise InputError("the view has no light; add one in LightVectors (a direction toward the light)")
    lights = []
    for i, v in enumerate(vecs):
        kind = kinds[i] if i < len(kinds) else "distant"
        if kind not in LIGHT_KINDS:
            raise InputError(f"light {i + 1}: kind {kind!r} is not one of: distant, point")
        s = float(ints[i]) if i < len(ints) else 1.0
        lights.append(Light(position=_vec(v), intensity=s) if kind == "point" else
                      Light(direction=_vec(v), intensity=s))
    return lights


def camera_of(obj, scene=None):
    target = _vec(obj.Target)
    if obj.AutoTarget and scene is not None:
        target = tuple(float(t) for t in scene.center())
    if obj.Perspective:
        d = float(obj.EyeDistance.Value)
        z = FreeCAD.Vector(obj.ViewDirection)
        if z.Length == 0:
            raise InputError("the view direction must not be the zero vector")
        z.normalize()
        eye = FreeCAD.Vector(*target) + z * d
        return Camera.perspective(_vec(eye), target, _vec(obj.UpVector))
    return Camera.orthographic(_vec(obj.ViewDirection), _vec(obj.UpVector), target)


def scene_of(obj):
    """Scene of the sources, tessellated per the accuracy preset, tones per source (Appel eq. 6)."""
    from . import extract
    sources = [o for o in obj.Sources if o is not None]
    if not sources:
        raise InputError("the shaded view has no sources; select solids and use Shade selection")
    shapes = []
    for o in sources:
        shape = getattr(o, "Shape", None)
        if shape is None or shape.isNull() or not shape.Faces:
            raise InputError(f"{o.Label} has no faces to shade; select solids, shells or faces")
        shapes.append(shape)
    frac, angular = presets.TESSELLATION[obj.Accuracy]
    diag = max(float(s.BoundBox.DiagonalLength) for s in shapes)
    linear = max(1e-4, frac * diag)
    tones = list(obj.Tones)
    import Part
    items = [extract.ShapeItem(o.Name, Part.getShape(o), o.Label, float(tones[i]) if i < len(tones) else 1.0)
             for i, o in enumerate(sources)]
    return extract.extract_shapes(items, extract.Tessellation(linear=linear, angular=angular,
                                                              align_walls=bool(obj.AlignWalls)))


def settings_of(obj, page=None):
    from ..engine.render import RenderSettings
    from ..engine.tone import ToneSettings
    sh = techdraw.page_sheet(page) if page is not None else techdraw.SHEETS["A4"]
    scale = float(obj.Scale)
    return RenderSettings(
        method=obj.Method, spacing_mm=float(obj.Spacing.Value), scale=scale if scale > 0 else None,
        fit_to_mm=sh.area_size, margin_mm=2.0, symbol=obj.Symbol, max_symbol=float(obj.MaxSymbol),
        tone=ToneSettings(contrast_h=float(obj.ContrastH), flight=float(obj.FLight), ftone=float(obj.FTone)),
        hidden_lines=bool(obj.HiddenLines), tangent_edges=bool(obj.TangentEdges),
        shadow_outlines=None if obj.ShadowOutlines == "none" else obj.ShadowOutlines,
        segment_length=float(obj.SegmentLength))


def render_view(obj):
    """Scene, camera, lights and settings from the properties, then the engine's one pipeline."""
    from ..engine.render import render
    return render(*prepare(obj))


def prepare(obj):
    """(scene, camera, lights, settings) for render(); reads FreeCAD objects, so call it on the main thread."""
    from dataclasses import replace

    from ..engine.render import picture_range
    scene = scene_of(obj)
    camera = camera_of(obj, scene)
    settings = settings_of(obj, page_of(obj))
    if settings.scale is None:
        lo, hi = picture_range(scene, camera)
        ext = [max(float(e), 1e-12) for e in hi - lo]
        w, h = settings.fit_to_mm
        m = settings.margin_mm
        settings = replace(settings, scale=standard_scale(min((w - 2 * m) / ext[0], (h - 2 * m) / ext[1])))
    return scene, camera, lights_of(obj), settings


def standard_scale(fit):
    """The largest ISO 5455 scale not above fit: 1:1, 1:2, 1:2.5, 1:5, 1:10, ... or 2:1, 5:1, 10:1, ..."""
    enlarge = [m * 10.0 ** k for k in range(0, 4) for m in (1.0, 2.0, 5.0)]
    reduce_ = [1.0 / (n * 10.0 ** j) for j in range(0, 6) for n in (1.0, 2.0, 2.5, 5.0)]
    ok = [c for c in enlarge + reduce_ if c <= fit * (1 + 1e-9)]
    return max(ok) if ok else fit


# ---- construction ---------------------------------------------------------------------------------------
def light_from_camera(camera):
    """A default light over the viewer's left shoulder: toward the eye, up and to the left."""
    import numpy as np
    _, x, y, z = camera.frame()
    d = z * 1.0 + y * 0.9 - x * 0.6
    return tuple(float(t) for t in d / np.linalg.norm(d))


def make_shaded_view(sources, page=None, camera=None, lights=None, method=None, name="ShadedView",
                     size="A4", scale=0.0, part_view="none", title=None, center=None, recompute=True, **props):
    """Create a ShadedView of `sources` with its symbol view on `page` (a new ISO 7200 page if None).

    Works in freecadcmd and the GUI. camera: engine Camera (default isometric); lights: engine
    Lights (default one over the viewer's left shoulder); props: any other property by name.
    """
    sources = [s for s in sources if s is not None]
    if not sources:
        raise InputError("nothing selected: select one or more solids to shade")
    doc = sources[0].Document
    obj = doc.addObject("App::FeaturePython", name)
    ShadedView(obj)
    if FreeCAD.GuiUp:
        from ..gui import viewproviders
        viewproviders.ViewProviderShadedView(obj.ViewObject)
    obj.Sources = sources
    camera = camera or Camera.orthographic((1, -1, 1))
    obj.ViewDirection = FreeCAD.Vector(*camera.view_dir)
    obj.UpVector = FreeCAD.Vector(*camera.up)
    obj.Perspective = camera.is_perspective
    if camera.is_perspective:
        obj.AutoTarget = False
        obj.Target = FreeCAD.Vector(*camera.target)
        obj.EyeDistance = camera.distance
    lights = list(lights) if lights else [Light(direction=light_from_camera(camera))]
    set_lights(obj, lights)
    if method and method not in _methods():
        raise InputError(f"unknown method {method!r}; use one of: {', '.join(_methods())}")
    if "Accuracy" in props:
        if props["Accuracy"] not in ACCURACY:
            raise InputError(f"unknown accuracy preset {props['Accuracy']!r}; use one of: {', '.join(ACCURACY)}")
        obj.Accuracy = props["Accuracy"]     # the preset's spacing and method; what the caller gives wins
    with obj.Proxy.quietly():
        if method:
            obj.Method = method
        obj.Scale = float(scale)
        for k, v in props.items():
            if k not in obj.PropertiesList:
                raise InputError(f"a ShadedView has no property {k!r}")
            setattr(obj, k, v)
    if page is None:
        page = techdraw.make_page(doc, size, name=name + "Page")
        techdraw.fill_title_block(page, title or doc.Label or doc.Name, None)
    sym = doc.addObject("TechDraw::DrawViewSymbol", name + "Symbol")
    sym.Label = obj.Label + " (shaded)"
    page.addView(sym)
    own_view(sym, obj)
    sh = techdraw.page_sheet(page)
    sym.X, sym.Y = center if center is not None else sh.area_center
    sym.ScaleType, sym.Scale = "Custom", 1.0
    obj.PartView = part_view
    if recompute:
        doc.recompute()
    return obj


def set_lights(obj, lights):
    obj.LightKinds = ["point" if L.is_point else "distant" for L in lights]
    obj.LightVectors = [FreeCAD.Vector(*(L.position if L.is_point else L.direction)) for L in lights]
    obj.LightIntensities = [float(L.intensity) for L in lights]
