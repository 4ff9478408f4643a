"""The forms of a scene's law that derive emits: its stress, its limits at rest, its poles.

A film's drag and power depend on the stress τ(γ̇) = μ(γ̇)·γ̇, not on μ alone: a power law
K γ̇^(n−1) with n < 1, Sisko, Herschel–Bulkley and the Papanastasiou-regularized plastics
have μ → ∞ (or 0/0) at rest while τ → 0 or τ → τ_y.  This module gives, for a law μ in
the rate ``var`` (the film's shear rate in 1/s):

- :func:`stress`: τ = μ·γ̇ with the rate multiplied into each term of μ (so γ̇·τ_y/γ̇
  cancels exactly and γ̇·γ̇^(n−1) is γ̇^n), in cancellation-free functions;
- :func:`finite_form`: an expression with every removable singularity at γ̇ = 0 replaced,
  term by term, by a series branch below a switch point chosen for double precision
  (the first omitted term of the series below 2^-53 of its leading term), where SymPy
  finds the limit within a time bound;
- :func:`singular_points`: the rates where a denominator or a logarithm's argument of an
  expression vanishes, as expressions of the law's parameters, which a check then
  samples exactly (a pole narrower than a grid's spacing is not missed);
- :func:`rest_limit`: the limit at γ̇ → 0+.

Every SymPy step that can take long (limits, series, solving) runs under
:data:`TIME_LIMIT`; one that does not finish is treated as "not known" (the form keeps
its plain term, a point is not a candidate), never waited for.  Units: the rate in 1/s,
μ in Pa s, τ in Pa.

>>> import sympy as sp
>>> g = sp.Symbol("gamma_dot", nonnegative=True)
>>> tau_y, M = sp.symbols("tau_y M", positive=True)
>>> stress(tau_y*(1 - sp.exp(-M*g))/g, g)
-tau_y*expm1(-M*gamma_dot)
>>> rest_limit(tau_y*(1 - sp.exp(-M*g))/g, g)
M*tau_y
>>> singular_points(1/sp.Abs(g - 10), g)
(10,)
"""
from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import sympy as sp
from sympy.codegen.cfunctions import expm1, log1p
from sympy.codegen.rewriting import expm1_opt, log1p_opt, optimize

#: seconds for one SymPy step (a limit, a series, a solve) on a law's expression
TIME_LIMIT = 10.0
#: double precision's unit roundoff: a series branch is used where its first omitted
#: term is below this fraction of its leading term
UNIT_ROUNDOFF = sp.Rational(1, 2**53)
#: terms of a series branch (its error at the switch is one unit roundoff, so the full
#: form needs to be accurate only from there on)
SERIES_TERMS = 6

T = TypeVar("T")


def bounded(fn: Callable[[], T], seconds: float = TIME_LIMIT) -> T | None:
    """fn() if it returns within ``seconds``, else None (also when it raises).

    The step runs in a daemon thread; one that does not finish is abandoned (a law is
    bounded in size by the parser, so such a step ends on its own)."""
    out: list = []

    def target():
        try:
            out.append(fn())
        except Exception:  # noqa: BLE001 - SymPy may raise anything on a hard limit
            pass

    worker = threading.Thread(target=target, daemon=True)
    worker.start()
    worker.join(seconds)
    return out[0] if out else None


def _exp_times_expm1(mul: sp.Expr) -> sp.Expr:
    """exp(−x)·expm1(x) → −expm1(−x): the same number, without inf·0 once x > 709."""
    factors = list(sp.Mul.make_args(mul))
    for i, f in enumerate(factors):
        if isinstance(f, sp.exp):
            for j, g in enumerate(factors):
                if isinstance(g, expm1) and sp.expand(g.args[0] + f.args[0]) == 0:
                    rest = [h for k, h in enumerate(factors) if k not in (i, j)]
                    return -sp.Mul(*rest) * expm1(f.args[0])
    return mul


def cancellation_free(expr: sp.Expr) -> sp.Expr:
    """1 − exp(x) → −expm1(x) and log(1 + x) → log1p(x) (the same mathematics)."""
    out = optimize(expr, [expm1_opt, log1p_opt])
    return out.replace(lambda e: e.is_Mul, _exp_times_expm1)


def _terms(expr: sp.Expr) -> tuple[sp.Expr, ...]:
    return sp.Add.make_args(expr)


def is_regular_at_rest(expr: sp.Expr, var: sp.Symbol) -> bool:
    """Whether ``expr`` at ``var`` = 0, substituted plainly, is a finite expression (no
    0^(a) of unknown sign, no 1/0, no log 0): what a generated function computes there."""
    value = expr.subs(var, 0)
    if value.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        return False
    return not any(p.base == 0 for p in value.atoms(sp.Pow))


