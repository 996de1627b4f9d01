"""embreex worker (runs in .venv-bench only): first hits and occlusion for rays saved in an .npz, timed.

Usage: .venv-bench/bin/python bench/embree_rays.py IN.npz OUT.npz
IN: tri_vertices (T,3,3), eye_o, eye_d (N,3), optional shadow_o, shadow_d (M,3), repeat.
OUT: prim (N,) (-1 miss), tfar (N,), occluded (M,) bool, build_s, eye_s, shadow_s (best wall of repeat),
eye_cpu_s, shadow_cpu_s (best process CPU time).
"""

import sys
import time

import numpy as np
from embreex import rtcore_scene as rtcs
from embreex.mesh_construction import TriangleMesh


def main(src, dst):
    d = np.load(src)
    repeat = int(d["repeat"]) if "repeat" in d else 1
    t0 = time.perf_counter()
    scene = rtcs.EmbreeScene()
    TriangleMesh(scene, np.ascontiguousarray(d["tri_vertices"], dtype=np.float32))
    eye_o = np.ascontiguousarray(d["eye_o"], dtype=np.float32)
    eye_d = np.ascontiguousarray(d["eye_d"], dtype=np.float32)
    first = scene.run(eye_o[:1], eye_d[:1], output=1)   # the BVH is committed on the first query
    build = time.perf_counter() - t0
    del first
    out = {"build_s": build}
    scene.run(eye_o, eye_d, output=1)  # one untimed batch (steady state: memory, caches), as for our engine
    best, best_cpu = np.inf, np.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        res = scene.run(eye_o, eye_d, output=1)
        best, best_cpu = min(best, time.perf_counter() - t0), min(best_cpu, time.process_time() - c0)
    out.update(prim=res["primID"].astype(np.int32), tfar=res["tfar"].astype(np.float64), eye_s=best,
               eye_cpu_s=best_cpu)
    if "shadow_o" in d:
        sh_o = np.ascontiguousarray(d["shadow_o"], dtype=np.float32)
        sh_d = np.ascontiguousarray(d["shadow_d"], dtype=np.float32)
        scene.run(sh_o, sh_d, query="OCCLUDED")  # untimed, as above
        best, best_cpu = np.inf, np.inf
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            occ = scene.run(sh_o, sh_d, query="OCCLUDED")
            best, best_cpu = min(best, time.perf_counter() - t0), min(best_cpu, time.process_time() - c0)
        out.update(occluded=(occ != -1), shadow_s=best, shadow_cpu_s=best_cpu)
    np.savez(dst, **out)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
