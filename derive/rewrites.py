"""Stability and cost rewrites applied to derived expressions before printing.

Small composable rules in the style of ``sympy.codegen.rewriting``: each is a
``ReplaceOptim`` (a query and a replacement) and ``optimize`` applies them in order.
They change the floating-point form, never the mathematics; tests evaluate the rewritten
forms against the unrewritten ones in high precision.
"""
from __future__ import annotations

import sympy as sp
from sympy.codegen.cfunctions import hypot
from sympy.codegen.rewriting import ReplaceOptim, optimize

from scalebeam_sym.symbols import psi


def _square_root(term: sp.Expr) -> sp.Expr | None:
    """x if ``term`` is literally x² (a product of even powers), else None."""
    factors = sp.Mul.make_args(term)
    roots = []
    for f in factors:
        base, exp = f.as_base_exp()
        if not (exp.is_Integer and exp % 2 == 0):
            return None
        roots.append(base ** (exp // 2))
    return sp.Mul(*roots)


def _two_squares(add: sp.Expr) -> tuple[sp.Expr, sp.Expr] | None:
    if not (add.is_Add and len(add.args) == 2):
        return None
    roots = []
    for t in add.args:
        if t == 1:
            roots.append(sp.Integer(1))
            continue
        r = _square_root(t)
        if r is None:
            return None
        roots.append(r)
    return roots[0], roots[1]


def _one_minus_square(add: sp.Expr) -> tuple[sp.Expr] | None:
    if not (add.is_Add and len(add.args) == 2 and sp.Integer(1) in add.args):
        return None
    other = add.args[0] if add.args[1] == 1 else add.args[1]
    coeff, rest = other.as_coeff_Mul()
    if coeff != -1:
        return None
    x = _square_root(rest)
    return None if x is None else (x,)


#: 1 − x² → (1 − x)(1 + x): no cancellation in forming 1 − x² when x → 1 (locking).
one_minus_square = ReplaceOptim(
    lambda e: e.is_Add and _one_minus_square(e) is not None,
    lambda e: (1 - _one_minus_square(e)[0]) * (1 + _one_minus_square(e)[0]),
)

#: (a² + b²)^(k/2) → hypot(a, b)^k: no overflow of the squares (Carreau arguments up to
#: 1e300) and no underflow for tiny sliding distances.
pow_hypot = ReplaceOptim(
    lambda e: e.is_Pow and not e.exp.is_Integer and _two_squares(e.base) is not None,
    lambda e: hypot(*_two_squares(e.base)) ** (2 * e.exp),
)


def triple_angle(expr: sp.Expr) -> sp.Expr:
    """sin/cos of 3ψ/2 in terms of sin/cos(ψ/2), so one sincos serves every angle."""
    u = psi / 2
    c, s = sp.cos(u), sp.sin(u)
    return expr.subs({sp.sin(3 * u): s * (3 - 4 * s**2), sp.cos(3 * u): c * (4 * c**2 - 3)})


def expand_angles(expr: sp.Expr) -> sp.Expr:
    """Expand sin/cos of (3ψ/2 − asin(·)) so no asin is fed back into a trig call."""
    return triple_angle(sp.expand_trig(expr))


RULES = [one_minus_square, pow_hypot]


def stabilize(expr: sp.Expr) -> sp.Expr:
    """Apply angle expansion, then the stability rules."""
    return optimize(expand_angles(expr), RULES)
