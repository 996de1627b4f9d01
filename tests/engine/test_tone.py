"""Appel's tone laws, eq. 1a/1b, 2-5 and 6, checked against the formulas computed by hand."""

import numpy as np
import pytest

from AppelWorkbench.engine.tone import ToneSettings, light_term, shadow_shares, surface_tone


def test_eq1a_lit_and_eq1b_shadow_single_light():
    cos = np.array([[1.0], [0.5], [0.0], [0.7]])
    lit = np.array([[True], [True], [True], [False]])
    h = light_term(cos, lit, shadow_shares([1.0]), contrast_h=0.8)
    np.testing.assert_allclose(h, [0.0, 0.8 * 0.5, 0.8, 1.0])


def test_single_light_of_any_intensity_gives_eq1a():
    cos = np.array([[0.3]])
    for i in (0.1, 1.0, 7.0):
        assert light_term(cos, [[True]], shadow_shares([i]), 0.8)[0] == pytest.approx(0.8 * 0.7)


def test_two_lights_1_and_3_in_all_four_combinations():
    shares = shadow_shares([1.0, 3.0])
    np.testing.assert_allclose(shares, [0.25, 0.75])
    c1, c2 = 0.6, 0.9
    cos = np.array([[c1, c2]] * 4)
    lit = np.array([[True, True], [True, False], [False, True], [False, False]])
    h = light_term(cos, lit, shares, 0.8)
    a = 0.25 * 0.8 * (1 - c1)
    b = 0.75 * 0.8 * (1 - c2)
    np.testing.assert_allclose(h, [a + b, a + 0.75, 0.25 + b, 1.0])


def test_eq6_surface_tones():
    s = ToneSettings(contrast_h=0.8, flight=0.5, ftone=0.2)
    h = np.array([0.4, 0.4, 0.4])
    tones = np.array([0.5, 1.0, 1.0])
    np.testing.assert_allclose(surface_tone(h, tones, s), [(0.4 * 0.5 + 0.2) * 0.5, 0.4, 0.4])
