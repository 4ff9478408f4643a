"""What derive emits: one FunctionSpec per generated function, built from the model.

Every expression here comes out of scalebeam_sym.model; this file only chooses names,
argument lists and which outputs are fused into one function.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from scalebeam_sym.model import kinematics as kin
from scalebeam_sym.model.effects import EFFECTS
from scalebeam_sym.model.groups import GROUPS, K_s, mu_ratio, tau_c, tau_f
from scalebeam_sym.model.moment import (DRB, DTH, RB, TH, carreau_ratio, energy_term, moment_term,
                                        odd_in)
from scalebeam_sym.symbols import SYMBOLS, d, eta, l, m, psi, psidot, theta0

from .rewrites import stable_gradients

#: r̄' and r̄'' in their stable forms (rewrites.hypot_gradient), put in before substitution
DRBAR = stable_gradients(kin.drbar_dpsi)
D2RBAR = stable_gradients(kin.d2rbar_dpsi2)
_KINEMATICS = {TH: kin.theta, DTH: kin.dtheta_dpsi, RB: kin.rbar, DRB: DRBAR}


def substitute_kinematics(expr: sp.Expr) -> sp.Expr:
    """moment.substitute_kinematics with the stable r̄' (same mathematics)."""
    return expr.subs(_KINEMATICS)


@dataclass(frozen=True)
class FunctionSpec:
    name: str
    args: tuple[sp.Symbol, ...]
    outputs: tuple[tuple[str, sp.Expr], ...]
    doc: str
    #: which effect this function belongs to ("kinematics", "groups" or an effect name)
    family: str
    #: arguments in which the function is odd, f(−x) = −f(x) (shown symbolically)
    odd_in: tuple[str, ...] = ()


KIN_ARGS = (psi, eta)
#: canonical argument order of generated functions: state first, then groups
_ARG_CANON = (psi, eta, theta0, psidot, K_s, tau_f, tau_c, mu_ratio, m)


def _args_of(expr: sp.Expr) -> tuple[sp.Symbol, ...]:
    """The arguments an expression needs, in canonical order (new symbols sort last)."""
    free = expr.free_symbols
    extra = sorted(free - set(_ARG_CANON), key=lambda s: s.name)
    return tuple(a for a in _ARG_CANON if a in free) + tuple(extra)


def _effect_args(name: str) -> tuple[sp.Symbol, ...]:
    # Every effect's function takes ψ; kinematic effects also η; engaged ones θ0 only
    # when the term itself depends on it (the caller applies engagement).
    args = _args_of(substitute_kinematics(moment_term(name)))
    return args if psi in args else (psi,) + args


def _engagement(expr: sp.Expr) -> sp.Expr:
    """H(θ − θ0) with H(0) = 1: engaged from θ = θ0 on (the paper's θ ≥ θ0)."""
    return sp.Heaviside(TH - theta0, 1) * expr


def _kinematic(name: str, expr: sp.Expr, doc: str) -> FunctionSpec:
    return FunctionSpec(name, KIN_ARGS, ((name, expr),), doc, "kinematics")


def _moment_total(effects: tuple[str, ...]) -> sp.Expr:
    total = sp.Integer(0)
    for e in effects:
        term = moment_term(e)
        total += _engagement(term) if EFFECTS[e].engaged_only else term
    return substitute_kinematics(total)


