"""Appel's tone laws: symbol size from light (eq. 1a/1b), several lights (eq. 2-5), surface tones (eq. 6).

Sizes are relative to the largest symbol Hs (1.0 = Hs). A point light uses the full law
I = S cos L / D^2; its comparative illumination is normalised at the reference distance D_ref (the
distance at which the factor at the surface's nearest and farthest point averages 1, engine/shading.py), so
that a far point light reduces to the distant-light law.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ToneSettings:
    contrast_h: float = 0.8   # Appel's contrast factor h (eq. 1a)
    flight: float = 1.0       # FLIGHT, influence of light (eq. 6)
    ftone: float = 0.0        # FTONE, influence of surface tone (eq. 6)


def shadow_shares(intensities):
    """H_si = I_i / I_total (eq. 3, 4)."""
    i = np.asarray(intensities, dtype=float)
    return i / i.sum()


def light_term(cos_theta, lit, shares, contrast_h, falloff=None):
    """H = sum_i H_i with H_i = H_si if in shadow, h H_si (1 - cos theta_i) if lit (eq. 2, 5; 1a/1b).

    cos_theta, lit: (S, L); shares: (L,); falloff: optional (S, L) factor (D_ref/D)^2 for point lights.
    A spot "lit" by light i means: faces it (seen from its lit side) and no surface hides the light.
    """
    c = np.asarray(cos_theta, dtype=float)
    if falloff is not None:
        c = c * np.asarray(falloff, dtype=float)
    c = np.clip(c, 0.0, 1.0)
    per = np.where(np.asarray(lit, dtype=bool), contrast_h * (1.0 - c), 1.0) * np.asarray(shares, float)[None, :]
    return per.sum(axis=1)


def surface_tone(h, tone, settings: ToneSettings):
    """HT = (H * FLIGHT + FTONE) * TONE_k (eq. 6), clamped to the largest symbol [0, 1]."""
    return np.clip((np.asarray(h, float) * settings.flight + settings.ftone) * np.asarray(tone, float), 0.0, 1.0)
