"""SVG writer: one group per layer, millimetre user units, y flipped from the Drawing's y-up frame."""

from xml.sax.saxutils import escape

import numpy as np


def _path_data(polylines, height):
    parts = []
    for p in polylines:
        pts = np.asarray(p, float)
        ys = height - pts[:, 1]
        s = "M" + " L".join(f"{x:.3f},{y:.3f}" for x, y in zip(pts[:, 0], ys))
        parts.append(s)
    return " ".join(parts)


def drawing_to_svg(drawing, title="Appel shaded drawing"):
    """The drawing as an SVG document (text). viewBox units are millimetres."""
    w, h = drawing.width_mm, drawing.height_mm
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w:.3f}mm" height="{h:.3f}mm" '
        f'viewBox="0 0 {w:.3f} {h:.3f}">',
        f"<title>{escape(title)}</title>",
    ]
    out.append(svg_body(drawing))
    out.append("</svg>")
    return "\n".join(out) + "\n"


def svg_body(drawing):
    """The layer groups only (for embedding in a TechDraw page or another SVG)."""
    out = []
    h = drawing.height_mm
    for layer in drawing.ordered_layers():
        if not layer.polylines:
            continue
        dash = f' stroke-dasharray="{layer.dash[0]:.3f},{layer.dash[1]:.3f}"' if layer.dash else ""
        out.append(f'<g id="{escape(layer.name)}" fill="none" stroke="{layer.color}" '
                   f'stroke-width="{layer.stroke_mm:.3f}" stroke-linecap="round" stroke-linejoin="round"{dash}>')
        # Chunk paths so no single attribute grows unbounded (viewers choke on huge d attributes).
        for i in range(0, len(layer.polylines), 2000):
            out.append(f'<path d="{_path_data(layer.polylines[i:i + 2000], h)}"/>')
        out.append("</g>")
    return "\n".join(out)
