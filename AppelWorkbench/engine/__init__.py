"""The engine: scene model, visibility, shading and drawings. numpy only; never imports FreeCAD."""

from .errors import AppelError, InputError, InternalError  # noqa: F401
from .scene import Camera, Light, Scene, SceneObject  # noqa: F401
