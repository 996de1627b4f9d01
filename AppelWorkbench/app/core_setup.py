"""First use without a compiled core (an Addon Manager clone): build it if a compiler is here, else say how."""

import os
import shutil
import subprocess

from ..engine.core import core
from ..engine.errors import CoreMissingError

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOLS = ("make", "cmake", "g++")


def build_command():
    return f"cd {ROOT} && make build"


def core_status():
    """None when the compiled core imports and is current, else the one-line reason."""
    try:
        core("orient3d")
        return None
    except CoreMissingError as e:
        return str(e)


def can_build():
    return all(shutil.which(t) for t in TOOLS) and os.path.isfile(os.path.join(ROOT, "Makefile"))


def missing_message():
    missing = [t for t in TOOLS if not shutil.which(t)]
    need = f" (this machine lacks {', '.join(missing)}: sudo apt-get install -y cmake g++ make python3-dev)" \
        if missing else ""
    return f"The Appel core (C++) is not built yet. Run in a terminal: {build_command()}{need}"


def build_core(progress=None, cancelled=lambda: False):
    """Run `make build` in the workbench folder, feeding each output line to progress(line).

    Returns (ok, message). The import cache is refreshed so the new module loads in this session.
    """
    if not can_build():
        return False, missing_message()
    proc = subprocess.Popen(["make", "build"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, bufsize=1)
    tail = []
    for line in proc.stdout:
        tail = (tail + [line.rstrip()])[-20:]
        if progress:
            progress(line.rstrip())
        if cancelled():
            proc.terminate()
            proc.wait()
            return False, f"core build cancelled; to build it later run: {build_command()}"
    rc = proc.wait()
    if rc != 0:
        return False, f"the core build failed ({tail[-1] if tail else 'no output'}); run it yourself: {build_command()}"
    import importlib
    importlib.invalidate_caches()
    status = core_status()
    return (status is None), (status or "the Appel core is built")
