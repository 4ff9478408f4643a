"""The effects a model can be composed of: each is an energy term and the inputs it needs.

A scene names effects; only those are derived, emitted and evaluated.  Adding an effect
(another rheology, an extra energy term) means adding one entry here.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import sympy as sp

from . import energies
from .rheology import carreau_viscosity, newtonian_viscosity


@dataclass(frozen=True)
class Effect:
    name: str
    energy: Callable[[], sp.Expr]
    #: "stored" (elastic, recoverable) or "dissipated"
    kind: str
    #: multiplied by the engagement step H(θ − θ0)
    engaged_only: bool
    #: dimensional parameters of the energy term (besides ψ, ψ̇ and η)
    params: tuple[str, ...]
    #: groups (groups.GROUPS) the normalized term depends on
    groups: tuple[str, ...]
    #: other effects this one cannot exist without
    requires: tuple[str, ...] = ()
    description: str = ""


EFFECTS: dict[str, Effect] = {
    e.name: e
    for e in [
        Effect("bending", energies.bending_energy, "stored", False, ("E_B", "H", "d"), (),
               description="substrate bending, ½E_B I_B ψ²/d²"),
        Effect("scales", energies.scale_energy, "stored", True,
               ("C_B", "n", "L", "D", "H", "d", "theta0"), ("K_s",), ("bending",),
               description="scale-base rotation spring, K_θ(θ−θ0)²/(2d)"),
        Effect("fluid_newtonian", lambda: energies.fluid_dissipation(newtonian_viscosity),
               "dissipated", True, ("mu0", "alpha_L", "delta_L", "E_B", "H", "d"), ("tau_f",),
               ("bending", "scales"), description="Couette drag of a Newtonian film"),
        Effect("fluid_carreau", lambda: energies.fluid_dissipation(carreau_viscosity),
               "dissipated", True,
               ("mu0", "mu_inf", "Lambda", "m", "alpha_L", "delta_L", "E_B", "H", "d"),
               ("tau_f", "tau_c", "mu_ratio"), ("bending", "scales"),
               description="Couette drag of a Carreau film"),
    ]
}


def effect(name: str) -> Effect:
    try:
        return EFFECTS[name]
    except KeyError:
        raise KeyError(f"unknown effect {name!r}; valid: {', '.join(EFFECTS)}") from None
