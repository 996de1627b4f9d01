"""Build the paper's Fig. 1 scene (a hollow console over a plane) and render it to out/demo/."""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass, field

# Best drawing method first: the demo improves as methods land in engine.render.METHODS.
METHOD_PREFERENCE = ("cutting-planes", "points", "lines", "wireframe")


def add_arguments(p):
    p.add_argument("-o", "--output", default=os.path.join("out", "demo"), metavar="OUTDIR",
                   help="folder for demo.FCStd, demo.svg, demo.png (default out/demo)")
    p.add_argument("--method", help="drawing method (default: the best one available)")
    p.add_argument("--spacing", type=float, default=2.0, metavar="MM", help="symbol spacing on the page (default 2)")


@dataclass
class DemoRun:
    """What the output steps share: the document, its model objects, the render result, where to write."""

    doc: object
    objects: list
    result: object
    outdir: str
    name: str = "demo"
    written: list = field(default_factory=list)
    page: object = None

    def path(self, ext):
        return os.path.join(self.outdir, f"{self.name}.{ext}")


def best_method(methods):
    return next(m for m in METHOD_PREFERENCE + tuple(sorted(methods)) if m in methods)


# ---- output steps, in order; each writes whole files and returns their paths ------------------------
def write_svg_png(run: DemoRun):
    from ..output.picture import write_picture

    return write_picture(run.result.drawing, run.outdir, run.name,
                         title=f"Appel 1968, Fig. 1: console ({run.result.settings.method})")


def write_hpgl(run: DemoRun):
    """demo.hpgl: the drawing for an HP 7475A on A4, pen paths optimized (plot it: bin/appel plot)."""
    from ..app.job import hpgl_summary
    from ..output.atomic import atomic_write
    from ..output.devices import load_device
    from ..output.hpgl import HpglOptions, drawing_to_hpgl

    device = load_device("hp7475a")
    res = drawing_to_hpgl(run.result.drawing, device, HpglOptions())
    atomic_write(run.path("hpgl"), res.text)
    print(hpgl_summary(res, device))
    return [run.path("hpgl")]


def save_document(run: DemoRun):
    """demo.FCStd: the model objects (and whatever pages earlier steps added), saved atomically."""
    os.makedirs(run.outdir, exist_ok=True)
    # A fresh folder beside the target (FreeCAD would back up an existing temp file as .FCStd1).
    tmpdir = tempfile.mkdtemp(prefix=f".{run.name}.", dir=run.outdir)
    try:
        tmp = os.path.join(tmpdir, f"{run.name}.FCStd")
        run.doc.saveAs(tmp)
        os.replace(tmp, run.path("FCStd"))
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)
    return [run.path("FCStd")]


def add_page(run: DemoRun):
    """A live ShadedView (same camera, lights, method) on an ISO 7200 TechDraw page, saved in demo.FCStd."""
    from ..app.features import make_shaded_view
    from ..engine.errors import InputError

    st = run.result.settings
    view = make_shaded_view(run.objects, camera=run.result.camera, lights=run.result.lights, method=st.method,
                            name="ShadedView", title="Appel 1968, Fig. 1: console", Spacing=st.spacing_mm)
    if view.Status != "ok":
        raise InputError(f"the demo's shaded view did not render: {view.Status}")
    from ..app.features import page_of
    run.page = page_of(view)
    return []


def write_pdf(run: DemoRun):
    """demo.pdf: TechDraw's own export of the saved page (offscreen Qt, app/page_export.py)."""
    from ..app.page_export import export_fcstd

    return export_fcstd(run.path("FCStd"), run.page.Name, pdf=run.path("pdf"))


# The TechDraw page goes before save_document so demo.FCStd holds it.
OUTPUT_STEPS = [write_svg_png, write_hpgl, add_page, save_document, write_pdf]


def main(args):
    from ..app.examples import console_scene
    from ..app.freecad_env import load_freecad
    from ..engine.errors import InputError
    from ..engine.render import METHODS, RenderSettings, render

    FreeCAD = load_freecad()
    method = args.method or best_method(METHODS)
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; use one of: {', '.join(sorted(METHODS))}")
    doc = FreeCAD.newDocument("Demo")
    try:
        objects, scene, camera, lights = console_scene(doc)
        result = render(scene, camera, lights, RenderSettings(method=method, spacing_mm=args.spacing))
        run = DemoRun(doc, objects, result, args.output)
        for step in OUTPUT_STEPS:
            run.written += step(run)
    finally:
        FreeCAD.closeDocument(doc.Name)
    print(f"demo: Appel's Fig. 1 console drawn with method {method!r}, {len(lights)} light")
    for p in run.written:
        print(f"wrote {p}")
    return 0
