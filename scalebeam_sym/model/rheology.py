"""Viscosity laws of the trapped fluid and the Couette drag (paper Sec. III)."""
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
