"""M̄ from the energy balance (paper Eq. 2): differentiate, substitute, normalize.

(1/d)∫M dψ = Σ energy terms  ⇒  M = d · dΣ/dψ, and M̄ = M d/(E_B I_B).  The energies are
written in θ(ψ), r̄(ψ) as undefined functions; after differentiation they are replaced by
plain symbols (θ, θ', r̄') and the result is rewritten in the dimensionless groups of
groups.py.  ``substitute_kinematics`` puts in the kinematics when a closed form is wanted.

Units: M is a moment in N m; M̄ = M d/(E_B I_B) is dimensionless, and so is every term
:func:`moment_term` returns, written in ψ, θ (rad), the dimensionless groups (K_s) and
time scales times rates (τ_f in s, ψ̇ in rad/s).

>>> import scalebeam_sym as sb
>>> sb.moment.moment_term("bending"), sb.moment.moment_term("fluid_newtonian")
(psi, drbar_dpsi**2*psidot*tau_f)
>>> sb.moment.total_moment(("bending", "scales"))
K_s*dtheta_dpsi*(theta - theta0) + psi
"""
from __future__ import annotations

from functools import lru_cache

import sympy as sp

from ..symbols import E_B, a_c, alpha_L, b, d, delta_L, eta, h, l, psi
from . import kinematics
from .effects import EFFECTS
from .energies import I_B, rbar_of, theta_of
from .groups import to_groups
#: the plain symbols standing for the kinematic quantities inside M̄
from .placeholders import DRB, DTH, RB, TH

_PLACEHOLDERS = {
    sp.Derivative(theta_of, psi): DTH,
    sp.Derivative(rbar_of, psi): DRB,
    theta_of: TH,
    rbar_of: RB,
}
_KINEMATICS = {
    TH: kinematics.theta,
    DTH: kinematics.dtheta_dpsi,
    RB: kinematics.rbar,
    DRB: kinematics.drbar_dpsi,
}

#: a_c = α_L b l, h = δ_L d, l = η d: the paper's dimensionless tribology and overlap
_TRIBOLOGY = {a_c: alpha_L * b * l, h: delta_L * d}


def _plain(expr: sp.Expr) -> sp.Expr:
    # Derivatives first: replacing θ(ψ) first would turn dθ/dψ into d(θ)/dψ = 0.
    for k in (sp.Derivative(theta_of, psi), sp.Derivative(rbar_of, psi)):
        expr = expr.subs(k, _PLACEHOLDERS[k])
    return expr.subs({theta_of: TH, rbar_of: RB})


def _nondimensionalize(expr: sp.Expr) -> sp.Expr:
    return expr.subs(_TRIBOLOGY).subs(l, eta * d)


@lru_cache(maxsize=None)
def normalized_energy(effect_name: str) -> sp.Expr:
    """Ū = d²/(E_B I_B) · (energy per length), dimensional, without the engagement step."""
    return _nondimensionalize(EFFECTS[effect_name].energy() * d**2 / (E_B * I_B))


@lru_cache(maxsize=None)
def moment_term_dimensional(effect_name: str) -> sp.Expr:
    """This effect's contribution to M̄ = dŪ/dψ in dimensional parameters and θ, θ', r̄'."""
    term = _plain(sp.diff(normalized_energy(effect_name), psi).doit())
    return sp.powsimp(sp.expand_power_base(term, force=True), force=True)


def _abs_factors(base: sp.Expr) -> tuple[sp.Expr, list[sp.Expr]] | None:
    """(c, [u_1, ...]) when base = c·|u_1 u_2 ...| with c ≥ 0 and real u_j."""
    c, absval = sp.Integer(1), None
    for f in sp.Mul.make_args(base):
        if isinstance(f, sp.Abs) and absval is None:
            absval = f
        elif f.is_nonnegative:
            c *= f
        else:
            return None
    if absval is None:
        return None
    us = list(sp.Mul.make_args(absval.args[0]))
    if not all(u.is_real for u in us):
        return None
    return c, us


