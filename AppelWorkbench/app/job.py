"""A render job: input, view, lights, picture settings and outputs, from options or a TOML file.

The CLI (`bin/appel render`) and the freecadcmd entry (app/fcjob.py) build the same Job and call
run_job, so both ways give the same lines.
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field, replace

import numpy as np

from ..engine.errors import InputError
from ..engine.render import RenderSettings, render
from ..engine.scene import Camera, Light
from ..engine.tone import ToneSettings
from ..output.hpgl import hpgl_request
from .extract import Tessellation

# Without --light, one distant light from over the viewer's left shoulder (in the camera frame x, y, z).
DEFAULT_LIGHT_CAMERA_FRAME = (-0.4, 0.6, 1.0)


@dataclass
class Job:
    input: str = ""
    objects: tuple = ()
    view_dir: tuple | None = None
    up: tuple | None = None
    perspective: bool = False
    eye: tuple | None = None
    target: tuple | None = None
    lights: list = field(default_factory=list)          # Light objects
    settings: RenderSettings = RenderSettings()
    tessellation: Tessellation = Tessellation()
    outdir: str = "out"
    name: str | None = None                             # output stem; default: the input's stem
    lines_json: str | None = None
    symbols_json: str | None = None
    write_png: bool = True
    hpgl: tuple | None = None                           # (path, Device, HpglOptions) from commands/hpgl_options


# ---- parsing of the option values ----------------------------------------------------------------
def parse_vec3(text, what):
    """"X,Y,Z" (or a list of 3 numbers from TOML) -> tuple of floats."""
    if isinstance(text, (list, tuple)):
        parts = list(text)
    else:
        parts = str(text).replace(" ", "").split(",")
    try:
        v = tuple(float(p) for p in parts)
    except (TypeError, ValueError):
        v = ()
    if len(v) != 3 or not all(np.isfinite(v)):
        raise InputError(f"{what} must be three numbers X,Y,Z, got {text!r}")
    return v


def parse_light(text, point=False):
    """"DX,DY,DZ[@I]" (distant, direction toward the light) or "X,Y,Z[@I]" (point) -> Light."""
    what = "--point-light" if point else "--light"
    if isinstance(text, dict):
        vec = text.get("position" if point else "direction")
        intensity = text.get("intensity", 1.0)
    else:
        vec, _, inten = str(text).partition("@")
        intensity = inten or 1.0
    v = parse_vec3(vec, what)
    try:
        i = float(intensity)
    except (TypeError, ValueError):
        raise InputError(f"{what} intensity after @ must be a number, got {intensity!r}") from None
    if not (np.isfinite(i) and i > 0):
        raise InputError(f"{what} intensity must be a positive number, got {intensity!r}")
    return Light(position=v, intensity=i) if point else Light(direction=v, intensity=i)


# ---- TOML jobs -------------------------------------------------------------------------------------
TOML_KEYS = {"input", "object", "view_dir", "up", "ortho", "perspective", "eye", "target", "light", "point_light",
             "spacing", "scale", "method", "output", "name", "lines_json", "symbols_json", "symbol", "contrast",
             "flight", "ftone", "hidden", "tangent_edges", "linear_deflection", "angular_deflection", "align_walls",
             "png", "force", "skip", "light_rays", "preset"}


def read_toml(path):
    """Settings dict from a job file; keys as the long options (dashes or underscores)."""
    try:
        with open(path, "rb") as fh:
            raw = tomllib.load(fh)
    except FileNotFoundError:
        raise InputError(f"no such job file: {path}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise InputError(f"{path} is not valid TOML ({e}); fix the job file") from None
    d = {k.replace("-", "_"): v for k, v in raw.items()}
    unknown = sorted(set(d) - TOML_KEYS)
    if unknown:
        raise InputError(f"{path}: unknown setting {unknown[0]!r}; use the long option names: "
                         f"{', '.join(sorted(TOML_KEYS))}")
    base = os.path.dirname(os.path.abspath(path))
    for k in ("input", "output", "lines_json", "symbols_json"):
        if isinstance(d.get(k), str) and not os.path.isabs(d[k]):
            d[k] = os.path.join(base, d[k])
    return d


def job_from_settings(d) -> Job:
    """Job from a settings dict (TOML keys; CLI options map onto the same keys)."""
    def num(key, default=None):
        if d.get(key) is None:
            return default
        try:
            return float(d[key])
        except (TypeError, ValueError):
            raise InputError(f"--{key.replace('_', '-')} must be a number, got {d[key]!r}") from None

    if d.get("preset"):
        # An accuracy preset (docs/accuracy.md) fills the settings the user did not give.
        from ..engine.presets import preset
        p = preset(str(d["preset"]))
        d = dict(d)
        d.setdefault("spacing", p["spacing_mm"])
        if d.get("angular_deflection") is None:
            d["angular_deflection"] = p["angular"]
        if not d.get("method") and p.get("method"):
            d["method"] = p["method"]
    if d.get("perspective") and d.get("ortho"):
        raise InputError("choose one of --ortho and --perspective")
    objects = d.get("object") or ()
    objects = (objects,) if isinstance(objects, str) else tuple(objects)
    lights = [parse_light(x) for x in _as_list(d.get("light"))]
    lights += [parse_light(x, point=True) for x in _as_list(d.get("point_light"))]
    tone = ToneSettings(contrast_h=num("contrast", ToneSettings.contrast_h), flight=num("flight", ToneSettings.flight),
                        ftone=num("ftone", ToneSettings.ftone))
    # Not given: the planner picks the faster shading method for the scene (as the GUI's default view).
    settings = RenderSettings(method=d.get("method") or "auto",
                              spacing_mm=num("spacing", RenderSettings.spacing_mm), scale=num("scale"),
                              symbol=d.get("symbol") or RenderSettings.symbol, tone=tone,
                              hidden_lines=bool(d.get("hidden", False)),
                              tangent_edges=bool(d.get("tangent_edges", False)),
                              force=tuple(_as_list(d.get("force"))), skip=tuple(_as_list(d.get("skip"))),
                              light_rays=int(num("light_rays", RenderSettings.light_rays)))
    align = True if d.get("align_walls") is None else d["align_walls"]
    if not isinstance(align, bool):
        raise InputError(f"align_walls must be true or false, got {align!r}; write align_walls = false in the job file")
    tess = Tessellation(linear=num("linear_deflection"), angular=num("angular_deflection", Tessellation.angular),
                        align_walls=align)
    if not d.get("input"):
        raise InputError("no input file; give a model (.FCStd, .step, .iges, .brep, .stl, .scad, .json)")
    job = Job(input=str(d["input"]), objects=objects,
              view_dir=parse_vec3(d["view_dir"], "--view-dir") if d.get("view_dir") is not None else None,
              up=parse_vec3(d["up"], "--up") if d.get("up") is not None else None,
              perspective=bool(d.get("perspective", False)),
              eye=parse_vec3(d["eye"], "--eye") if d.get("eye") is not None else None,
              target=parse_vec3(d["target"], "--target") if d.get("target") is not None else None,
              lights=lights, settings=settings.validated(), tessellation=tess.validated(),
              outdir=str(d.get("output") or "out"), name=d.get("name"),
              lines_json=d.get("lines_json"), symbols_json=d.get("symbols_json"),
              write_png=bool(d.get("png", True)), hpgl=hpgl_request(d))
    if job.perspective and job.eye is None:
        raise InputError("--perspective needs --eye X,Y,Z (and optionally --target X,Y,Z)")
    if job.eye is not None and not job.perspective:
        raise InputError("--eye is only used with --perspective; add --perspective or drop --eye")
    return job


def _as_list(v):
    if v is None:
        return []
    if isinstance(v, (str, dict)):
        return [v]
    return list(v)


# ---- running ---------------------------------------------------------------------------------------
def make_camera(job: Job, scene, scene_camera=None):
    """The job's camera; defaults: the scene file's camera, else view (1,1,1), up +Z (+Y for a top view)."""
    if job.perspective:
        target = job.target if job.target is not None else tuple(scene.center())
        up = job.up or _default_up(np.subtract(job.eye, target))
        return Camera.perspective(job.eye, target, up)
    if job.view_dir is None and scene_camera is not None and job.up is None and job.target is None:
        return scene_camera
    view = job.view_dir or (scene_camera.view_dir if scene_camera is not None else (1.0, 1.0, 1.0))
    up = job.up or _default_up(view)
    return Camera.orthographic(view, up, job.target or (0.0, 0.0, 0.0))


def _default_up(view):
    v = np.asarray(view, float)
    n = np.linalg.norm(v)
    if n > 0 and abs(v[2]) / n > 0.999:
        return (0.0, 1.0, 0.0)
    return (0.0, 0.0, 1.0)


def default_lights(camera):
    _, x, y, z = camera.frame()
    a, b, c = DEFAULT_LIGHT_CAMERA_FRAME
    return [Light(direction=tuple(a * x + b * y + c * z))]


@dataclass
class JobResult:
    result: object
    written: list
    loaded: object


def run_job(job: Job, loaded=None) -> JobResult:
    """Load (unless given), render, and write every output whole or not at all."""
    from ..output.atomic import atomic_write
    from .inputs import load_input
    from ..output.picture import write_picture

    loaded = loaded or load_input(job.input, job.objects, job.tessellation)
    camera = make_camera(job, loaded.scene, loaded.camera)
    lights = job.lights or loaded.lights or default_lights(camera)
    result = render(loaded.scene, camera, lights, job.settings)
    name = job.name or loaded.name
    # Serialize everything first, then write: no half-written set of outputs on an error.
    import json

    texts = []
    if job.lines_json:
        texts.append((job.lines_json, json.dumps(result.lines_json()), "w"))
    if job.symbols_json:
        texts.append((job.symbols_json, json.dumps(result.symbols_json()), "w"))
    if job.hpgl:
        from ..output.hpgl import drawing_to_hpgl
        path, device, options = job.hpgl
        res = drawing_to_hpgl(result.drawing, device, options)
        texts.append((path, res.text, "w"))
        result.notes.append(hpgl_summary(res, device))
    written = write_picture(result.drawing, job.outdir, name, png=job.write_png, title=f"{name} ({job.settings.method})")
    for path, data, mode in texts:
        atomic_write(path, data, mode)
        written.append(path)
    return JobResult(result, written, loaded)


def hpgl_summary(res, device):
    """One line of pen-path statistics for the user (before -> after optimization, estimated plot time, and
    the time the serial line needs for the file: at 9600 baud it can be the slower of the two)."""
    # The sender's own pacing formula and its OA queries (imported only when HPGL is asked for).
    from ..output.plotter import bytes_on_line, line_seconds

    b, a = res.before, res.after
    mech = res.plot_time_s
    nbytes = len(res.text.encode("ascii", "replace"))
    send = line_seconds(bytes_on_line(res.text, device.buffer_bytes), device.baud)
    slower = ", the slower: the plot can not go faster" if send > mech else ""
    return (f"HPGL for {device.name}: {a.strokes} strokes ({b.strokes} before, {a.duplicates_dropped} duplicates "
            f"dropped, {a.joins} joins), pen-up travel {b.pen_up_mm / 1000:.2f} m -> {a.pen_up_mm / 1000:.2f} m, "
            f"{a.pen_lifts} pen lifts, estimated plot time {_min_s(mech)} (sending {nbytes / 1000:.0f} kB at "
            f"{device.baud} baud: {_min_s(send)}{slower})")


def _min_s(seconds):
    m, s = divmod(int(round(seconds)), 60)
    return f"{m} min {s:02d} s"


def with_outdir(job: Job, outdir) -> Job:
    return replace(job, outdir=outdir)
