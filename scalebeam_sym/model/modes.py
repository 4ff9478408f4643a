"""Modal (Galerkin) form of the simply supported beam: mass, curvature and force factors.

w(x, t) = Σ_k W_k(t) sin(kπx/L_B).  The local curvature angle is ψ = −d ∂²w/∂x², so mode k
carries ψ with amplitude a_k = d (kπ/L_B)² W_k and ψ(ξ) = Σ a_k sin(kπξ), ξ = x/L_B.
Virtual work per mode, (ρ_B b H L_B/2) Ẅ_k + ∫ M (kπ/L_B)² sin(kπx/L_B) dx = 0 with
M = (E_B I_B/d) M̄, becomes, in a_k and ξ,

    ä_k = −c_k Ω_n² ∫₀¹ M̄(ψ, ψ̇) sin(kπξ) dξ,

and the kinetic energy, in the energy scale E_B I_B L_B/d² (in which the stored energy
is ∫₀¹ Ū dξ and the dissipated power ∫₀¹ M̄ ψ̇ dξ), is Σ κ_k ȧ_k²/Ω_n².  c_k and κ_k are
derived here from the mode shape, the mass and Ω_n; nothing is typed.
"""
from __future__ import annotations

import sympy as sp

from ..symbols import E_B, H, L_B, b, d, rho_B
from .energies import I_B, natural_frequency

#: mode number (odd for the modes symmetric about mid-span)
k = sp.Symbol("k", positive=True, integer=True)
x = sp.Symbol("x", positive=True)


def mode_shape() -> sp.Expr:
    """φ_k(x) = sin(kπx/L_B), simply supported at x = 0 and L_B."""
    return sp.sin(k * sp.pi * x / L_B)


def modal_mass() -> sp.Expr:
    """m_k = ∫₀^L_B ρ_B b H φ_k² dx."""
    return sp.simplify(sp.integrate(rho_B * b * H * mode_shape() ** 2, (x, 0, L_B)))


def curvature_ratio() -> sp.Expr:
    """−φ_k''/φ_k = (kπ/L_B)²: the curvature of a mode per unit deflection."""
    phi = mode_shape()
    return sp.simplify(-sp.diff(phi, x, 2) / phi)


def force_factor() -> sp.Expr:
    """c_k with ä_k = −c_k Ω_n² ∫₀¹ M̄ sin(kπξ) dξ (a_k = d (−φ_k''/φ_k) W_k)."""
    q = curvature_ratio()
    # ∫₀^L M (−φ_k'') dx = (E_B I_B/d) q L_B ∫₀¹ M̄ sin(kπξ) dξ, and ä_k = d q Ẅ_k
    coeff = d * q * (E_B * I_B / d) * q * L_B / modal_mass()
    return sp.simplify(sp.powsimp(coeff / natural_frequency() ** 2, force=True))


def kinetic_factor() -> sp.Expr:
    """κ_k with ½ m_k Ẇ_k² = (E_B I_B L_B/d²) κ_k ȧ_k²/Ω_n²."""
    q = curvature_ratio()
    coeff = sp.Rational(1, 2) * modal_mass() / (d * q) ** 2 / (E_B * I_B * L_B / d**2)
    return sp.simplify(sp.powsimp(coeff * natural_frequency() ** 2, force=True))