def combine_abs_powers(expr: sp.Expr) -> sp.Expr:
    """u^k·(c|u·w|)^a → sign(u)^k |u|^(k+a) c^a |w|^a in every product (exact for real u,
    c ≥ 0): a rate law singular at zero shear rate (a power law with m < 1, |γ̇|^(m−1))
    times the rate it multiplies keeps its finite limit, 0 instead of 0·∞ = NaN."""
    def rule(mul: sp.Mul) -> sp.Expr:
        factors = list(mul.args)
        for i, f in enumerate(factors):
            if not (f.is_Pow and not f.exp.is_Integer):
                continue
            split = _abs_factors(f.base)
            if split is None:
                continue
            c, us = split
            a = f.exp
            rest = factors[:i] + factors[i + 1:]
            out = [c**a]
            changed = False
            for u in us:
                power = [k for k, g in enumerate(rest) if (g == u) or (
                    g.is_Pow and g.base == u and g.exp.is_Integer and g.exp > 0)]
                if power:
                    k = power[0]
                    n = 1 if rest[k] == u else int(rest[k].exp)
                    rest.pop(k)
                    out.append(sp.sign(u) ** (n % 2) * sp.Abs(u) ** (n + a))
                    changed = True
                else:
                    out.append(sp.Abs(u) ** a)
            if changed:
                return sp.Mul(*rest, *out)
        return mul
    return expr.replace(lambda e: e.is_Mul, rule)


@lru_cache(maxsize=None)
def moment_term(effect_name: str) -> sp.Expr:
    """This effect's contribution to M̄ in the groups and θ, θ', r̄' (engaged form)."""
    return combine_abs_powers(to_groups(moment_term_dimensional(effect_name)))


def is_odd_in(expr: sp.Expr, symbol: sp.Symbol) -> bool:
    """Whether expr(−x) = −expr(x) in ``symbol``, decided symbolically (False when SymPy
    cannot show it, and for an expression without the symbol)."""
    if not expr.has(symbol):
        return False
    flipped = expr.subs(symbol, -symbol)
    return sp.simplify(flipped + expr) == 0


@lru_cache(maxsize=None)
def bounded_by_lock(effect_name: str) -> bool:
    """Whether this effect's M̄ term uses the scales' kinematics (θ, θ', r̄, r̄'), which
    are defined for |ψ| < ψ_lock only (θ = asin(ηψ cos(ψ/2)) − ψ/2): its domain in ψ,
    found from the term, not declared.  Bending, a substrate's damping and other terms
    of ψ alone are defined for every ψ."""
    return bool(moment_term(effect_name).free_symbols & {TH, DTH, RB, DRB})


@lru_cache(maxsize=None)
def odd_in(effect_name: str, symbol: sp.Symbol) -> bool:
    """Whether this effect's M̄ term changes sign with ``symbol`` (the fluid's with ψ̇:
    then a sine load's falling arc dissipates what its rising arc does)."""
    return is_odd_in(moment_term(effect_name), symbol)


@lru_cache(maxsize=None)
def energy_term(effect_name: str) -> sp.Expr:
    """Normalized stored energy of a stored effect, in groups and θ (engaged form)."""
    if EFFECTS[effect_name].kind != "stored":
        raise ValueError(f"{effect_name} is dissipative: its energy is the integral of M̄")
    return to_groups(_plain(normalized_energy(effect_name)))


def substitute_kinematics(expr: sp.Expr) -> sp.Expr:
    """Replace the symbols θ, θ', r̄, r̄' by their closed forms in ψ and η."""
    return expr.subs(_KINEMATICS)


def total_moment(effect_names: tuple[str, ...], engaged: bool = True) -> sp.Expr:
    """M̄ of a composition of effects (engaged terms dropped when ``engaged`` is False)."""
    total = sp.Integer(0)
    for name in effect_names:
        if EFFECTS[name].engaged_only and not engaged:
            continue
        total += moment_term(name)
    return total


def viscosity_ratio(effect_name: str) -> sp.Expr:
    """μ/μ0 of a film effect's viscosity law at ṙ = l ψ̇ r̄', in groups and r̄'."""
    from ..symbols import mu0, psidot

    law = EFFECTS[effect_name].viscosity
    if law is None:
        raise ValueError(f"{effect_name} has no viscosity law")
    rdot = l * DRB * psidot
    return to_groups(_nondimensionalize(law(rdot) / mu0))
