"""Kinematics of one pair of sliding scales (paper Sec. II), derived from the geometry.

The scale angle θ(ψ) is the kinematic relation of the biomimetic-beam literature; the
sliding distance r is *derived* as the distance to point E from its coordinates, never
typed from the printed closed form.  Derivatives come from SymPy differentiation.

Units: ψ, θ and θ0 in rad, η = l/d dimensionless, d and l in m; r̄ = r/l and
g(ψ) = η ψ cos(ψ/2) − 1 are dimensionless.

>>> import scalebeam_sym as sb
>>> at = {sb.SYMBOLS["psi"]: 0.1, sb.SYMBOLS["eta"]: 5.0}   # psi in rad, eta = l/d
>>> round(float(sb.kinematics.theta.subs(at)), 4)   # theta in rad
0.4729
>>> round(float(sb.kinematics.rbar.subs(at)), 4)    # r/l, dimensionless
0.8215
"""
from __future__ import annotations

import sympy as sp

from ..symbols import d, eta, l, psi

#: sin(θ + ψ/2): the argument of the arcsine, reused by the locking and stability rewrites.
lock_argument = eta * psi * sp.cos(psi / 2)

#: θ(ψ) = asin(η ψ cos(ψ/2)) − ψ/2
theta = sp.asin(lock_argument) - psi / 2


def point_E(theta_expr: sp.Expr = theta) -> tuple[sp.Expr, sp.Expr]:
    """Coordinates of point E of the unit cell, (d − l cos(θ−ψ), ψ d/2 + l sin(θ−ψ))."""
    return (d - l * sp.cos(theta_expr - psi), psi * d / 2 + l * sp.sin(theta_expr - psi))


def sliding_distance(theta_expr: sp.Expr = theta) -> sp.Expr:
    """r = |OE|, the distance to E, in terms of d and l."""
    x, y = point_E(theta_expr)
    return sp.sqrt(x**2 + y**2)


def _rbar_from_geometry() -> sp.Expr:
    # r̄ = r/l with l = η d: substitute and cancel d (positive), keeping the geometric
    # sqrt(x² + y²) form so the printers can emit hypot.
    x, y = point_E()
    xs = sp.expand(x.subs(l, eta * d) / d / eta)
    ys = sp.expand(y.subs(l, eta * d) / d / eta)
    return sp.sqrt(xs**2 + ys**2)


#: r̄ = r/l, dimensionless sliding distance
rbar = _rbar_from_geometry()

dtheta_dpsi = sp.diff(theta, psi)
d2theta_dpsi2 = sp.diff(theta, psi, 2)
drbar_dpsi = sp.diff(rbar, psi)
d2rbar_dpsi2 = sp.diff(rbar, psi, 2)

#: g(ψ) = η ψ cos(ψ/2) − 1; ψ_lock is its first positive root (θ' is singular there).
lock_residual = lock_argument - 1
dlock_residual_dpsi = sp.diff(lock_residual, psi)
