"""bin/appel render end to end: real files, exit codes, one-line errors, JSON lines vs OpenCASCADE,
and the same job through freecadcmd giving the same lines."""

import json
import os
import subprocess

import numpy as np
import pytest
from shared_models import MODELS, AS1

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
APPEL = os.path.join(ROOT, "bin", "appel")


def appel(*args, cwd=None):
    return subprocess.run([APPEL, *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=300)


@pytest.fixture(scope="module")
def as1_render(tmp_path_factory):
    out = tmp_path_factory.mktemp("as1")
    r = appel("render", AS1, "--view-dir", "1,1,1", "--up", "0,0,1", "--ortho", "--method", "wireframe", "-o", out,
              "--lines-json", out / "lines.json")
    assert r.returncode == 0, r.stderr
    return out, json.loads((out / "lines.json").read_text())


def test_render_writes_svg_png_and_lines_json(as1_render):
    out, data = as1_render
    assert (out / "as1-oc-214.svg").read_text().startswith("<?xml")
    assert (out / "as1-oc-214.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert set(data) >= {"frame", "visible", "hidden", "shadow_outlines", "timings_s"}
    z = np.ones(3) / np.sqrt(3)
    x = np.cross([0, 0, 1], z)
    x /= np.linalg.norm(x)
    np.testing.assert_allclose(data["frame"]["z"], z, atol=1e-15)
    np.testing.assert_allclose(data["frame"]["x"], x, atol=1e-15)
    np.testing.assert_allclose(data["frame"]["y"], np.cross(z, x), atol=1e-15)
    assert len(data["visible"]) > 1000 and data["hidden"] == []


def _sample(polylines, step):
    pts = []
    for p in polylines:
        p = np.asarray(p, float)
        for a, b in zip(p[:-1], p[1:]):
            n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
            t = np.linspace(0, 1, n + 1)[:, None]
            pts.append(a + t * (b - a))
    return np.concatenate(pts)


def _max_gap(src, dst, cell):
    """Largest distance from a point of src (N,2) to its nearest point of dst (M,2), exact where it is
    below cell (a grid of that cell size, 3x3 neighbourhoods); inf where no dst point is that close."""
    from collections import defaultdict

    buckets = defaultdict(list)
    for k, key in enumerate(map(tuple, np.floor(dst / cell).astype(np.int64))):
        buckets[key].append(k)
    groups = defaultdict(list)
    for k, key in enumerate(map(tuple, np.floor(src / cell).astype(np.int64))):
        groups[key].append(k)
    worst = 0.0
    for (i, j), ks in groups.items():
        near = [m for di in (-1, 0, 1) for dj in (-1, 0, 1) for m in buckets.get((i + di, j + dj), ())]
        if not near:
            return np.inf
        d = np.sqrt(((src[ks][:, None, :] - dst[near][None]) ** 2).sum(-1)).min(axis=1)
        worst = max(worst, float(d.max()))
    return worst


def test_wireframe_lines_are_opencascades_sharp_edges(as1_render):
    """Independent oracle: OCC's reflectLines (same frame: X = Up x Z) gives every sharp edge, seen
    and hidden; our wireframe and OCC's edges cover each other to the mesher's chord tolerance."""
    import FreeCAD
    import Part

    _, data = as1_render
    shape = Part.Shape()
    shape.read(AS1)
    V = FreeCAD.Vector
    polys = []
    for vis in (True, False):
        comp = shape.reflectLines(ViewDir=V(1, 1, 1), ViewPos=V(0, 0, 0), UpDir=V(0, 0, 1), EdgeType="Sharp",
                                  Visible=vis)
        for e in comp.Edges:
            pts = e.discretize(Deflection=0.02)
            polys.append([(p.x, p.y) for p in pts])
    ours = [s.reshape(2, 2) for s in np.asarray(data["visible"], float)]
    tol = 1e-3 * shape.BoundBox.DiagonalLength     # the default chord tolerance (0.1 % of the diagonal)
    step = tol / 8                                 # samples this dense stand for the curves within tol/16
    occ_pts, our_pts = _sample(polys, step), _sample(ours, step)
    assert _max_gap(our_pts, occ_pts, tol) < tol
    assert _max_gap(occ_pts, our_pts, tol) < tol


def test_same_job_through_freecadcmd_gives_the_same_lines(as1_render, tmp_path):
    _, data = as1_render
    job = tmp_path / "job.toml"
    job.write_text(f'input = "{AS1}"\nview_dir = [1, 1, 1]\nup = "0,0,1"\northo = true\nmethod = "wireframe"\n'
                   f'output = "out"\nlines_json = "out/lines.json"\n')
    env = dict(os.environ, APPEL_JOB=str(job))
    code = f"import sys; sys.path.insert(0,{ROOT!r}); from AppelWorkbench.app import fcjob; fcjob.main()"
    r = subprocess.run(["freecadcmd", "-c", code], env=env, capture_output=True, text=True, timeout=300,
                       stdin=subprocess.DEVNULL)
    assert r.returncode == 0, r.stdout + r.stderr
    other = json.loads((tmp_path / "out" / "lines.json").read_text())
    assert other["frame"] == data["frame"] and other["visible"] == data["visible"]


def test_freecadcmd_job_errors_exit_2(tmp_path):
    job = tmp_path / "job.toml"
    job.write_text('input = "missing.step"\n')
    env = dict(os.environ, APPEL_JOB=str(job))
    code = f"import sys; sys.path.insert(0,{ROOT!r}); from AppelWorkbench.app import fcjob; fcjob.main()"
    r = subprocess.run(["freecadcmd", "-c", code], env=env, capture_output=True, text=True, timeout=120,
                       stdin=subprocess.DEVNULL)
    assert r.returncode == 2 and "appel: error: no such file" in r.stderr


def test_job_file_holds_the_same_settings(tmp_path):
    job = tmp_path / "job.toml"
    job.write_text(f'input = "{MODELS}/face_recognition_sample_part.stp"\nview-dir = "0,0,1"\n'
                   f'light = ["1,1,1@2"]\nspacing = 3\nlines_json = "l.json"\n')
    r = appel("render", "--job", job, "-o", tmp_path / "o")
    assert r.returncode == 0, r.stderr
    d = json.loads((tmp_path / "l.json").read_text())
    np.testing.assert_allclose(d["frame"]["z"], [0, 0, 1])
    np.testing.assert_allclose(d["frame"]["y"], [0, 1, 0])      # a top view defaults to up = +Y
    assert (tmp_path / "o" / "face_recognition_sample_part.svg").exists()


def test_splinecage_renders(tmp_path):
    r = appel("render", os.path.join(MODELS, "splinecage.stp"), "-o", tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "splinecage.svg").exists()


@pytest.mark.parametrize("content, message", [("", "is empty"), ("NaN NaN NaN\n" * 40, "not a readable STEP")])
def test_empty_or_nan_file_one_line_exit_2_no_output(tmp_path, content, message):
    bad = tmp_path / "bad.stp"
    bad.write_text(content)
    out = tmp_path / "out"
    r = appel("render", bad, "-o", out, "--lines-json", out / "lines.json")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("appel: error: ") and message in lines[0]
    assert not out.exists()


@pytest.mark.parametrize("args, message", [
    (["--view-dir", "0,0,1", "--up", "0,0,2"], "parallel"),
    (["--view-dir", "1,nan,1"], "--view-dir"),
    (["--light", "1,1,1@-1"], "intensity"),
    (["--perspective"], "--eye"),
    (["--object", "X"], "--object"),
])
def test_bad_options_are_one_line_errors(tmp_path, args, message):
    r = appel("render", os.path.join(MODELS, "face_recognition_sample_part.stp"), "-o", tmp_path / "o", *args)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and message in r.stderr
    assert not (tmp_path / "o").exists()


def test_unknown_option_and_method_exit_2(tmp_path):
    assert appel("render", AS1, "--bogus").returncode == 2
    r = appel("render", AS1, "--method", "nonsense")
    assert r.returncode == 2 and "invalid choice" in r.stderr


def test_method_choices_follow_the_methods_table():
    from AppelWorkbench.engine.render import METHODS

    r = appel("render", "--help")
    assert r.returncode == 0
    for m in METHODS:
        assert m in r.stdout


def test_perspective_view_point_light_and_symbols_json(tmp_path):
    """A cube of a BREP file seen in perspective: each corner lands where screen = (x, y) f / (f - z)
    puts it, computed here from the eye by hand."""
    import Part

    brep = tmp_path / "cube.brep"
    Part.makeBox(10, 10, 10).exportBrep(str(brep))
    eye, target = np.array([40.0, -30.0, 25.0]), np.array([5.0, 5.0, 5.0])
    r = appel("render", brep, "--perspective", "--eye", "40,-30,25", "--target", "5,5,5", "--point-light",
              "30,-20,40@2", "-o", tmp_path, "--lines-json", tmp_path / "l.json", "--symbols-json",
              tmp_path / "s.json")
    assert r.returncode == 0, r.stderr
    lines = json.loads((tmp_path / "l.json").read_text())
    syms = json.loads((tmp_path / "s.json").read_text())
    assert "spacing_model_mm" in syms and len(syms["sites"]) > 50   # the default method shades
    assert json.loads((tmp_path / "l.json").read_text())["hidden"] == []
    z = (eye - target) / np.linalg.norm(eye - target)
    x = np.cross([0, 0, 1], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    f = np.linalg.norm(eye - target)
    corners = np.array([[i, j, k] for i in (0, 10) for j in (0, 10) for k in (0, 10)], float)
    q = corners - target
    screen = np.stack([q @ x, q @ y], axis=1) * (f / (f - q @ z))[:, None]
    ends = np.asarray(lines["visible"], float).reshape(-1, 2)
    assert len(lines["visible"]) == 9          # three faces seen: hidden lines removed (not drawn)
    for p in ends:
        assert np.min(np.linalg.norm(screen - p, axis=1)) < 1e-9
