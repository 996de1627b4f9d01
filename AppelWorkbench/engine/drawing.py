"""A Drawing: named layers of polylines in page millimetres (origin bottom-left, y up)."""

from dataclasses import dataclass, field

import numpy as np

# Layer names shared by every writer (SVG, HPGL, TechDraw) and the pen map.
LAYER_TONE = "tone"                # halftone symbols (one layer per surface-tone plate: "tone", "tone.1", ...)
LAYER_OUTLINE = "outline"          # visible material lines (QI 0), or every edge in a wireframe
LAYER_HIDDEN = "hidden"            # hidden lines with QI 1
LAYER_HIDDEN_DEEP = "hidden2"      # hidden lines with QI >= 2
LAYER_SHADOW = "shadow_outline"    # outlines of cast shadows
LAYER_LIGHT_RAYS = "light_rays"    # marks of the random light-ray experiment

DEFAULT_STYLE = {
    LAYER_TONE: dict(stroke_mm=0.18, dash=None, color="#000000"),
    LAYER_OUTLINE: dict(stroke_mm=0.35, dash=None, color="#000000"),
    LAYER_HIDDEN: dict(stroke_mm=0.18, dash=(1.5, 1.0), color="#404040"),
    LAYER_HIDDEN_DEEP: dict(stroke_mm=0.13, dash=(0.6, 0.8), color="#808080"),
    LAYER_SHADOW: dict(stroke_mm=0.25, dash=None, color="#000000"),
    LAYER_LIGHT_RAYS: dict(stroke_mm=0.18, dash=None, color="#000000"),
}
LAYER_ORDER = [LAYER_TONE, LAYER_SHADOW, LAYER_HIDDEN_DEEP, LAYER_HIDDEN, LAYER_OUTLINE, LAYER_LIGHT_RAYS]


@dataclass
class Layer:
    name: str
    polylines: list = field(default_factory=list)   # each an (k, 2) float array, page mm
    stroke_mm: float = 0.25
    dash: tuple | None = None
    color: str = "#000000"

    def add(self, poly):
        p = np.asarray(poly, dtype=float)
        if p.ndim == 2 and len(p) >= 2:
            self.polylines.append(p)

    def segment_count(self):
        return sum(len(p) - 1 for p in self.polylines)


@dataclass
class Drawing:
    width_mm: float
    height_mm: float
    layers: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def layer(self, name):
        if name not in self.layers:
            base = name.split(".")[0]
            self.layers[name] = Layer(name, **DEFAULT_STYLE.get(base, DEFAULT_STYLE[LAYER_OUTLINE]))
        return self.layers[name]

    def ordered_layers(self):
        def key(name):
            base = name.split(".")[0]
            return (LAYER_ORDER.index(base) if base in LAYER_ORDER else len(LAYER_ORDER), name)
        return [self.layers[n] for n in sorted(self.layers, key=key)]

    def bounds(self):
        pts = [p for layer in self.layers.values() for p in layer.polylines]
        if not pts:
            return np.zeros(2), np.zeros(2)
        allp = np.concatenate(pts)
        return allp.min(axis=0), allp.max(axis=0)


@dataclass(frozen=True)
class PageTransform:
    """pageFromPicture: page = scale * picture + offset (picture = model mm in the camera frame)."""

    scale: float
    offset: tuple

    def apply(self, xy):
        return np.asarray(xy, float) * self.scale + np.asarray(self.offset)

    def apply_segments(self, seg):
        seg = np.asarray(seg, float).reshape(-1, 4)
        out = seg * self.scale
        out[:, 0::2] += self.offset[0]
        out[:, 1::2] += self.offset[1]
        return out


def fit_transform(pic_min, pic_max, scale=None, margin_mm=5.0, fit_to=(277.0, 190.0)):
    """Page transform and drawing size for a picture range. scale None: fit within fit_to (mm)."""
    pic_min, pic_max = np.asarray(pic_min, float), np.asarray(pic_max, float)
    ext = np.maximum(pic_max - pic_min, 1e-12)
    if scale is None:
        scale = float(min((fit_to[0] - 2 * margin_mm) / ext[0], (fit_to[1] - 2 * margin_mm) / ext[1]))
    w, h = ext * scale + 2 * margin_mm
    offset = (margin_mm - pic_min[0] * scale, margin_mm - pic_min[1] * scale)
    return PageTransform(scale, offset), float(w), float(h)


def segments_to_layer(layer, seg):
    """Append (M,4) segments as two-point polylines (views of one array: no per-segment copies)."""
    seg = np.ascontiguousarray(seg, dtype=float).reshape(-1, 2, 2)
    layer.polylines.extend(list(seg))


def dash_polyline(poly, on, off):
    """The dashes of a polyline (k, 2) as a list of polylines: `on` mm drawn, `off` mm skipped, the
    pattern starting afresh at the polyline's first point (as SVG's stroke-dasharray does on each
    subpath) and running on across its corners. A dash may turn a corner (it keeps that vertex)."""
    p = np.asarray(poly, float)
    if len(p) < 2:
        return []
    if not (on > 0 and off > 0):
        return [p]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*(p[1:] - p[:-1]).T))])
    total = s[-1]
    if total == 0:
        return [p[:2].copy()]
    period = on + off
    starts = np.arange(0.0, total, period)
    ends = np.minimum(starts + on, total)
    x = np.interp(starts, s, p[:, 0]), np.interp(ends, s, p[:, 0])
    y = np.interp(starts, s, p[:, 1]), np.interp(ends, s, p[:, 1])
    # The vertices strictly inside each dash (a dash across a corner keeps it).
    lo = np.searchsorted(s, starts, side="right")
    hi = np.searchsorted(s, ends, side="left")
    out = []
    for k in range(len(starts)):
        inner = p[lo[k]:hi[k]]
        out.append(np.vstack([[x[0][k], y[0][k]], inner, [x[1][k], y[1][k]]]) if len(inner)
                   else np.array([[x[0][k], y[0][k]], [x[1][k], y[1][k]]]))
    return out


def dashed_polylines(layer):
    """A layer's polylines as they are drawn: split into its dashes when it has a dash pattern."""
    if not layer.dash:
        return layer.polylines
    on, off = layer.dash
    return [d for p in layer.polylines for d in dash_polyline(p, on, off)]
