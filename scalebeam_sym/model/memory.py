"""Films with memory: an effect whose moment follows a state with its own rate equation.

A film's drag is the lever K (film_lever: M̄ = K·τ) times its stress.  A viscous film's
stress is its law at the rate, τ = μ(γ̇) γ̇.  A Maxwell film's stress is a state:

    τ̇ = G (γ̇_s − τ/μ(γ̇)),   G = μ0/λ_M  (a scene's own law: μ(0)/λ_M),

with γ̇_s = ṙ/h the signed rate of the sliding.  This is the White–Metzner form with a
constant modulus G (its relaxation time λ_M μ(γ̇)/μ0 follows the law's viscosity); with
μ constant it is the upper-convected Maxwell fluid's shear stress, τ + λ_M τ̇ = μ0 γ̇_s,
exactly.  The modulus is constant so that the stored energy τ²/(2G) per unit volume
closes the balance for any law: with λ_M fixed instead, d/dt(τ²λ_M/2μ) carries a term in
μ̇ that is neither stored nor dissipated.

Per unit volume the film stores τ²/(2G) and dissipates τ²/μ; the volume factor V that
turns these into the normalized energies of M̄ is the lever's, V = K ψ̇/γ̇_s (constant:
the film's volume does not move with ψ).  Where the scales are disengaged the film is
not sheared (γ̇_s = 0, M̄ = 0) and τ relaxes at the law's viscosity at rest.

:func:`balance_residual` is the check derive runs: d(stored)/dt + dissipation − M̄ψ̇,
which must vanish identically, engaged and not.

Units: τ in Pa, λ_M in s, G in Pa; M̄, the stored energy and the dissipation rate (per
second) in the normalized units of every other M̄ term.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from ..symbols import h, k_b, l, lambda_M, mu0, mu_inf, psi, psidot, t_b
from .effects import EFFECTS
from .film_lever import STRESS, film_lever
from .moment import _nondimensionalize
from .placeholders import DRB

#: the film's shear stress, signed with the sliding (Pa): the Maxwell film's state
TAU = sp.Symbol("tau_film", real=True)
#: the film's structure, 1 built up, 0 broken down (1): the Moore film's state
STRUCTURE = sp.Symbol("lambda_s", real=True)


@dataclass(frozen=True)
class StateLaw:
    """An effect with state: its variables, their rate equations and its energy terms.

    Every expression is in ψ, ψ̇, the kinematic placeholders, the state and the
    parameters; ``rates`` and ``moment`` are the engaged form, ``rest_rates`` the form
    where the effect's scales are disengaged (its moment is then 0)."""

    effect: str
    state: tuple[sp.Symbol, ...]
    #: the state's meaning and unit, for the manifest and the docs
    meanings: tuple[tuple[str, str], ...]
    rates: tuple[sp.Expr, ...]
    rest_rates: tuple[sp.Expr, ...]
    moment: sp.Expr
    stored: sp.Expr
    dissipation: sp.Expr
    rest_dissipation: sp.Expr
    #: the state of a film at rest, relaxed
    initial: tuple[float, ...]
    #: the parameters that are all nonzero where this law is the effect's (each 0 is
    #: the law without that part of the state: no memory, no structure)
    switches: tuple[sp.Symbol, ...]
    #: what its generated function holds beside the terms, for its docstring
    what: str = ""


def _sign_free(expr: sp.Expr, arg: sp.Expr) -> sp.Expr:
    """``expr``·sign(arg) with sign(arg)² = 1 (the lever's sign taken out: the stress
    carries it now)."""
    return sp.expand(expr * sp.sign(arg)).replace(
        lambda e: e.is_Pow and isinstance(e.base, sp.sign) and e.exp == 2, lambda e: 1)


