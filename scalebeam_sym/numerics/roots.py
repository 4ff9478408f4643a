"""ψ_lock(η) and ψ_e(η, θ0) by bracketed Newton on the generated residuals, vectorized.

Newton steps use the generated derivatives; a step that leaves the bracket is replaced by
bisection, so convergence is guaranteed once a sign change is bracketed.  Where no root
exists the caller gets a ModelDomainError saying why, never a NaN.
"""
from __future__ import annotations

from functools import lru_cache
from typing import Mapping

import numpy as np

from ..evaluators.backends import get_backend
from ..errors import ModelDomainError
from ..evaluators.registry import call, kinematic_params

#: ψ* where ψcos(ψ/2) peaks (u tan u = 1, u = ψ*/2); every ψ_lock lies in (0, ψ*)
PSI_PEAK = 1.7206680622262145
#: max of ψ cos(ψ/2): locking exists iff η ≥ 1/PEAK_VALUE (< 1, so for every η > 1)
PEAK_VALUE = 1.1221953363806377


def _kin(kin) -> dict[str, np.ndarray]:
    """The kinematic parameters by name: a mapping, or one array when the kinematics have
    a single parameter (η in the paper's model)."""
    names = kinematic_params()
    if isinstance(kin, Mapping):
        missing = [n for n in names if n not in kin]
        if missing:
            raise KeyError(f"the kinematics need {missing}")
        return {n: np.asarray(kin[n], dtype=float) for n in names}
    if len(names) != 1:
        raise TypeError(f"the kinematics take {names}: pass them as a mapping")
    return {names[0]: np.asarray(kin, dtype=float)}


def _bracketed_newton(fdf, lo, hi, max_iter: int = 200, x0=None):
    """Root of f in [lo, hi] (f(lo) < 0 < f(hi)), elementwise on arrays; ``fdf(x)`` gives
    (f, f') in one backend call; ``x0`` (inside the bracket) starts the iteration."""
    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    x = 0.5 * (lo + hi) if x0 is None else np.array(x0, dtype=float)
    # converged elements are frozen, so an element's root does not depend on its neighbours
    # (a vectorized call returns the scalar call's value, bit for bit)
    frozen = np.zeros(x.shape, dtype=bool)
    for _ in range(max_iter):
        fx, dfx = fdf(x)
        neg = fx < 0
        lo = np.where(neg, x, lo)
        hi = np.where(neg, hi, x)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = x - fx / dfx
        # a step onto the bracket's end is the root to rounding (f below resolution there):
        # accepted, not replaced by a bisection that would throw the converged x away
        ok = np.isfinite(step) & (step >= lo) & (step <= hi)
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


def _checked(kin) -> dict[str, np.ndarray]:
    k = _kin(kin)
    if "eta" in k:
        check_overlap(k["eta"])
    for name, v in k.items():
        if not np.all(np.isfinite(v)):
            raise ModelDomainError(f"{name} must be finite")
    return k


def psi_lock(kin, backend: str = "numpy") -> np.ndarray | float:
    """Locking curvature: the first positive root of the generated locking residual g(ψ)
    (η ψ cos(ψ/2) = 1 in the paper's kinematics), bracketed in (0, PSI_PEAK].

    One set of kinematic parameters (a sweep over anything else: one geometry row) is
    solved once per process and backend: the root of a row does not depend on its
    neighbours, so the remembered value is the one a new solve would return, bit for bit.

    >>> round(float(psi_lock({"eta": 5.0})), 9)   # rad, for scales overlapping eta = 5
    0.20101444
    """
    k = _checked(kin)
    # a model's evaluators share the built-in kinematics: solve (and remember) on those
    be = getattr(get_backend(backend), "base", get_backend(backend))
    if all(v.size == 1 for v in k.values()):
        items = tuple((n, float(v.reshape(-1)[0])) for n, v in k.items())
        root = _psi_lock_row(be.lock_residual_with_slope, items, be.name)
        shape = np.broadcast_shapes(*(v.shape for v in k.values()))
        return root if not shape else np.full(shape, root)
    return _psi_lock(k, be)


@lru_cache(maxsize=256)
def _psi_lock_row(residual, items: tuple, backend: str) -> float:
    # ``residual`` (the backend's generated function) keys the cache to the evaluator
    # that solved it
    del residual
    k = {n: np.asarray(v) for n, v in items}
    return float(_psi_lock(k, get_backend(backend)))


