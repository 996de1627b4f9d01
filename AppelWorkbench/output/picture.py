"""Write a drawing as OUTDIR/<name>.svg and a PNG preview OUTDIR/<name>.png, each file whole or not at all."""

import os

from .atomic import atomic_write
from .raster import png_bytes, rasterize
from .svg import drawing_to_svg

PREVIEW_DPI = 150.0


def write_picture(drawing, outdir, name, png=True, title="Appel shaded drawing"):
    """Both files are encoded before either is written. Returns the paths written."""
    svg = drawing_to_svg(drawing, title=title)
    data = png_bytes(rasterize(drawing, dpi=PREVIEW_DPI, antialias=True)) if png else None
    paths = [os.path.join(outdir, f"{name}.svg")]
    atomic_write(paths[0], svg)
    if data is not None:
        paths.append(os.path.join(outdir, f"{name}.png"))
        atomic_write(paths[1], data, "wb")
    return paths
