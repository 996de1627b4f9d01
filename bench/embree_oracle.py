"""Run the embreex worker in the bench venv on arrays saved to a temporary .npz (never in FreeCAD's python)."""

import os
import subprocess
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BENCH_PY = os.path.join(ROOT, ".venv-bench", "bin", "python")
WORKER = os.path.join(ROOT, "bench", "embree_rays.py")


def ensure_bench_venv():
    """Build .venv-bench (make bench-venv) if it is missing; returns its python."""
    if not os.path.exists(os.path.join(ROOT, ".venv-bench", ".stamp")):
        subprocess.run(["make", "-C", ROOT, "bench-venv"], check=True, stdout=subprocess.DEVNULL)
    return BENCH_PY


def embree_rays(scene, eye_o, eye_d, shadow_o=None, shadow_d=None, repeat=1):
    """embreex's answers and timings for these rays against the scene's triangles (a dict of arrays)."""
    py = ensure_bench_venv()
    tri_vertices = scene.vertices[scene.triangles].astype(np.float32)
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = os.path.join(tmp, "in.npz"), os.path.join(tmp, "out.npz")
        arrays = dict(tri_vertices=tri_vertices, eye_o=eye_o, eye_d=eye_d, repeat=repeat)
        if shadow_o is not None:
            arrays.update(shadow_o=shadow_o, shadow_d=shadow_d)
        np.savez(src, **arrays)
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
        subprocess.run([py, WORKER, src, dst], check=True, env=env)
        with np.load(dst) as d:
            return {k: d[k] for k in d.files}
