"""TechDraw's own page export (SVG, PDF) inside a GUI session, and the offscreen job that runs it headless.

The job is started by app/page_export.py as `QT_QPA_PLATFORM=offscreen freecadcmd -c ...`; its
parameters come in a JSON file named by $APPEL_EXPORT_JOB (freecadcmd mis-parses extra argv).
"""

import json
import os
import sys
import traceback


def export_shown_page(page, svg=None, pdf=None):
    """Show the page (creates its Qt scene), then export it with TechDrawGui. Returns files written."""
    import FreeCADGui
    import TechDrawGui
    page.ViewObject.show()
    FreeCADGui.updateGui()
    written = []
    for dest, fn in ((svg, TechDrawGui.exportPageAsSvg), (pdf, TechDrawGui.exportPageAsPdf)):
        if not dest:
            continue
        dest = os.path.abspath(dest)
        os.makedirs(os.path.dirname(dest), exist_ok=True)
        base, ext = os.path.splitext(dest)
        tmp = f"{base}.part{os.getpid()}{ext}"
        fn(page, tmp)
        if not os.path.isfile(tmp) or os.path.getsize(tmp) == 0:
            raise RuntimeError(f"TechDraw wrote no {ext} file for page {page.Label}")
        os.replace(tmp, dest)
        written.append(dest)
    return written


def main():
    """Entry of the offscreen job: open, recompute, show, export, report, and always os._exit."""
    job = {}
    code = 1
    try:
        with open(os.environ["APPEL_EXPORT_JOB"], encoding="utf-8") as fh:
            job = json.load(fh)
        if job["root"] not in sys.path:
            sys.path.insert(0, job["root"])
        import FreeCAD
        import FreeCADGui
        FreeCADGui.showMainWindow()
        doc = FreeCAD.openDocument(job["fcstd"])
        doc.recompute()
        page = doc.getObject(job["page"])
        if page is None:
            raise RuntimeError(f"no page named {job['page']} in {job['fcstd']}")
        export_shown_page(page, job.get("svg"), job.get("pdf"))
        result = {"ok": True}
        code = 0
    except BaseException as e:  # the job must report, then leave the GUI loop for good
        traceback.print_exc()
        result = {"ok": False, "error": f"{type(e).__name__}: {e}".splitlines()[0]}
    try:
        if job.get("result"):
            with open(job["result"], "w", encoding="utf-8") as fh:
                json.dump(result, fh)
    finally:
        sys.stdout.flush()
        os._exit(code)
