"""The effects registry: every effect a model can be composed of, and all it declares.

An effect is one energy term of the paper's energy balance (Eq. 2) with what the rest of
the toolkit needs to know about it: whether it is stored or dissipated, whether it acts
only while the scales are engaged, its dimensional parameters and dimensionless groups,
which other effects it needs, how a scene names it, and whether a scene without an
``effects`` key includes it.  derive reads this table and writes it, with the derived
facts (argument lists, odd symmetry, separable factors, branch points), into the
manifest; the numeric code reads only the manifest.  Adding an effect (another
rheology, an extra energy term) is one entry here.

Scene naming: an effect is selected by its ``token`` in the scene's ``effects`` list.
Several effects may share a token as *variants* (the fluid: ``effects = ["fluid"]`` with
``[fluid] model = "carreau"``); the variant key is ``<token>.model``.  Several effects may
also share a token as *parts* of one mechanism, all selected together: the substrate's
viscosity (``kelvin_voigt``) is a bending part, always active, and a scale-root part,
active while engaged and present only when the model has scales (``conditional``).  Each
part is an ordinary effect with one engagement, so no integral or fused evaluator ever
mixes an engaged and an unengaged term.

Units: an effect's energy is per unit beam length (J/m, see energies.py) and its
``params`` are the SI parameters of :data:`~scalebeam_sym.symbols.PARAMS`, each with its
unit there; its ``groups`` are the dimensionless groups and time scales of groups.py.

>>> import scalebeam_sym as sb
>>> fluid = sb.effects.effect("fluid_newtonian")
>>> fluid.kind, fluid.engaged_only, fluid.groups, fluid.requires
('dissipated', True, ('tau_f',), ('scales',))
>>> [(p, sb.PARAMS[p].unit) for p in fluid.params[:3]]
[('mu0', 'Pa s'), ('alpha_L', '1'), ('delta_L', '1')]
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Callable

import sympy as sp

from ..symbols import h
from . import energies
from .rheology import VISCOSITY_LAWS


@dataclass(frozen=True)
class Effect:
    """One registry entry (see the module docstring)."""

    name: str
    energy: Callable[[], sp.Expr]
    #: "stored" (elastic, recoverable) or "dissipated"
    kind: str
    #: multiplied by the engagement step H(θ − θ0)
    engaged_only: bool
    #: dimensional parameters of the energy term (besides ψ, ψ̇ and the geometry)
    params: tuple[str, ...]
    #: groups (groups.GROUPS) the normalized term depends on
    groups: tuple[str, ...]
    #: other effects (by token) this one cannot exist without
    requires: tuple[str, ...] = ()
    description: str = ""
    #: the name a scene's ``effects`` list uses for it
    token: str = ""
    #: the value of ``<token>.model`` that selects it, when the token has variants
    variant: str | None = None
    #: whether a scene without an ``effects`` key includes this token (and, for a
    #: variant, whether it is the variant chosen when ``<token>.model`` is not given)
    default: bool = False
    #: scene keys this effect needs that have no default (a scene must set them)
    required_keys: tuple[str, ...] = ()
    #: part of every model, listed or not (the substrate always bends)
    always: bool = False
    #: with a token shared by several effects (not variants): join the model only when the
    #: tokens in ``requires`` are there too (the scale roots' share of the substrate's
    #: viscosity exists only on a scaled beam)
    conditional: bool = False
    #: for a film effect: the viscosity law μ(ṙ), so derive can emit μ/μ0
    viscosity: Callable[[sp.Expr], sp.Expr] | None = field(default=None, compare=False)

    @property
    def scene_token(self) -> str:
        return self.token or self.name


@lru_cache(maxsize=None)
def _rest_forms(variant: str) -> tuple[sp.Expr, sp.Expr] | None:
    """(μ, τ) in the shear rate γ̇ of a law not finite at rest as written (μ → ∞ or 0/0 at
    γ̇ = 0: a power law with m < 1, a yield stress), finite there where their limits are
    (law_forms); None for a law finite at rest (Newtonian, Carreau), which is used as
    written.  The rule a scene's law follows (custom_effects), so that a law written here
    and the same law written in a scene enter the drag alike."""
    from .law_forms import finite_form, is_regular_at_rest, stress

    mu = VISCOSITY_LAWS[variant](_RATE * h)
    if is_regular_at_rest(mu, _RATE):
        return None
    return finite_form(mu, _RATE).expr, finite_form(stress(mu, _RATE), _RATE).expr


def _film(variant: str, params: tuple[str, ...], groups: tuple[str, ...], description: str,
          default: bool = False, required_keys: tuple[str, ...] = ()) -> Effect:
    law = VISCOSITY_LAWS[variant]

    def viscosity(rdot: sp.Expr) -> sp.Expr:
        forms = _rest_forms(variant)
        return law(rdot) if forms is None else forms[0].subs(_RATE, sp.Abs(rdot) / h)

    def drag_viscosity(rdot: sp.Expr) -> sp.Expr:
        # through the stress, sign(v)·τ(|v|/h)·h/v: the drag μ a_c v/h becomes
        # a_c sign(v) τ(|v|/h), the v cancelling exactly, finite (0 or ±a_c τ_y) at rest
        forms = _rest_forms(variant)
        if forms is None:
            return law(rdot)
        return sp.sign(rdot) * forms[1].subs(_RATE, sp.Abs(rdot) / h) * h / rdot

    return Effect(f"fluid_{variant}", lambda: energies.fluid_dissipation(drag_viscosity),
                  "dissipated", True, params, groups, ("scales",), description,
                  token="fluid", variant=variant, default=default,
                  required_keys=required_keys, viscosity=viscosity)


#: the film's shear rate γ̇ = |ṙ|/h in 1/s, the variable of a law's forms at rest
_RATE = sp.Symbol("gamma_dot", nonnegative=True)


_FILM_PARAMS = ("mu0", "alpha_L", "delta_L", "E_B", "H", "d")
_KV = "substrate viscosity (Kelvin–Voigt, retardation time τ_B)"

EFFECTS: dict[str, Effect] = {
    e.name: e
    for e in [
        Effect("bending", energies.bending_energy, "stored", False, ("E_B", "H", "d"), (),
               description="substrate bending, ½E_B I_B ψ²/d²", default=True, always=True),
        Effect("scales", energies.scale_energy, "stored", True,
               ("C_B", "n", "L", "D", "H", "d", "theta0"), ("K_s",), ("bending",),
               description="scale-base rotation spring, K_θ(θ−θ0)²/(2d)", default=True),
        _film("newtonian", _FILM_PARAMS, ("tau_f",), "Couette drag of a Newtonian film",
              default=True),
        _film("carreau", _FILM_PARAMS + ("mu_inf", "Lambda", "m"),
              ("tau_f", "tau_c", "mu_ratio"), "Couette drag of a Carreau film",
              required_keys=("fluid.m",)),
        Effect("kelvin_voigt_bending", lambda: energies.rayleigh_dissipation("bending", False),
               "dissipated", False, ("E_B", "H", "d", "tau_B"), (),
               description=f"{_KV} in bending, Rayleigh ½E_B I_B τ_B ψ̇²/d²",
               token="kelvin_voigt", required_keys=("beam.tau_B",)),
        Effect("kelvin_voigt_scales", lambda: energies.rayleigh_dissipation("scales", True),
               "dissipated", True, ("C_B", "n", "L", "D", "H", "d", "tau_B"), ("K_s",),
               ("scales",), description=f"{_KV} of the scale roots, Rayleigh ½K_θ τ_B θ̇²/d",
               token="kelvin_voigt", required_keys=("beam.tau_B",), conditional=True),
    ]
}

#: fused evaluators derive also emits: name → the effects summed (engagement applied)
COMPOSITIONS: dict[str, tuple[str, ...]] = {
    "total_newtonian": ("bending", "scales", "fluid_newtonian"),
    "total_carreau": ("bending", "scales", "fluid_carreau"),
    "total_dry": ("bending", "scales"),
}
#: compositions also emitted as one fused pass of the kinematics and M̄ ("state_<name>")
STATE_COMPOSITIONS: dict[str, str] = {"state_carreau": "total_carreau"}


def effect(name: str) -> Effect:
    try:
        return EFFECTS[name]
    except KeyError:
        raise KeyError(f"unknown effect {name!r}; valid: {', '.join(EFFECTS)}") from None


__all__ = ["Effect", "EFFECTS", "COMPOSITIONS", "STATE_COMPOSITIONS", "effect"]
