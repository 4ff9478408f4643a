"""The film's M̄ term for any law, as the law's stress times a lever of the kinematics.

The film's drag is a_c sign(v) τ(|v|/h) (custom_effects, effects._film), and M̄ is that
force times ∂r/∂ψ, normalized: linear in the stress.  Written with the stress as one
symbol, the term splits into

    M̄ = K(ψ, ψ̇; geometry) · τ(γ̇),   γ̇ = |ṙ|/h,

with K and γ̇ derived here from the same energy as every film's.  derive emits K and γ̇
(and their gradients, and their forms in a sine load's phase) once, with the built-in
model; a scene's law then needs only its own τ(γ̇) and its derivatives, derived and
compiled in a fraction of a second (derive/custom.py).
"""
from __future__ import annotations

from functools import lru_cache

import sympy as sp

from ..symbols import h, l, psidot
from . import energies
from .effects import _FILM_PARAMS, EFFECTS, Effect
from .groups import to_groups
from .moment import DRB, DTH, RB, TH, _nondimensionalize, moment_term

#: the law's stress at the film's rate, standing in for any law (Pa)
STRESS = sp.Symbol("tau_law", real=True)
#: the registry name the derivation uses for the lever's effect (never left registered)
_NAME = "film_lever"


@lru_cache(maxsize=None)
def film_lever() -> tuple[sp.Expr, sp.Expr]:
    """(K, γ̇): the lever K = ∂M̄/∂τ (engaged form, in θ, θ', r̄' and the dimensional
    parameters) and the film's shear rate γ̇ = |ṙ|/h in 1/s; raises ValueError if the
    film's term is not K·τ."""
    def drag_viscosity(rdot: sp.Expr) -> sp.Expr:
        return sp.sign(rdot) * STRESS * h / rdot

    EFFECTS[_NAME] = Effect(_NAME, lambda: energies.fluid_dissipation(drag_viscosity),
                            "dissipated", True, _FILM_PARAMS, (), ("scales",),
                            "a film's lever", token="fluid", variant="lever")
    try:
        term = moment_term(_NAME)
    finally:
        EFFECTS.pop(_NAME, None)
    lever = sp.diff(term, STRESS)
    if lever.has(STRESS) or sp.expand(term - lever * STRESS) != 0:
        raise ValueError(f"the film's M̄ term is not linear in its stress: {term}")
    # |u| as u·sign(u): its derivative is sign(u)·u' without the kink's own term, as the
    # lever's is (its sign's derivative is 0 away from the jump)
    v = l * DRB * psidot
    rate = to_groups(_nondimensionalize(v * sp.sign(v) / h))
    return lever, rate


def uses_kinematics(expr: sp.Expr) -> bool:
    """Whether ``expr`` uses θ, θ', r̄ or r̄' (its domain in ψ is then |ψ| < ψ_lock)."""
    return bool(expr.free_symbols & {TH, DTH, RB, DRB})


__all__ = ["STRESS", "film_lever", "uses_kinematics"]
