"""Cost and range rewrites applied by the backends around the stability rules.

``square_hypot``: (1 + t)^e → hypot(1, √t)^(2e) wherever t is provably the square of a
real expression (a product of even powers, of non-negative sums of squares to any power,
and of positive numbers, possibly inside a Piecewise whose every branch is such).  In a
rate law's factor with t = (τ_c ψ̇ r̄')², whose square overflows from Λṙ/h ≈ 1e154 on: the
rewritten form stays finite up to the top of the double range (and exactly 1 where
τ_c ψ̇ r̄' = 0, where the squared form gave 0·inf = NaN for τ_c ≳ 1e155).  √t is formed
symbolically from the factors, so no square root is evaluated at run time; the
sums of squares to half-integer powers become hypot through rewrites.pow_hypot, which CSE
then shares with r̄' itself.

``fast_calls`` (after the stability rules): the calls left after stabilization that have
a short vectorizable form where the model puts their arguments — sin/cos(ψ/2), the
kinematic hypot, a rate law's power hypot(1, z)^k — become FastCall functions, which the C backend
evaluates branch-free in vectorized loops with a libm repair pass outside that range.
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


#: (1 + t)^e → hypot(1, √t)^(2e) for t a literal square (a rate law's factor)
square_hypot = ReplaceOptim(
    lambda e: _one_plus_square(e) is not None,
    lambda e: hypot(sp.Integer(1), _one_plus_square(e)) ** (2 * e.exp),
)


class Engaged(sp.Function):
    """Engaged(a, x) = x where a ≥ 0, else exactly 0 (H(a)·x with H(0) = 1, as a select).

    The product H(θ − θ0)·x is 0·inf = NaN where a disengaged term overflows (a rate law
    with m > 1 at huge τ_c ψ̇ r̄'); the select returns the 0 the mathematics says.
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

RULES = [square_hypot, engaged_select]


def fast_forms(expr: sp.Expr) -> sp.Expr:
    """Apply the range and cost rules of this module (before rewrites.stabilize)."""
    return optimize(expr, RULES)


# ---------------------------------------------------------------- vectorizable calls
# After stabilization the remaining libm calls are scalar in C (no libmvec without
# -ffast-math) while NumPy's are SIMD.  The functions below mark calls that have a short
# branch-free form on the range the model puts them in, with the exact libm call kept as
# a fallback outside it; the C backend evaluates the short form in a vectorized loop and
# repairs the (rare) out-of-range elements in a scalar pass.  NumPy calls numpy's function
# or, for Norm2 and Pow1p2, a helper of the same two-pass shape (see backends._NUMPY_HELPERS).


class FastCall(sp.Function):
    """A libm call with a vectorizable form on part of its domain (see printers.C_HELPERS).

    ``c_fast``: the inline helper holding the short form; ``c_out``: the inline predicate,
    true where the short form does not hold (NaN, ±inf and out-of-range arguments
    included); ``c_exact``: the libm function used there; ``c_scalar``: the helper that
    selects between the two for one element.
    """

    c_fast = c_out = c_exact = c_scalar = numpy_name = ""


class SinHalf(FastCall):
    """sin(x) for x = ψ/2, |x| < 0.62 on the valid domain |ψ| < ψ_lock < 1.23."""

    nargs = 1
    c_fast, c_out, c_exact, c_scalar, numpy_name = (
        "sb_sin_poly", "sb_trig_out", "sin", "sb_sin", "numpy.sin")


class CosHalf(FastCall):
    """cos(x) for x = ψ/2 (see SinHalf)."""

    nargs = 1
    c_fast, c_out, c_exact, c_scalar, numpy_name = (
        "sb_cos_poly", "sb_trig_out", "cos", "sb_cos", "numpy.cos")


class Norm2(FastCall):
    """hypot(a, b) of the kinematic coordinates (O(1), or O(η) when scaled by η): √(a²+b²)
    while the sum of squares is a normal number, hypot where it over- or underflows."""

    nargs = 2
    c_fast, c_out, c_exact, c_scalar, numpy_name = (
        "sb_norm2_fast", "sb_norm2_out", "hypot", "sb_norm2", "_norm2")


class Pow1p2(FastCall):
    """hypot(1, z)^k = (1 + z²)^(k/2), a rate law's factor (z = τ_c ψ̇ r̄', k = m − 1)."""

    nargs = 2
    c_fast, c_out, c_exact, c_scalar, numpy_name = (
        "sb_pow_1p2_fast", "sb_pow_1p2_out", "sb_pow_1p2", "sb_pow_1p2_sel", "_pow_1p2")


def _hypot_pow(e: sp.Expr) -> sp.Expr | None:
    if (e.is_Pow and isinstance(e.base, hypot) and e.base.args[0] == 1
            and not e.exp.is_Integer):
        return Pow1p2(e.base.args[1], e.exp)
    return None


def _half_psi_trig(e: sp.Expr) -> sp.Expr | None:
    from scalebeam_sym.symbols import psi

    if isinstance(e, (sp.sin, sp.cos)) and e.args[0] == psi / 2:
        return (SinHalf if isinstance(e, sp.sin) else CosHalf)(e.args[0])
    return None


def _kinematic_hypot(e: sp.Expr) -> sp.Expr | None:
    # hypot(1, z) is a rate law's factor (z up to 1e300): printed as sb_pow_1p2, kept
    if isinstance(e, hypot) and sp.Integer(1) not in e.args:
        return Norm2(*e.args)
    return None


#: a rate law's power, sin/cos(ψ/2) and kinematic hypot → their vectorizable forms (after
#: rewrites.stabilize)
fast_calls_rules = [
    ReplaceOptim(lambda e: _hypot_pow(e) is not None, _hypot_pow),
    ReplaceOptim(lambda e: _half_psi_trig(e) is not None, _half_psi_trig),
    ReplaceOptim(lambda e: _kinematic_hypot(e) is not None, _kinematic_hypot),
]


def fast_calls(expr: sp.Expr) -> sp.Expr:
    """Mark the calls that have a vectorizable form (apply after rewrites.stabilize)."""
    return optimize(expr, fast_calls_rules)
