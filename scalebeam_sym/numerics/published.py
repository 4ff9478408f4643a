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

from ..backends import get_backend
from ..registry import DEFAULT_VARIANT, call, effects as registry_effects


def _matlab_heaviside(x):
    return np.where(x > 0, 1.0, np.where(x == 0, 0.5, 0.0))


def published_red(effects: Sequence[str], values: Mapping[str, Any], *, kind: str = "ramp",
                  end=None, omega=None, points: int | None = None,
                  backend: str = "numpy") -> np.ndarray:
    """The published RED of a composition: ``end`` is ψ_end (ramp) or A (sine), default
    0.9/η; ``values["psidot"]`` is the ramp's rate."""
    be = get_backend(backend)
    reg = registry_effects()
    e = np.asarray(values["eta"], float)
    end = 0.9 / e if end is None else np.asarray(end, float)
    if kind == "ramp":
        n = points or 100
        psi = np.asarray(end)[..., None] * np.linspace(0.0, 1.0, n)
        pdot = np.asarray(values.get("psidot", 1.0), float)[..., None] * np.ones_like(psi)
    elif kind == "sine":
        n = points or 200
        om = np.asarray(omega, float)
        t = (2 * np.pi / om / 4)[..., None] * np.linspace(0.0, 1.0, n)
        psi = np.asarray(end)[..., None] * np.sin(om[..., None] * t)
        pdot = np.asarray(end)[..., None] * om[..., None] * np.cos(om[..., None] * t)
    else:
        raise ValueError(f"kind must be 'ramp' or 'sine', got {kind!r}")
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


def published_trapezoid_red(eta, theta0, K_s, tau_f, *, kind: str = "ramp", psidot=1.0,
                            psi_end=None, amplitude=None, omega=None,
                            fluid: str | None = DEFAULT_VARIANT, points: int | None = None,
                            backend: str = "numpy",
                            **groups) -> np.ndarray:
    """:func:`published_red` of the paper's composition with the paper's arguments."""
    from .energy import paper_effects

    vals = {"eta": eta, "theta0": theta0, "K_s": K_s, "tau_f": tau_f, "psidot": psidot,
            **{k: v for k, v in groups.items() if v is not None}}
    end = psi_end if kind == "ramp" else amplitude
    return published_red(paper_effects(fluid), vals, kind=kind, end=end, omega=omega,
                         points=points, backend=backend)


__all__ = ["published_red", "published_trapezoid_red"]
