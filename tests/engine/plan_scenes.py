"""The planner's scenes (issue 8): each with a camera, lights and settings, shared by the proofs in
test_plan.py and by bench/bench_plan.py."""

from dataclasses import dataclass, field, replace

import numpy as np

from AppelWorkbench.engine import primitives as P
from AppelWorkbench.engine.render import RenderSettings
from AppelWorkbench.engine.scene import KIND_SOLID, Camera, Light, Scene, SceneObject
from AppelWorkbench.engine.tone import ToneSettings

VIEW = (1.0, -2.0, 1.5)
LIGHT = (-0.8, -0.4, 0.6)


@dataclass
class PlanScene:
    name: str
    scene: Scene
    camera: Camera
    lights: list
    settings: RenderSettings = field(default_factory=lambda: RenderSettings(method="points", spacing_mm=4.0))

    def with_settings(self, **kw):
        return replace(self, settings=replace(self.settings, **kw))


def l_prism(name="L"):
    """An L-shaped prism (not convex): its upright arm shadows its foot."""
    prof = [(0, 0), (2, 0), (2, 0.5), (0.5, 0.5), (0.5, 2), (0, 2)]     # (x, z)
    n = len(prof)
    v = [(x, 0.0, z) for x, z in prof] + [(x, 1.0, z) for x, z in prof]
    faces = [[list(range(n))[::-1]], [list(range(n, 2 * n))]]
    faces += [[[k, (k + 1) % n, n + (k + 1) % n, n + k]] for k in range(n)]
    s = Scene.from_polygons(np.array(v, float), faces, objects=(SceneObject(name, KIND_SOLID),))
    if s.signed_volume() < 0:
        faces = [[loop[::-1] for loop in f] for f in faces]
        s = Scene.from_polygons(np.array(v, float), faces, objects=(SceneObject(name, KIND_SOLID),))
    return s


def two_boxes():
    return P.combine([(*P.box_polygons((0, 0, 0), (1, 1, 1)), SceneObject("A")),
                      (*P.box_polygons((2, 0, 0), (3, 1, 1)), SceneObject("B"))])


def toned_boxes(tones):
    return P.combine([(*P.box_polygons((0, 0, 0), (1, 1, 1)), SceneObject("A", tone=tones[0])),
                      (*P.box_polygons((0, 2, 0), (1, 3, 1)), SceneObject("B", tone=tones[1]))])


def scenes():
    """name -> PlanScene: the issue's scenes, and the ones where the planner keeps each effect."""
    cam = Camera.orthographic(VIEW)
    sun = [Light(direction=LIGHT)]
    out = [
        PlanScene("one_box", P.box(), cam, sun),
        PlanScene("one_sphere", P.uv_sphere(n_lat=12, n_lon=24), cam, sun),
        PlanScene("box_on_plate", P.box_on_plate(), cam, sun),
        # Lit along the line through both boxes (from +x): B shadows A's face toward it.
        PlanScene("two_boxes_along", two_boxes(), Camera.orthographic((0.6, -1.0, 0.5)),
                  [Light(direction=(1.0, -0.1, 0.15))]),
        # The same boxes lit from above: neither can shadow the other.
        PlanScene("two_boxes_above", two_boxes(), Camera.orthographic((0.2, -1.0, 0.6)),
                  [Light(direction=(0.1, -0.2, 1.0))]),
        PlanScene("light_at_eye", P.box_on_plate(), cam, [Light(direction=VIEW)]),
        PlanScene("light_at_eye_perspective", P.box_on_plate(), Camera.perspective((4, -8, 6), (0, 0, 0)),
                  [Light(position=(4, -8, 6))]),
        PlanScene("near_point_light", P.box_on_plate(), cam, [Light(position=(1.5, -2.0, 2.5))]),
        PlanScene("far_point_light", P.box_on_plate(), cam, [Light(position=(300.0, -500.0, 1000.0))]),
        PlanScene("dominant_and_weak_light", P.box_on_plate(), cam,
                  [Light(direction=LIGHT, intensity=1.0), Light(direction=(-1.0, -0.3, 0.4), intensity=0.004)]),
        PlanScene("two_strong_lights", P.box_on_plate(), cam,
                  [Light(direction=LIGHT, intensity=1.0), Light(direction=(-1.0, -0.3, 0.4), intensity=0.6)]),
        PlanScene("tones_all_ones", toned_boxes((1.0, 1.0)), cam, sun),
        PlanScene("tones_mixed", toned_boxes((0.5, 1.0)), cam, sun),
        PlanScene("l_prism", l_prism(), Camera.orthographic((0.4, -1.0, 0.5)), [Light(direction=(-1.0, -0.3, 0.8))]),
        PlanScene("no_light_influence", P.box(), cam, sun,
                  RenderSettings(method="points", spacing_mm=4.0, tone=ToneSettings(flight=0.0, ftone=0.0))),
        PlanScene("dense_box_on_plate", P.box_on_plate(), cam, sun,
                  RenderSettings(method="points", spacing_mm=0.35, scale=8.0)),
        PlanScene("one_box_hidden", P.box(), cam, sun, RenderSettings(method="points", spacing_mm=4.0, hidden_lines=True)),
        PlanScene("plate_alone_hidden", P.combine([(*P.quad_polygons([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]]),
                                                     SceneObject("Plate", "sheet"))]), cam, sun,
                  RenderSettings(method="points", spacing_mm=4.0, hidden_lines=True)),
        PlanScene("box_on_plate_hidden", P.box_on_plate(), cam, sun,
                  RenderSettings(method="points", spacing_mm=4.0, hidden_lines=True)),
    ]
    return {s.name: s for s in out}
