"""Energy terms per unit beam length (paper Eq. 2), one function per physical effect.

Each is dimensional, in the paper's own quantities (E_B, I_B, K_θ, F_D); moment.py turns
their sum into M̄.  The fluid term is a dissipated work written as the integral it is,
(1/d)∫F_D dr from engagement, so that M̄ comes out by differentiation (Leibniz rule),
not by typing its integrand.

Units (SI): every energy term is per unit beam length, in J/m; E_B in Pa, lengths in m,
ψ and θ in rad, ψ̇ in rad/s, τ_B in s; :func:`natural_frequency` is in rad/s.

>>> import scalebeam_sym as sb
>>> S = sb.SYMBOLS
>>> sb.energies.bending_energy()
E_B*H**3*b*psi**2/(24*d**2)
>>> at = {S["E_B"]: 3.4e5, S["b"]: 0.007, S["H"]: 0.005, S["d"]: 0.005, S["psi"]: 0.1}
>>> round(float(sb.energies.bending_energy().subs(at)), 6)   # J/m
0.004958
>>> round(float(sb.energies.natural_frequency().subs({S["E_B"]: 3.4e5, S["H"]: 0.005,
...     S["rho_B"]: 854000.0, S["L_B"]: 0.064})), 4)   # Omega_n in rad/s
2.1945
"""
from __future__ import annotations

from typing import Callable

import sympy as sp

from ..symbols import C_B, D, E_B, H, L, L_B, b, d, l, n, psi, psidot, rho_B, tau_B, theta0
from .rheology import couette_drag

#: θ(ψ) and r̄(ψ) as undefined functions: the energies are written in them, and
#: moment.substitute_kinematics() puts in the kinematics.  Keeps M̄ small and structured
#: (θ, θ', r̄' appear as themselves) so CSE and the group rewrite stay cheap.
theta_of = sp.Function("theta")(psi)
rbar_of = sp.Function("rbar")(psi)
theta = theta_of
rbar = rbar_of

#: ψ at engagement, θ(ψ_e) = θ0: the lower limit of the dissipation integral
psi_e = sp.Symbol("psi_e", real=True)
#: integration variable of the dissipation integral
_s = sp.Symbol("s", real=True)

#: second moment of area of the beam cross-section, b H³/12
I_B = b * H**3 / 12
#: rotational stiffness of the scale base, C_B E_B b D² (L/D)^n
K_theta = C_B * E_B * b * D**2 * (L / D) ** n


def bending_energy() -> sp.Expr:
    """Substrate bending energy per length: ½ E_B I_B ψ²/d²."""
    return E_B * I_B * psi**2 / (2 * d**2)


def scale_energy() -> sp.Expr:
    """Scale-rotation spring energy per length: K_θ (θ − θ0)²/(2d), valid when engaged."""
    return K_theta * (theta - theta0) ** 2 / (2 * d)


def sliding_velocity() -> sp.Expr:
    """v_rel = ṙ = (∂r/∂ψ) ψ̇ with r = l r̄."""
    return sp.diff(l * rbar, psi) * psidot


def fluid_dissipation(viscosity_law: Callable[[sp.Expr], sp.Expr]) -> sp.Expr:
    """Dissipated work per length, (1/d)∫_{r_e}^{r} F_D dr, written over ψ from ψ_e."""
    v = sliding_velocity()
    force = couette_drag(viscosity_law(v), v)
    dr_dpsi = sp.diff(l * rbar, psi)
    integrand = (force * dr_dpsi).subs(psi, _s)
    return sp.Integral(integrand, (_s, psi_e, psi)) / d


def substrate_rayleigh() -> dict[str, sp.Expr]:
    """Rayleigh dissipation function per length of a Kelvin–Voigt substrate, by the
    substrate part it belongs to.

    Each stored substrate energy ½k q² gets its viscous twin ½k τ_B q̇² (stress
    E(ε + τ_B ε̇)): the beam's bending ½E_B I_B τ_B ψ̇²/d², and the scale-root springs,
    which are the same material, ½K_θ τ_B θ̇²/d with θ̇ = θ'(ψ) ψ̇ (acting only while
    engaged, as the springs do).
    """
    theta_rate = sp.diff(theta, psi) * psidot
    return {"bending": E_B * I_B * tau_B * psidot**2 / (2 * d**2),
            "scales": K_theta * tau_B * theta_rate**2 / (2 * d)}


def rayleigh_dissipation(part: str, engaged: bool) -> sp.Expr:
    """Dissipated work per length of one Rayleigh part: ∫ (∂R/∂ψ̇) dψ, from ψ_e for an
    engaged part and from 0 otherwise (M̄ = dŪ/dψ is then ∂R/∂ψ̇ by the Leibniz rule)."""
    force = sp.diff(substrate_rayleigh()[part], psidot)
    lower = psi_e if engaged else sp.Integer(0)
    return sp.Integral(force.subs(psi, _s), (_s, lower, psi))


def natural_frequency() -> sp.Expr:
    """Ω_n of the unscaled simply supported beam, π²√(E_B I_B/(ρ_B b H L_B⁴)) (b cancels)."""
    return sp.pi**2 * sp.sqrt(sp.powsimp(E_B * I_B / (rho_B * b * H * L_B**4), force=True))
