"""The generated functions of effects with state (model/memory.py): one per film, its
state's rate and its moment, stored-energy and dissipation terms in one pass.

derive refuses a state law whose energy balance does not close symbolically,
d(stored)/dt + dissipation = M̄ ψ̇, engaged and disengaged (memory.balance_residual).
"""
from __future__ import annotations

import sympy as sp

from scalebeam_sym.model.effects import EFFECTS
from scalebeam_sym.model.memory import StateLaw, balance_residual, maxwell

from .function_spec import FunctionSpec, ModelError, _args_of

#: the outputs of a state function, in order: the rate of each state variable
#: (d<state>_dt), then the terms every load needs
TERMS = ("Mbar", "stored", "dissipation")


def state_function(effect: str) -> str:
    return f"memory_{effect}"


def checked_law(law: StateLaw) -> StateLaw:
    """The law, if its energy balance closes engaged and disengaged."""
    for engaged in (True, False):
        rest = balance_residual(law, engaged)
        if rest != 0:
            raise ModelError(
                f"{state_function(law.effect)}: the energy balance of its state does not "
                f"close {'engaged' if engaged else 'disengaged'}: d(stored)/dt + "
                f"dissipation - Mbar*psidot = {rest}")
    return law


def state_laws() -> list[StateLaw]:
    """The state law of every film effect (every effect with a viscosity law)."""
    return [checked_law(maxwell(name)) for name, eff in EFFECTS.items()
            if eff.viscosity is not None]


def memory_specs(substitute, with_psi) -> list[FunctionSpec]:
    """One FunctionSpec per state law: its rates and terms in the engaged form, the
    kinematics put in by ``substitute``; disengaged, the caller passes ψ̇ = 0 (the film
    is not sheared) and takes the moment as 0."""
    specs = []
    for law in state_laws():
        outs = tuple((f"d{x.name}_dt", substitute(r)) for x, r in zip(law.state, law.rates))
        outs += tuple((n, substitute(getattr(law, n if n != "Mbar" else "moment")))
                      for n in TERMS)
        args = with_psi(_args_of(sp.Add(*(e for _, e in outs))))
        specs.append(FunctionSpec(
            state_function(law.effect), args, outs,
            f"{EFFECTS[law.effect].description} with memory (Maxwell, modulus μ0/λ_M): the "
            "rate of its stress τ_film [Pa/s], its M̄ term, its stored energy and its "
            "dissipation rate [1/s] (engaged form; disengaged: ψ̇ = 0 and M̄ = 0)",
            law.effect))
    return specs


def memory_entry(effect: str, by_name: dict) -> dict | None:
    """The manifest's view of an effect's state: its function and variables."""
    spec = by_name.get(state_function(effect))
    if spec is None:
        return None
    law = maxwell(effect)
    return {"function": spec.name, "args": [a.name for a in spec.args],
            "state": [x.name for x in law.state],
            "rates": [f"d{x.name}_dt" for x in law.state],
            "meanings": [list(m) for m in law.meanings],
            "initial": list(law.initial), "switch": law.switch.name,
            "terms": {"moment": "Mbar", "stored": "stored", "dissipation": "dissipation"}}


__all__ = ["TERMS", "checked_law", "memory_entry", "memory_specs", "state_function",
           "state_laws"]
