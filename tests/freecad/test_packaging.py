"""Packaging: package.xml, self-tests registered through Init.py, and a clone without the compiled core."""

import os
import shutil
import subprocess

from fc_run import ROOT, run_job


def test_init_registers_self_tests_that_pass_in_freecadcmd_and_package_xml_is_valid(tmp_path):
    rc, out, res = run_job("selftest", tmp_path, {"package_xml": os.path.join(ROOT, "package.xml")})
    assert rc == 0 and res.get("ok"), out[-3000:] + res.get("error", "")
    assert res["registered"] and res["tests_run"] >= 3 and res["failures"] == 0, out[-3000:]
    m = res["meta"]
    assert m["classname"] == "AppelWorkbench" and m["supports"]
    assert os.path.isfile(os.path.join(ROOT, m["icon"]))


def test_a_clone_without_the_core_says_the_command_instead_of_an_import_error(tmp_path):
    clone = tmp_path / "clone"
    shutil.copytree(os.path.join(ROOT, "AppelWorkbench"), clone / "AppelWorkbench",
                    ignore=shutil.ignore_patterns("_appel*.so", "__pycache__", "cpp"))
    shutil.copy(os.path.join(ROOT, "Makefile"), clone / "Makefile")
    code = (
        "import sys; sys.path.append('/usr/lib/freecad-python3/lib'); sys.path.insert(0, sys.argv[1])\n"
        "import FreeCAD\n"
        "from AppelWorkbench.app import core_setup, features\n"
        "print('STATUS', core_setup.core_status())\n"
        "print('CANBUILD', core_setup.can_build())\n"
        "doc = FreeCAD.newDocument('c'); box = doc.addObject('Part::Box', 'Box'); doc.recompute()\n"
        "sv = features.make_shaded_view([box], method='points')\n"
        "print('VIEW', sv.Status)\n")
    r = subprocess.run(["/usr/bin/python3", "-c", code, str(clone)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    lines = {l.split(" ", 1)[0]: l.split(" ", 1)[1] for l in r.stdout.splitlines() if " " in l}
    assert "make build" in lines["STATUS"] and "_appel" in lines["STATUS"]
    assert lines["CANBUILD"] == "True"
    assert "make build" in lines["VIEW"] and "Traceback" not in r.stdout + r.stderr
    assert str(clone) in _msg(clone)


def _msg(clone):
    r = subprocess.run(["/usr/bin/python3", "-c",
                        "import sys; sys.path.insert(0, sys.argv[1]); from AppelWorkbench.app import core_setup;"
                        "print(core_setup.missing_message())", str(clone)], capture_output=True, text=True)
    return r.stdout


def test_found_through_freecad_user_data_as_the_readme_says(tmp_path):
    data = tmp_path / "fcdata"
    (data / "Mod").mkdir(parents=True)
    os.symlink(ROOT, data / "Mod" / "AppelWorkbench")
    env = dict(os.environ, FREECAD_USER_DATA=str(data))
    code = ("import FreeCAD, sys; ok = 'TestAppelWorkbench' in FreeCAD.__unit_test__ and "
            "FreeCAD.getExportType().get('hpgl') == 'AppelWorkbench.app.hpgl_export'; sys.exit(0 if ok else 3)")
    r = subprocess.run(["freecadcmd", "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]


def test_first_use_build_streams_progress_and_a_failed_build_says_the_command(tmp_path):
    """build_core runs the clone's real `make build`; this clone lacks the C++ sources, so it fails fast."""
    clone = tmp_path / "clone"
    shutil.copytree(os.path.join(ROOT, "AppelWorkbench"), clone / "AppelWorkbench",
                    ignore=shutil.ignore_patterns("_appel*.so", "__pycache__", "cpp"))
    shutil.copy(os.path.join(ROOT, "Makefile"), clone / "Makefile")
    code = ("import sys; sys.path.insert(0, sys.argv[1])\n"
            "from AppelWorkbench.app import core_setup\n"
            "lines = []\n"
            "ok, msg = core_setup.build_core(progress=lines.append)\n"
            "print('OK', ok); print('LINES', len(lines)); print('MSG', msg)\n")
    r = subprocess.run(["/usr/bin/python3", "-c", code, str(clone)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    got = {l.split(" ", 1)[0]: l.split(" ", 1)[1] for l in r.stdout.splitlines() if " " in l}
    assert got["OK"] == "False" and int(got["LINES"]) >= 1
    assert f"cd {clone} && make build" in got["MSG"]