def build_specs() -> list[FunctionSpec]:
    specs = [
        _kinematic("theta", kin.theta, "scale angle θ(ψ) = asin(ηψcos(ψ/2)) − ψ/2 [rad]"),
        _kinematic("dtheta_dpsi", kin.dtheta_dpsi, "∂θ/∂ψ"),
        _kinematic("d2theta_dpsi2", kin.d2theta_dpsi2, "∂²θ/∂ψ²"),
        _kinematic("rbar", kin.rbar, "sliding distance r̄ = r/l, r = |OE|"),
        _kinematic("drbar_dpsi", DRBAR, "∂r̄/∂ψ (= ṙ̄/ψ̇)"),
        _kinematic("d2rbar_dpsi2", D2RBAR, "∂²r̄/∂ψ²"),
        _kinematic("lock_residual", kin.lock_residual,
                   "g = ηψcos(ψ/2) − 1; ψ_lock is its first positive root"),
        _kinematic("dlock_residual_dpsi", kin.dlock_residual_dpsi, "∂g/∂ψ"),
        FunctionSpec("kinematics", KIN_ARGS,
                     (("theta", kin.theta), ("dtheta_dpsi", kin.dtheta_dpsi),
                      ("rbar", kin.rbar), ("drbar_dpsi", DRBAR)),
                     "θ, ∂θ/∂ψ, r̄, ∂r̄/∂ψ in one pass (shared subexpressions)", "kinematics"),
    ]
    for name, eff in EFFECTS.items():
        args = _effect_args(name)
        specs.append(FunctionSpec(
            f"Mbar_{name}", args, ((f"Mbar_{name}", substitute_kinematics(moment_term(name))),),
            f"{eff.description}: its M̄ term"
            + (" when engaged (θ ≥ θ0); the caller applies engagement" if eff.engaged_only
               else ""), name,
            # the kinematics do not depend on the rate, so the symmetry of the term in the
            # groups is the symmetry of the generated function
            odd_in=("psidot",) if odd_in(name, psidot) else ()))
        if eff.kind == "stored":
            specs.append(FunctionSpec(
                f"U_{name}", args, ((f"U_{name}", substitute_kinematics(energy_term(name))),),
                f"{eff.description}: normalized stored energy Ū"
                + (" when engaged" if eff.engaged_only else ""), name))
    specs.append(FunctionSpec(
        "viscosity_ratio_carreau", (psi, eta, psidot, tau_c, mu_ratio, m),
        (("viscosity_ratio_carreau", substitute_kinematics(carreau_ratio())),),
        "Carreau μ/μ0 at the sliding rate ṙ = l ψ̇ ∂r̄/∂ψ", "fluid_carreau"))
    all_args = (psi, eta, theta0, psidot, K_s, tau_f, tau_c, mu_ratio, m)
    for fluid in ("newtonian", "carreau"):
        effects = ("bending", "scales", f"fluid_{fluid}")
        args = all_args if fluid == "carreau" else all_args[:6]
        specs.append(FunctionSpec(
            f"Mbar_total_{fluid}", args, ((f"Mbar_total_{fluid}", _moment_total(effects)),),
            f"M̄ of bending + scales + {fluid} fluid, engagement applied (H(0) = 1)",
            f"fluid_{fluid}"))
    specs.append(FunctionSpec(
        "Mbar_total_dry", (psi, eta, theta0, K_s),
        (("Mbar_total_dry", _moment_total(("bending", "scales"))),),
        "M̄ of bending + scales (no fluid), engagement applied (H(0) = 1)", "scales"))
    specs.append(FunctionSpec(
        "state_carreau", all_args,
        (("theta", kin.theta), ("dtheta_dpsi", kin.dtheta_dpsi), ("rbar", kin.rbar),
         ("drbar_dpsi", DRBAR),
         ("Mbar", _moment_total(("bending", "scales", "fluid_carreau")))),
        "θ, ∂θ/∂ψ, r̄, ∂r̄/∂ψ and M̄ (Carreau, engaged) fused in one pass", "fluid_carreau"))
    for gname, g in GROUPS.items():
        definition = g.definition.subs(l, eta * d)
        args = tuple(sorted(definition.free_symbols, key=lambda s: _ARG_ORDER.index(s.name)))
        specs.append(FunctionSpec(f"group_{gname}", args, ((f"group_{gname}", definition),),
                                  f"{g.meaning} [{g.unit}]", "groups"))
    return specs


_ARG_ORDER = list(SYMBOLS)
