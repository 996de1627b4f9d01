"""Drawing -> HPGL text for a device profile (pure): pens per layer, optimized pen paths, integer units
(relative moves after one absolute move per pen, or absolute throughout)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..engine.drawing import dashed_polylines
from ..engine.errors import InputError
from ..engine.halftone import plus_signs_in_one_stroke
from ..engine.optimize import OptimizeSettings, PathStats, optimize, plot_time_s
from .devices import Device

PLACEMENTS = ("center", "origin")


@dataclass(frozen=True)
class HpglOptions:
    paper: str | None = None             # None: the device's default paper
    placement: str = "center"            # "center": page centred on the paper; "origin": page (0,0) at plotter (0,0)
    rotation: int | None = None          # None: the device's rotation (degrees, counter-clockwise)
    pen_map: tuple = ()                  # ((layer or base name, pen), ...); pen 0 leaves the layer out
    pen_speeds: tuple = ()               # ((pen, cm/s), ...) over the device's pen_speeds
    optimize: OptimizeSettings | None = OptimizeSettings()
    dashes: bool = True                  # dashed layers (hidden lines) plotted as their dashes, as the SVG shows them
    one_stroke_plus: bool = True         # each plus sign of a tone layer in one stroke (one pen lift, not two)
    relative: bool = True                # PR moves (short numbers: the demo sheet 45 % fewer bytes); False: PA throughout


@dataclass
class HpglResult:
    text: str
    before: PathStats
    after: PathStats
    plot_time_s: float
    pens: dict = field(default_factory=dict)          # pen -> layer names
    bbox_units: tuple = ()                            # (xmin, ymin, xmax, ymax) of the strokes


def parse_pen_map(items):
    """["tone=2", "outline=1", ...] or "tone=2,outline=1" -> ((layer, pen), ...); InputError on a bad item."""
    if isinstance(items, str):
        items = [items]
    out = []
    for item in items or ():
        for part in str(item).split(","):
            if not part.strip():
                continue
            name, sep, pen = part.partition("=")
            if not sep or not name.strip() or not pen.strip().isdigit():
                raise InputError(f"bad pen map item {part!r}; write LAYER=PEN, e.g. --pen tone=2 --pen outline=1")
            out.append((name.strip(), int(pen)))
    return tuple(out)


def pen_for_layer(name, pen_map):
    """Pen of a layer: its exact name, then its base name (tone.2 -> tone), then '*', else pen 1."""
    table = dict(pen_map)
    for key in (name, name.split(".")[0], "*"):
        if key in table:
            return table[key]
    return 1


def plotter_from_page(drawing, device: Device, options: HpglOptions):
    """The affine map page mm -> plotter units as (matrix 2x2, offset 2) for the paper, rotation and placement."""
    rot = device.rotation if options.rotation is None else options.rotation
    if rot not in (0, 90, 180, 270):
        raise InputError(f"--rotate must be 0, 90, 180 or 270 (got {rot})")
    if options.placement not in PLACEMENTS:
        raise InputError(f"--place must be one of {', '.join(PLACEMENTS)} (got {options.placement!r})")
    W, H = drawing.width_mm, drawing.height_mm
    # Turn the page counter-clockwise by rot and slide it back to x, y >= 0.
    R = {0: ((1, 0), (0, 1)), 90: ((0, -1), (1, 0)), 180: ((-1, 0), (0, -1)), 270: ((0, 1), (-1, 0))}[rot]
    shift = {0: (0, 0), 90: (H, 0), 180: (W, H), 270: (0, W)}[rot]
    size = (H, W) if rot in (90, 270) else (W, H)
    paper = device.paper(options.paper)
    u = device.units_per_mm
    d = np.array([device.x_direction, device.y_direction], float)
    M = np.asarray(R, float) * (u * d)[:, None]
    off = np.asarray(shift, float) * u * d
    if options.placement == "center":
        mid = np.array([(paper.x[0] + paper.x[1]) / 2, (paper.y[0] + paper.y[1]) / 2])
        off = off + mid - d * np.asarray(size) * u / 2
    return M, off, paper, size


def _pen_commands(polylines, M, off, max_bytes, relative=False):
    """PU/PD commands for ordered polylines (page mm) in integer plotter units: absolute, or (relative)
    one absolute PU to the first point, then PR and every move as the difference of the rounded
    absolute points (so no rounding accumulates: each point lands exactly where PA would put it)."""
    cmds = []
    prev = None
    for p in polylines:
        q = np.rint(np.asarray(p, float) @ M.T + off).astype(np.int64)
        keep = np.r_[True, np.any(q[1:] != q[:-1], axis=1)]
        q = q[keep]
        if len(q) == 1:
            q = np.vstack([q, q])       # a mark smaller than a plotter unit: a dot
        if not relative:
            first, rest = q[0], q[1:]
        elif prev is None:
            cmds += ["PA;", f"PU{q[0, 0]},{q[0, 1]};", "PR;"]
            first, rest = None, np.diff(q, axis=0)
        else:
            first, rest = q[0] - prev, np.diff(q, axis=0)
        if first is not None:
            cmds.append(f"PU{first[0]},{first[1]};")
        prev = q[-1]
        cur = "PD"
        for x, y in rest.tolist():
            item = f"{x},{y}"
            if len(cur) + len(item) + 2 > max_bytes and cur != "PD":
                cmds.append(cur + ";")
                cur = "PD"
            cur += ("," if cur != "PD" else "") + item
        cmds.append(cur + ";")
    return cmds


def plotted_strokes(layer, options):
    """A layer's strokes as the pen draws them: dashed layers as their dashes, plus signs in one stroke.
    Dashes are strokes of their own (the pen lifts between them), so the pattern is exactly the SVG's on
    any device, where HP-GL's LT line types are sized by each plotter's own P1-P2 diagonal."""
    if layer.dash and options.dashes:
        return dashed_polylines(layer)
    if options.one_stroke_plus and layer.name.split(".")[0] == "tone":
        return plus_signs_in_one_stroke(layer.polylines)
    return layer.polylines


def drawing_to_hpgl(drawing, device: Device, options: HpglOptions = HpglOptions()) -> HpglResult:
    """HPGL for a Drawing: IN, then per pen SP (and VS), optimized PU/PD strokes, then PU and SP0."""
    M, off, paper, size = plotter_from_page(drawing, device, options)
    speeds = dict(device.pen_speeds)
    speeds.update({int(p): float(v) for p, v in options.pen_speeds})
    for pen, v in speeds.items():
        if not v > 0 or (device.vs_max_cm_s and v > device.vs_max_cm_s):
            raise InputError(f"pen {pen} speed {v} cm/s is outside 0..{device.vs_max_cm_s or 'max'} for {device.name}")
    # Group layers by pen (drawing order within a pen).
    groups = {}
    for layer in drawing.ordered_layers():
        pen = pen_for_layer(layer.name, options.pen_map)
        if pen == 0 or not layer.polylines:
            continue
        if not 1 <= pen <= device.pens:
            raise InputError(f"layer {layer.name!r} is mapped to pen {pen} but {device.name} has pens 1..{device.pens}; "
                             "change --pen")
        groups.setdefault(pen, []).append(layer)
    # Check every stroke lands on the paper: an error, never a silent clip.
    pts = [p for layers in groups.values() for L in layers for p in L.polylines]
    if pts:
        allq = np.concatenate(pts) @ M.T + off
        lo, hi = np.rint(allq.min(axis=0)), np.rint(allq.max(axis=0))
        if lo[0] < paper.x[0] or lo[1] < paper.y[0] or hi[0] > paper.x[1] or hi[1] > paper.y[1]:
            span = (hi - lo) / device.units_per_mm
            room = paper.size_mm(device.units_per_mm)
            if span[0] <= room[0] and span[1] <= room[1]:
                hint = "use --place center" if options.placement == "origin" else "move the drawing on its page"
            else:
                hint = "use a larger --paper, --rotate 90, or render with a smaller --scale"
            raise InputError(f"the drawing ({span[0]:.1f} x {span[1]:.1f} mm of strokes, placed {options.placement}) "
                             f"does not fit {device.name} paper {paper.name} ({room[0]:.1f} x {room[1]:.1f} mm); {hint}")
        bbox = (int(lo[0]), int(lo[1]), int(hi[0]), int(hi[1]))
    else:
        bbox = ()
    cmds = ["IN;"]
    before, after = PathStats(), PathStats()
    total_time = 0.0
    pens = {}
    # The pen starts at the plotter's origin; in page mm that is the inverse map of (0, 0).
    start = tuple(np.linalg.solve(M, -off))
    for pen in sorted(groups):
        polys = [p for L in groups[pen] for p in plotted_strokes(L, options)]
        pens[pen] = [L.name for L in groups[pen]]
        if options.optimize is not None:
            from dataclasses import replace
            res = optimize(polys, replace(options.optimize, start=start))
            polys, b, a = res.polylines, res.before, res.after
        else:
            from ..engine.optimize import Strokes, path_stats
            b = a = path_stats(Strokes.from_polylines(polys), start)
        for tot, s in ((before, b), (after, a)):
            for k in ("strokes", "pen_lifts", "pen_down_mm", "pen_up_mm", "duplicates_dropped", "joins",
                      "two_opt_moves"):
                setattr(tot, k, getattr(tot, k) + getattr(s, k))
        down = 10.0 * speeds.get(pen, device.pen_down_cm_s)
        total_time += plot_time_s(a, down, 10.0 * device.pen_up_cm_s, device.pen_lift_s)
        cmds.append(f"SP{pen};")
        if pen in speeds:
            cmds.append(f"VS{speeds[pen]:g};")
        elif speeds:
            cmds.append("VS;")          # back to the default speed after another pen's VS
        cmds += _pen_commands(polys, M, off, device.max_command_bytes, options.relative)
        if polys:
            start = tuple(polys[-1][-1])
    cmds += ["PU;", "SP0;"]
    return HpglResult("\n".join(cmds) + "\n", before, after, total_time, pens, bbox)


def hpgl_request(d):
    """(path, Device, HpglOptions) from settings keys, or None when no --hpgl is asked for."""
    if not d.get("hpgl"):
        return None
    from dataclasses import replace

    from .devices import load_device

    device = load_device(str(d.get("device") or "hp7475a"))
    speeds = _pairs(d.get("pen_speed"), "--pen-speed")
    opt = OptimizeSettings()
    if d.get("two_opt") is not None:
        if int(d["two_opt"]) < 0:
            raise InputError("--two-opt must be 0 or more passes")
        opt = replace(opt, two_opt_passes=int(d["two_opt"]), two_opt_max_strokes=None)
    options = HpglOptions(paper=d.get("paper"), placement=d.get("place") or "center",
                          rotation=d.get("rotate"), pen_map=parse_pen_map(d.get("pen") or ()),
                          pen_speeds=tuple(speeds), optimize=opt, dashes=not d.get("solid_hidden"),
                          one_stroke_plus=not d.get("two_stroke_plus"), relative=not d.get("absolute"))
    device.paper(options.paper)          # an unknown paper fails before any rendering
    return str(d["hpgl"]), device, options


def _pairs(items, what):
    out = []
    for item in ([items] if isinstance(items, str) else items or ()):
        for part in str(item).split(","):
            pen, sep, v = part.partition("=")
            try:
                out.append((int(pen), float(v)))
            except ValueError:
                raise InputError(f"bad {what} item {part!r}; write PEN=CM_S, e.g. {what} 1=20") from None
    return out
