"""bin/appel batch: shards together equal one unsharded run, a re-run does no work, failures stay local."""

import filecmp
import json
import os
import subprocess
import sys

from AppelWorkbench.engine import primitives

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
APPEL = os.path.join(ROOT, "bin", "appel")


def _run(*args):
    return subprocess.run([sys.executable, APPEL, *args], capture_output=True, text=True, cwd=ROOT)


def _jobs(tmp_path, extra=""):
    for name, scene in (("box", primitives.box()), ("boxplate", primitives.box_on_plate())):
        (tmp_path / f"{name}.json").write_text(json.dumps(scene.to_json_dict()))
    jobs = tmp_path / "jobs.toml"
    jobs.write_text(f"""
methods = ["wireframe"]
[defaults]
spacing = 2.0
[[model]]
name = "box"
input = "box.json"
[[model]]
name = "boxplate"
input = "boxplate.json"
[[view]]
name = "iso"
view_dir = [1, 1, 1]
up = [0, 0, 1]
[[view]]
name = "front"
view_dir = [0, -1, 0.2]
up = [0, 0, 1]
[[lights]]
name = "sun"
light = ["1,0.5,2"]
{extra}
""")
    return jobs


def _files(root):
    out = set()
    for d, _, fs in os.walk(root):
        for f in fs:
            if f != ".appel-sheet.json":
                out.add(os.path.relpath(os.path.join(d, f), root))
    return out


def test_two_shards_equal_one_run_and_rerun_skips(tmp_path):
    jobs = _jobs(tmp_path)
    one, two = tmp_path / "one", tmp_path / "two"
    r = _run("batch", str(jobs), "-o", str(one), "--jobs", "2")
    assert r.returncode == 0, r.stderr
    assert "4 sheets: 4 rendered, 0 skipped, 0 failed" in r.stdout
    r1 = _run("batch", str(jobs), "-o", str(two), "--shard", "1/2")
    r2 = _run("batch", str(jobs), "-o", str(two), "--shard", "2/2")
    assert r1.returncode == 0 and r2.returncode == 0, r1.stderr + r2.stderr
    assert "2 sheets: 2 rendered" in r1.stdout and "2 sheets: 2 rendered" in r2.stdout
    files = _files(one)
    assert files == _files(two) and len(files) >= 8  # an SVG and a PNG per sheet
    for f in files:
        assert filecmp.cmp(one / f, two / f, shallow=False), f
    again = _run("batch", str(jobs), "-o", str(one))
    assert "4 sheets: 0 rendered, 4 skipped, 0 failed" in again.stdout
    # Changing the input of one model re-renders only its sheets.
    (tmp_path / "box.json").write_text(json.dumps(primitives.box(hi=(2, 1, 1)).to_json_dict()))
    third = _run("batch", str(jobs), "-o", str(one))
    assert "4 sheets: 2 rendered, 2 skipped, 0 failed" in third.stdout


def test_a_failing_sheet_is_reported_and_the_others_render(tmp_path):
    jobs = _jobs(tmp_path, extra='[[sheet]]\nname = "broken"\ninput = "missing.step"\n')
    r = _run("batch", str(jobs), "-o", str(tmp_path / "o"))
    assert r.returncode == 1
    assert "5 sheets: 4 rendered, 0 skipped, 1 failed" in r.stdout
    assert "broken" in r.stdout and "no such file" in r.stdout


def test_bad_shard_and_jobs_file_are_one_line_errors(tmp_path):
    jobs = _jobs(tmp_path)
    for args in (("--shard", "3/2"), ("--shard", "x")):
        r = _run("batch", str(jobs), *args)
        assert r.returncode == 2 and r.stderr.strip().count("\n") == 0 and "appel: error: --shard" in r.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text("[[model]]\nname = 'a'\ninput = 'a.json'\nbogus = 1\n[[view]]\nname='v'\nview_dir=[0,0,1]\nwhat=2\n")
    r = _run("batch", str(bad))
    assert r.returncode == 2 and "unknown key 'what'" in r.stderr
