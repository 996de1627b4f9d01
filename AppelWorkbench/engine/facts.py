"""The cheap facts about a scene that the effect planner decides from, computed before any ray is cast.

Everything here is O(faces + edges + vertices) or a bounded exact convexity test per object
(engine/unobstructed.py); each fact is computed once, on first use.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from .drawing import fit_transform
from .scene import KIND_SHEET, Scene
from .shading import distance_range, reference_from_range
from .unobstructed import (GRAZE_REL, GRAZE_ROUNDED, Viewpoint, closed_objects, grazed_faces, object_label,
                           reflex_objects, object_faces, overlapping_pairs,
                           self_hiding_free)

# Methods by what they draw (a method not listed draws lines only).
TONE_METHODS = ("points", "cutting-planes", "light-rays")
LINE_ONLY_METHODS = ("wireframe",)
SHADING_METHODS = ("points", "cutting-planes")     # the candidates of the method choice

# The smallest change of symbol size a pen plotter draws: one HPGL plotter unit (0.025 mm); a tone
# step is that over Hs, and never more than MAX_TONE_STEP of Hs (tiny symbols keep a fine step).
PLOTTER_STEP_MM = 0.025
MAX_TONE_STEP = 0.01
# Appel: "the dot spacing should be at least seventy dots to the inch" for tones to fuse.
FUSION_SPACING_MM = 25.4 / 70.0
# Shadows are legible by tone alone when their caster spans at least this many spacings on the page.
LEGIBLE_SPACINGS = 20.0


class SceneFacts:
    """Facts of one (scene, camera, lights, settings); `method` is the method the plan is made for."""

    def __init__(self, scene: Scene, camera, lights, settings, method):
        self.scene, self.camera, self.lights, self.settings = scene, camera, list(lights), settings
        self.method = method
        from .render import picture_range   # late import: render imports the planner
        self.pic_min, self.pic_max = picture_range(scene, camera)
        tr, _, _ = fit_transform(self.pic_min, self.pic_max, settings.scale, settings.margin_mm, settings.fit_to_mm)
        self.scale = tr.scale                                # page mm per model mm
        self.spacing_model = settings.spacing_mm / tr.scale
        self.radius = max(scene.radius(), 1e-300)
        self.off_lights = None      # the lights the plan drops (set by the planner after overrides)

    # ---- what the method draws --------------------------------------------------------------------
    @property
    def draws_tone(self):
        return self.method in TONE_METHODS

    @property
    def draws_lines(self):
        return self.method not in ("light-rays",)

    @property
    def lights_draw_lines(self):
        """The lights draw lines too: shadow outlines are requested."""
        return self.settings.shadow_outlines is not None

    @property
    def line_only(self):
        return self.method in LINE_ONLY_METHODS

    # ---- the roster (Appel's step 1-2) ------------------------------------------------------------
    @cached_property
    def n_roster(self):
        """Spots of the staggered roster over the picture range."""
        w, h = self.pic_max - self.pic_min
        s = self.spacing_model
        return int((np.floor(w / s) + 1) * (np.floor(h / s) + 1))

    @cached_property
    def coverage(self):
        """Fraction of the picture range the faces cover (projected area of the seen sides, capped at 1)."""
        v = np.asarray(self.camera.view_dir, float)
        nv = self.scene.face_normal @ v
        seen = np.where(self.scene.face_two_sided(), np.abs(nv), np.maximum(nv, 0.0))
        area = float(np.sum(self.scene.face_areas() * seen))
        if self.camera.is_perspective:
            c = self.scene.center()
            depth = self.camera.distance - float((c - np.asarray(self.camera.target)) @ v)
            if not depth > 1e-100 * self.camera.distance:
                return 1.0  # the scene centre is at or behind the eye: take the picture as covered
            area *= (self.camera.distance / depth) ** 2
        box = float(np.prod(np.maximum(self.pic_max - self.pic_min, 1e-300)))
        return min(1.0, area / box)

    @cached_property
    def n_hit(self):
        """Spots expected on a surface (eye rays that hit)."""
        return self.n_roster * self.coverage

    # ---- tone laws (eq. 1-6) ----------------------------------------------------------------------
    @cached_property
    def tone_step(self):
        """One tone step, relative to Hs: one plotter unit over the largest symbol on the page, at most 1%."""
        hs_mm = self.settings.max_symbol * self.settings.spacing_mm
        return min(PLOTTER_STEP_MM / hs_mm, MAX_TONE_STEP)

    @cached_property
    def tones(self):
        return np.asarray(self.scene.face_tone, float)

    @cached_property
    def max_tone_gain(self):
        """The largest factor eq. 6 applies to a change of H: |FLIGHT| * max |TONE_k|."""
        t = self.tones
        return abs(self.settings.tone.flight) * (float(np.max(np.abs(t))) if len(t) else 1.0)

    @cached_property
    def all_symbols_zero(self):
        """Eq. 6 gives HT <= 0 (no symbol) for every H in [0, 1] on every face."""
        ts = self.settings.tone
        lo, hi = min(ts.ftone, ts.flight + ts.ftone), max(ts.ftone, ts.flight + ts.ftone)
        t = self.tones
        return bool(len(t) == 0 or np.all(np.maximum(lo * t, hi * t) <= 0.0))

    @cached_property
    def shares(self):
        i = np.array([L.intensity for L in self.lights], float)
        return i / i.sum() if len(i) else i

    @cached_property
    def dropped_lights(self):
        """Lights dropped as below one tone step: weakest first while the dropped shares, times the gain
        of eq. 6, stay below one tone step (dropping shares s changes any H by at most s); the strongest
        light is never dropped."""
        if len(self.lights) < 2:
            return frozenset()
        order = np.argsort(self.shares, kind="stable")
        strongest = int(np.argmax(self.shares))
        dropped, total = [], 0.0
        for i in order:
            i = int(i)
            if i == strongest:
                continue
            if (total + self.shares[i]) * self.max_tone_gain < self.tone_step:
                dropped.append(i)
                total += self.shares[i]
            else:
                break
        return frozenset(dropped)

    @property
    def kept_shares(self):
        off = self.dropped_lights if self.off_lights is None else self.off_lights
        keep = np.array([i not in off for i in range(len(self.lights))], bool)
        s = np.where(keep, self.shares, 0.0)
        return s / s.sum() if s.sum() > 0 else s

    def falloff_range(self, i):
        """(D_min, D_max, D_ref, max |(D_ref/D)^2 - 1|) over the scene's surface for point light i (exact)."""
        d_min, d_max = distance_range(self.scene, self.lights[i].position)
        d_ref = reference_from_range(d_min, d_max)   # within [d_min, d_max]
        if d_min <= 0:
            return d_min, d_max, d_ref, np.inf
        dev = max((d_ref / d_min) ** 2 - 1.0, 1.0 - (d_ref / d_max) ** 2)
        return d_min, d_max, d_ref, dev

    def light_off(self, i):
        return self.off_lights is not None and i in self.off_lights

    @property
    def falloff_bounds(self):
        """Per point light: the largest change of any symbol (relative to Hs) if its falloff is dropped:
        h * share * |FLIGHT| * max tone * max |(D_ref/D)^2 - 1| (eq. 1a with I = S cos L / D^2, eq. 6)."""
        out = {}
        h = self.settings.tone.contrast_h
        for i, L in enumerate(self.lights):
            if L.is_point:
                out[i] = h * self.kept_shares[i] * self.max_tone_gain * self.falloff_range(i)[3]
        return out

    # ---- who can hide what from whom (engine/unobstructed.py) -------------------------------------
    @cached_property
    def self_free(self):
        """Per object: (level "exact"/"rounding"/None, why)."""
        closed = closed_objects(self.scene)
        reflex = reflex_objects(self.scene)
        return [self_hiding_free(self.scene, o, bool(closed[o]), reflex) for o in range(len(self.scene.objects))]

    @cached_property
    def self_hiders(self):
        return [o for o, (lvl, _) in enumerate(self.self_free) if lvl is None and len(object_faces(self.scene, o))]

    def grazed(self, view, zero_ok):
        """Faces grazed by the viewpoint, with the margin their object's convexity proof needs."""
        out = []
        for o, (lvl, _) in enumerate(self.self_free):
            faces = object_faces(self.scene, o)
            margin = GRAZE_ROUNDED if lvl == "rounding" else GRAZE_REL
            g = grazed_faces(self.scene, view, margin, faces)
            if not zero_ok and view.direction is not None:
                n = self.scene.face_normal[faces] @ np.asarray(view.direction, float)
                g = np.union1d(g, faces[(n == 0) & np.any(self.scene.face_normal[faces] != 0, axis=1)])
            out.extend(int(f) for f in g)
        return out

    @cached_property
    def eye(self):
        return Viewpoint.of_camera(self.camera)

    @cached_property
    def eye_pairs(self):
        return overlapping_pairs(self.scene, self.eye, first_only=True)

    @cached_property
    def eye_grazed(self):
        return self.grazed(self.eye, zero_ok=False)

    @cached_property
    def nothing_hidden_from_eye(self):
        """No line can be hidden: every object an exactly flat sheet, none overlapping another from the eye."""
        sheets = all(o.kind == KIND_SHEET and lvl is not None
                     for o, (lvl, _) in zip(self.scene.objects, self.self_free))
        return bool(sheets and self.eye_pairs == [] and not self.eye_grazed)

    def light_view(self, i):
        return Viewpoint.of_light(self.lights[i])

    def light_at_eye(self, i):
        return self.light_view(i).same_as(self.eye, self.radius)

    @cached_property
    def _light_pairs(self):
        return {}

    def light_pairs(self, i):
        if i not in self._light_pairs:
            self._light_pairs[i] = overlapping_pairs(self.scene, self.light_view(i), first_only=True)
        return self._light_pairs[i]

    def light_grazed(self, i):
        return self.grazed(self.light_view(i), zero_ok=True)

    def shadow_free(self, i):
        """True when no shadow (cast or self) can fall from light i on a spot the eye sees."""
        if self.light_at_eye(i):
            return True
        pairs = self.light_pairs(i)
        return pairs == [] and not self.self_hiders and not self.light_grazed(i)

    # ---- sizes on the page ------------------------------------------------------------------------
    def object_page_size(self, o):
        """Smallest extent of the object's picture-plane box, on the page (mm)."""
        faces = object_faces(self.scene, o)
        verts = np.unique(self.scene.triangles[np.isin(self.scene.tri_face, faces)])
        if len(verts) == 0:
            return np.inf
        p = self.camera.project(self.scene.vertices[verts])
        p = p[np.all(np.isfinite(p), axis=1)]
        if len(p) == 0:
            return np.inf
        return float(np.min(np.ptp(p, axis=0))) * self.scale

    def name(self, o):
        return object_label(self.scene, o)

    @cached_property
    def n_drawn_edges(self):
        return len(self.scene.drawn_edges(tangent=self.settings.tangent_edges))

    @cached_property
    def n_outline_samples(self):
        """Eye-ray samples along the drawn edges (one per quarter spacing of projected length)."""
        e = self.scene.edges[self.scene.drawn_edges(tangent=self.settings.tangent_edges)]
        if len(e) == 0:
            return 0.0
        a = self.camera.project(self.scene.vertices[e[:, 0]])
        b = self.camera.project(self.scene.vertices[e[:, 1]])
        length = np.linalg.norm(b - a, axis=1)
        length = length[np.isfinite(length)]
        return float(np.sum(np.maximum(1.0, np.ceil(length / (self.spacing_model / 4.0)))))

    @cached_property
    def has_sheets(self):
        return any(o.kind == KIND_SHEET for o in self.scene.objects)
