"""The TechDraw page: an ISO 7200 sheet with its title block filled and one embedded SVG per shaded view.

A shaded drawing (engine Drawing, page mm, y up) becomes ONE DrawViewSymbol, never thousands of
items (TechDraw slows down per graphics item). Sizing: TechDraw's Qt renderer reads a symbol's
width/height at 90 dpi when given in mm, so the symbol is written with width/height in unitless px at
96 dpi and its viewBox in mm; then 1 viewBox unit is exactly 1 page mm (notes: freecad-0.20-headless).
"""

from __future__ import annotations

import datetime
import os
from dataclasses import dataclass

import FreeCAD

from ..engine.errors import InputError
from ..output.svg import svg_body

PX_PER_MM = 96.0 / 25.4
APPEL_NOTE = "shaded per Appel 1968"
VIEW_PROPERTY = "AppelShadedView"   # dynamic link on a symbol view back to its ShadedView (features.py)


@dataclass(frozen=True)
class Sheet:
    """A FreeCAD-shipped landscape template and the free drawing area above its title block (page mm, y up)."""

    name: str
    file: str
    width: float
    height: float
    area: tuple   # (x0, y0, x1, y1)

    @property
    def path(self):
        return os.path.join(FreeCAD.getResourceDir(), "Mod", "TechDraw", "Templates", self.file)

    @property
    def area_size(self):
        x0, y0, x1, y1 = self.area
        return (x1 - x0, y1 - y0)

    @property
    def area_center(self):
        x0, y0, x1, y1 = self.area
        return (0.5 * (x0 + x1), 0.5 * (y0 + y1))


# Areas: inside the frame and above the title block, 2 mm to spare (frames measured on the exported
# PDFs: A4 x 10..287, y 10..190, title block top 48; A3 x 20..410, y 10..287, title block top 70).
SHEETS = {
    "A4": Sheet("A4", "A4_Landscape_ISO7200TD.svg", 297.0, 210.0, (12.0, 50.0, 285.0, 188.0)),
    "A3": Sheet("A3", "A3_Landscape_ISO7200TD.svg", 420.0, 297.0, (22.0, 72.0, 408.0, 285.0)),
}


def sheet(size):
    try:
        return SHEETS[str(size).upper()]
    except KeyError:
        raise InputError(f"unknown sheet size {size!r}; use one of: {', '.join(SHEETS)}") from None


def scale_text(scale):
    """Page scale as drawing convention writes it: 1:2, 1:1, 5:1 (rounded to 3 significant digits)."""
    s = float(scale)
    if not (s > 0):
        return "-"
    if s >= 1:
        return f"{_g(s)}:1"
    return f"1:{_g(1.0 / s)}"


def _g(v):
    return f"{v:.3g}" if abs(v - round(v)) > 1e-3 * v else str(int(round(v)))


def symbol_svg(drawing, title="Appel shaded view"):
    """The drawing as a symbol SVG: width/height in 96-dpi px, viewBox in mm (1 unit = 1 page mm)."""
    w, h = drawing.width_mm, drawing.height_mm
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{w * PX_PER_MM:.4f}" height="{h * PX_PER_MM:.4f}" '
            f'viewBox="0 0 {w:.4f} {h:.4f}">\n<title>{_esc(title)}</title>\n{svg_body(drawing)}\n</svg>\n')


def _esc(t):
    return str(t).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def make_page(doc, size="A4", name="AppelPage"):
    """A DrawPage with the ISO 7200 template of this size (the template is set before any view is added)."""
    sh = sheet(size)
    if not os.path.isfile(sh.path):
        raise InputError(f"the FreeCAD template {sh.path} is missing; reinstall the freecad package")
    page = doc.addObject("TechDraw::DrawPage", name)
    tpl = doc.addObject("TechDraw::DrawSVGTemplate", name + "Template")
    tpl.Template = sh.path
    page.Template = tpl
    page.Label = name
    return page


def page_sheet(page):
    """The Sheet whose template this page uses (A4 when the template is not one of ours)."""
    tpl = page.Template
    f = os.path.basename(getattr(tpl, "Template", "") or "")
    for sh in SHEETS.values():
        if sh.file == f:
            return sh
    return SHEETS["A4"]


def fill_title_block(page, title, scale=None, date=None, note=APPEL_NOTE, author=None):
    """Fill the ISO 7200 fields: title, scale, date, sheet size, and the note "shaded per Appel 1968"."""
    tpl = page.Template
    texts = dict(tpl.EditableTexts)
    sh = page_sheet(page)
    date = date or datetime.date.today().strftime("%d/%m/%Y")
    values = {"DRAWING_TITLE": title, "FC-DATE": date, "FC-SI": sh.name, "FC-SH": "1 / 1",
              "FreeCAD_DRAWING": note, "FC-REV": ""}
    if scale is not None:
        values["FC-SC"] = scale_text(scale)
    if author is not None:
        values["AUTHOR_NAME"] = author
    for k, v in values.items():
        if k in texts:
            texts[k] = str(v)
    tpl.EditableTexts = texts
    return texts


def add_symbol_view(page, drawing, name="AppelShade", center=None, label=None):
    """One DrawViewSymbol holding the whole drawing, centred at `center` (page mm), scale exactly 1."""
    doc = page.Document
    sym = doc.addObject("TechDraw::DrawViewSymbol", name)
    if label:
        sym.Label = label
    page.addView(sym)
    update_symbol_view(sym, drawing, center if center is not None else page_sheet(page).area_center)
    return sym


def update_symbol_view(sym, drawing, center=None):
    """Replace the symbol's SVG; keep it at scale 1 (the drawing is already in page mm)."""
    sym.Symbol = symbol_svg(drawing)
    sym.ScaleType = "Custom"
    sym.Scale = 1.0
    if center is not None:
        # addView moves a new view to the page centre, so the position is set after it (notes).
        sym.X, sym.Y = float(center[0]), float(center[1])


def drawing_fits(page, drawing):
    w, h = page_sheet(page).area_size
    return drawing.width_mm <= w + 1e-6 and drawing.height_mm <= h + 1e-6


def build_page(doc, drawing, page=None, size="A4", title=None, scale=None, center=None, name="AppelShade",
               date=None):
    """The page for one shaded drawing: template + filled title block + one embedded symbol view.

    drawing: engine Drawing in page mm (RenderResult.drawing); scale: page mm per model mm for the
    title block (RenderResult.transform.scale; read from drawing.meta when None). Returns the page.
    """
    if page is None:
        page = make_page(doc, size)
    if scale is None:
        scale = drawing.meta.get("scale")
    fill_title_block(page, title or doc.Label or doc.Name, scale, date=date)
    add_symbol_view(page, drawing, name=name, center=center)
    return page


def symbol_views(page):
    return [v for v in page.Views if v.isDerivedFrom("TechDraw::DrawViewSymbol")]


def view_bounds(view):
    """(x0, y0, x1, y1) page mm of a symbol view: centre X,Y, size from the viewBox times Scale."""
    import re
    m = re.search(r'viewBox="([^"]+)"', view.Symbol)
    if not m:
        raise InputError(f"the symbol view {view.Name} has no viewBox")
    vb = [float(t) for t in m.group(1).replace(",", " ").split()]
    w, h = vb[2] * view.Scale, vb[3] * view.Scale
    x, y = view.X.Value, view.Y.Value
    return (x - w / 2, y - h / 2, x + w / 2, y + h / 2)
