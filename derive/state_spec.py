"""The generated functions of effects with state (model/memory.py): one per film and
form of its state (memory, structure, both), its state's rates and its moment,
stored-energy and dissipation terms in one pass.

derive refuses a state law whose energy balance does not close symbolically,
d(stored)/dt + dissipation = M̄ ψ̇, engaged and disengaged (memory.balance_residual).
"""
from __future__ import annotations

import sympy as sp

from scalebeam_sym.model.effects import EFFECTS
from scalebeam_sym.model.memory import FORMS, StateLaw, balance_residual

from .function_spec import FunctionSpec, ModelError, _args_of

#: the outputs of a state function, in order: the rate of each state variable
#: (d<state>_dt), then the terms every load needs
TERMS = ("Mbar", "stored", "dissipation")


def state_function(effect: str, form: str = "memory") -> str:
    return f"{form}_{effect}"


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


def state_laws() -> list[tuple[str, StateLaw]]:
    """(form, law) of every state form of every film effect (every effect with a
    viscosity law), each checked."""
    return [(form, checked_law(make(name))) for name, eff in EFFECTS.items()
            if eff.viscosity is not None for form, make in FORMS]


def state_spec(form: str, law: StateLaw, substitute, with_psi, description: str
               ) -> FunctionSpec:
    """The FunctionSpec of one state law: its rates and terms in the engaged form, the
    kinematics put in by ``substitute``; disengaged, the caller passes ψ̇ = 0 (the film
    is not sheared) and takes the moment as 0."""
    outs = tuple((f"d{x.name}_dt", substitute(r)) for x, r in zip(law.state, law.rates))
    outs += tuple((n, substitute(getattr(law, n if n != "Mbar" else "moment")))
                  for n in TERMS)
    args = with_psi(_args_of(sp.Add(*(e for _, e in outs))))
    return FunctionSpec(
        state_function(law.effect, form), args, outs,
        f"{description} {law.what}, its M̄ term, its stored energy and its dissipation "
        "rate [1/s] (engaged form; disengaged: ψ̇ = 0 and M̄ = 0)", law.effect)


def memory_specs(substitute, with_psi) -> list[FunctionSpec]:
    """One FunctionSpec per state law of the built-in films (:func:`state_spec`)."""
    return [state_spec(form, law, substitute, with_psi, EFFECTS[law.effect].description)
            for form, law in state_laws()]


def memory_entry(effect: str, by_name: dict, laws=None) -> list[dict]:
    """The manifest's view of an effect's state: each form's function and variables,
    and the switches that choose it (the form whose switches are all nonzero and the
    others' 0).  ``laws``: (form, law) of the effect's forms; the built-in film's by
    default (model.memory.FORMS)."""
    rows = []
    if laws is None:
        laws = [(form, make(effect)) for form, make in FORMS
                if state_function(effect, form) in by_name]
    for form, law in laws:
        spec = by_name.get(state_function(effect, form))
        if spec is None:
            continue
        rows.append({
            "form": form, "function": spec.name, "args": [a.name for a in spec.args],
            "state": [x.name for x in law.state],
            "rates": [f"d{x.name}_dt" for x in law.state],
            "meanings": [list(m) for m in law.meanings],
            "initial": list(law.initial), "switches": [x.name for x in law.switches],
            # its parameters, groups written out in theirs (the state is not one)
            "params": _params(a.name for a in spec.args
                              if a.name not in {x.name for x in law.state}
                              and a.name not in ("psi", "psidot")),
            "terms": {"moment": "Mbar", "stored": "stored", "dissipation": "dissipation"}})
    return rows


def _params(args) -> list[str]:
    """The parameters of these arguments (a group's the scene sets: l as η d)."""
    from scalebeam_sym.model.groups import GROUPS
    from scalebeam_sym.symbols import d, eta, l

    out = set()
    for a in args:
        out |= ({p.name for p in GROUPS[a].definition.subs(l, eta * d).free_symbols}
                if a in GROUPS else {a})
    return sorted(out)


__all__ = ["TERMS", "checked_law", "memory_entry", "memory_specs", "state_function",
           "state_laws", "state_spec"]
