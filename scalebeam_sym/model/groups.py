"""Dimensionless groups (and time scales) through which M̄ depends on dimensional inputs.

Each group is defined here once from the dimensional parameters; moment.py rewrites the
derived M̄ in terms of them and tests prove that nothing dimensional is left over.

Units: each :class:`Group` states its own (``unit``): K_s and μ∞/μ0 are dimensionless,
τ_f and τ_c are times in s.  :func:`group_values` takes the dimensional inputs in SI.

>>> import scalebeam_sym as sb
>>> [(name, sb.GROUPS[name].unit) for name in ("K_s", "tau_f", "tau_c", "mu_ratio")]
[('K_s', '1'), ('tau_f', 's'), ('tau_c', 's'), ('mu_ratio', '1')]
>>> v = sb.groups.group_values(mu0=1.0, E_B=3.4e5, alpha_L=0.01, delta_L=2e-4, eta=5.0,
...                            d=0.005, H=0.005)   # Pa s, Pa, 1, 1, 1, m, m
>>> round(v["tau_f"], 6)   # s
0.220588
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..symbols import C_B, D, E_B, H, L, Lambda, alpha_L, d, delta_L, eta, l, mu0, mu_inf, n


@dataclass(frozen=True)
class Group:
    symbol: sp.Symbol
    definition: sp.Expr
    meaning: str
    unit: str
    #: the dimensional parameter the group replaces when M̄ is rewritten in groups
    solves_for: sp.Symbol


K_s = sp.Symbol("K_s", positive=True)
tau_f = sp.Symbol("tau_f", positive=True)
tau_c = sp.Symbol("tau_c", nonnegative=True)
mu_ratio = sp.Symbol("mu_ratio", nonnegative=True)

GROUPS: dict[str, Group] = {
    "K_s": Group(K_s, 12 * C_B * (L / D) ** n * (D / H) ** 2 * (d / H),
                 "scale-spring prefactor K_θ d/(E_B I_B)", "1", C_B),
    "tau_f": Group(tau_f, 12 * mu0 / E_B * (alpha_L / delta_L) * (l / H) ** 3,
                   "fluid time scale (fluid prefactor per unit curvature rate)", "s", mu0),
    "tau_c": Group(tau_c, Lambda * l / (delta_L * d),
                   "Carreau time scale: Λ ṙ/h = τ_c ψ̇ r̄'", "s", Lambda),
    "mu_ratio": Group(mu_ratio, mu_inf / mu0, "viscosity ratio μ∞/μ0", "1", mu_inf),
}


def group_values(**values: float) -> dict[str, float]:
    """Numerical group values from dimensional inputs given by parameter name (l = η d)."""
    from ..symbols import SYMBOLS

    vals = dict(values)
    if "l" not in vals and "eta" in vals and "d" in vals:
        vals["l"] = vals["eta"] * vals["d"]
    subs = {SYMBOLS[k]: v for k, v in vals.items() if k in SYMBOLS}
    out = {}
    for name, g in GROUPS.items():
        if g.definition.free_symbols <= set(subs):
            out[name] = float(g.definition.subs(subs))
    return out


def to_groups(expr: sp.Expr) -> sp.Expr:
    """Rewrite a dimensional expression in the groups (each replaces its ``solves_for``)."""
    subs, needs = {}, {}
    for g in GROUPS.values():
        definition = g.definition.subs(l, eta * d)
        sol = sp.solve(sp.Eq(g.symbol, definition), g.solves_for, dict=True)
        subs[g.solves_for] = sol[0][g.solves_for]
        needs[g.solves_for] = definition.free_symbols
    out = expr

    def applies(s: sp.Symbol) -> bool:
        # a group stands for its parameters together: in an expression without one of
        # them (a scene's law with τ_y but its own regularization time, where the group
        # is τ_y m_p/μ0) the replacement would bring in a parameter the expression does
        # not have, and a group the scene cannot compute; the parameter stays as it is
        return needs[s] <= out.free_symbols

    # A group defined through another group's parameter (μ∞/μ0 through μ0) brings that
    # parameter back in when it is replaced: replace it first, before the parameters it
    # brings, then the rest at once (SymPy orders a dict's replacements by name, not by
    # what each brings in, and a group τ_y m_p/μ0 would leave μ0 and m_p behind).
    while True:
        brought = set().union(*(r.free_symbols for r in subs.values()))
        first = [s for s, r in subs.items() if r.free_symbols & set(subs) and s not in brought
                 and applies(s)]
        if not first:
            break
        for s in first:
            out = out.subs(s, subs.pop(s))
    out = out.subs({s: r for s, r in subs.items() if applies(s)})
    # expand_power_base + powsimp cancel the dimensional factors without a global
    # simplify (which is slow and unstable on the Carreau term).
    out = sp.powsimp(sp.expand_power_base(out, force=True), force=True)
    return sp.factor_terms(out)


__all__ = ["GROUPS", "Group", "K_s", "tau_f", "tau_c", "mu_ratio", "group_values", "to_groups",
           "eta"]
