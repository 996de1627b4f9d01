"""Cutting planes against point-by-point on real models: as1-oc-214.stp and the demo console (Fig. 1).

Both methods run at the same spacing on the same spots; >= 99.5% of the spots must get the same face
and lit state per light, and every disagreement must lie within one spacing of a face or shadow
boundary: the point-by-point machinery (the BVH ray caster) re-classifies a ring of points around each
disagreeing spot and must see a change there. The test prints where the disagreements are.
"""

import json
import os
import subprocess

import numpy as np
import pytest

from AppelWorkbench.engine.raycast import RayScene
from AppelWorkbench.engine.render import RenderSettings, render
from AppelWorkbench.engine.scene import Camera, Light
from AppelWorkbench.engine.shading import spot_lighting
from shared_models import AS1

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
APPEL = os.path.join(ROOT, "bin", "appel")


def classify(scene, camera, lights, xy):
    """Point-by-point (face, lit) at arbitrary picture points: eye ray, facing, shadow rays."""
    rays = RayScene.for_scene(scene, 2)
    hits = rays.eye_hits(camera, np.asarray(xy, float))
    on = hits.hit
    face = np.where(on, hits.face, -1)
    lit = np.zeros((len(xy), len(lights)), bool)
    if on.any():
        lighting = spot_lighting(scene, camera, lights, hits.face[on], hits.point[on])
        blocked = rays.blocked_to_lights(hits.point[on], hits.face[on], lights, p_error=hits.p_error[on],
                                         need=lighting.lit_side)
        lit[on] = lighting.lit_side & ~np.asarray(blocked, bool)
    return face, lit


def check_agreement(scene, camera, lights, spacing_mm):
    a = render(scene, camera, lights, RenderSettings(method="cutting-planes", spacing_mm=spacing_mm)).sites
    r = render(scene, camera, lights, RenderSettings(method="points", spacing_mm=spacing_mm))
    b, spacing = r.sites, r.spacing_model
    assert np.array_equal(a["xy"], b["xy"]), "the two methods must shade the same spots"
    same = (a["face"] == b["face"]) & np.all(a["lit"] == b["lit"], axis=1)
    bad = np.nonzero(~same)[0]
    ang = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    ring = np.concatenate([np.stack([np.cos(ang), np.sin(ang)], 1) * f for f in (0.25, 0.5, 1.0)]) * spacing
    far = []
    if len(bad):
        xy = a["xy"][bad]
        f0, l0 = classify(scene, camera, lights, xy)
        f1, l1 = classify(scene, camera, lights, (xy[:, None, :] + ring[None]).reshape(-1, 2))
        k = len(ring)
        changes = (f1.reshape(-1, k) != f0[:, None]) | np.any(l1.reshape(-1, k, len(lights)) != l0[:, None], axis=2)
        far = xy[~changes.any(axis=1)]
    return same.mean(), len(a["h"]), far, a["xy"][bad]


@pytest.fixture(scope="module")
def as1():
    from AppelWorkbench.app.inputs import load_input

    return load_input(AS1).scene


@pytest.mark.parametrize("view,lights", [
    ((1.0, 1.0, 1.0), [Light(direction=(0.4, -0.25, 1.0))]),
    ((1.0, -1.0, 0.5), [Light(direction=(-0.3, -0.6, 0.8)), Light(direction=(0.7, 0.2, 0.5), intensity=0.5)]),
])
def test_as1_cutting_planes_agree_with_points(as1, view, lights):
    share, n, far, bad = check_agreement(as1, Camera.orthographic(view), lights, 1.5)
    print(f"as1 view {view}: {n} spots, {share:.4%} identical; disagreements at {bad[:20].tolist()}")
    assert n > 15000
    assert share >= 0.995
    assert len(far) == 0, f"disagreements away from any boundary at {far[:10].tolist()}"


def test_demo_console_cutting_planes_agree_with_points():
    import FreeCAD

    from AppelWorkbench.app.examples import console_scene

    doc = FreeCAD.newDocument("SectionsConsole")
    try:
        _, scene, camera, lights = console_scene(doc)
    finally:
        FreeCAD.closeDocument(doc.Name)
    share, n, far, bad = check_agreement(scene, camera, lights, 1.5)
    print(f"console: {n} spots, {share:.4%} identical; disagreements at {bad[:20].tolist()}")
    assert n > 15000 and share >= 0.995
    assert len(far) == 0, f"disagreements away from any boundary at {far[:10].tolist()}"


def test_cli_cutting_planes_writes_symbols_at_the_points_positions(tmp_path):
    args = ["render", AS1, "--view-dir", "1,-1,0.5", "--ortho", "--light", "0.4,-0.25,1", "--spacing", "3",
            "--no-png"]
    out = {}
    for m in ("cutting-planes", "points"):
        r = subprocess.run([APPEL, *args, "--method", m, "-o", tmp_path / m, "--symbols-json", tmp_path / f"{m}.json"],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        out[m] = json.loads((tmp_path / f"{m}.json").read_text())
        assert (tmp_path / m / "as1-oc-214.svg").exists()
    a, b = np.array([s[:2] for s in out["cutting-planes"]["sites"]]), np.array([s[:2] for s in out["points"]["sites"]])
    assert len(a) > 3000 and np.array_equal(a, b)
    fa = np.array([s[3] for s in out["cutting-planes"]["sites"]])
    fb = np.array([s[3] for s in out["points"]["sites"]])
    assert (fa == fb).mean() >= 0.995
