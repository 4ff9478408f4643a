"""Effects built from a law a user writes in a scene (``[fluid] model = "custom"``).

A scene token listed in :data:`CUSTOM_SLOTS` accepts, as its variant ``custom``, a law
written as text (parsed safely by :mod:`.custom_law`).  derive emits a law's own
functions and composes its film of them and the built-in lever (film_lever);
:func:`custom_effect` states the same film the long way, as an ordinary registry entry:
the same energy (the film's Couette dissipation), the same Leibniz rule, the groups
wherever the law's parameters are the groups' own (μ0, μ∞, Λ).  The tests hold the
composed film to it.

A law that is finite at rest as written (Carreau, Cross) enters the drag as μ·v.  One
that is not (μ → ∞ or 0/0 at γ̇ = 0: a power law, Sisko,
Herschel–Bulkley, Bingham–Papanastasiou) enters through its stress (law_forms): the drag
is a_c·sign(v)·τ(|v|/h), exactly μ a_c v/h, and finite wherever τ is, so M̄ is finite at
ψ̇ = 0 and 0 where the stress vanishes.  A built-in law follows the same rule
(effects._film).
"""
from __future__ import annotations

from dataclasses import replace

import sympy as sp

from ..symbols import h
from . import energies
from .custom_law import CustomLaw
from .custom_slots import (CUSTOM_SLOTS, CustomSlot, finite_law_expression,  # noqa: F401
                           law_expression, stress_expression)
from .law_forms import finite_form, is_regular_at_rest
from .effects import _FILM_PARAMS, EFFECTS, Effect
from .groups import GROUPS


def custom_effect(token: str, law: CustomLaw, name: str) -> Effect:
    """Register (in :data:`EFFECTS`) and return the effect of a user's law."""
    if token not in CUSTOM_SLOTS:
        raise KeyError(f"{token!r} takes no custom law; valid: {', '.join(CUSTOM_SLOTS)}")
    # the law's parameters that are the model's own get the model's symbols (and their
    # assumptions), so the group rewrite finds them
    expr = law_expression(law)
    plain = is_regular_at_rest(expr, law.variable)
    mu = expr if plain else finite_form(expr, law.variable).expr
    tau = None if plain else stress_expression(law)

    def viscosity(rdot: sp.Expr) -> sp.Expr:
        return mu.subs(law.variable, sp.Abs(rdot) / h)

    def drag_viscosity(rdot: sp.Expr) -> sp.Expr:
        # sign(v)·τ(|v|/h)·h/v: the drag μ a_c v/h becomes a_c sign(v) τ(|v|/h), the v
        # cancelling exactly
        if tau is None:
            return viscosity(rdot)
        return sp.sign(rdot) * tau.subs(law.variable, sp.Abs(rdot) / h) * h / rdot

    eff = Effect(name, lambda: energies.fluid_dissipation(drag_viscosity), "dissipated", True,
                 tuple(dict.fromkeys(_FILM_PARAMS + law.parameters)), (), ("scales",),
                 f"Couette drag of a film with mu = {law.text.strip()}", token=token,
                 variant=CUSTOM_SLOTS[token].variant, viscosity=viscosity)
    EFFECTS[name] = eff
    from .moment import moment_term

    used = moment_term(name).free_symbols
    eff = replace(eff, groups=tuple(g for g, grp in GROUPS.items() if grp.symbol in used))
    EFFECTS[name] = eff
    return eff


__all__ = ["CustomSlot", "CUSTOM_SLOTS", "custom_effect", "law_expression",
           "finite_law_expression", "stress_expression"]
