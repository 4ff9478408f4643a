"""Gradient kernels: SymPy differentiates every term the energies integrate or evaluate.

For a term written in the kinematic placeholders θ, θ', r̄, r̄' (moment.TH, ...), the
total derivative in an argument a at fixed ψ is the chain rule through the placeholders,

    dF/da = ∂F/∂a + Σ_K ∂F/∂K · dK/da,

with dK/dψ the next placeholder (θ → θ', θ' → θ'', r̄ → r̄', r̄' → r̄'') and dK/dp of a
kinematic parameter p the derivative of K's closed form.  Differentiating at the
placeholder level keeps the kernels as structured as the values (θ, r̄' and their
derivatives appear once each, so CSE shares them), and |r̄'| of a real r̄' differentiates
to sign(r̄'), which the printers emit as a real sign.

Each kernel returns the value first, then ``d_<arg>`` for every argument, in the
argument order: one pass gives the value and its whole gradient.
"""
from __future__ import annotations

import sympy as sp
from sympy.codegen.cfunctions import expm1, log1p
from sympy.codegen.rewriting import ReplaceOptim, log1p_opt, optimize

from scalebeam_sym.model.placeholders import DRB, DTH, RB, TH
from scalebeam_sym.symbols import psi

#: placeholders of the second ψ-derivatives (dθ'/dψ, dr̄'/dψ), put in with the others
D2TH, D2RB = sp.symbols("d2theta_dpsi2 d2rbar_dpsi2", real=True)

#: d(placeholder)/dψ as placeholders
_NEXT = {TH: DTH, DTH: D2TH, RB: DRB, DRB: D2RB}


def total_derivative(term: sp.Expr, a: sp.Symbol, closed: dict[sp.Symbol, sp.Expr]) -> sp.Expr:
    """dF/da of a term in the placeholders, ψ-derivatives as placeholders (``closed``:
    each placeholder's closed form, differentiated for a kinematic parameter)."""
    out = sp.diff(term, a)
    for K in (TH, DTH, RB, DRB):
        if not term.has(K):
            continue
        if a == psi:
            dK = _NEXT[K]
        else:
            dK = sp.diff(closed[K], a)
            if dK == 0:
                continue
        out += sp.diff(term, K) * dK
    return out


def _pow_minus_one(add: sp.Expr):
    """(s, x, k) when ``add`` is s·(1 − (1 + x)^k) literally (s = ±1, k not an integer or
    k = −1)."""
    if not (add.is_Add and len(add.args) == 2):
        return None
    for one, other in ((add.args[0], add.args[1]), (add.args[1], add.args[0])):
        if one not in (1, -1):
            continue
        coeff, p = other.as_coeff_Mul()
        if coeff != -one or not (p.is_Pow and (not p.exp.is_Integer or p.exp == -1)
                                  and p.base.is_Add and 1 in p.base.args):
            continue
        return one, p.base - 1, p.exp
    return None


def _without_cancellation(s: int, x: sp.Expr, k: sp.Expr) -> sp.Expr:
    # k = −1 (a rate law with a factor 1/(1 + z)): 1 − 1/(1 + x) is x/(1 + x), one
    # rounding; expm1(−log1p(x)) would cost |log1p(x)| ulps at large x, which no
    # parameter's condition number pays for (k is a number, not an argument)
    return s * x / (1 + x) if k == -1 else -s * expm1(k * log1p(x))


#: 1 − (1 + x)^k → −expm1(k log1p(x)), and 1 − 1/(1 + x) → x/(1 + x): ∂M̄/∂(μ∞/μ0) of a
#: film's rate law is ∝ 1 − (1 + z²)^k or 1 − 1/(1 + z), which the plain form rounds to
#: 0, or to a few digits, for small z (z → 0 near ψ = 0 and at slow rates)
pow_minus_one = ReplaceOptim(
    lambda e: e.is_Add and _pow_minus_one(e) is not None,
    lambda e: _without_cancellation(*_pow_minus_one(e)),
)

def _tanh_square(add: sp.Expr):
    """(a, u) when ``add`` is literally a − a·tanh(u)² with a a number, else None."""
    if not (add.is_Add and len(add.args) == 2):
        return None
    for a, other in ((add.args[0], add.args[1]), (add.args[1], add.args[0])):
        if not a.is_Number:
            continue
        coeff, p = other.as_coeff_Mul()
        if coeff == -a and p.is_Pow and p.exp == 2 and isinstance(p.base, sp.tanh):
            return a, p.base.args[0]
    return None


