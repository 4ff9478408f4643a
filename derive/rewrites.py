"""Stability and cost rewrites applied to derived expressions before printing.

Small composable rules in the style of ``sympy.codegen.rewriting``: each is a
``ReplaceOptim`` (a query and a replacement) and ``optimize`` applies them in order.
They change the floating-point form, never the mathematics; tests evaluate the rewritten
forms against the unrewritten ones in high precision.
"""
from __future__ import annotations

from functools import lru_cache

import sympy as sp
from sympy.codegen.cfunctions import hypot
from sympy.codegen.rewriting import ReplaceOptim, optimize

from scalebeam_sym.symbols import eta, psi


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

#: (a² + b²)^(k/2) → hypot(a, b)^k: no overflow of the squares (a rate law's arguments up
#: to 1e300) and no underflow for tiny sliding distances.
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
    """Expand sin/cos of (3ψ/2 − asin(·)) so no asin is fed back into a trig call.

    Only sin and cos are expanded: ``expand_trig`` of the whole expression would also
    expand hyperbolic functions of sums, which for a nested law (tanh(tanh(tanh(x + y))))
    grows without bound."""
    angles = lambda e: isinstance(e, (sp.sin, sp.cos)) and e.args[0].is_Add  # noqa: E731
    return triple_angle(expr.replace(angles, lambda e: sp.expand_trig(e, deep=False)))


def pythagorean_square(norm: sp.Expr) -> sp.Expr:
    """A² + B² of ``norm`` = sqrt(A² + B²), expanded with sin²u + cos²u = 1 applied."""
    a, b = _two_squares(norm.base)
    q = sp.expand(a**2 + b**2)
    for s in sorted(q.atoms(sp.sin), key=sp.default_sort_key):
        q = sp.expand(q.subs(s**2, 1 - sp.cos(s.args[0]) ** 2))
    return q


def hypot_gradient(norm: sp.Expr, var: sp.Symbol = psi,
                   switch: sp.Basic | None = None) -> dict[sp.Expr, sp.Expr]:
    """Stable first and second ``var``-derivatives of a norm r = sqrt(A² + B²).

    The differentiated norm has numerator A A' + B B'.  For r̄ = |OE|/l both products are
    O(η) while their sum is O(1): the cos φ sin φ parts cancel exactly, so the plain form
    loses ~log10(η) digits (measured error/(eps·(|r'| + Σ|x ∂r'/∂x|)): 10 at η = 50, 2000 at
    η = 1e4).  Differentiating the square with sin² + cos² = 1 already applied, q = r², gives
    the same values without that cancellation: r' = q'/(2r), r'' = (q''/2 − r'²)/r.  With
    ``switch`` the plain form is kept where it holds (a Piecewise); the keys of the returned
    mapping are the exact trees sp.diff produces for the plain derivatives.
    """
    q = pythagorean_square(norm)
    # Scale by a symbol k of the square's denominators (η for r̄): k q and k r hold no
    # k² divisor, which the NumPy printer would render as a/k*k (x**2 is printed as x*x
    # without parentheses), and they cannot overflow sooner than the plain form.
    k = _lone_square_divisor(q)
    kq = sp.expand(k * q)
    a, b = _two_squares(norm.base)
    k_norm = sp.sqrt(sp.expand(k * a) ** 2 + sp.expand(k * b) ** 2)  # = k r, k > 0
    d1 = sp.diff(kq, var) / (2 * k_norm)
    d2 = (sp.diff(kq, var, 2) / 2 - k * d1**2) / k_norm
    plain1, plain2 = sp.diff(norm, var), sp.diff(norm, var, 2)
    if switch is None:
        return {plain1: d1, plain2: d2}
    # The squared form loses digits where r is small (q' = 2 r r' is formed from O(1)
    # terms), the plain form where r is not: keep each where it is accurate.
    return {plain1: sp.Piecewise((plain1, switch), (d1, True)),
            plain2: sp.Piecewise((plain2, switch), (d2, True))}


def _lone_square_divisor(q: sp.Expr) -> sp.Expr:
    dens = [t.as_numer_denom()[1] for t in sp.Add.make_args(q)]
    syms = sorted({b for den in dens for b, e in (f.as_base_exp() for f in sp.Mul.make_args(den))
                   if b.is_Symbol and e == 2}, key=sp.default_sort_key)
    return syms[0] if syms else sp.Integer(1)


@lru_cache(maxsize=None)
def _model_gradients() -> dict[sp.Expr, sp.Expr]:
    from scalebeam_sym.model import kinematics as kin

    # r̄ ≥ 1 − 1/η: below η = 2 the plain form is the accurate one (measured ≤ 1.3 ulp·(1 +
    # cond) for both forms at η = 1.5…2; the squared form reaches 1e6 at η = 1 + 1e-8).
    return hypot_gradient(kin.rbar, switch=sp.StrictLessThan(eta, 2))


def stable_gradients(expr: sp.Expr) -> sp.Expr:
    """Put in the stable derivatives of r̄ (see hypot_gradient) for the plain ones.

    Apply it to the kinematic closed forms *before* they are substituted into M̄: once
    squared, (N/√S)² auto-expands to N²/S and the plain tree is no longer there to find.
    """
    return expr.xreplace(_model_gradients())


RULES = [one_minus_square, pow_hypot]


def stabilize(expr: sp.Expr) -> sp.Expr:
    """Apply angle expansion, then the stability rules (spec.py applies stable_gradients)."""
    return optimize(expand_angles(expr), RULES)
