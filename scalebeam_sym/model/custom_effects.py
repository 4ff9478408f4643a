"""Effects built from a law a user writes in a scene (``[fluid] model = "custom"``).

A scene token listed in :data:`CUSTOM_SLOTS` accepts, as its variant ``custom``, a law
written as text (parsed safely by :mod:`.custom_law`).  :func:`custom_effect` turns it
into an ordinary registry entry: the same energy (the film's Couette dissipation), the
same Leibniz rule, the groups wherever the law's parameters are the groups' own
(μ0, μ∞, Λ), and derive then emits it like any built-in effect.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import sympy as sp

from ..symbols import PARAMS, SYMBOLS, h
from . import energies
from .custom_law import VARIABLE, CustomLaw
from .effects import _FILM_PARAMS, EFFECTS, Effect
from .groups import GROUPS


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


def custom_effect(token: str, law: CustomLaw, name: str) -> Effect:
    """Register (in :data:`EFFECTS`) and return the effect of a user's law."""
    if token not in CUSTOM_SLOTS:
        raise KeyError(f"{token!r} takes no custom law; valid: {', '.join(CUSTOM_SLOTS)}")
    # the law's parameters that are the model's own get the model's symbols (and their
    # assumptions), so the group rewrite finds them
    canon = {s: SYMBOLS[s.name] for s in law.expr.free_symbols if s.name in PARAMS}
    expr = law.expr.xreplace(canon)

    def viscosity(rdot: sp.Expr) -> sp.Expr:
        return expr.subs(law.variable, sp.Abs(rdot) / h)

    eff = Effect(name, lambda: energies.fluid_dissipation(viscosity), "dissipated", True,
                 tuple(dict.fromkeys(_FILM_PARAMS + law.parameters)), (), ("scales",),
                 f"Couette drag of a film with mu = {law.text.strip()}", token=token,
                 variant=CUSTOM_SLOTS[token].variant, viscosity=viscosity)
    EFFECTS[name] = eff
    from .moment import moment_term

    used = moment_term(name).free_symbols
    eff = replace(eff, groups=tuple(g for g, grp in GROUPS.items() if grp.symbol in used))
    EFFECTS[name] = eff
    return eff


def law_expression(law: CustomLaw) -> sp.Expr:
    """The law in the model's symbols (μ as a function of the shear-rate symbol)."""
    canon = {s: SYMBOLS[s.name] for s in law.expr.free_symbols if s.name in PARAMS}
    return law.expr.xreplace(canon)


__all__ = ["CustomSlot", "CUSTOM_SLOTS", "custom_effect", "law_expression"]
