"""Test helper: run a job script in a fresh freecadcmd with an isolated user home whose Mod holds us."""

import json
import os
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
JOBS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "jobs")


def user_home(tmp):
    """FREECAD_USER_HOME=<tmp>/home with Mod/AppelWorkbench -> the repository (discovery as a user has it)."""
    home = os.path.join(str(tmp), "home")
    mod = os.path.join(home, "Mod")
    os.makedirs(mod, exist_ok=True)
    link = os.path.join(mod, "AppelWorkbench")
    if not os.path.islink(link):
        os.symlink(ROOT, link)
    return home


def run_job(job, tmp, params, gui=False, timeout=240):
    """Run jobs/<job>.py in freecadcmd; params reach it as JSON in $APPEL_TEST_JOB. Returns (rc, out, result)."""
    tmp = str(tmp)
    result = os.path.join(tmp, f"{job}.result.json")
    params = dict(params, result=result)
    pfile = os.path.join(tmp, f"{job}.params.json")
    with open(pfile, "w") as fh:
        json.dump(params, fh)
    env = dict(os.environ, FREECAD_USER_HOME=user_home(tmp), APPEL_TEST_JOB=pfile, PYTHONDONTWRITEBYTECODE="1")
    if gui:
        env.update(QT_QPA_PLATFORM="offscreen", QTWEBENGINE_DISABLE_SANDBOX="1")
    # exec in the real __main__: FreeCAD's GUI start script needs the names its App script left there
    # (runpy would swap __main__ and showMainWindow fails with NameError: Log).
    path = os.path.join(JOBS, job + ".py")
    code = f"exec(compile(open({path!r}).read(), {path!r}, 'exec'))"
    p = subprocess.run(["freecadcmd", "-c", code], env=env, cwd=tmp, timeout=timeout,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    res = {}
    if os.path.exists(result):
        with open(result) as fh:
            res = json.load(fh)
    return p.returncode, p.stdout, res