#: a(1 − tanh(u)²) → a/cosh(u)²: d tanh(u)/du as SymPy writes it cancels to nothing once
#: |u| is a few units (a regularized friction tanh(ṙ/v_s) at speeds ≫ v_s)
tanh_derivative = ReplaceOptim(
    lambda e: e.is_Add and _tanh_square(e) is not None,
    lambda e: (lambda a, u: a / sp.cosh(u) ** 2)(*_tanh_square(e)),
)

#: terms of the series of expm1(A) − A·e^A = Σ_{k≥2} (1 − k) A^k/k! used for |A| < 1,
#: where the last one omitted, 20·A^21/21!, is below 2^-53 of the first, A²/2
_EXPM1_SERIES_TERMS = 19


def _expm1_pair(add: sp.Expr):
    """(i, j, a, A) when terms i and j of ``add`` are a·expm1(A) and −a·A·exp(A), else
    None."""
    terms = sp.Add.make_args(add)
    for i, t in enumerate(terms):
        for e1 in t.atoms(expm1):
            a = t / e1
            if a.has(e1):
                continue
            A, e = e1.args[0], sp.exp(e1.args[0])
            for j, u in enumerate(terms):
                if j != i and u.has(e) and not (u / e).has(e) \
                        and sp.cancel(u / e + a * A) == 0:
                    return i, j, a, A
    return None


def _expm1_minus_x_exp(add: sp.Expr) -> sp.Expr:
    i, j, a, A = _expm1_pair(add)
    rest = [t for k, t in enumerate(sp.Add.make_args(add)) if k not in (i, j)]
    # in Horner form in A: the powers A^k, written out, become products of the powers
    # of A's factors (τ^20 |u|^20), which overflow where A does not
    t = sp.Dummy("A")
    series = sp.Integer(0)
    for k in range(1 + _EXPM1_SERIES_TERMS, 1, -1):
        series = sp.Rational(1 - k, sp.factorial(k)) + t * series
    series = (t * t * series).xreplace({t: A})
    return sp.Add(*rest) + a * sp.Piecewise((series, sp.Abs(A) < 1),
                                            (expm1(A) - A * sp.exp(A), True))


#: a·expm1(A) − a·A·e^A → a·(its series for |A| < 1, else the plain form): the derivative
#: of expm1(−τx)/τ in its time τ (an exponentially regularized yield term's), which
#: cancels to about A²/2 from terms of size |A|, losing digits as 2/|A| (three at
#: A = 2.5e-5, all as A → 0 at ψ = 0 and at slow rates)
expm1_minus_x_exp = ReplaceOptim(
    lambda e: e.is_Add and _expm1_pair(e) is not None, _expm1_minus_x_exp)

#: the rules the derivatives get (log(1 + x) → log1p(x): ∂/∂m of (1 + z²)^k)
RULES = [pow_minus_one, tanh_derivative, expm1_minus_x_exp, log1p_opt]


def stable_derivative(expr: sp.Expr) -> sp.Expr:
    """A derivative with the rules above applied (same mathematics, no cancellation), and
    the derivative of sign(u) — 2δ(u), from a law written with |u| — dropped: it is zero
    except where u = 0 exactly (the derivative everywhere else, which is what the integrals
    and the fits use)."""
    deltas = expr.atoms(sp.DiracDelta)
    if deltas:
        expr = expr.xreplace({dd: sp.Integer(0) for dd in deltas})
    return optimize(expr, RULES)


def gradient_outputs(term: sp.Expr, args: tuple[sp.Symbol, ...], value_name: str,
                     substitute, closed: dict[sp.Symbol, sp.Expr]
                     ) -> tuple[tuple[str, sp.Expr], ...]:
    """(value, d_<arg> for each arg), each with the kinematics substituted by
    ``substitute`` (which must also replace D2TH and D2RB); ``closed``: the placeholders'
    closed forms (the stable r̄', so that its parameter derivatives start from it)."""
    outs = [(value_name, substitute(term))]
    for a in args:
        outs.append((f"d_{a.name}",
                     substitute(stable_derivative(total_derivative(term, a, closed)))))
    return tuple(outs)


def closed_gradient(expr: sp.Expr, args: tuple[sp.Symbol, ...], value_name: str
                    ) -> tuple[tuple[str, sp.Expr], ...]:
    """(value, d_<arg>...) of an expression already in closed form (a group, θ, Ω_n)."""
    return ((value_name, expr),) + tuple((f"d_{a.name}", sp.diff(expr, a)) for a in args)


__all__ = ["D2TH", "D2RB", "total_derivative", "stable_derivative", "gradient_outputs", "closed_gradient"]
