"""A sine load in its phase: ψ = s_ψ A sin φ and ψ̇ = s_r A Ω cos φ (φ = Ωt).

A moment term written in the phase and weighted by w_sin sin φ + w_cos cos φ gives every
integral a sine load needs over φ: with w_cos = s_r A, M̄ ψ̇ dt of a quarter's work; with
w_sin = s_ψ or w_cos = s_r, the storage and loss parts of the first harmonic.  derive
emits the form of every term (``Mphase_<effect>``); the reference composes the same from
the unrewritten term.  The harmonic's two parts also come fused (``Mharmonic_<effect>``:
M̄ s_ψ sin φ and M̄ s_r cos φ from one evaluation of M̄), since they integrate over the
same quarters.
"""
from __future__ import annotations

import sympy as sp

from ..symbols import psi, psidot

#: the form's leading arguments, in order
PHASE_ARGS = tuple(sp.Symbol(n, real=True)
                   for n in ("phi", "A", "Omega", "s_psi", "s_rate", "w_sin", "w_cos"))


def at_phase(expr: sp.Expr) -> sp.Expr:
    """``expr`` (a function of ψ and ψ̇) at ψ = s_ψ A sin φ, ψ̇ = s_r A Ω cos φ."""
    phi, A, om, s_psi, s_rate, _, _ = PHASE_ARGS
    return expr.xreplace({psi: s_psi * A * sp.sin(phi), psidot: s_rate * A * om * sp.cos(phi)})


def phase_form(expr: sp.Expr) -> sp.Expr:
    """``expr`` (a function of ψ and ψ̇) at ψ = s_ψ A sin φ, ψ̇ = s_r A Ω cos φ, times
    w_sin sin φ + w_cos cos φ."""
    phi, _, _, _, _, w_sin, w_cos = PHASE_ARGS
    return at_phase(expr) * (w_sin * sp.sin(phi) + w_cos * sp.cos(phi))


#: the fused harmonic's leading arguments: the phase form's without the weights
HARMONIC_ARGS = PHASE_ARGS[:5]


def harmonic_forms(expr: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """The storage and loss integrands of the first harmonic, the phase form at
    (w_sin, w_cos) = (s_ψ, 0) and (0, s_r)."""
    form = phase_form(expr)
    _, _, _, s_psi, s_rate, w_sin, w_cos = PHASE_ARGS
    return (form.xreplace({w_sin: s_psi, w_cos: sp.Integer(0)}),
            form.xreplace({w_sin: sp.Integer(0), w_cos: s_rate}))


__all__ = ["PHASE_ARGS", "HARMONIC_ARGS", "at_phase", "phase_form", "harmonic_forms"]
