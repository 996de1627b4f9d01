"""Render a model (FCStd, STEP, IGES, BREP, STL, OpenSCAD, scene JSON) to SVG and PNG."""

from __future__ import annotations

from ..engine.halftone import SYMBOLS
from ..engine.render import METHODS
from .hpgl_options import KEYS as HPGL_KEYS, add_hpgl_arguments


def add_arguments(p):
    add_model_arguments(p)
    add_output_arguments(p)


def add_model_arguments(p):
    """What to draw and how: input, view, lights, picture, effects, tessellation (shared with `plan`)."""
    p.add_argument("input", nargs="?", help="model file (.FCStd .step .stp .iges .igs .brep .brp .stl .scad .json)")
    p.add_argument("--job", metavar="FILE.toml", help="job file with the same settings (options given here win)")
    p.add_argument("--object", action="append", metavar="NAME", help="object of a FreeCAD document to draw "
                   "(Name or Label; repeatable; default: every visible solid)")
    g = p.add_argument_group("view")
    g.add_argument("--view-dir", metavar="X,Y,Z", help="direction from the model toward the eye (0,0,1 = top view)")
    g.add_argument("--up", metavar="X,Y,Z", help="up on the page (default +Z, or +Y for a top view)")
    g.add_argument("--ortho", action="store_true", default=None, help="orthographic view (the default)")
    g.add_argument("--perspective", action="store_true", default=None, help="perspective view from --eye")
    g.add_argument("--eye", metavar="X,Y,Z", help="eye position (with --perspective)")
    g.add_argument("--target", metavar="X,Y,Z", help="point looked at; the picture frame's origin")
    g = p.add_argument_group("lights")
    g.add_argument("--light", action="append", metavar="DX,DY,DZ[@I]",
                   help="distant light: direction toward it, intensity I (default 1); repeatable")
    g.add_argument("--point-light", action="append", metavar="X,Y,Z[@I]", help="point light; repeatable")
    g = p.add_argument_group("picture")
    g.add_argument("--method", choices=sorted(METHODS) + ["auto"],
                   help="drawing method (default auto: the planner picks the faster shading method, points or "
                        "cutting-planes, for this scene and spacing)")
    g.add_argument("--light-rays", type=int, metavar="N", help="rays of the random light-ray experiment "
                   "(--method light-rays, default 1000)")
    g.add_argument("--spacing", type=float, metavar="MM", help="symbol spacing on the page in mm (default 2)")
    g.add_argument("--preset", choices=["draft", "normal", "fine", "plotter", "print"],
                   help="accuracy preset from the accuracy study (docs/accuracy.md); options given win")
    g.add_argument("--scale", type=float, metavar="S", help="page mm per model mm (default: fit an A4 page)")
    g.add_argument("--symbol", choices=list(SYMBOLS), help="halftone symbol (default plus)")
    g.add_argument("--contrast", type=float, metavar="H", help="Appel's contrast factor h (eq. 1a, default 0.8)")
    g.add_argument("--flight", type=float, help="FLIGHT, influence of light (eq. 6, default 1)")
    g.add_argument("--ftone", type=float, help="FTONE, influence of surface tone (eq. 6, default 0)")
    g.add_argument("--hidden", action="store_true", default=None, help="draw hidden lines dashed")
    g.add_argument("--tangent-edges", action="store_true", default=None, help="draw edges where faces meet tangentially")
    g = p.add_argument_group("tessellation")
    g.add_argument("--linear-deflection", type=float, metavar="MM", help="mesher chord tolerance "
                   "(default 0.1%% of the model's size)")
    g.add_argument("--angular-deflection", type=float, metavar="RAD", help="mesher angle tolerance (default 0.3)")
    g.add_argument("--keep-mesh-walls", dest="align_walls", action="store_false", default=None,
                   help="keep the mesher's cylinder walls as they are (default: re-mesh walls along a coordinate "
                        "axis so their rims match, docs/hidden-lines.md)")
    g = p.add_argument_group("effects (docs/effects.md)")
    g.add_argument("--force", action="append", metavar="EFFECT[:LIGHT]",
                   help="simulate an effect the planner would skip (repeatable)")
    g.add_argument("--skip", action="append", metavar="EFFECT[:LIGHT]",
                   help="do not simulate an effect (repeatable; the drawing may change)")


def add_output_arguments(p):
    g = p.add_argument_group("outputs")
    g.add_argument("-o", "--output", metavar="OUTDIR", help="folder for <name>.svg and <name>.png (default out)")
    g.add_argument("--name", help="stem of the output files (default: the input's)")
    g.add_argument("--lines-json", metavar="FILE", help="write the drawn lines (picture frame, model mm) as JSON")
    g.add_argument("--symbols-json", metavar="FILE", help="write every symbol site as JSON")
    g.add_argument("--no-png", dest="png", action="store_false", default=None, help="skip the PNG preview")
    add_hpgl_arguments(p)


def settings_from_args(args):
    """The settings dict (TOML keys) from the job file, overridden by the options given."""
    from ..app.job import read_toml

    d = read_toml(args.job) if args.job else {}
    for key in ("input", "object", "view_dir", "up", "ortho", "perspective", "eye", "target", "light", "point_light",
                "method", "spacing", "scale", "symbol", "contrast", "flight", "ftone", "hidden", "tangent_edges",
                "linear_deflection", "angular_deflection", "align_walls", "preset", "output", "name", "lines_json", "symbols_json", "png",
                "force", "skip", "light_rays", *HPGL_KEYS):
        v = getattr(args, key, None)
        if v is not None:
            d[key] = v
    if args.ortho:
        d.pop("perspective", None)
    if args.perspective:
        d.pop("ortho", None)
    return d


def main(args):
    from ..app.job import job_from_settings, run_job

    job = job_from_settings(settings_from_args(args))
    out = run_job(job)
    for path in out.written:
        print(path)
    if out.result.plan is not None:
        for line in out.result.plan.summary_lines():
            print(f"plan: {line}")
    for note in out.result.notes + out.loaded.scene.warnings[:5]:
        print(f"note: {note}")
    return 0
