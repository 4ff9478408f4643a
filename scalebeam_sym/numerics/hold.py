"""Where a film with a yield stress holds a beam at rest: the plug of a path.

At rest the film can carry any moment between its limits at ψ̇ → 0− and ψ̇ → 0+ (the
limits of a stress τ_y sign(γ̇) + ...: a dry friction's interval), so a beam stopped at ψ
with no load on it stays there when

    M_rest−(ψ) ≤ −M_stored(ψ) ≤ M_rest+(ψ).

This module finds the intervals of a range of ψ where that holds, from the two sides'
margins sampled on a grid and their sign changes refined by Brent's method.  It knows
nothing of effects or loads: the caller gives the moments as functions of ψ.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

#: a rate standing for ψ̇ → 0±: a stress's limit at rest is its value there (the rate
#: terms of a law, μ γ̇ or K γ̇^m, are below 1e-200 of their scale, far below an ulp)
REST_RATE = 1e-200


def margin(stored: np.ndarray, rest_up: np.ndarray, rest_down: np.ndarray) -> np.ndarray:
    """How far inside the film's interval at rest the moment that holds the beam lies:
    min(M_rest+ + M_stored, −(M_rest− + M_stored)), ≥ 0 where the beam is held."""
    return np.minimum(rest_up + stored, -(rest_down + stored))


def held_intervals(margin_at: Callable[[np.ndarray], np.ndarray], psi: np.ndarray,
                   xtol: float = 1e-12) -> list[tuple[float, float]]:
    """The intervals of ``psi`` (an increasing grid) where ``margin_at`` is ≥ 0, with ends
    refined to ``xtol`` × the range (an end where the margin jumps, the scales engaging,
    is the jump's place); a point alone, where the margin only touches 0, is no interval.
    Whether a film carries anything there is the caller's to judge (loads/plug.py)."""
    from scipy.optimize import brentq  # here: scipy.optimize costs 0.2 s of every start-up

    psi = np.asarray(psi, float)
    g = np.asarray(margin_at(psi), float)
    inside = g >= 0.0
    scale = max(float(np.ptp(psi)), 1e-300)

    def edge(a: float, b: float) -> float:
        fa = float(margin_at(np.array([a]))[0])
        fb = float(margin_at(np.array([b]))[0])
        if (fa >= 0.0) == (fb >= 0.0) or not (np.isfinite(fa) and np.isfinite(fb)):
            return 0.5 * (a + b)
        f = lambda x: float(margin_at(np.array([x]))[0])  # noqa: E731
        return brentq(f, a, b, xtol=xtol * scale, rtol=4 * np.finfo(float).eps)

    out: list[tuple[float, float]] = []
    k, n = 0, len(psi)
    while k < n:
        if not inside[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and inside[j + 1]:
            j += 1
        lo = float(psi[0]) if k == 0 else edge(float(psi[k - 1]), float(psi[k]))
        hi = float(psi[-1]) if j == n - 1 else edge(float(psi[j]), float(psi[j + 1]))
        if hi > lo:
            out.append((lo, hi))
        k = j + 1
    return out


__all__ = ["REST_RATE", "margin", "held_intervals"]
