"""Where a scene may write its own law, and the law's forms in the model's symbols.

Its own module (the parser, the law's forms and the parameter table only), so that a
scene's law is derived without building the registry's effects (custom_effects.py states
the same film the long way, for the tests).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..symbols import PARAMS, SYMBOLS, h
from .custom_law import VARIABLE, CustomLaw
from .law_forms import finite_form, is_regular_at_rest, stress


@dataclass(frozen=True)
class CustomSlot:
    """Where a scene may write its own law: ``<token>.<key>`` when ``<token>.model`` is
    ``variant``; the law is a function of ``variable`` in ``unit``."""

    token: str
    key: str
    variant: str
    variable: str
    unit: str
    meaning: str


CUSTOM_SLOTS: dict[str, CustomSlot] = {
    "fluid": CustomSlot("fluid", "viscosity", "custom", VARIABLE, "Pa s",
                        "viscosity law mu(gamma_dot) in Pa s of the film, gamma_dot = "
                        "|v_rel|/h in 1/s"),
}


def law_expression(law: CustomLaw) -> sp.Expr:
    """The law in the model's symbols (μ as a function of the shear-rate symbol)."""
    canon = {s: SYMBOLS[s.name] for s in law.expr.free_symbols if s.name in PARAMS}
    return law.expr.xreplace(canon)


def finite_law_expression(law: CustomLaw) -> sp.Expr:
    """μ with its removable singularities at rest written as series branches
    (law_forms.finite_form): the generated law function, finite at γ̇ = 0 where the limit
    is (Bingham–Papanastasiou: μ_p + τ_y M)."""
    return finite_form(law_expression(law), law.variable).expr


def memory_viscosity(law: CustomLaw):
    """The law as a film's viscosity, a function of the sliding velocity ṙ (μ at
    |ṙ|/h), for its memory (model.memory.maxwell_of); None where μ is not finite at rest
    as written (a power law, Bingham): the stress of a film with memory relaxes at rest
    at τ/μ(0), which such a law does not give."""
    mu = law_expression(law)
    if not is_regular_at_rest(mu, law.variable):
        return None

    def viscosity(rdot: sp.Expr) -> sp.Expr:
        return mu.subs(law.variable, sp.Abs(rdot) / h)

    return viscosity


def stress_expression(law: CustomLaw) -> sp.Expr:
    """τ = μ·γ̇ in Pa, finite at rest where its limit is (law_forms.stress, finite_form)."""
    return finite_form(stress(law_expression(law), law.variable), law.variable).expr


__all__ = ["CustomSlot", "CUSTOM_SLOTS", "law_expression", "finite_law_expression",
           "memory_viscosity", "stress_expression"]
