"""Accuracy presets: the study's table reaches the CLI, and options given on the command line win."""

import json
import os
import subprocess
import sys

import pytest

from AppelWorkbench.engine import presets, primitives
from AppelWorkbench.engine.errors import InputError

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_every_preset_has_a_spacing_and_a_tessellation():
    table = presets.load_presets()
    for name in presets.NAMES:
        p = table[name]
        assert p["spacing_mm"] > 0 and 0 < p["linear_fraction"] < 0.01 and 0 < p["angular"] < 1
    assert table["print"]["spacing_mm"] == pytest.approx(25.4 / 70, rel=1e-3)   # Appel's 70 per inch
    with pytest.raises(InputError, match="unknown preset"):
        presets.preset("ultra")


@pytest.mark.parametrize("name", ["draft", "fine"])
def test_cli_preset_sets_the_spacing_unless_given(tmp_path, name):
    scene = tmp_path / "box.json"
    scene.write_text(json.dumps(primitives.box().to_json_dict()))
    sym = tmp_path / "s.json"

    def run(*extra):
        r = subprocess.run([sys.executable, os.path.join(ROOT, "bin", "appel"), "render", str(scene), "--view-dir",
                            "1,1,1", "--method", "points", "--scale", "10", "--preset", name, "--symbols-json",
                            str(sym), "-o", str(tmp_path), "--no-png", *extra], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        return json.loads(sym.read_text())["spacing_model_mm"]

    assert run() == pytest.approx(presets.preset(name)["spacing_mm"] / 10)
    assert run("--spacing", "5") == pytest.approx(0.5)
