"""The authors' method, ported for comparisons: RED by the trapezoid rule on uniform samples.

RED = trapz(ψ, Σ M̄_dissipated)/trapz(ψ, M̄_total), with MATLAB's heaviside(0) = 0.5 for
the engagement step and the samples starting at ψ = 0 (so the grid straddles the jump at
ψ_e wherever θ0 > 0).  Ramp: ψ = linspace(0, ψ_end, points=100).  Sine (first quarter):
t = linspace(0, T/4, points=200), ψ = A sin(Ωt), ψ̇ = AΩ cos(Ωt).  Vectorized:
parameters broadcast, samples run along a trailing axis.
"""
from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from ..evaluators.backends import get_backend
from ..evaluators.registry import call, effects_of


def _matlab_heaviside(x):
    return np.where(x > 0, 1.0, np.where(x == 0, 0.5, 0.0))


def ramp_samples(end, psidot, points: int = 100):
    """(ψ, ψ̇) of the scripts' ramp: ``points`` uniform samples of ψ in [0, ψ_end]."""
    psi = np.asarray(end, float)[..., None] * np.linspace(0.0, 1.0, points)
    pdot = np.asarray(psidot, float)[..., None] * np.ones_like(psi)
    return psi, pdot


def sine_quarter_samples(end, omega, points: int = 200):
    """(ψ, ψ̇) of the scripts' sine: ``points`` uniform samples of t over the first
    loading quarter [0, T/4]."""
    om = np.asarray(omega, float)
    t = (2 * np.pi / om / 4)[..., None] * np.linspace(0.0, 1.0, points)
    psi = np.asarray(end, float)[..., None] * np.sin(om[..., None] * t)
    pdot = np.asarray(end, float)[..., None] * om[..., None] * np.cos(om[..., None] * t)
    return psi, pdot


def published_red_on(effects: Sequence[str], values: Mapping[str, Any], psi, pdot,
                     backend: str = "numpy") -> np.ndarray:
    """The published RED of a composition on sampled (ψ, ψ̇): the trapezoid rule of the
    dissipated terms over that of all terms, with MATLAB's heaviside(0) = 1/2."""
    be = get_backend(backend)
    reg = effects_of(be)
    ex = {k: np.asarray(v, float)[..., None] for k, v in values.items()
          if v is not None and k != "psidot"}
    Hv = None
    if any(reg[x].engaged_only for x in effects):
        Hv = _matlab_heaviside(call(be, "theta", ex, psi=psi) - ex["theta0"])
    total = np.zeros(psi.shape)
    dissipated = np.zeros(psi.shape)
    for name in effects:
        info = reg[name]
        term = np.asarray(call(be, info.moment, ex, psi=psi, psidot=pdot), float)
        if info.engaged_only:
            term = term * Hv
        total = total + term
        if info.dissipated:
            dissipated = dissipated + term
    return np.trapezoid(dissipated, psi, axis=-1) / np.trapezoid(total, psi, axis=-1)


def default_end(values: Mapping[str, Any], end=None) -> np.ndarray:
    """The scripts' end curvature or amplitude: ``end``, else 0.9/η."""
    return 0.9 / np.asarray(values["eta"], float) if end is None else np.asarray(end, float)


__all__ = ["published_red_on", "ramp_samples", "sine_quarter_samples", "default_end"]
