"""Page export to SVG and PDF: TechDraw's own exporter, headless through the offscreen Qt route.

FreeCAD 0.20 has no App-side page export. When the GUI is up we call TechDrawGui directly; otherwise
the document is saved to a temporary copy and a `QT_QPA_PLATFORM=offscreen freecadcmd` job
(gui/export_job.py) opens it, shows the page and exports (about a second). `compose_page_svg` is the
GUI-free fallback: the processed template plus the symbol views, composed as text.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

import FreeCAD

from ..engine.errors import AppelError, InputError, InternalError
from ..output.atomic import atomic_write

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FREECADCMD = shutil.which("freecadcmd") or "/usr/bin/freecadcmd"


def export_page(page, svg=None, pdf=None, timeout=180):
    """Export a TechDraw page to svg and/or pdf paths. Returns the list of files written."""
    if not svg and not pdf:
        raise InputError("say where to export the page: give an .svg or a .pdf path")
    if FreeCAD.GuiUp:
        from ..gui.export_job import export_shown_page
        return export_shown_page(page, svg, pdf)
    doc = page.Document
    with tempfile.TemporaryDirectory(prefix="appel-export-") as tmp:
        fcstd = os.path.join(tmp, "page.FCStd")
        doc.saveCopy(fcstd)
        return export_fcstd(fcstd, page.Name, svg, pdf, timeout=timeout, workdir=tmp)


def export_fcstd(fcstd, page_name, svg=None, pdf=None, timeout=180, workdir=None):
    """Open a saved document in an offscreen freecadcmd, recompute, export one page to svg/pdf."""
    own = workdir is None
    tmp = tempfile.mkdtemp(prefix="appel-export-") if own else workdir
    try:
        job = {"fcstd": os.path.abspath(fcstd), "page": page_name, "root": ROOT,
               "svg": os.path.join(tmp, "out.svg") if svg else None,
               "pdf": os.path.join(tmp, "out.pdf") if pdf else None,
               "result": os.path.join(tmp, "result.json")}
        job_file = os.path.join(tmp, "job.json")
        with open(job_file, "w", encoding="utf-8") as fh:
            json.dump(job, fh)
        home = os.path.join(tmp, "home")
        os.makedirs(home, exist_ok=True)
        env = dict(os.environ, QT_QPA_PLATFORM="offscreen", APPEL_EXPORT_JOB=job_file,
                   FREECAD_USER_HOME=home, QTWEBENGINE_DISABLE_SANDBOX="1")
        code = (f"import sys; sys.path.insert(0, {ROOT!r}); "
                "from AppelWorkbench.gui import export_job; export_job.main()")
        try:
            proc = subprocess.run([FREECADCMD, "-c", code], env=env, cwd=tmp, timeout=timeout,
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        except subprocess.TimeoutExpired:
            raise InternalError(f"the offscreen page export did not finish in {timeout} s") from None
        result = _read_json(job["result"])
        if proc.returncode != 0 or not result.get("ok"):
            msg = result.get("error") or _last_line(proc.stdout)
            raise InternalError(f"page export failed: {msg}")
        written = []
        for key, dest in (("svg", svg), ("pdf", pdf)):
            if dest:
                with open(job[key], "rb") as fh:
                    atomic_write(dest, fh.read(), "wb")
                written.append(os.path.abspath(dest))
        return written
    finally:
        if own:
            shutil.rmtree(tmp, ignore_errors=True)


def _read_json(path):
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return {}


def _last_line(text):
    lines = [l for l in (text or "").splitlines() if l.strip()]
    return lines[-1] if lines else "no output"


def compose_page_svg(page):
    """The page as SVG text without the GUI: processed template + symbol views (+ part views' SVG)."""
    import TechDraw
    tpl = page.Template
    if tpl is None:
        raise InputError(f"page {page.Label} has no template")
    page.Document.recompute()
    W, H = tpl.Width.Value, tpl.Height.Value
    with open(tpl.PageResult, encoding="utf-8") as fh:
        tsvg = fh.read()
    body = []
    for v in page.Views:
        x, y, s = v.X.Value, v.Y.Value, v.Scale
        if v.isDerivedFrom("TechDraw::DrawViewPart"):
            body.append(f'<g transform="translate({x:.4f},{H - y:.4f})">{TechDraw.viewPartAsSvg(v)}</g>')
        elif v.isDerivedFrom("TechDraw::DrawViewSymbol"):
            sym = re.sub(r"^<\?xml[^>]*>", "", v.Symbol).strip()
            vb = [float(t) for t in re.search(r'viewBox="([^"]+)"', sym).group(1).replace(",", " ").split()]
            w, h = vb[2] * s, vb[3] * s
            inner = re.sub(r"^<svg[^>]*>|</svg>\s*$", "", sym)
            # Nested <svg> elements mis-render in QtSvg: a transformed group instead (notes).
            body.append(f'<g transform="translate({x - w / 2 - vb[0] * s:.4f},{H - y - h / 2 - vb[1] * s:.4f}) '
                        f'scale({s})">{inner}</g>')
    i = tsvg.rfind("</svg>")
    return tsvg[:i] + "\n".join(body) + tsvg[i:]


def write_composed_svg(page, path):
    atomic_write(path, compose_page_svg(page))
    return os.path.abspath(path)


__all__ = ["export_page", "export_fcstd", "compose_page_svg", "write_composed_svg", "AppelError"]
