# Fresh freecadcmd: Init.py registered our self-tests with FreeCAD's test framework; run them there.
import json
import os
import sys
import traceback
import unittest

P = json.load(open(os.environ["APPEL_TEST_JOB"]))
out = {}
try:
    import FreeCAD
    out["registered"] = "TestAppelWorkbench" in FreeCAD.__unit_test__
    meta = FreeCAD.Metadata(P["package_xml"])
    wb = meta.Content["workbench"][0]
    out["meta"] = {"name": meta.Name, "classname": wb.Classname, "icon": meta.Icon,
                   "supports": meta.supportsCurrentFreeCAD()}
    suite = unittest.defaultTestLoader.loadTestsFromName("TestAppelWorkbench")
    res = unittest.TextTestRunner(verbosity=2).run(suite)
    out["tests_run"], out["failures"] = res.testsRun, len(res.failures) + len(res.errors)
    out["ok"] = True
except Exception:
    out["error"] = traceback.format_exc()
with open(P["result"], "w") as fh:
    json.dump(out, fh)
sys.exit(0 if out.get("ok") else 1)
