"""The example scenes of resources/examples/ (FreeCAD scripts), loaded by name."""

import importlib.util
import os

from ..engine.errors import InputError

EXAMPLES_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                            "resources", "examples")


def load_example(name):
    """The module resources/examples/<name>.py (it builds its objects with build(doc, ...))."""
    path = os.path.join(EXAMPLES_DIR, f"{name}.py")
    if not os.path.isfile(path):
        have = sorted(f[:-3] for f in os.listdir(EXAMPLES_DIR) if f.endswith(".py"))
        raise InputError(f"no example named {name!r}; examples: {', '.join(have)}")
    from .freecad_env import load_freecad

    load_freecad()
    spec = importlib.util.spec_from_file_location(f"appel_example_{name}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def console_scene(doc):
    """The demo's scene (Appel's Fig. 1 console built into doc): (objects, scene, camera, lights)."""
    from ..engine.scene import Camera, Light
    from .extract import extract_objects

    console = load_example("console")
    objects = console.build(doc)
    view = console.VIEWS["fig1"]
    camera = Camera.orthographic(view["view_dir"], view["up"])
    lights = [Light(direction=L["direction"], intensity=L["intensity"]) for L in console.LIGHTS]
    return objects, extract_objects(objects), camera, lights
