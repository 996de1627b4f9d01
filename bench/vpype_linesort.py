"""Run inside .venv-bench: vpype's linesort (and linemerge + linesort, and --two-opt) on strokes from an .npz.

Usage: .venv-bench/bin/python bench/vpype_linesort.py STROKES.npz [--merge] [--two-opt]   (prints JSON)
Times: wall and CPU (process time: the time on one core, what a shared machine does not inflate).
The .npz holds pts (P,2) and off (n+1) as written by bench/bench_plot.py.
"""

import json
import sys
import time

import numpy as np
import vpype
import vpype_cli


def document(pts, off):
    lc = vpype.LineCollection()
    z = pts[:, 0] + 1j * pts[:, 1]
    for a, b in zip(off[:-1], off[1:]):
        lc.append(z[a:b])
    doc = vpype.Document()
    doc.add(lc, 1)
    return doc


def run(pts, off, pipeline):
    doc = document(pts, off)
    t0, c0 = time.perf_counter(), time.process_time()
    doc = vpype_cli.execute(pipeline, document=doc)
    dt, dc = time.perf_counter() - t0, time.process_time() - c0
    lc = doc.layers[1]
    return {"pipeline": pipeline, "seconds": dt, "cpu_seconds": dc, "pen_up": float(lc.pen_up_length()[0]),
            "strokes": len(lc)}


def main():
    data = np.load(sys.argv[1])
    pts, off = data["pts"], data["off"]
    out = {"vpype": vpype.__version__, "runs": [run(pts, off, "linesort")]}
    if "--merge" in sys.argv:
        out["runs"].append(run(pts, off, "linemerge --tolerance 0.001 linesort"))
    if "--two-opt" in sys.argv:
        out["runs"].append(run(pts, off, "linemerge --tolerance 0.001 linesort --two-opt --passes 250"))
    print(json.dumps(out))


if __name__ == "__main__":
    main()
