"""What the toolkit finds in a law written in a scene, at the scene's values.

The view a rheologist checks a law by before trusting a run with it: the law as parsed,
its stress τ = μ·γ̇ as the film uses it, whether it enters the drag through μ (finite at
rest) or through τ (μ infinite or 0/0 at rest), the limits of μ and τ at γ̇ → 0+, the
rates below which a series branch replaces a form that would lose digits, and the rates
where a denominator or a logarithm's argument vanishes.  Every SymPy step is bounded in
time (law_forms.TIME_LIMIT); a step that does not finish is reported as not known.
Units: rates in 1/s, μ in Pa s, τ in Pa.

>>> e = explain("mu_p + tau_y*(1 - exp(-M_fl*gamma_dot))/gamma_dot",
...             {"mu_p": 0.125, "tau_y": 2.0, "M_fl": 100.0})
>>> e["enters_through"], e["viscosity_at_rest"]["value"], e["stress_at_rest"]["value"]
('stress', 200.125, 0.0)
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import sympy as sp

from .custom_law import parse_viscosity
from .law_forms import bounded, finite_form, is_regular_at_rest, rest_limit, singular_points, stress

#: the range of rates (log10, 1/s) a series branch's switch is looked for in
_SWITCH_SEARCH = (-300.0, 6.0)


#: a value that is not real at the scene's values (a root of a negative base)
_COMPLEX = object()


def _value(expr: sp.Expr | None, subs: Mapping[sp.Symbol, float]):
    """The number of ``expr`` at the scene's values (inf where it is infinite; None where
    it is not known; _COMPLEX where it is not real)."""
    if expr is None:
        return None
    if expr.xreplace(subs) in (sp.oo, sp.zoo):
        return math.inf
    v = bounded(lambda: complex(sp.N(expr.xreplace(subs), 17)))
    if v is None:
        return None
    if abs(v.imag) > 1e-12 * max(1.0, abs(v.real)):
        return _COMPLEX
    return float(v.real)


def _limit(expr: sp.Expr, var: sp.Symbol, subs) -> dict[str, Any]:
    """The limit at rest: its value found at the scene's values (exact binary
    rationals), and its expression in the law's symbols where SymPy finds one that has
    that value (a symbolic limit may take a power's exponent as positive where the
    constants make it negative: Herschel–Bulkley–Papanastasiou with n < 1)."""
    exact = {k: sp.Rational(v) for k, v in subs.items()}
    at = rest_limit(expr.xreplace(exact), var)
    value = None if at is None else _value(at, {})
    if value is None or value is _COMPLEX:
        value = None
    lim = rest_limit(expr, var)
    lv = None if lim is None else _value(lim, subs)
    same = isinstance(lv, float) and value is not None and (
        lv == value or abs(lv - value) <= 1e-12 * max(1.0, abs(value)))
    text = ("oo" if lim in (sp.oo, sp.zoo) else sp.sstr(lim)) if same else None
    return {"expression": text, "value": value}


def _switch_rate(condition: sp.Basic, var: sp.Symbol, subs) -> float | None:
    """The rate below which ``condition`` (the series branch's) holds: bisection on the
    log of the rate, the condition being true at small rates."""
    try:
        f = sp.lambdify(var, (condition.lhs - condition.rhs).xreplace(subs), "mpmath")
    except (TypeError, ValueError, AttributeError):
        return None
    import mpmath

    def holds(log_rate: float) -> bool:
        x = f(mpmath.mpf(10) ** log_rate)
        return bool(x <= 0) if condition.rel_op == "<=" else bool(x >= 0)

    lo, hi = _SWITCH_SEARCH
    if not holds(lo):
        return None
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if holds(mid) else (lo, mid)
    return float(10.0 ** lo)


def explain(text: str, values: Mapping[str, float],
            key: str = "fluid.viscosity") -> dict[str, Any]:
    """What the toolkit finds in the viscosity law ``text`` (in ``gamma_dot``, 1/s) with
    the constants ``values``: a dict of ``law``, ``viscosity`` and ``stress`` (as parsed
    and as the film uses them), ``enters_through`` ("viscosity" or "stress"),
    ``viscosity_at_rest`` and ``stress_at_rest`` (expression and value of the limit at
    γ̇ → 0+; "oo" for infinite, None where not known), ``series_branches`` (the form
    each replaces and the rate in 1/s below which it does), ``singular_rates`` (where a
    denominator or a logarithm's argument vanishes: expression and value) and
    ``constants``.  Raises CustomLawError (an InputError) for a law that does not parse."""
    law = parse_viscosity(text, values, key=key)
    g = law.variable
    subs = {law.symbol(k): float(values[k]) for k in law.parameters}
    tau = stress(law.expr, g)
    through = "viscosity" if is_regular_at_rest(law.expr, g) else "stress"
    branches = []
    for of, form in (("viscosity", law.expr), ("stress", tau)):
        for cond in finite_form(form, g).switches:
            branches.append({"of": of, "below_rate": _switch_rate(cond, g, subs)})
    rates = []
    for p in dict.fromkeys(singular_points(law.expr, g) + singular_points(tau, g)):
        v = _value(p, subs)
        if v is not _COMPLEX:  # no real rate at these values
            rates.append({"expression": sp.sstr(p), "value": v})
    return {"law": text.strip(), "viscosity": sp.sstr(law.expr), "stress": sp.sstr(tau),
            "enters_through": through, "viscosity_at_rest": _limit(law.expr, g, subs),
            "stress_at_rest": _limit(tau, g, subs), "series_branches": branches,
            "singular_rates": rates,
            "constants": {k: float(values[k]) for k in law.parameters}}


def explanation_text(e: Mapping[str, Any]) -> list[str]:
    """The explanation as lines for a terminal."""
    def num(d):
        v = d["value"]
        return "not known" if v is None else ("inf" if v == math.inf else f"{v:.6g}")

    def lim(d):
        return (f"{d['expression']} = " if d["expression"] not in (None, "oo") else "") + num(d)

    out = [f"law:            mu = {e['law']}  (Pa s, gamma_dot in 1/s)",
           f"stress:         tau = mu*gamma_dot = {e['stress']}  (Pa)",
           f"enters through: the {e['enters_through']}"
           + (" (finite at rest)" if e["enters_through"] == "viscosity" else
              " (its symbols do not show mu finite at rest; the drag is a_c sign(v) "
              "tau(|v|/h))"),
           f"at rest:        mu -> {lim(e['viscosity_at_rest'])} Pa s, tau -> "
           f"{lim(e['stress_at_rest'])} Pa"]
    for b in e["series_branches"]:
        r = b["below_rate"]
        out.append(f"series branch:  the {b['of']} below gamma_dot = "
                   f"{'not known' if r is None else f'{r:.3g}'} 1/s (six terms, exact to "
                   "2^-53 there)")
    for s in e["singular_rates"]:
        v = s["value"]
        out.append(f"singular at:    gamma_dot = {s['expression']} = "
                   f"{'not known' if v is None else f'{v:.6g}'} 1/s")
    if e["constants"]:
        out.append("constants:      " + ", ".join(f"{k} = {v:g}"
                                                  for k, v in e["constants"].items()))
    return out


__all__ = ["explain", "explanation_text"]