def stress(mu: sp.Expr, var: sp.Symbol) -> sp.Expr:
    """τ = μ·γ̇, the rate multiplied into each term of μ (γ̇·γ̇^(n−1) = γ̇^n and
    γ̇·a/γ̇ = a), cancellation-free."""
    terms = [sp.powsimp(t * var, combine="exp") for t in _terms(sp.expand(
        mu, deep=False, mul=True, power_base=False, power_exp=False, multinomial=False,
        log=False))]
    return cancellation_free(sp.Add(*terms))


def rest_limit(expr: sp.Expr, var: sp.Symbol) -> sp.Expr | None:
    """lim_{var → 0+} expr, or None when SymPy does not find it within the time limit."""
    if is_regular_at_rest(expr, var):
        return expr.subs(var, 0)
    out = bounded(lambda: sp.limit(expr, var, 0, "+"))
    if out is None or out.has(sp.Limit, sp.nan, sp.zoo):
        return None
    return out


def _finite(value: sp.Expr | None) -> bool:
    return value is not None and not value.has(sp.oo, -sp.oo, sp.zoo, sp.nan, sp.Limit)


@dataclass(frozen=True)
class FiniteForm:
    """An expression finite at rest where its limit is, and the switch conditions of its
    series branches (True where the series is used)."""

    expr: sp.Expr
    switches: tuple[sp.Basic, ...]


def _series_branch(term: sp.Expr, var: sp.Symbol) -> tuple[sp.Expr, sp.Basic] | None:
    """(series of ``SERIES_TERMS`` terms, condition where it is accurate to a unit
    roundoff) of a term with a finite limit at rest, or None."""
    def expand(n: int) -> sp.Expr:
        return sp.series(term, var, 0, n).removeO()

    series = bounded(lambda: expand(SERIES_TERMS))
    if series is None or not is_regular_at_rest(series, var):
        return None
    omitted = None
    for extra in range(1, 5):
        longer = bounded(lambda: expand(SERIES_TERMS + extra))
        if longer is None:
            return None
        omitted = sp.expand(longer - series)
        if omitted != 0:
            break
    if not omitted:
        return None
    lead = bounded(lambda: series.as_leading_term(var))
    if lead is None or lead == 0:
        return None
    condition = sp.Le(sp.Abs(omitted), UNIT_ROUNDOFF * sp.Abs(lead))
    return series, condition


def finite_form(expr: sp.Expr, var: sp.Symbol) -> FiniteForm:
    """``expr`` with each term that is 0/0 at rest but has a finite limit there written
    as ``where(series accurate, series, term)``; other terms as they are (a term whose
    limit is infinite stays, and gives inf or NaN at rest)."""
    out, switches = [], []
    for term in _terms(cancellation_free(expr)):
        if is_regular_at_rest(term, var) or not _finite(rest_limit(term, var)):
            out.append(term)
            continue
        branch = _series_branch(term, var)
        if branch is None:
            out.append(term)
            continue
        series, condition = branch
        out.append(sp.Piecewise((series, condition), (term, True)))
        switches.append(condition)
    return FiniteForm(sp.Add(*out), tuple(switches))


def _vanishing(expr: sp.Expr, var: sp.Symbol) -> list[sp.Expr]:
    """Subexpressions in ``var`` whose zeros make ``expr`` infinite: bases of negative
    powers and the arguments of logarithms (log1p(x): 1 + x)."""
    out = []
    for node in sp.preorder_traversal(expr):
        if isinstance(node, sp.Pow) and node.exp.is_negative and node.base.has(var):
            out.append(node.base)
        elif isinstance(node, sp.log) and node.args[0].has(var):
            out.append(node.args[0])
        elif isinstance(node, log1p) and node.args[0].has(var):
            out.append(1 + node.args[0])
    return out


def singular_points(expr: sp.Expr, var: sp.Symbol) -> tuple[sp.Expr, ...]:
    """Rates > 0 where a denominator or a logarithm's argument of ``expr`` vanishes, as
    expressions of its parameters (those SymPy solves for within the time limit; the
    rest are left to sampling).  Rate 0 is the rest limit's and is left out."""
    points: list[sp.Expr] = []
    for g in _vanishing(expr, var):
        roots = bounded(lambda: sp.solve(g, var))
        for r in roots or ():
            if r.has(sp.I) or r.has(var) or r == 0 or r.is_negative:
                continue
            if r not in points:
                points.append(r)
    return tuple(sorted(points, key=sp.default_sort_key))


__all__ = ["stress", "finite_form", "FiniteForm", "rest_limit", "singular_points",
           "is_regular_at_rest", "cancellation_free", "bounded", "TIME_LIMIT",
           "UNIT_ROUNDOFF", "SERIES_TERMS"]
