"""bin/appel plan end to end: the stable JSON form, the text summary, --force/--skip on plan and render."""

import json
import os
import subprocess

import pytest

from AppelWorkbench.engine import primitives as P
from AppelWorkbench.engine.effects import EFFECT_NAMES
from AppelWorkbench.engine.scene import Camera, Light
from shared_models import AS1

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
APPEL = os.path.join(ROOT, "bin", "appel")


def appel(*args):
    return subprocess.run([APPEL, *map(str, args)], capture_output=True, text=True, timeout=300)


@pytest.fixture
def plate_json(tmp_path):
    d = P.box_on_plate().to_json_dict()
    d["camera"] = Camera.orthographic((1, -2, 1.5)).to_json()
    d["lights"] = [Light(direction=(0.3, -0.5, 1)).to_json(), Light(direction=(-1, 0, 0.3), intensity=0.002).to_json()]
    path = tmp_path / "plate.json"
    path.write_text(json.dumps(d))
    return path


def test_plan_json_has_the_documented_schema_on_a_step_model():
    r = appel("plan", AS1, "--view-dir", "1,1,1", "--light", "0.2,-0.5,1", "--point-light", "500,300,800@0.3",
              "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert {"effects", "method"} <= set(d)
    names = {e["name"] for e in d["effects"]}
    assert names == set(EFFECT_NAMES)
    for e in d["effects"]:
        assert set(e) == {"name", "light", "enabled", "reason", "cost_s"}
        assert isinstance(e["enabled"], bool) and isinstance(e["reason"], str) and e["cost_s"] >= 0
    assert {e["light"] for e in d["effects"] if e["name"] == "cast_shadows"} == {0, 1}


def test_plan_text_and_overrides(plate_json):
    r = appel("plan", plate_json, "--method", "auto", "--skip", "hidden_lines")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("method: ")
    assert "hidden_lines" in r.stdout and "[skip]" in r.stdout


def test_unknown_effect_is_exit_2_with_one_line(plate_json):
    for cmd in ("plan", "render"):
        r = appel(cmd, plate_json, "--force", "glow")
        assert r.returncode == 2
        assert "unknown effect 'glow'" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_render_prints_the_same_summary(plate_json, tmp_path):
    r = appel("render", plate_json, "-o", tmp_path / "out", "--no-png")
    assert r.returncode == 0, r.stderr
    p = appel("plan", plate_json)
    summary = [ln[len("plan: "):] for ln in r.stdout.splitlines() if ln.startswith("plan: ")]
    assert summary == p.stdout.splitlines()
