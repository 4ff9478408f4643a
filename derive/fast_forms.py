"""Cost and range rewrites applied by the backends before the stability rules.

``carreau_hypot``: (1 + t)^e → hypot(1, √t)^(2e) wherever t is provably the square of a
real expression (a product of even powers, of non-negative sums of squares to any power,
and of positive numbers, possibly inside a Piecewise whose every branch is such).  In the
Carreau factor t = (τ_c ψ̇ r̄')², whose square overflows from Λṙ/h ≈ 1e154 on: the
rewritten form stays finite up to the top of the double range (and exactly 1 where
τ_c ψ̇ r̄' = 0, where the squared form gave 0·inf = NaN for τ_c ≳ 1e155).  √t is formed
symbolically from the factors, so no square root is evaluated at run time; the
sums of squares to half-integer powers become hypot through rewrites.pow_hypot, which CSE
then shares with r̄' itself.
"""
from __future__ import annotations

import sympy as sp
from sympy.codegen.cfunctions import hypot
from sympy.codegen.rewriting import ReplaceOptim, optimize


def _is_square_sum(b: sp.Expr) -> bool:
    # a sum whose every term is literally a square (or a positive number): b ≥ 0
    return b.is_Add and all(square_root(t) is not None for t in b.args)


def square_root(t: sp.Expr) -> sp.Expr | None:
    """r with r² = t for real r if ``t`` is literally a square, else None."""
    if t.is_Number:
        return sp.sqrt(t) if t.is_positive else None
    if t.is_Mul:
        roots = [square_root(f) for f in t.args]
        return None if any(r is None for r in roots) else sp.Mul(*roots)
    if t.is_Pow:
        base, exp = t.args
        if exp.is_Integer and exp % 2 == 0:
            return base ** (exp // 2)
        if exp.is_Rational and _is_square_sum(base):
            return base ** (exp / 2)
        return None
    if isinstance(t, sp.Piecewise):
        branches = [(square_root(e), c) for e, c in t.args]
        if any(r is None for r, _ in branches):
            return None
        return sp.Piecewise(*branches)
    return None


def _one_plus_square(e: sp.Expr) -> sp.Expr | None:
    if not (e.is_Pow and not e.exp.is_Integer and e.base.is_Add and len(e.base.args) == 2):
        return None
    a, b = e.base.args
    if a == 1:
        return square_root(b)
    if b == 1:
        return square_root(a)
    return None


#: (1 + t)^e → hypot(1, √t)^(2e) for t a literal square (the Carreau factor)
carreau_hypot = ReplaceOptim(
    lambda e: _one_plus_square(e) is not None,
    lambda e: hypot(sp.Integer(1), _one_plus_square(e)) ** (2 * e.exp),
)


class Engaged(sp.Function):
    """Engaged(a, x) = x where a ≥ 0, else exactly 0 (H(a)·x with H(0) = 1, as a select).

    The product H(θ − θ0)·x is 0·inf = NaN where a disengaged term overflows (a Carreau
    term with m > 1 at huge τ_c ψ̇ r̄'); the select returns the 0 the mathematics says.
    """

    nargs = 2


def _engaged(e: sp.Expr) -> sp.Expr | None:
    if not e.is_Mul:
        return None
    hs = [f for f in e.args if isinstance(f, sp.Heaviside)
          and len(f.args) == 2 and f.args[1] == 1]
    if len(hs) != 1:
        return None
    rest = sp.Mul(*[f for f in e.args if f is not hs[0]])
    return Engaged(hs[0].args[0], rest)


#: H(a)·x → Engaged(a, x): disengaged terms are 0 even where x is not finite
engaged_select = ReplaceOptim(lambda e: _engaged(e) is not None, _engaged)

RULES = [carreau_hypot, engaged_select]


def fast_forms(expr: sp.Expr) -> sp.Expr:
    """Apply the range and cost rules of this module (before rewrites.stabilize)."""
    return optimize(expr, RULES)
