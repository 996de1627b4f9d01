"""Every command in the README runs: its sh blocks in order in bash, its Python block in freecadcmd.

`make test` is the one line not run here: it is what CI runs, and it would run this test again.
"""

import os
import re
import shutil
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
README = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
BLOCKS = re.findall(r"```(\w+)\n(.*?)```", README, re.S)


def test_readme_has_the_blocks_a_newcomer_needs():
    kinds = [k for k, _ in BLOCKS]
    assert kinds.count("sh") >= 4 and "python" in kinds
    text = "\n".join(b for _, b in BLOCKS)
    for needed in ("make demo", "make test", "bin/appel render", "bin/appel batch", "--shard", "bin/appel plot",
                   "bin/appel emulate", "freecadcmd"):
        assert needed in text, needed


@pytest.mark.skipif(not os.path.isdir(os.path.join(ROOT, "..", "shared", "models")),
                    reason="the README's examples use ../shared/models")
def test_every_sh_block_of_the_readme_runs(tmp_path):
    shutil.rmtree(os.path.join(ROOT, "out", "readme"), ignore_errors=True)   # count what this run writes
    os.makedirs(os.path.join(ROOT, "out", "readme"))
    # The plot block sends out/demo/demo.hpgl; a run killed mid-plot leaves its journal, and `plot`
    # then (rightly) refuses to start over without --resume. This run plots from the start.
    try:
        os.remove(os.path.join(ROOT, "out", "demo", "demo.hpgl.journal"))
    except FileNotFoundError:
        pass
    for i, (kind, body) in enumerate(BLOCKS):
        if kind != "sh":
            continue
        lines = [ln for ln in body.splitlines() if ln.split("#")[0].strip() != "make test"]
        script = "set -euo pipefail\n" + "\n".join(lines) + "\n"
        r = subprocess.run(["bash", "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=900,
                           env=dict(os.environ, QT_QPA_PLATFORM="offscreen"))
        assert r.returncode == 0, f"README block {i} failed:\n{body}\n--- stdout\n{r.stdout[-3000:]}\n--- stderr\n{r.stderr[-3000:]}"
    assert os.path.getsize(os.path.join(ROOT, "out", "readme", "plotted.png")) > 1000
    assert os.path.exists(os.path.join(ROOT, "out", "readme", "lines.json"))
    assert len([d for d in os.listdir(os.path.join(ROOT, "out", "readme", "batch")) if not d.startswith(".")]) == 4


def test_the_python_console_block_runs_in_freecadcmd(tmp_path):
    (body,) = [b for k, b in BLOCKS if k == "python"]
    script = tmp_path / "readme_block.py"
    script.write_text("import sys, os\nsys.path.insert(0, %r)\nos.makedirs('out/readme', exist_ok=True)\n"
                      "try:\n%s\nexcept BaseException:\n    import traceback; traceback.print_exc(); os._exit(1)\n"
                      "os._exit(0)\n" % (ROOT, "\n".join("    " + ln for ln in body.splitlines())))
    r = subprocess.run(["freecadcmd", "-c", f"exec(open({str(script)!r}).read())"], cwd=ROOT, capture_output=True,
                       text=True, timeout=600, env=dict(os.environ, QT_QPA_PLATFORM="offscreen"))
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert open(os.path.join(ROOT, "out", "readme", "box.pdf"), "rb").read(5) == b"%PDF-"
