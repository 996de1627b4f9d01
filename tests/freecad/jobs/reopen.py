# Fresh freecadcmd: reopen a saved ShadedView, check its proxy and migrated properties, recompute, save.
import json
import os
import sys
import traceback

P = json.load(open(os.environ["APPEL_TEST_JOB"]))
out = {}
try:
    import FreeCAD
    doc = FreeCAD.openDocument(P["fcstd"])
    sv = doc.getObject(P["view"])
    out["proxy"] = f"{type(sv.Proxy).__module__}.{type(sv.Proxy).__name__}"
    out["props"] = list(sv.PropertiesList)
    out["schema"] = sv.SchemaVersion
    out["gui_up"] = FreeCAD.GuiUp
    from AppelWorkbench.app import features
    out["module_file"] = features.__file__
    before = features.symbol_view(sv).Symbol
    for k, v in P.get("set", {}).items():
        setattr(sv, k, v)
    sv.touch()
    doc.recompute()
    out["status"] = sv.Status
    out["symbols"] = sv.SymbolCount
    out["svg_same"] = features.symbol_view(sv).Symbol == before
    from AppelWorkbench.app import techdraw
    out["bounds"] = list(techdraw.view_bounds(features.symbol_view(sv)))
    out["invalid"] = [o.Name for o in doc.Objects if "Invalid" in o.State]
    doc.saveAs(P["out"])
    out["ok"] = True
except Exception:
    out["error"] = traceback.format_exc()
with open(P["result"], "w") as fh:
    json.dump(out, fh)
sys.exit(0 if out.get("ok") else 1)
