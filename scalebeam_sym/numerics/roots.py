"""ψ_lock(η) and ψ_e(η, θ0) by bracketed Newton on the generated residuals, vectorized.

Newton steps use the generated derivatives; a step that leaves the bracket is replaced by
bisection, so convergence is guaranteed once a sign change is bracketed.  Where no root
exists the caller gets a ModelDomainError saying why, never a NaN.
"""
from __future__ import annotations

import numpy as np

from ..backends import get_backend
from ..errors import ModelDomainError

#: ψ* where ψcos(ψ/2) peaks (u tan u = 1, u = ψ*/2); every ψ_lock lies in (0, ψ*)
PSI_PEAK = 1.7206680622262145
#: max of ψ cos(ψ/2): locking exists iff η ≥ 1/PEAK_VALUE (< 1, so for every η > 1)
PEAK_VALUE = 1.1221953363806377


def _bracketed_newton(f, df, lo, hi, max_iter: int = 200):
    """Root of f in [lo, hi] (f(lo) < 0 < f(hi)), elementwise on arrays."""
    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    x = 0.5 * (lo + hi)
    # converged elements are frozen, so an element's root does not depend on its neighbours
    # (a vectorized call returns the scalar call's value, bit for bit)
    frozen = np.zeros(x.shape, dtype=bool)
    for _ in range(max_iter):
        fx = f(x)
        neg = fx < 0
        lo = np.where(neg, x, lo)
        hi = np.where(neg, hi, x)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = x - fx / df(x)
        ok = np.isfinite(step) & (step > lo) & (step < hi)
        x_new = np.where(ok, step, 0.5 * (lo + hi))
        x_new = np.where(fx == 0, x, x_new)
        done = (np.abs(x_new - x) <= 2 * np.finfo(float).eps * np.abs(x_new)) | (fx == 0) | (
            hi - lo <= 4 * np.finfo(float).eps * np.abs(hi))
        x = np.where(frozen, x, x_new)
        frozen |= done
        if np.all(frozen):
            break
    return x


def check_overlap(eta) -> np.ndarray:
    eta = np.asarray(eta, dtype=float)
    if not np.all(np.isfinite(eta)) or np.any(eta <= 1.0):
        bad = eta[~(np.isfinite(eta) & (eta > 1.0))].ravel()[0]
        raise ModelDomainError(f"eta must be a finite number > 1 (the scales must overlap), "
                               f"got {bad:g}")
    return eta


def psi_lock(eta, backend: str = "numpy") -> np.ndarray | float:
    """Locking curvature: the first positive root of η ψ cos(ψ/2) = 1 (η > 1)."""
    eta = check_overlap(eta)
    be = get_backend(backend)
    root = _bracketed_newton(lambda x: be.lock_residual(x, eta),
                             lambda x: be.dlock_residual_dpsi(x, eta),
                             np.zeros_like(eta), np.full_like(eta, PSI_PEAK))
    return float(root) if root.ndim == 0 else root


def psi_engage(eta, theta0, backend: str = "numpy") -> np.ndarray | float:
    """Engagement curvature: θ(ψ_e) = θ0 on (−ψ_lock, ψ_lock), |θ0| < θ(ψ_lock).

    θ0 = 0 gives ψ_e = 0 exactly.  |θ0| ≥ θ(ψ_lock) = π/2 − ψ_lock/2 means the scales lock
    before they engage: ModelDomainError.
    """
    eta = check_overlap(eta)
    theta0 = np.asarray(theta0, dtype=float)
    eta, theta0 = np.broadcast_arrays(eta, theta0)
    if not np.all(np.isfinite(theta0)):
        raise ModelDomainError("theta0 must be finite")
    pl = np.asarray(psi_lock(eta, backend))
    theta_max = np.pi / 2 - pl / 2
    if np.any(theta0 >= theta_max):
        i = np.argmax(theta0 >= theta_max)
        raise ModelDomainError(
            f"theta0 = {theta0.ravel()[i]:.6g} rad never engages: it must be below "
            f"theta(psi_lock) = {theta_max.ravel()[i]:.6g} rad for eta = {eta.ravel()[i]:g}")
    # θ is odd in ψ: on the negative side the scales lock at θ(−ψ_lock) = −θ(ψ_lock) first.
    if np.any(theta0 <= -theta_max):
        i = np.argmax(theta0 <= -theta_max)
        raise ModelDomainError(
            f"theta0 = {theta0.ravel()[i]:.6g} rad never engages: it must be above "
            f"theta(-psi_lock) = {-theta_max.ravel()[i]:.6g} rad for eta = {eta.ravel()[i]:g}")
    be = get_backend(backend)
    root = np.zeros(theta0.shape)
    # θ(0) = 0 exactly: θ0 = 0 is engaged at ψ = 0 without iterating (and a zero residual
    # at the bracket end would otherwise keep the bisection busy to no purpose).
    solve = theta0 != 0
    if np.any(solve):
        e, t0, p = eta[solve], theta0[solve], pl[solve]
        lo = np.where(t0 > 0, 0.0, -p)
        hi = np.where(t0 > 0, p, 0.0)
        root[solve] = _bracketed_newton(lambda x: be.theta(x, e) - t0,
                                        lambda x: be.dtheta_dpsi(x, e), lo, hi)
    return float(root) if root.ndim == 0 else root
