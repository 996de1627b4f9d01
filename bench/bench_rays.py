"""Ray engine throughput: eye and shadow Mrays/s, 1 and 2 threads, against embreex on the same rays in the same run.

Scenes: four UV spheres on a ground quad (15,874 triangles, the scene of the project's performance
notes) and as1-oc-214.stp. Writes bench/results/rays.json. Run: make bench-rays (or
/usr/bin/python3 bench/bench_rays.py [--size 1024] [--repeat 5]). Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time

# numpy's BLAS threads spin-wait after each product (e.g. the shadow origins' n @ LIGHT) and the
# process CPU time of the next timed batch would count them: one BLAS thread.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from AppelWorkbench.engine import primitives  # noqa: E402
from AppelWorkbench.engine.raycast import RayScene  # noqa: E402
from AppelWorkbench.engine.render import picture_range  # noqa: E402
from AppelWorkbench.engine.scene import Camera  # noqa: E402
from AppelWorkbench.output.atomic import atomic_write  # noqa: E402
from bench.embree_oracle import embree_rays  # noqa: E402

from bench.models import AS1  # noqa: E402
LIGHT = np.array([0.35, -0.25, 0.9]) / np.linalg.norm([0.35, -0.25, 0.9])


def spheres_scene():
    """Four UV spheres (32 x 64) on a ground quad: 4 x 3968 + 2 = 15,874 triangles."""
    from AppelWorkbench.engine.scene import Scene, SceneObject

    parts = []
    for c in ((-1.2, -1.2, 1.0), (1.2, -1.2, 1.0), (-1.2, 1.2, 1.0), (1.2, 1.2, 1.0)):
        s = primitives.uv_sphere(center=c, radius=1.0, n_lat=32, n_lon=64)
        parts.append(s)
    verts, faces, fobj = [], [], []
    base = 0
    for k, s in enumerate(parts):
        verts.append(s.vertices)
        faces += [[list(base + t)] for t in s.triangles]
        fobj += [k] * len(s.triangles)
        base += len(s.vertices)
    verts.append(np.array([[-4, -4, 0], [4, -4, 0], [4, 4, 0], [-4, 4, 0]], float))
    faces.append([[base, base + 1, base + 2, base + 3]])
    fobj.append(4)
    objects = [SceneObject(f"Sphere{k}") for k in range(4)] + [SceneObject("Ground", "sheet")]
    return Scene.from_polygons(np.concatenate(verts), faces, fobj, None, objects)


def as1_scene():
    from AppelWorkbench.app.inputs import load_input

    return load_input(AS1).scene


def eye_rays(scene, camera, size):
    lo, hi = picture_range(scene, camera)
    u = np.linspace(lo[0], hi[0], size)
    v = np.linspace(lo[1], hi[1], size)
    uv = np.stack(np.meshgrid(u, v), axis=-1).reshape(-1, 2)
    return camera.eye_rays(uv, scene.radius())


def best_of(fn, repeat):
    """(best wall seconds, best CPU seconds of this process, result): on a shared machine the CPU time
    is the per-core figure, the wall time shows what the load left us. One untimed call first (the
    first batches of a process ran up to 2.8x slower: fresh memory; embreex's worker does the same)."""
    fn()
    best, best_cpu, out = np.inf, np.inf, None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return best, best_cpu, out


def bench_scene(name, scene, size, repeat, rounds=3):
    """One scene's row. `rounds` rounds, each ours (eye and shadow, 1 then 2 threads, best of
    `repeat`) and then embreex (best of `repeat`); every figure is the best over the rounds. This
    VM's single-thread speed moves between phases seconds long (the same eye batch 12-19 Mrays/s
    within a minute), so one block of ours and one of embreex could compare two phases; rounds let
    each side meet the fast one."""
    c = scene.center()
    camera = Camera.perspective(c + 3.0 * scene.radius() * np.array([0.55, -0.65, 0.52]), c)
    o, d = eye_rays(scene, camera, size)
    t0 = time.perf_counter()
    rays = RayScene(scene)
    build = time.perf_counter() - t0
    row = {"scene": name, "triangles": int(len(scene.triangles)), "eye_rays": int(len(o)),
           "bvh_build_s": build, "bvh_depth": rays.bvh_depth, "traversal": rays.traversal, "isa": rays.isa,
           "rounds": rounds}
    hits = rays.first_hit(o, d, threads=2)
    on = hits.hit
    row["eye_hit_fraction"] = float(on.mean())
    # Shadow rays from every hit toward a distant light; the same offset origins for both engines
    # (1e-4 of the scene radius along the face normal, toward the light) so the batches are equal.
    n = scene.face_normal[hits.face[on]]
    n = n * np.sign(n @ LIGHT)[:, None]
    so = hits.point[on] + 1e-4 * scene.radius() * n
    sd = np.broadcast_to(LIGHT, so.shape).copy()
    ex = hits.face[on]
    best = {}

    def keep(key, t, cpu):
        w, c0 = best.get(key, (np.inf, np.inf))
        best[key] = (min(w, t), min(c0, cpu))

    occ = None
    emb = None
    for _ in range(rounds):
        # 1-thread runs before 2-thread ones within a round (the core starts std::threads per batch,
        # which do not spin after it, but another library's idle workers could still be counted in a
        # following 1-thread run's process CPU time).
        for th in (1, 2):
            t, cpu, _ = best_of(lambda: rays.first_hit(o, d, threads=th), repeat)
            keep(f"eye_{th}t", t, cpu)
            t, cpu, occ = best_of(lambda: rays.occluded(so, directions=sd, exclude=ex, threads=th), repeat)
            keep(f"shadow_{th}t", t, cpu)
        e = embree_rays(scene, o, d, so, sd, repeat=repeat)
        for kind in ("eye", "shadow"):
            keep(f"embreex_{kind}", float(e[f"{kind}_s"]), float(e[f"{kind}_cpu_s"]))
        if emb is None:
            emb = e
        row["embreex_build_s"] = min(row.get("embreex_build_s", np.inf), float(e["build_s"]))
    for kind, count in (("eye", len(o)), ("shadow", len(so))):
        for th in (1, 2):
            t, cpu = best[f"{kind}_{th}t"]
            row[f"{kind}_mrays_s_{th}t"] = count / t / 1e6
            row[f"{kind}_mrays_per_cpu_s_{th}t"] = count / cpu / 1e6
        t, cpu = best[f"embreex_{kind}"]
        row[f"embreex_{kind}_mrays_s"] = count / t / 1e6
        row[f"embreex_{kind}_mrays_per_cpu_s"] = count / cpu / 1e6
    row["shadow_light_grid"] = rays.used_light_grid
    row["shadow_rays"] = int(len(so))
    row["shadow_occluded_fraction"] = float(occ.mean())
    row["eye_scaling_2t"] = row["eye_mrays_s_2t"] / row["eye_mrays_s_1t"]
    row["shadow_scaling_2t"] = row["shadow_mrays_s_2t"] / row["shadow_mrays_s_1t"]
    row["ratio_eye_per_cpu_vs_embreex"] = row["eye_mrays_per_cpu_s_1t"] / row["embreex_eye_mrays_per_cpu_s"]
    row["ratio_shadow_per_cpu_vs_embreex"] = row["shadow_mrays_per_cpu_s_1t"] / row["embreex_shadow_mrays_per_cpu_s"]
    row["ratio_eye_1t_vs_embreex"] = row["eye_mrays_s_1t"] / row["embreex_eye_mrays_s"]
    row["ratio_shadow_1t_vs_embreex"] = row["shadow_mrays_s_1t"] / row["embreex_shadow_mrays_s"]
    row["ratio_eye_2t_vs_embreex"] = row["eye_mrays_s_2t"] / row["embreex_eye_mrays_s"]
    row["ratio_shadow_2t_vs_embreex"] = row["shadow_mrays_s_2t"] / row["embreex_shadow_mrays_s"]
    prim = emb["prim"]
    ours = hits.face
    theirs = np.where(prim >= 0, scene.tri_face[np.maximum(prim, 0)], -1)
    row["face_agreement_all_spots"] = float((ours == theirs).mean())
    row["shadow_agreement"] = float((occ == emb["occluded"]).mean())
    return row


class TwoThreadProbe:
    """bench/two_threads.c, built once: what the machine gives a second thread right now (a
    compute-bound and an L2-bound loop, nothing shared). On this VM it moves between ~1.0x and 2.0x
    within minutes, and no program's 2-thread scaling beats it, so each row records it beside ours."""

    def __init__(self):
        self.exe, self.error, self._dir = None, None, None
        cc = shutil.which("cc") or shutil.which("gcc")
        if cc is None:
            self.error = "no C compiler"
            return
        self._dir = tempfile.mkdtemp(prefix="appel-two-threads-")
        exe = os.path.join(self._dir, "two_threads")
        r = subprocess.run([cc, "-O2", "-mavx2", "-mfma", "-pthread", os.path.join(ROOT, "bench", "two_threads.c"),
                            "-o", exe], capture_output=True, text=True)
        if r.returncode != 0:
            self.error = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else "compile failed"
        else:
            self.exe = exe

    def measure(self, reps=3):
        if self.exe is None:
            return {"error": self.error}
        r = subprocess.run([self.exe, str(reps)], capture_output=True, text=True)
        return json.loads(r.stdout) if r.returncode == 0 else {"error": r.stderr.strip()[-200:]}

    def close(self):
        if self._dir is not None:
            shutil.rmtree(self._dir, ignore_errors=True)


def with_machine(row, before, after):
    """The machine's 2-thread ratios around a row's runs, and our scaling as a share of the FMA one."""
    row["machine_two_threads_before"], row["machine_two_threads_after"] = before, after
    fma = [m["fma"]["ratio_median"] for m in (before, after) if "fma" in m]
    if fma:
        row["machine_fma_2t_ratio"] = float(np.mean(fma))
        for kind in ("eye", "shadow"):
            row[f"{kind}_scaling_2t_of_machine"] = row[f"{kind}_scaling_2t"] / row["machine_fma_2t_ratio"]
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=1024, help="eye rays per side (default 1024 x 1024)")
    ap.add_argument("--repeat", type=int, default=5, help="best of this many runs (the machine is shared)")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results", "rays.json"))
    ap.add_argument("--rounds", type=int, default=3, help="rounds of ours then embreex; each figure the best over them")
    ap.add_argument("--skip-as1", action="store_true")
    args = ap.parse_args(argv)
    load_before = os.getloadavg()
    probe = TwoThreadProbe()
    scenes = [("spheres-16k", spheres_scene)]
    if not args.skip_as1 and os.path.exists(AS1):
        scenes.append(("as1-oc-214", as1_scene))
    try:
        rows, before = [], probe.measure()
        for name, make in scenes:
            row = bench_scene(name, make(), args.size, args.repeat, args.rounds)
            after = probe.measure()
            rows.append(with_machine(row, before, after))
            before = after
    finally:
        probe.close()
    result = {
        "what": "ray engine (double, watertight, SAH BVH collapsed to 4-wide, packets of 16 coherent rays in 4 x 4 "
                "tiles of the roster's rows, incoherent ones as halves and quads, per-ray setup four rays at a time, "
                "AVX2 kernels with SSE2 fallback, std::threads; shadow rays toward the distant light through a "
                "light-space grid built in the call; freed output buffers kept for the next batch) vs embreex 4 (float, "
                "rtcIntersect1 from Python) on the same rays, same run; both time only the batch call",
        "when_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "machine": {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                    "loadavg_before": load_before, "loadavg_after": os.getloadavg()},
        "size": args.size, "repeat": args.repeat, "rounds": args.rounds, "rows": rows,
    }
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    atomic_write(args.out, json.dumps(result, indent=2) + "\n")
    for r in rows:
        print(f"{r['scene']:>12} {r['triangles']:>6} tris | wall Mrays/s: eye {r['eye_mrays_s_1t']:.2f} 1t "
              f"{r['eye_mrays_s_2t']:.2f} 2t, shadow {r['shadow_mrays_s_1t']:.2f} 1t {r['shadow_mrays_s_2t']:.2f} 2t; "
              f"embreex eye {r['embreex_eye_mrays_s']:.2f} shadow {r['embreex_shadow_mrays_s']:.2f} | per CPU-s: "
              f"eye {r['eye_mrays_per_cpu_s_1t']:.2f} shadow {r['shadow_mrays_per_cpu_s_1t']:.2f}, embreex eye "
              f"{r['embreex_eye_mrays_per_cpu_s']:.2f} shadow {r['embreex_shadow_mrays_per_cpu_s']:.2f} | "
              f"face agreement {r['face_agreement_all_spots']:.4f}")
        if "machine_fma_2t_ratio" in r:
            print(f"{'':>12} 2-thread scaling: eye {r['eye_scaling_2t']:.2f}x, shadow {r['shadow_scaling_2t']:.2f}x; "
                  f"the machine gave two threads {r['machine_fma_2t_ratio']:.2f}x (bench/two_threads.c, before and "
                  f"after), so eye {r['eye_scaling_2t_of_machine']:.2f}, shadow {r['shadow_scaling_2t_of_machine']:.2f} of it")
    print(f"load average before {load_before}, after {os.getloadavg()}; wrote {args.out}")


if __name__ == "__main__":
    main()
