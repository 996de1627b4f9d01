"""The paper's scenes, rendered small: the properties each figure is there to show.

The console casts a shadow on the plane behind it and the shadow is outlined (Figs. 1-2); the light
passes through the block's opening onto the floor inside (Fig. 14) and not with Fig. 13's light; the
building's planes cast shadows on the ground (Figs. 3-5); make gallery writes every figure.
"""

import os
import subprocess
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXAMPLES = os.path.join(ROOT, "resources", "examples")
sys.path.insert(0, EXAMPLES)

from AppelWorkbench.app.freecad_env import load_freecad  # noqa: E402
from AppelWorkbench.engine.render import METHODS, RenderSettings, render  # noqa: E402
from AppelWorkbench.engine.scene import Camera, Light  # noqa: E402

load_freecad()
import FreeCAD  # noqa: E402

from AppelWorkbench.app.extract import Tessellation, extract_objects  # noqa: E402

SHADING = [m for m in ("points", "cutting-planes") if m in METHODS]


def _scene(build):
    doc = FreeCAD.newDocument("G")
    try:
        objs = build(doc)
        return extract_objects(objs, Tessellation(linear=0.5))
    finally:
        FreeCAD.closeDocument(doc.Name)


def _render(scene, view, lights, method, spacing=2.0, **kw):
    cam = Camera.orthographic(view["view_dir"], view["up"], target=tuple(scene.center()))
    ls = [Light(direction=L["direction"], intensity=L.get("intensity", 1.0)) for L in lights]
    return render(scene, cam, ls, RenderSettings(method=method, spacing_mm=spacing, **kw))


def _shadowed_spots(res, faces):
    s = res.sites
    lit = np.asarray(s["lit"], bool).reshape(len(s["h"]), -1)
    on = np.isin(np.asarray(s["face"]), faces)
    return int(np.count_nonzero(on & ~lit.any(axis=1))), int(np.count_nonzero(on & lit.any(axis=1)))


@pytest.mark.parametrize("method", SHADING)
def test_console_casts_an_outlined_shadow_on_the_plane(method):
    import console
    scene = _scene(console.build)
    plane = [i for i, o in enumerate(scene.objects) if o.kind == "sheet"]
    assert plane, "the console scene has its bounded plane as a sheet"
    floor_faces = np.nonzero(np.isin(scene.face_object, plane))[0]
    res = _render(scene, console.VIEWS["fig1"], console.LIGHTS, method)
    shadowed, lit = _shadowed_spots(res, floor_faces)
    assert shadowed > 20 and lit > 20, (shadowed, lit)
    try:
        from AppelWorkbench.engine import shadows  # noqa: F401
    except ImportError:
        pytest.skip("shadow outlines (engine/shadows.py) have not landed; the shadow itself is checked")
    assert len(res.lines.get("shadow_outline", [])) > 0, "the cast shadow is outlined"


def _inner_floor(scene, z):
    """Faces of the block whose plane is z = const with the normal up (the floor inside the block)."""
    n, d = scene.face_normal, scene.face_offset
    return np.nonzero((n[:, 2] > 0.999) & (np.abs(d - z) < 1e-6))[0]


@pytest.mark.parametrize("method", SHADING)
def test_light_passes_through_the_opening_onto_the_floor_inside(method):
    import machine_parts as mp
    scene = _scene(mp.build_block)
    floor = _inner_floor(scene, 3.0)   # the block's wall thickness: the inner floor sits at z = 3
    assert len(floor) >= 1
    view = mp.VIEWS["fig14"]
    through = _render(scene, view, mp.LIGHTS["fig14"], method, spacing=1.0, scale=4.0)
    side = _render(scene, view, mp.LIGHTS["fig13"], method, spacing=1.0, scale=4.0)
    sh14, lit14 = _shadowed_spots(through, floor)
    sh13, lit13 = _shadowed_spots(side, floor)
    assert sh14 + lit14 > 10, "the floor inside is seen through the front window"
    assert lit14 > 0, "Fig. 14: light through the opening lands on the floor inside"
    assert lit14 > lit13, (lit14, lit13)


@pytest.mark.parametrize("method", SHADING)
def test_building_planes_cast_shadows_on_the_ground(method):
    import building
    scene = _scene(building.build)
    ground = [i for i, o in enumerate(scene.objects) if o.name == "Ground"]
    faces = np.nonzero(np.isin(scene.face_object, ground))[0]
    res = _render(scene, building.VIEWS["fig5"], building.LIGHTS, method)
    shadowed, lit = _shadowed_spots(res, faces)
    assert shadowed > 30 and lit > 100, (shadowed, lit)


def test_make_gallery_writes_every_figure(tmp_path):
    out, docs = tmp_path / "out", tmp_path / "docs"
    r = subprocess.run([sys.executable, os.path.join(EXAMPLES, "gallery.py"), "--quick", "--methods", "wireframe",
                        "-o", str(out), "--docs", str(docs)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    import gallery
    md = (docs / "gallery.md").read_text()
    for fig in gallery.FIGURES:
        assert (docs / "gallery" / f"{fig}-wireframe.png").stat().st_size > 1000, fig
        assert (docs / "gallery" / f"{fig}.pdf").read_bytes()[:5] == b"%PDF-", fig
        assert f"| {fig}:" in md
    assert "about 30 minutes" in md and "about two minutes" in md