def _psi_lock(k: dict, be) -> np.ndarray | float:
    shape = np.broadcast_shapes(*(v.shape for v in k.values()))
    hi = np.full(shape, PSI_PEAK)
    lo = np.zeros(shape)
    g_lo, g_hi = (np.asarray(call(be, "lock_residual", k, psi=x)) for x in (lo, hi))
    if np.any(~(g_hi >= 0)):
        raise ModelDomainError("the scales never lock on (0, "
                               f"{PSI_PEAK:.6g}] rad for these kinematic parameters")
    # start from the chord's root (regula falsi): Newton from the bracket's middle
    # overshoots on this concave residual and takes a dozen steps, from here a few
    with np.errstate(divide="ignore", invalid="ignore"):
        x0 = np.where(g_hi > g_lo, lo - g_lo * (hi - lo) / (g_hi - g_lo), 0.5 * (lo + hi))
    x0 = np.where(np.isfinite(x0) & (x0 > lo) & (x0 < hi), x0, 0.5 * (lo + hi))
    root = _bracketed_newton(lambda x: call(be, "lock_residual_with_slope", k, psi=x),
                             lo, hi, x0=x0)
    return float(root) if root.ndim == 0 else root


def theta_at(psi, kin, backend: str = "numpy") -> np.ndarray:
    """θ(ψ) from the generated kinematics."""
    return np.asarray(call(get_backend(backend), "theta", _kin(kin), psi=psi), float)


def psi_engage(kin, theta0, backend: str = "numpy", psi_lock_value=None) -> np.ndarray | float:
    """Engagement curvature: θ(ψ_e) = θ0 on (−ψ_lock, ψ_lock).

    θ0 = θ(0) (computed from the kinematics, 0 in the paper's) gives ψ_e = 0 exactly.  θ0
    at or beyond θ(±ψ_lock) means the scales lock before they engage: ModelDomainError.
    ``psi_lock_value``: ψ_lock of the same points when the caller has it already.
    θ0 and the returned ψ_e are in rad; the kinematic parameters (η) are dimensionless.

    >>> round(float(psi_engage({"eta": 5.0}, 0.05)), 6)   # rad, for theta0 = 0.05 rad
    0.011105
    >>> [round(float(p), 5) for p in psi_engage({"eta": 5.0}, [0.0, 0.1])]   # rad
    [0.0, 0.02217]
    """
    k = _checked(kin)
    theta0 = np.asarray(theta0, dtype=float)
    if not np.all(np.isfinite(theta0)):
        raise ModelDomainError("theta0 must be finite")
    shape = np.broadcast_shapes(theta0.shape, *(v.shape for v in k.values()))
    k = {n: np.broadcast_to(v, shape) for n, v in k.items()}
    theta0 = np.broadcast_to(theta0, shape)
    pl = np.asarray(psi_lock(k, backend) if psi_lock_value is None else
                    np.broadcast_to(np.asarray(psi_lock_value, float), shape))
    be = get_backend(backend)
    theta_max = np.asarray(call(be, "theta", k, psi=pl), float)
    theta_min = np.asarray(call(be, "theta", k, psi=-pl), float)
    theta_rest = np.asarray(call(be, "theta", k, psi=np.zeros(shape)), float)
    names = ", ".join(f"{n} = {float(np.ravel(v)[0]):g}" for n, v in k.items())
    if np.any(theta0 >= theta_max):
        i = np.argmax(theta0 >= theta_max)
        raise ModelDomainError(
            f"theta0 = {theta0.ravel()[i]:.6g} rad never engages: it must be below "
            f"theta(psi_lock) = {theta_max.ravel()[i]:.6g} rad for {names}")
    if np.any(theta0 <= theta_min):
        i = np.argmax(theta0 <= theta_min)
        raise ModelDomainError(
            f"theta0 = {theta0.ravel()[i]:.6g} rad never engages: it must be above "
            f"theta(-psi_lock) = {theta_min.ravel()[i]:.6g} rad for {names}")
    root = np.zeros(shape)
    # θ0 = θ(0): engaged at ψ = 0 without iterating (a zero residual at the bracket end
    # would otherwise keep the bisection busy to no purpose)
    solve = theta0 != theta_rest
    if np.any(solve):
        ks = {n: v[solve] for n, v in k.items()}
        t0, p = theta0[solve], pl[solve]
        lo = np.where(t0 > theta_rest[solve], 0.0, -p)
        hi = np.where(t0 > theta_rest[solve], p, 0.0)

        def fdf(x):
            th, dth = call(be, "theta_with_slope", ks, psi=x)
            return th - t0, dth
        root[solve] = _bracketed_newton(fdf, lo, hi)
    return float(root) if root.ndim == 0 else root