@lru_cache(maxsize=None)
def signed_lever() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(K_s, γ̇_s, V): the lever and the sliding's rate with their common sign removed
    (M̄ = K_s τ for a stress τ signed with the sliding), and the volume factor V =
    K_s ψ̇/γ̇_s; raises ValueError if V depends on the state of the beam."""
    lever, rate = film_lever()
    v = _nondimensionalize(l * DRB * psidot / h)
    K_s = sp.factor_terms(_sign_free(lever, v))
    if K_s.has(sp.sign):
        raise ValueError(f"the film's lever has a sign the sliding does not: {lever}")
    rate_s = sp.factor_terms(sp.cancel(_sign_free(rate, v)))
    V = sp.cancel(K_s * psidot / rate_s)
    if V.free_symbols & {psi, psidot, DRB}:
        raise ValueError(f"the film's volume factor moves with the beam: {V}")
    return K_s, rate_s, V


def _viscosity(effect: str, rate_s: sp.Expr, law=None) -> sp.Expr:
    """The effect's viscosity (or ``law``'s, a function of the sliding velocity) at the
    signed rate ``rate_s``."""
    law = law or EFFECTS[effect].viscosity
    if law is None:
        raise ValueError(f"{effect} has no viscosity law")
    # the law's own argument is the sliding velocity ṙ = γ̇_s h
    return _nondimensionalize(law(_nondimensionalize(rate_s * h)))


def _structured(mu: sp.Expr) -> sp.Expr:
    """A Moore film's viscosity: the law's above μ∞ in proportion to the structure
    (μ∞ + (μ0 − μ∞) λ_s for a constant law)."""
    return mu_inf + (mu - mu_inf) * STRUCTURE


_STRESS_MEANING = ("the film's shear stress, signed with the sliding", "Pa")
_STRUCTURE_MEANING = ("the film's structure (1 built up, 0 broken down)", "1")


@lru_cache(maxsize=None)
def maxwell(effect: str) -> StateLaw:
    """The Maxwell (White–Metzner, constant modulus) form of a film effect."""
    return maxwell_of(effect, EFFECTS[effect].viscosity)


def maxwell_of(effect: str, viscosity, own_modulus: bool = False) -> StateLaw:
    """The Maxwell form of a film whose viscosity is ``viscosity`` (a function of the
    sliding velocity ṙ, as an effect's): a scene's own law takes its memory here, with
    ``own_modulus`` its viscosity at rest over λ_M (finite: it is taken only for a law
    finite at rest), else the model's μ0/λ_M (a built-in law's, whatever its form)."""
    K_s, rate_s, V = signed_lever()
    mu = _viscosity(effect, rate_s, viscosity)
    mu_rest = _viscosity(effect, sp.Integer(0), viscosity)
    # a scene's law's own zero-shear viscosity, whatever its constants are called
    G = (mu_rest if own_modulus else mu0) / lambda_M
    return StateLaw(
        effect=effect,
        state=(TAU,),
        meanings=(_STRESS_MEANING,),
        rates=(G * (rate_s - TAU / mu),),
        rest_rates=(-G * TAU / mu_rest,),
        moment=K_s * TAU,
        stored=V * TAU**2 / (2 * G),
        dissipation=V * TAU**2 / mu,
        rest_dissipation=V * TAU**2 / mu_rest,
        initial=(0.0,),
        switches=(lambda_M,),
        what="with memory (Maxwell, modulus μ0/λ_M): the rate of its stress τ_film [Pa/s]")


def _structure_rates(rate_s: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """dλ_s/dt sheared at γ̇_s and at rest: rebuilt in t_b, broken by k_b |γ̇|."""
    return ((1 - STRUCTURE) / t_b - k_b * sp.Abs(rate_s) * STRUCTURE,
            (1 - STRUCTURE) / t_b)


@lru_cache(maxsize=None)
def moore(effect: str) -> StateLaw:
    """The thixotropic (Moore) form of a film effect without memory: its stress the
    structured viscosity at the rate, τ = μ(λ_s, γ̇) γ̇_s; the structure stores no
    energy, so the film dissipates all the work done on it."""
    K_s, rate_s, V = signed_lever()
    mu = _structured(_viscosity(effect, rate_s))
    build, rebuild = _structure_rates(rate_s)
    return StateLaw(
        effect=effect,
        state=(STRUCTURE,),
        meanings=(_STRUCTURE_MEANING,),
        rates=(build,),
        rest_rates=(rebuild,),
        moment=K_s * mu * rate_s,
        stored=sp.Integer(0),
        dissipation=V * mu * rate_s**2,
        rest_dissipation=sp.Integer(0),
        initial=(1.0,),
        switches=(t_b,),
        what="with structure (Moore, rebuilt in t_b, broken by k_b|γ̇|): the rate of its "
             "structure λ_s [1/s]")


@lru_cache(maxsize=None)
def maxwell_moore(effect: str) -> StateLaw:
    """The thixotropic film with memory: the Maxwell stress relaxing at the structured
    viscosity, τ̇ = G (γ̇_s − τ/μ(λ_s, γ̇)), beside the structure's own rate."""
    K_s, rate_s, V = signed_lever()
    G = mu0 / lambda_M
    mu = _structured(_viscosity(effect, rate_s))
    mu_rest = _structured(_viscosity(effect, sp.Integer(0)))
    build, rebuild = _structure_rates(rate_s)
    return StateLaw(
        effect=effect,
        state=(TAU, STRUCTURE),
        meanings=(_STRESS_MEANING, _STRUCTURE_MEANING),
        rates=(G * (rate_s - TAU / mu), build),
        rest_rates=(-G * TAU / mu_rest, rebuild),
        moment=K_s * TAU,
        stored=V * TAU**2 / (2 * G),
        dissipation=V * TAU**2 / mu,
        rest_dissipation=V * TAU**2 / mu_rest,
        initial=(0.0, 1.0),
        switches=(lambda_M, t_b),
        what="with memory and structure: the rates of its stress τ_film [Pa/s] and of its "
             "structure λ_s [1/s]")


#: the state laws a film has, each chosen where its switches are all nonzero (and the
#: others 0): the name of its generated function's family and the law
FORMS = (("memory", maxwell), ("structure", moore), ("memory_structure", maxwell_moore))


def balance_residual(law: StateLaw, engaged: bool = True) -> sp.Expr:
    """d(stored)/dt + dissipation − M̄ ψ̇ along the law's own rates (0 when it closes);
    disengaged, the moment is 0 and the rates are the rest rates."""
    rates = law.rates if engaged else law.rest_rates
    dissipation = law.dissipation if engaged else law.rest_dissipation
    power = law.moment * psidot if engaged else sp.Integer(0)
    du = sum((sp.diff(law.stored, x) * r for x, r in zip(law.state, rates)), sp.Integer(0))
    du += sp.diff(law.stored, psi) * psidot
    return sp.simplify(sp.cancel(du + dissipation - power))


__all__ = ["FORMS", "STRUCTURE", "StateLaw", "TAU", "balance_residual", "maxwell",
           "maxwell_moore", "maxwell_of", "moore", "signed_lever", "STRESS"]
