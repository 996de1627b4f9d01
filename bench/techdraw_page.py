"""TechDraw page costs: ShadedView recompute and page export, against TechDraw's own part view (same run).

Run: python3 bench/techdraw_page.py [--repeat N]
Writes bench/results/techdraw_page.json. The peer is TechDraw's DrawViewPart of the same projection
(exact HLRBRep and CoarseView PolyAlgo) on the same assembly, timed in the same process; ratios are
what to quote (2 shared cores: absolute times are noisy).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.append("/usr/lib/freecad-python3/lib")

import FreeCAD  # noqa: E402
import Part  # noqa: E402

from AppelWorkbench.app import features, page_export, techdraw  # noqa: E402
from AppelWorkbench.engine.render import METHODS  # noqa: E402
from AppelWorkbench.engine.scene import Camera, Light  # noqa: E402

from bench.models import AS1 as MODEL  # noqa: E402
OUT = os.path.join(ROOT, "bench", "results", "techdraw_page.json")


def _time(fn, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), ts


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    doc = FreeCAD.newDocument("Bench")
    shape = Part.read(MODEL)
    objs = []
    for i, s in enumerate(shape.Solids):
        f = doc.addObject("Part::Feature", f"Solid{i}")
        f.Shape = s
        objs.append(f)
    cam = Camera.orthographic((1, -1, 1))
    rows = {"model": os.path.basename(MODEL), "solids": len(objs), "faces": len(shape.Faces),
            "machine": platform.machine(), "cpus": os.cpu_count(), "repeat": args.repeat, "timings_s": {}}
    T = rows["timings_s"]
    methods = [m for m in ("points", "cutting-planes") if m in METHODS] or ["wireframe"]
    for method in methods:
        for acc in ("draft", "normal"):
            sv = features.make_shaded_view(objs, camera=cam, lights=[Light(direction=(-0.4, -0.9, 1.4))],
                                           method=method, Accuracy=acc, name=f"SV_{method}_{acc}".replace("-", "_"))
            assert sv.Status == "ok", sv.Status

            def rec(sv=sv):
                sv.touch()
                doc.recompute()
            med, ts = _time(rec, args.repeat)
            T[f"shaded_view_recompute[{method},{acc}]"] = med
            rows[f"symbols[{method},{acc}]"] = sv.SymbolCount
            if "page_export_svg_pdf_offscreen" not in T:
                # Page export through the offscreen route (a fresh freecadcmd per export), while the
                # document holds only the solids and this one view.
                spage = features.page_of(sv)
                with tempfile.TemporaryDirectory() as tmp:
                    med, _ = _time(lambda: page_export.export_page(spage, svg=os.path.join(tmp, "p.svg"),
                                                                   pdf=os.path.join(tmp, "p.pdf")), args.repeat)
                T["page_export_svg_pdf_offscreen"] = med
    # The peer: TechDraw's own part view, same projection and scale, on its own page.
    page = techdraw.make_page(doc, "A4", name="PeerPage")
    for coarse in (False, True):
        v = doc.addObject("TechDraw::DrawViewPart", f"Peer{int(coarse)}")
        page.addView(v)
        o, x, _, z = cam.frame()
        v.Source, v.Direction, v.XDirection = objs, FreeCAD.Vector(*z), FreeCAD.Vector(*x)
        v.CoarseView, v.HardHidden = coarse, True

        def rec_v(v=v):
            v.touch()
            doc.recompute()
            v.getVisibleEdges()
        med, ts = _time(rec_v, args.repeat)
        T[f"techdraw_part_view_recompute[{'coarse' if coarse else 'exact'}]"] = med
    exact = T["techdraw_part_view_recompute[exact]"]
    rows["ratios_vs_techdraw_exact_hlr"] = {k: round(v / exact, 2) for k, v in T.items() if k.startswith("shaded")}
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as fh:
        json.dump(rows, fh, indent=1)
    print(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
