"""Facade over the compiled core: finds AppelWorkbench._appel and checks arrays before every call."""

import numpy as np

from .errors import CoreMissingError

BUILD_HINT = "run: make build (in the workbench folder)"


def core(required=None):
    """The compiled module; CoreMissingError with the command to run when it is missing or stale."""
    try:
        from .. import _appel
    except ImportError as e:
        raise CoreMissingError(f"the compiled core AppelWorkbench._appel is missing ({e}); {BUILD_HINT}") from None
    if required and not hasattr(_appel, required):
        raise CoreMissingError(f"the compiled core is older than the Python code (no {required}); {BUILD_HINT}")
    return _appel


def f64(a, cols=None):
    a = np.ascontiguousarray(a, dtype=np.float64)
    if cols is not None:
        a = a.reshape(-1, cols)
    return a


def i32(a, cols=None):
    a = np.ascontiguousarray(a, dtype=np.int32)
    if cols is not None:
        a = a.reshape(-1, cols)
    return a


def orient2d(a, b, c):
    """Exact signs (+1/0/-1) of orient2d for rows of (N,2) arrays."""
    return core("orient2d").orient2d(f64(a, 2), f64(b, 2), f64(c, 2))


def orient3d(a, b, c, d):
    """Exact signs (+1/0/-1) of orient3d for rows of (N,3) arrays (Shewchuk's sign convention)."""
    return core("orient3d").orient3d(f64(a, 3), f64(b, 3), f64(c, 3), f64(d, 3))
