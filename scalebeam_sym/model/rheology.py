"""Viscosity laws of the trapped fluid and the Couette drag (paper Sec. III).

Units (SI): viscosities μ0, μ∞, μ in Pa s, Λ in s, m dimensionless, the gap h in m,
the sliding rate ṙ in m/s (shear rate ṙ/h in 1/s), the area a_c in m², the drag F_D in N.

>>> import sympy as sp, scalebeam_sym as sb
>>> S, rdot = sb.SYMBOLS, sp.Symbol("rdot")
>>> mu = sb.rheology.carreau_viscosity(rdot).subs({S["mu0"]: 1.0, S["mu_inf"]: 0.01,
...     S["Lambda"]: 0.05, S["m"]: 0.5, S["h"]: 1e-6, rdot: 1e-4})   # shear rate 100 1/s
>>> round(float(mu), 4)   # Pa s: a thinning film (m < 1) below mu0 = 1 Pa s
0.4484
>>> sb.rheology.couette_drag(S["mu0"], sp.Symbol("v_rel"))   # N
a_c*mu0*v_rel/h
"""
from __future__ import annotations

import sympy as sp

from ..symbols import Lambda, a_c, h, m, mu0, mu_inf


def newtonian_viscosity(rdot: sp.Expr) -> sp.Expr:
    """μ = μ0, whatever the shear."""
    return mu0 + 0 * rdot


def carreau_viscosity(rdot: sp.Expr) -> sp.Expr:
    """Carreau law μ = μ∞ + (μ0 − μ∞)(1 + Λ² ṙ²/h²)^((m−1)/2), shear rate ṙ/h."""
    return mu_inf + (mu0 - mu_inf) * (1 + Lambda**2 * rdot**2 / h**2) ** ((m - 1) / 2)


VISCOSITY_LAWS = {"newtonian": newtonian_viscosity, "carreau": carreau_viscosity}


def couette_drag(mu: sp.Expr, v_rel: sp.Expr) -> sp.Expr:
    """F_D = μ a_c v_rel / h: plane Couette flow across a gap h over the area a_c."""
    return mu * a_c * v_rel / h
