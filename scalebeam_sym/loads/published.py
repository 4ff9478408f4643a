"""The authors' published method on a load, with the paper's arguments (for comparisons).

The trapezoid rule itself and the scripts' sample grids are in
:mod:`scalebeam_sym.numerics.published`; the grid of a load is the load's own
(``Load.published_samples``).
"""
from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from ..evaluators.registry import DEFAULT_VARIANT
from ..numerics.energy import paper_effects
from ..numerics.published import published_red_on
from . import get


def published_red(effects: Sequence[str], values: Mapping[str, Any], *, kind: str = "ramp",
                  end=None, omega=None, points: int | None = None,
                  backend: str = "numpy") -> np.ndarray:
    """The published RED of a composition on load ``kind``'s grid: ``end`` is its end
    curvature (ψ_end, or the amplitude A), default 0.9/η; ``values["psidot"]`` is the
    ramp's rate, ``omega`` the sine's Ω."""
    psi, pdot = get(kind).published_samples(values, end, omega, points)
    return published_red_on(effects, values, psi, pdot, backend)


def published_trapezoid_red(eta, theta0, K_s, tau_f, *, kind: str = "ramp", psidot=1.0,
                            psi_end=None, amplitude=None, omega=None,
                            fluid: str | None = DEFAULT_VARIANT, points: int | None = None,
                            backend: str = "numpy",
                            **groups) -> np.ndarray:
    """:func:`published_red` of the paper's composition with the paper's arguments."""
    vals = {"eta": eta, "theta0": theta0, "K_s": K_s, "tau_f": tau_f, "psidot": psidot,
            **{k: v for k, v in groups.items() if v is not None}}
    end = {"psi_end": psi_end, "amplitude": amplitude}[get(kind).end_name]
    return published_red(paper_effects(fluid), vals, kind=kind, end=end, omega=omega,
                         points=points, backend=backend)


__all__ = ["published_red", "published_trapezoid_red"]
