"""Fixtures of the plotter tests (helpers live in plotkit.py)."""

import pytest

from plotkit import wireframe_and_halftone


@pytest.fixture(scope="session")
def test_drawing():
    return wireframe_and_halftone(spacing=5.0)


@pytest.fixture(scope="session")
def small_drawing():
    return wireframe_and_halftone(spacing=10.0, seed=3)
