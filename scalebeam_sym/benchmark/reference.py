"""50-digit references for the integrated quantities (W_D, RED) and, as a fallback, points.

Everything here is evaluated with mpmath on the *unrewritten* symbolic model (the closed
forms of scalebeam_sym.model before any stability rewrite), so a rewrite or a printer bug
cannot hide in both the method and its reference.  Integrals are split at the engagement
curvature ψ_e (found at full precision) and graded towards both ends, where the integrand
has nearby singularities (the Carreau branch points near ψ_e = 0, the lock past ψ_end).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import mpmath
import sympy as sp

from ..model import kinematics as kin
from ..model.groups import K_s, mu_ratio, tau_c, tau_f
from ..model.moment import moment_term, substitute_kinematics
from ..symbols import eta, m, psi, psidot, theta0

#: working precision of every reference (decimal digits)
DPS = 50

_KIN = {"theta": kin.theta, "dtheta_dpsi": kin.dtheta_dpsi, "rbar": kin.rbar,
        "drbar_dpsi": kin.drbar_dpsi, "lock_residual": kin.lock_residual}


@lru_cache(maxsize=None)
def _mp(name: str):
    """An mpmath callable of one unrewritten model quantity."""
    if name in _KIN:
        return sp.lambdify((psi, eta), _KIN[name], modules="mpmath", cse=True)
    if name == "Mbar_fluid_carreau":
        e = substitute_kinematics(moment_term("fluid_carreau"))
        return sp.lambdify((psi, eta, psidot, tau_f, tau_c, mu_ratio, m), e, modules="mpmath",
                           cse=True)
    if name == "Mbar_fluid_newtonian":
        e = substitute_kinematics(moment_term("fluid_newtonian"))
        return sp.lambdify((psi, eta, psidot, tau_f), e, modules="mpmath", cse=True)
    if name == "Mbar_scales":
        e = substitute_kinematics(moment_term("scales"))
        return sp.lambdify((psi, eta, theta0, K_s), e, modules="mpmath", cse=True)
    if name == "drbar_sq":
        # the Newtonian geometry integrand r̄'² (W_D = τ_f ψ̇ ∫ r̄'² dψ)
        return sp.lambdify((psi, eta), kin.drbar_dpsi**2, modules="mpmath", cse=True)
    raise KeyError(f"no reference for {name!r}")


def _mpf(x) -> mpmath.mpf:
    # floats are taken exactly (the reference is of the float64 inputs, not of a decimal)
    return mpmath.mpf(x)


def point(name: str, *args, dps: int = DPS) -> mpmath.mpf:
    """One model quantity at one point, at ``dps`` digits (mpf)."""
    with mpmath.workdps(dps):
        return _mp(name)(*(_mpf(a) for a in args))


def psi_lock(eta_v, dps: int = DPS) -> mpmath.mpf:
    """First positive root of η ψ cos(ψ/2) = 1 at ``dps`` digits."""
    with mpmath.workdps(dps + 10):
        e = _mpf(eta_v)
        f = lambda x: e * x * mpmath.cos(x / 2) - 1
        # the root lies in (0, ψ*), ψ* the maximiser of ψcos(ψ/2) (≈1.72)
        return mpmath.findroot(f, (mpmath.mpf(0), mpmath.mpf("1.7206680622262145")),
                               solver="anderson")


def psi_engage(eta_v, theta0_v, dps: int = DPS) -> mpmath.mpf:
    """θ(ψ_e) = θ0 on (0, ψ_lock) for θ0 ≥ 0, at ``dps`` digits (0 for θ0 = 0)."""
    if theta0_v == 0:
        return mpmath.mpf(0)
    with mpmath.workdps(dps + 10):
        e, t0 = _mpf(eta_v), _mpf(theta0_v)
        pl = psi_lock(eta_v, dps)
        f = lambda x: mpmath.asin(e * x * mpmath.cos(x / 2)) - x / 2 - t0
        return mpmath.findroot(f, (mpmath.mpf(0), pl * (1 - mpmath.mpf(10) ** (-dps))),
                               solver="anderson")


def _graded(a, b, levels: int = 8):
    """Split points of [a, b] graded geometrically towards both ends."""
    L = b - a
    left = [a + L * mpmath.mpf(10) ** (-k) / 2 for k in range(levels, 0, -1)]
    right = [b - L * mpmath.mpf(10) ** (-k) / 2 for k in range(1, levels + 1)]
    return [a] + left + right + [b]


def _quad(f, pts):
    val, err = mpmath.quad(f, pts, error=True, maxdegree=10)
    return val, err


@dataclass(frozen=True)
class Fluid:
    """The fluid groups and law of one reference integral."""

    tau_f: float
    tau_c: float = 0.0
    mu_ratio: float = 0.0
    m: float = 1.0
    newtonian: bool = False

    def moment(self, psi_v, eta_v, psidot_v):
        if self.newtonian:
            return _mp("Mbar_fluid_newtonian")(psi_v, eta_v, psidot_v, _mpf(self.tau_f))
        return _mp("Mbar_fluid_carreau")(psi_v, eta_v, psidot_v, _mpf(self.tau_f),
                                        _mpf(self.tau_c), _mpf(self.mu_ratio), _mpf(self.m))


def elastic_energy(eta_v, theta0_v, psi_v, K_s_v, dps: int = DPS) -> mpmath.mpf:
    """U_el = ψ²/2 + K_s (θ − θ0)²/2 · H(θ − θ0), normalized."""
    with mpmath.workdps(dps + 10):
        p = _mpf(psi_v)
        th = _mp("theta")(p, _mpf(eta_v))
        u = p**2 / 2
        if th >= _mpf(theta0_v):
            u += _mpf(K_s_v) * (th - _mpf(theta0_v)) ** 2 / 2
        return u


def ramp_WD(eta_v, theta0_v, psi_end, psidot_v, fluid: Fluid, dps: int = DPS):
    """W_D = ∫_{ψ_e}^{ψ_end} M̄_fluid dψ at constant ψ̇; returns (value, error estimate)."""
    with mpmath.workdps(dps + 10):
        e, pd = _mpf(eta_v), _mpf(psidot_v)
        pe = psi_engage(eta_v, theta0_v, dps)
        b = _mpf(psi_end)
        if b <= pe:
            return mpmath.mpf(0), mpmath.mpf(0)
        val, err = _quad(lambda x: fluid.moment(x, e, pd), _graded(pe, b))
        return val, err


def ramp_RED(eta_v, theta0_v, psi_end, psidot_v, K_s_v, fluid: Fluid, dps: int = DPS):
    """RED = W_D/(U_el + W_D) for a ramp; returns (RED, 1 − RED, error estimate of W_D)."""
    with mpmath.workdps(dps + 10):
        wd, err = ramp_WD(eta_v, theta0_v, psi_end, psidot_v, fluid, dps)
        u = elastic_energy(eta_v, theta0_v, psi_end, K_s_v, dps)
        return wd / (u + wd), u / (u + wd), err


def sine_WD(eta_v, theta0_v, amplitude, omega, fluid: Fluid, part: str = "quarter",
            dps: int = DPS):
    """W_D of ψ = A sin(Ωt) over the first quarter or the full cycle (θ0 ≥ 0).

    Integrated in u = Ωt: W_D = ∫ M̄_fluid(A sin u, AΩ cos u) A cos u du over the engaged
    arcs, which makes the integrand smooth up to the quarter point where ψ̇ = 0.  For ψ < 0
    no scale engages (θ0 ≥ 0), so the full cycle is twice the first half's rising and
    falling arcs [u_e, π − u_e].
    """
    with mpmath.workdps(dps + 10):
        e, A, W = _mpf(eta_v), _mpf(amplitude), _mpf(omega)
        pe = psi_engage(eta_v, theta0_v, dps)
        if A <= pe:
            return mpmath.mpf(0), mpmath.mpf(0)
        ue = mpmath.asin(pe / A)
        f = lambda u: fluid.moment(A * mpmath.sin(u), e, A * W * mpmath.cos(u)) * A * mpmath.cos(u)
        q, err = _quad(f, _graded(ue, mpmath.pi / 2))
        if part == "quarter":
            return q, err
        if part == "cycle":
            # the falling arc: ψ̇ → −ψ̇ changes the sign of M̄_fluid and of dψ alike
            q2, err2 = _quad(f, _graded(mpmath.pi / 2, mpmath.pi - ue))
            return q + q2, err + err2
        raise ValueError(f"part must be 'quarter' or 'cycle', got {part!r}")


def sine_RED_quarter(eta_v, theta0_v, amplitude, omega, K_s_v, fluid: Fluid,
                     dps: int = DPS):
    """RED over the first quarter cycle: W_D/(U_el(A) + W_D); returns (RED, 1 − RED, err)."""
    with mpmath.workdps(dps + 10):
        wd, err = sine_WD(eta_v, theta0_v, amplitude, omega, fluid, "quarter", dps)
        u = elastic_energy(eta_v, theta0_v, amplitude, K_s_v, dps)
        return wd / (u + wd), u / (u + wd), err


# ---------------------------------------------------------------- conditioning floors


def _sensitivity(g, xs):
    """Σ_i |x_i ∂g/∂x_i| at ``xs`` by mpmath.diff (central, steps far below the precision)."""
    total = mpmath.mpf(0)
    for i, x in enumerate(xs):
        if x == 0:
            continue  # an exactly-zero input carries no relative error

        def gi(y, i=i):
            ys = list(xs)
            ys[i] = y
            return g(*ys)
        total += abs(x * mpmath.diff(gi, x))
    return total


def _floor_quad(f, pts):
    # a bound needs two digits, not fifty: low degree on the same graded splitting
    return mpmath.quad(f, pts, maxdegree=2)


def ramp_WD_floor(eta_v, theta0_v, psi_end, psidot_v, fluid: Fluid, dps: int = 15):
    """Σ of the input sensitivities of W_D for a ramp (absolute): ∫ Σ_i |x_i ∂g/∂x_i| dψ
    over the integrand's inputs, plus the end terms |ψ_end g(ψ_end)| and, at ψ_e (which
    moves with θ0 and η), |g(ψ_e)|·(|θ0| + |η ∂_η θ|)/|θ'|.  eps times this is what the
    rounding of the inputs alone costs any algorithm."""
    with mpmath.workdps(dps):
        e, pd = _mpf(eta_v), _mpf(psidot_v)
        fp = [_mpf(fluid.tau_f), _mpf(fluid.tau_c), _mpf(fluid.mu_ratio), _mpf(fluid.m)]

        def g(x, e_, pd_, tf, tc, mr, m_):
            return Fluid(tf, tc, mr, m_, fluid.newtonian).moment(x, e_, pd_)
        pe = psi_engage(eta_v, theta0_v, dps)
        b = _mpf(psi_end)
        if b <= pe:
            return mpmath.mpf(0)
        total = _floor_quad(lambda x: _sensitivity(g, [x, e, pd, *fp]), _graded(pe, b))
        total += abs(b * fluid.moment(b, e, pd))
        if pe > 0:
            dth = _mp("dtheta_dpsi")(pe, e)
            deta = mpmath.diff(lambda y: _mp("theta")(pe, y), e)
            total += (abs(fluid.moment(pe, e, pd)) * (abs(_mpf(theta0_v)) + abs(e * deta))
                      / abs(dth))
        return total


def sine_WD_floor(eta_v, theta0_v, amplitude, omega, fluid: Fluid, dps: int = 15):
    """The same floor for the first quarter of a sine, integrated in u = Ωt."""
    with mpmath.workdps(dps):
        e, A, W = _mpf(eta_v), _mpf(amplitude), _mpf(omega)
        fp = [_mpf(fluid.tau_f), _mpf(fluid.tau_c), _mpf(fluid.mu_ratio), _mpf(fluid.m)]

        def g(u, e_, A_, W_, tf, tc, mr, m_):
            c = mpmath.cos(u)
            return Fluid(tf, tc, mr, m_, fluid.newtonian).moment(A_ * mpmath.sin(u), e_,
                                                                 A_ * W_ * c) * A_ * c
        pe = psi_engage(eta_v, theta0_v, dps)
        if A <= pe:
            return mpmath.mpf(0)
        ue = mpmath.asin(pe / A)
        total = _floor_quad(lambda u: _sensitivity(g, [u, e, A, W, *fp]),
                            _graded(ue, mpmath.pi / 2))
        if pe > 0:
            dth = _mp("dtheta_dpsi")(pe, e)
            total += abs(g(ue, e, A, W, *fp)) * abs(_mpf(theta0_v)) / abs(
                dth * A * mpmath.cos(ue))
        return total
