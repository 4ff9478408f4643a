"""Stored energy U_el, dissipated work W_D, RED = W_D/(U_el + W_D) and β = U_el/W_D.

All functions take arrays of dimensionless groups (broadcast together: one entry per
parameter point) and return arrays; nothing loops over points in Python.

* Ramp (constant ψ̇ from 0 to ψ_end): U_el = Ū_bending(ψ_end) + Ū_scales(ψ_end)·H and
  W_D = ∫_{ψ_e}^{ψ_end} M̄_fluid dψ.  For a Newtonian film M̄_fluid = τ_f ψ̇ r̄'², so
  W_D = τ_f ψ̇ G(η, θ0, ψ_end) with the geometry integral G = ∫ r̄'² dψ computed once per
  distinct geometry and reused for every (α_L, δ_L, μ0, E_B, ψ̇) point.
* Sine ψ = A sin(Ωt): with φ = Ωt, W_D over the loading quarter is
  ∫_{φ_e}^{π/2} M̄_fluid(A sin φ, AΩ cos φ)·A cos φ dφ (Newtonian: τ_f Ω G_s(η, θ0, A)
  with G_s = A² ∫ cos²φ r̄'(A sin φ)² dφ); the unloading quarter is the same integral with
  ψ̇ → −ψ̇, hence equal to the loading one wherever derive has shown M̄_fluid odd in ψ̇
  (the manifest's ``odd_in``; then it is not integrated again).
  RED_quarter = W_q/(U_el(A) + W_q) is the paper's Fig. 7 quantity;
  RED_cycle = W_cycle/(U_el(A) + W_cycle) uses the dissipation of a whole cycle and the
  peak stored energy (the model has no memory, so every cycle dissipates the same).

Integrals start at engagement (ψ_e, φ_e) and use :func:`quadrature.integrate` with the
mesh graded toward the locking singularity; Carreau integrals start from
:func:`quadrature.carreau_panels` (ramps through :func:`quadrature.integrate_graded`,
one C call per sweep with the C backend), graded also toward the branch points of the Carreau
factor (distance :func:`carreau_branch_distance` from ψ_e; for a sine also those near
the quarter point, where ψ̇ → 0), so that a sweep at rtol 1e-10 usually needs a single
integrand call, with |K15 − G7| as the reported (conservative) error.  Scales that
never engage (θ0 ≥ θ(ψ_end)) give W_D = 0 and RED = 0 exactly.
:func:`published_trapezoid_red` ports the authors'
method (trapezoid on uniform points, MATLAB heaviside(0) = 0.5) for comparisons.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..backends import get_backend, manifest
from .quadrature import FIRST_SHARE, QuadResult, carreau_panels, integrate, integrate_graded
from .roots import ModelDomainError, check_overlap, psi_engage, psi_lock

FLUID_MODELS = ("newtonian", "carreau")


@dataclass
class RampEnergy:
    """Energies of ramp loads, one entry per parameter point."""

    U_el: np.ndarray
    W_D: np.ndarray
    RED: np.ndarray
    beta: np.ndarray
    psi_engage: np.ndarray
    engaged: np.ndarray
    #: absolute error estimates of W_D and of RED; whether W_D met its tolerance
    W_D_error: np.ndarray
    RED_error: np.ndarray
    converged: np.ndarray
    stats: dict = field(default_factory=dict)


@dataclass
class SineEnergy:
    """Energies of sine loads over the first quarter and a whole cycle, per point."""

    U_peak: np.ndarray
    W_quarter: np.ndarray
    W_cycle: np.ndarray
    RED_quarter: np.ndarray
    RED_cycle: np.ndarray
    psi_engage: np.ndarray
    engaged: np.ndarray
    W_quarter_error: np.ndarray
    W_cycle_error: np.ndarray
    RED_quarter_error: np.ndarray
    RED_cycle_error: np.ndarray
    converged: np.ndarray
    stats: dict = field(default_factory=dict)


def _unique_rows(*arrays: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """Distinct rows of the stacked columns (sorted) and the inverse index."""
    cols = [np.ravel(np.asarray(a, float)) for a in arrays]
    n = cols[0].size
    if n == 0:
        return [c.copy() for c in cols], np.zeros(0, np.intp)
    # lexsort + neighbour comparison: far cheaper than np.unique(axis=0) on small batches
    order = np.lexsort(cols[::-1])
    new = np.zeros(n, bool)
    new[0] = True
    for c in cols:
        sc = c[order]
        new[1:] |= sc[1:] != sc[:-1]
    group = np.cumsum(new) - 1
    inverse = np.empty(n, np.intp)
    inverse[order] = group
    first = order[new]
    return [c[first] for c in cols], inverse


def _common_shape(arrays) -> tuple:
    """np.broadcast_shapes of the arrays' shapes, without its cost in the common cases
    (all one shape, or one shape and 0-d values)."""
    shapes = {x.shape for x in arrays}
    if len(shapes) == 1:
        return shapes.pop()
    if len(shapes) == 2 and () in shapes:
        return (shapes - {()}).pop()
    return np.broadcast_shapes(*shapes)


def _is_constant(x: np.ndarray) -> bool:
    """Whether every entry of x equals the first (a broadcast scalar has zero strides)."""
    if x.size <= 1 or not any(x.strides):
        return True
    f = x.reshape(-1)
    return bool(f[0] == f[-1] and np.all(f == f[0]))


def _distinct_points(shape: tuple, *arrays: np.ndarray) -> tuple[list, np.ndarray | None]:
    """Distinct rows of columns broadcast to ``shape``, for evaluation (order not sorted).

    Constant columns come back as 0-d arrays (scalars for the evaluators); the inverse is
    None when the rows are already distinct (a strictly monotone column, as in a sweep),
    which spares both the sort and the gathers back to the inputs.
    """
    n = math.prod(shape)
    if n == 0:
        return [np.zeros(0) for _ in arrays], None
    const = [_is_constant(x) for x in arrays]
    if all(const):
        return [np.asarray(x.reshape(-1)[0], float) for x in arrays], np.zeros(n, np.intp)
    flat = {i: (x if x.shape == shape else np.broadcast_to(x, shape)).reshape(-1)
            for i, x in enumerate(arrays) if not const[i]}
    for c in flat.values():
        d = np.diff(c)
        if np.all(d > 0) or np.all(d < 0):
            cols = [np.asarray(x.reshape(-1)[0], float) if const[i] else
                    np.ascontiguousarray(flat[i]) for i, x in enumerate(arrays)]
            return cols, None
    varying, inv = _unique_rows(*flat.values())
    it = iter(varying)
    cols = [np.asarray(x.reshape(-1)[0], float) if const[i] else next(it)
            for i, x in enumerate(arrays)]
    return cols, inv


@lru_cache(maxsize=1024)
def _psi_lock_one(eta: float, backend: str) -> float:
    return float(psi_lock(np.array([eta]), backend)[0])


@lru_cache(maxsize=1024)
def _psi_engage_one(eta: float, theta0: float, backend: str) -> float:
    return float(np.asarray(psi_engage(np.array([eta]), np.array([theta0]), backend))[0])


#: up to this many distinct geometries, roots are solved one by one and memoized (a sweep
#: over fluid groups repeats one geometry; each vectorized solve costs ~10 backend calls)
_MEMO_ROOTS = 16


def _psi_lock_distinct(eta, backend: str) -> np.ndarray:
    """ψ_lock per entry, solved once per distinct η (sweeps repeat the geometry)."""
    if np.ndim(eta) == 0:
        # psi_lock validates η; only valid values reach the memo
        return np.asarray(_psi_lock_one(float(eta), backend))
    (u_eta,), inv = _unique_rows(eta)
    if u_eta.size <= _MEMO_ROOTS:
        check_overlap(u_eta)
        roots_ = np.array([_psi_lock_one(float(e), backend) for e in u_eta])
    else:
        roots_ = np.asarray(psi_lock(u_eta, backend)).reshape(-1)
    return roots_[inv].reshape(np.shape(eta))


@lru_cache(maxsize=1024)
def _rbar_slopes_one(psi: float, eta: float, backend: str) -> tuple[float, float]:
    """(r̄'(ψ), |r̄''(ψ)|) at one point."""
    be = get_backend(backend)
    return (float(np.ravel(be.drbar_dpsi(psi, eta))[0]),
            abs(float(np.ravel(be.d2rbar_dpsi2(psi, eta))[0])))


def carreau_branch_distance(psi_e, eta, psidot, tau_c, m, backend: str = "numpy"):
    """Distance from ψ_e of the Carreau factor's branch points nearest the real axis.

    (1 + (τ_c ψ̇ r̄')²)^((m−1)/2) branches where r̄' = ±i/(τ_c ψ̇); linearising r̄' about
    ψ_e gives |ψ − ψ_e| ≈ |r̄'(ψ_e) ∓ i/(τ_c ψ̇)|/|r̄''(ψ_e)| (≈ 1/(τ_c |ψ̇| r̄''(0)) at
    θ0 = 0, where r̄'(0) = 0).  +inf where there is no branch point ((m − 1)/2 ∈ {0, 1,
    2, ...}, τ_c ψ̇ = 0) or r̄''(ψ_e) = 0.
    """
    arrays = [np.asarray(x, float) for x in (psi_e, eta, tau_c, psidot, m)]
    shape = _common_shape(arrays)
    psi_e, eta, tau_c, psidot, m = arrays
    if psi_e.size == 1 and eta.size == 1:
        # one geometry: r̄' and r̄'' at ψ_e are memoized (two evaluator calls spared)
        d1, d2 = _rbar_slopes_one(psi_e.item(), eta.item(), backend)
    else:
        be = get_backend(backend)
        d1 = np.asarray(be.drbar_dpsi(psi_e, eta), float)
        d2 = np.abs(np.asarray(be.d2rbar_dpsi2(psi_e, eta), float))
    rate = np.abs(tau_c * psidot)
    with np.errstate(divide="ignore", invalid="ignore"):
        # d2 = 0 gives inf or NaN here, both off below
        dist = np.hypot(d1, 1.0 / rate) / d2
    # (m − 1)/2 a non-negative integer: the factor is a polynomial in r̄', no branch point
    k = (m - 1) / 2
    entire = (k >= 0) & (k == np.round(k))
    out = np.where(entire | (rate == 0) | ~np.isfinite(dist), np.inf, dist)
    return out if out.shape == shape else np.broadcast_to(out, shape).copy()


def engagement(eta, theta0, psi_end, backend: str = "numpy"):
    """(engaged, ψ_e): engaged iff θ0 < θ(ψ_end); ψ_e = NaN where never engaged."""
    be = get_backend(backend)
    eta, theta0, psi_end = np.broadcast_arrays(*(np.asarray(x, float) for x in
                                                 (eta, theta0, psi_end)))
    return _engagement_at(eta, theta0, np.asarray(be.theta(psi_end, eta)), backend)


def _engagement_at(eta, theta0, theta_end, backend: str):
    """engagement() given θ(ψ_end) (callers that also need θ(ψ_end) compute it once)."""
    engaged = theta0 < theta_end
    psi_e = np.full(eta.shape, np.nan)
    psi_e[engaged & (theta0 == 0)] = 0.0  # θ(0) = 0: no root search needed
    todo = engaged & (theta0 != 0)
    if todo.any():
        # one root per distinct (η, θ0): sweeps over fluid parameters repeat geometries
        (u_eta, u_th), inv = _unique_rows(eta[todo], theta0[todo])
        if u_eta.size <= _MEMO_ROOTS:
            u_pe = np.array([_psi_engage_one(float(e), float(t), backend)
                             for e, t in zip(u_eta, u_th)])
        else:
            u_pe = np.asarray(psi_engage(u_eta, u_th, backend))
        psi_e[todo] = u_pe.reshape(-1)[inv]
    return engaged, psi_e


def stored_energy(psi, eta=None, theta0=None, K_s=None, scales: bool = True,
                  backend: str = "numpy") -> np.ndarray:
    """U_el(ψ) = Ū_bending + Ū_scales·H(θ − θ0) (scales term only if ``scales``)."""
    be = get_backend(backend)
    return _stored_at(be, psi, eta, theta0, K_s, scales,
                      be.theta(psi, eta) if scales else None)


def _stored_at(be, psi, eta, theta0, K_s, scales: bool, theta_psi):
    """stored_energy() given θ(ψ)."""
    u = np.asarray(be.U_bending(psi), float)
    if scales:
        on = theta0 <= theta_psi
        u = u + np.where(on, be.U_scales(psi, eta, theta0, K_s), 0.0)
    return u


def _red(U, W, W_err):
    total = U + W
    with np.errstate(divide="ignore", invalid="ignore"):
        red = np.where(W > 0, W / total, 0.0)
        beta = np.where(W > 0, U / W, np.inf)
        # dRED/dW = U/(U+W)², formed as two ratios so that huge W cannot overflow
        red_err = np.where(W > 0, (U / total) * (W_err / total), 0.0)
    return red, beta, red_err


# ---------------------------------------------------------------- ramp
def ramp_geometry_integral(eta, theta0, psi_end, rtol: float = 1e-10,
                           backend: str = "numpy"):
    """G = ∫_{ψ_e}^{ψ_end} r̄'² dψ per point (0 where never engaged): (G, error, converged).

    Evaluated on distinct (η, θ0, ψ_end) only; W_D(Newtonian ramp) = τ_f ψ̇ G.
    """
    be = get_backend(backend)
    (u_eta, u_th, u_end), inv = _unique_rows(eta, theta0, psi_end)
    engaged, psi_e = engagement(u_eta, u_th, u_end, backend)
    a = np.where(engaged, psi_e, u_end)
    c = _psi_lock_distinct(u_eta, backend) - u_end
    # the generated integrand itself (at ψ̇ = τ_f = 1), so that its C panel kernel is used
    res = integrate(be.Mbar_fluid_newtonian, a, u_end, args=(u_eta, 1.0, 1.0), rtol=rtol,
                    singular_distance=c)
    shape = np.broadcast_shapes(*(np.shape(x) for x in (eta, theta0, psi_end)))
    out = [np.asarray(v)[inv].reshape(shape) for v in (res.value, res.error, res.converged)]
    return out[0], out[1], out[2], {"distinct_geometries": int(u_eta.size),
                                    "integrand_calls": res.n_calls,
                                    "integrand_evals": res.n_evals}


def _prepared(backend, fluid, scales, eta, theta0, rate, psi_end, K_s, tau_f, tau_c,
              mu_ratio, m, broadcast: bool = True):
    """Broadcast inputs (absent fluid groups as neutral values), engagement and U_el at
    the end of loading: the set-up ramp_energy and sine_energy share.  With
    ``broadcast`` False the inputs come back as given (as float arrays) and engagement
    and U_el in their common broadcast shape."""
    if fluid is not None and not scales:
        raise ValueError("a fluid needs scales: the film sits between overlapping scales")
    arrays = [np.asarray(x, float) for x in (
        eta, theta0, rate, psi_end, K_s,
        tau_f if tau_f is not None else 0.0, tau_c if tau_c is not None else 0.0,
        mu_ratio if mu_ratio is not None else 0.0, m if m is not None else 1.0)]
    shape = _common_shape(arrays)
    if scales and (arrays[1] < 0).any():
        # A load path starts at ψ = 0, where θ = 0: with θ0 < 0 the scales would start
        # engaged and pre-stressed, which the energies here (from engagement on) do not model.
        bad = float(arrays[1][arrays[1] < 0].ravel()[0])
        raise ModelDomainError(f"theta0 must be >= 0 for the energies (scales engage from "
                               f"theta = theta0 on, starting at psi = 0), got {bad:g}")
    one_geometry = all(arrays[i].size == 1 for i in (0, 1, 3, 4))  # η, θ0, ψ_end, K_s
    if broadcast:
        arrays = np.broadcast_arrays(*arrays)
    be = get_backend(backend)
    if one_geometry:
        # one geometry (a sweep over the fluid or the load): its engagement and U_el are
        # memoized like the roots, and spread over the points
        eng1, pe1, U1 = _geometry_one(float(np.ravel(eta)[0]), float(np.ravel(theta0)[0]),
                                      float(np.ravel(psi_end)[0]), float(np.ravel(K_s)[0]),
                                      bool(scales), backend)
        return (be, arrays, np.full(shape, eng1), np.full(shape, pe1), np.full(shape, U1))
    # Engagement and U_el depend on the geometry alone: evaluate them on the geometry's
    # own broadcast shape (one value when a sweep varies only the fluid) and spread after.
    geo = np.broadcast_arrays(*(np.asarray(x, float) for x in (eta, theta0, psi_end, K_s)))
    engaged, psi_e, U = _geometry(be, *geo, scales, backend)
    if geo[0].shape != shape:
        engaged, psi_e, U = (np.broadcast_to(v, shape).copy() for v in (engaged, psi_e, U))
    return be, arrays, engaged, psi_e, U


@lru_cache(maxsize=256)
def _geometry_one(eta: float, theta0: float, psi_end: float, K_s: float, scales: bool,
                  backend: str) -> tuple[bool, float, float]:
    """(engaged, ψ_e, U_el(ψ_end)) of one geometry (see _prepared)."""
    engaged, psi_e, U = _geometry(get_backend(backend),
                                  *(np.array([v]) for v in (eta, theta0, psi_end, K_s)),
                                  scales, backend)
    return bool(engaged[0]), float(psi_e[0]), float(np.ravel(U)[0])


def _geometry(be, g_eta, g_th, g_end, g_K, scales: bool, backend: str):
    """(engaged, ψ_e, U_el(ψ_end)) on the geometry's own arrays (η, θ0, ψ_end, K_s)."""
    if scales:
        th_end = np.asarray(be.theta(g_end, g_eta))
        engaged, psi_e = _engagement_at(g_eta, g_th, th_end, backend)
    else:
        th_end = None
        engaged, psi_e = np.zeros(g_eta.shape, bool), np.full(g_eta.shape, np.nan)
    U = np.asarray(_stored_at(be, g_end, g_eta, g_th, g_K, scales, th_end), float)
    return engaged, psi_e, U


def ramp_energy(eta, theta0, psidot, psi_end, K_s, *, fluid: str | None = "newtonian",
                tau_f=None, tau_c=None, mu_ratio=None, m=None, scales: bool = True,
                rtol: float = 1e-10, backend: str = "numpy") -> RampEnergy:
    """U_el, W_D, RED, β of ramps to ψ_end at ψ̇, vectorized over the broadcast inputs.

    ``fluid`` None means a dry beam (W_D = 0); "newtonian" uses the separable form;
    "carreau" integrates M̄_fluid_carreau at every distinct point, from panels graded
    toward ψ_e and ψ_lock (:func:`quadrature.carreau_panels`), refined where needed.
    """
    be, arrays, engaged, psi_e, U = _prepared(backend, fluid, scales, eta, theta0, psidot,
                                              psi_end, K_s, tau_f, tau_c, mu_ratio, m,
                                              broadcast=False)
    shape = U.shape
    if fluid != "carreau":
        arrays = np.broadcast_arrays(*arrays)
    eta, theta0, psidot, psi_end, K_s, tau_f, tau_c, mu_ratio, m = arrays
    stats: dict = {}
    if fluid is None:
        W = np.zeros(shape)
        W_err = np.zeros(shape)
        conv = np.ones(shape, bool)
    elif fluid == "newtonian":
        G, G_err, conv, stats = ramp_geometry_integral(eta, theta0, psi_end, rtol, backend)
        W = tau_f * psidot * G
        W_err = np.abs(tau_f * psidot) * G_err
    elif fluid == "carreau":
        cols, inv = _distinct_points(shape, eta, theta0, psidot, psi_end, tau_f, tau_c,
                                     mu_ratio, m)
        u_eta, u_th, u_pd, u_end, u_tf, u_tc, u_mr, u_m = cols
        # engagement was solved for every entry already: take any entry of each distinct
        # point (they share η, θ0, ψ_end, hence ψ_e)
        eng_f, pe_f = engaged.reshape(-1), psi_e.reshape(-1)
        if all(np.ndim(v) == 0 for v in (u_eta, u_th, u_end)):
            u_eng, u_pe = eng_f[:1].reshape(()), pe_f[:1].reshape(())
        elif inv is None:
            u_eng, u_pe = eng_f, pe_f
        else:
            first = np.zeros(int(inv.max()) + 1, np.intp)
            first[inv] = np.arange(inv.size)
            u_eng, u_pe = eng_f[first], pe_f[first]
        a = np.where(u_eng, u_pe, u_end)
        c = _psi_lock_distinct(u_eta, backend) - u_end
        # start graded toward ψ_e (branch points) and ψ_lock; refine only what misses rtol
        near = carreau_branch_distance(a, u_eta, u_pd, u_tc, u_m, backend)
        # one mesh per distinct point; a, ψ_end and the lock distance stay shared values
        # when the sweep shares the geometry
        res = integrate_graded(be.Mbar_fluid_carreau, a, u_end, near, c,
                               args=(u_eta, u_pd, u_tf, u_tc, u_mr, u_m), rtol=rtol)
        if inv is None:
            W, W_err, conv = (np.reshape(v, shape) for v in
                              (res.value, res.error, res.converged))
        else:
            W, W_err, conv = (np.reshape(v, -1)[inv].reshape(shape)
                              for v in (res.value, res.error, res.converged))
        stats = {"distinct_points": int(np.size(res.value)), "integrand_calls": res.n_calls,
                 "integrand_evals": res.n_evals}
    else:
        raise ValueError(f"fluid must be None or one of {FLUID_MODELS}, got {fluid!r}")
    W = np.where(engaged, W, 0.0)
    W_err = np.where(engaged, W_err, 0.0)
    red, beta, red_err = _red(U, W, W_err)
    return RampEnergy(U, W, red, beta, psi_e, engaged, W_err, red_err, conv, stats)


def red_ramp(eta, theta0, psidot, psi_end, K_s, tau_f, *, fluid: str = "newtonian",
             tau_c=None, mu_ratio=None, m=None, rtol: float = 1e-10,
             backend: str = "numpy") -> tuple[np.ndarray, np.ndarray]:
    """(RED, error estimate) of ramps, vectorized over group arrays (benchmark entry)."""
    e = ramp_energy(eta, theta0, psidot, psi_end, K_s, fluid=fluid, tau_f=tau_f, tau_c=tau_c,
                    mu_ratio=mu_ratio, m=m, rtol=rtol, backend=backend)
    return e.RED, e.RED_error


# ---------------------------------------------------------------- sine
def _sine_integrand(be, fluid: str, sign: float):
    """M̄_fluid(A sin φ, sAΩ cos φ)·sA cos φ: M̄_fluid ψ̇ dt written in φ = Ωt."""
    if fluid == "newtonian":
        def f(phi, eta, A, om, tau_f, *_):
            cos = np.cos(phi)
            return be.Mbar_fluid_newtonian(A * np.sin(phi), eta, sign * A * om * cos,
                                           tau_f) * (sign * A * cos)
    else:
        def f(phi, eta, A, om, tau_f, tau_c, mu_ratio, m):
            cos = np.cos(phi)
            return be.Mbar_fluid_carreau(A * np.sin(phi), eta, sign * A * om * cos, tau_f,
                                         tau_c, mu_ratio, m) * (sign * A * cos)
    return f


def _lock_phase_distance(eta, A, backend):
    # A sin φ = ψ_lock at φ = π/2 ± i·acosh(ψ_lock/A): the singularity's distance from π/2.
    return np.arccosh(np.maximum(_psi_lock_distinct(eta, backend) / A, 1.0))


def _sine_branch_distances(be, phi_e, eta, A, om, tau_c, m):
    """Distances in φ of the Carreau branch points from φ_e and from π/2.

    The factor's argument g(φ) = τ_c AΩ cos φ · r̄'(A sin φ) vanishes at φ = π/2 (ψ̇ = 0)
    and, for θ0 = 0, at φ_e = 0; it branches where g = ±i, at |φ − φ0| ≈ |g(φ0) ∓ i|/|g'(φ0)|
    to first order.  +inf where there is no branch point (see carreau_branch_distance).
    """
    k = (np.asarray(m, float) - 1) / 2
    entire = (k >= 0) & (k == np.round(k))
    rate = np.abs(tau_c * A * om)
    ends = []
    for phi0 in (phi_e, np.full_like(phi_e, np.pi / 2)):
        sn, cs = np.sin(phi0), np.cos(phi0)
        psi0 = A * sn
        d1 = np.asarray(be.drbar_dpsi(psi0, eta), float)
        d2 = np.asarray(be.d2rbar_dpsi2(psi0, eta), float)
        g = rate * cs * d1
        dg = rate * (A * cs**2 * d2 - sn * d1)
        with np.errstate(divide="ignore", invalid="ignore"):
            dist = np.hypot(g, 1.0) / np.abs(dg)
        off = entire | (rate == 0) | ~np.isfinite(dist)
        ends.append(np.where(off, np.inf, dist))
    return ends


def _sine_carreau_quarters(be, phi_e, c, pars, rtol, backend, falling: bool = True):
    """Rising- and falling-quarter Carreau integrals as one batch on graded panels (the
    falling one only with ``falling``; else the rising one stands for both)."""
    u_eta, u_A, u_om, u_tf, u_tc, u_mr, u_m = pars
    near_a, near_b = _sine_branch_distances(be, phi_e, u_eta, u_A, u_om, u_tc, u_m)
    L = np.pi / 2 - phi_e
    # Toward π/2 the integrand vanishes like cos^(m+1) φ (ψ̇ → 0): the branch points there
    # need resolving only down to the panel whose share of W_D is below rtol; the lock's
    # (complex) distance c limits the grading too.
    share = np.abs(L) * rtol ** (1 / 3) * FIRST_SHARE
    far = np.minimum(c, np.clip(share, near_b, 10 * near_b))
    far = np.where(np.isfinite(near_b), far, c)
    lo, hi, owner = carreau_panels(phi_e, np.pi / 2, near_a, far, rtol)
    P = phi_e.size

    def f(phi, eta, A, om, tau_f, tau_c, mu_ratio, m, sign):
        cos = np.cos(phi)
        return be.Mbar_fluid_carreau(A * np.sin(phi), eta, sign * A * om * cos, tau_f,
                                     tau_c, mu_ratio, m) * (sign * A * cos)
    if not falling:
        res = integrate(f, phi_e, np.pi / 2, args=(*pars, 1.0), rtol=rtol,
                        panels=(lo, hi, owner), error="gauss")
        return res, res
    signs = np.concatenate([np.ones(P), -np.ones(P)])
    panels = (np.concatenate([lo, lo]), np.concatenate([hi, hi]),
              np.concatenate([owner, owner + P]))
    two = tuple(np.concatenate([p, p]) for p in pars) + (signs,)
    a2 = np.concatenate([phi_e, phi_e])
    res = integrate(f, a2, np.pi / 2, args=two, rtol=rtol, panels=panels, error="gauss")
    halves = []
    for part in (slice(0, P), slice(P, 2 * P)):
        halves.append(QuadResult(res.value[part], res.error[part], res.converged[part],
                                 res.n_intervals[part], res.n_calls, res.n_evals // 2))
    return halves[0], halves[1]


def falling_arc_mirrors_rising(fluid: str) -> bool:
    """Whether the generated M̄ of ``fluid`` is odd in ψ̇ (derive shows it symbolically
    and records it in the manifest): then M̄(ψ, −ψ̇)·(−ψ̇) = M̄(ψ, ψ̇)·ψ̇, and a sine
    load's falling quarter dissipates exactly what its rising quarter does."""
    entry = next((e for e in manifest() if e["name"] == f"Mbar_fluid_{fluid}"), None)
    return entry is not None and "psidot" in entry.get("odd_in", [])


def sine_energy(eta, theta0, amplitude, omega, K_s, *, fluid: str | None = "newtonian",
                tau_f=None, tau_c=None, mu_ratio=None, m=None, scales: bool = True,
                rtol: float = 1e-10, backend: str = "numpy") -> SineEnergy:
    """Energies of ψ = A sin(Ωt): first-quarter and whole-cycle W_D, RED, per point."""
    # The stored energy and engagement are those of the peak curvature A (ψ_end = A).
    be, arrays, engaged, psi_e, U = _prepared(backend, fluid, scales, eta, theta0, omega,
                                              amplitude, K_s, tau_f, tau_c, mu_ratio, m)
    eta, theta0, om, A, K_s, tau_f, tau_c, mu_ratio, m = arrays
    shape = eta.shape
    zeros = np.zeros(shape)
    stats: dict = {}
    if fluid is None:
        Wq, Wu, eq, eu, conv = zeros, zeros, zeros, zeros, np.ones(shape, bool)
    elif fluid in FLUID_MODELS:
        if fluid == "newtonian":
            # Separable: W = τ_f Ω · G_s(η, θ0, A); integrate G_s on distinct geometries.
            cols, inv = _unique_rows(eta, theta0, A)
            u_eta, u_th, u_A = cols
            pars = (u_eta, u_A, np.ones_like(u_A), np.ones_like(u_A))
        else:
            cols, inv = _unique_rows(eta, theta0, A, om, tau_f, tau_c, mu_ratio, m)
            u_eta, u_th, u_A = cols[:3]
            pars = (u_eta, u_A, *cols[3:])
        u_eng, u_pe = engagement(u_eta, u_th, u_A, backend)
        phi_e = np.where(u_eng, np.arcsin(np.clip(np.nan_to_num(u_pe) / u_A, 0.0, 1.0)),
                         np.pi / 2)
        c = _lock_phase_distance(u_eta, u_A, backend)
        # one quarter stands for both when the model's M̄_fluid is odd in ψ̇ (as derived)
        falling = not falling_arc_mirrors_rising(fluid)
        if fluid == "newtonian":
            up = integrate(_sine_integrand(be, fluid, 1.0), phi_e, np.pi / 2, args=pars,
                           rtol=rtol, singular_distance=c)
            down = (integrate(_sine_integrand(be, fluid, -1.0), phi_e, np.pi / 2, args=pars,
                              rtol=rtol, singular_distance=c) if falling else up)
        else:
            up, down = _sine_carreau_quarters(be, phi_e, c, pars, rtol, backend, falling)
        # ∫ M̄ ψ̇ dt = ∫ M̄·A cos φ dφ; Newtonian G_s was taken at Ω = τ_f = 1.
        if fluid == "newtonian":
            scale = tau_f * om
            Wq, Wu = scale * up.value[inv].reshape(shape), scale * down.value[inv].reshape(shape)
            eq = np.abs(scale) * up.error[inv].reshape(shape)
            eu = np.abs(scale) * down.error[inv].reshape(shape)
        else:
            Wq, Wu = up.value[inv].reshape(shape), down.value[inv].reshape(shape)
            eq, eu = up.error[inv].reshape(shape), down.error[inv].reshape(shape)
        conv = (up.converged & down.converged)[inv].reshape(shape)
        stats = {"distinct_points": int(u_eta.size),
                 "integrand_calls": up.n_calls + (down.n_calls if falling else 0),
                 "integrand_evals": up.n_evals + (down.n_evals if falling else 0),
                 "falling_quarter": "integrated" if falling else "mirrors the rising one"}
    else:
        raise ValueError(f"fluid must be None or one of {FLUID_MODELS}, got {fluid!r}")
    Wq = np.where(engaged, Wq, 0.0)
    Wc = np.where(engaged, Wq + Wu, 0.0)
    eq = np.where(engaged, eq, 0.0)
    ec = np.where(engaged, eq + eu, 0.0)
    red_q, _, red_q_err = _red(U, Wq, eq)
    red_c, _, red_c_err = _red(U, Wc, ec)
    return SineEnergy(U, Wq, Wc, red_q, red_c, psi_e, engaged, eq, ec, red_q_err, red_c_err,
                      conv, stats)


def red_sine_quarter(eta, theta0, amplitude, omega, K_s, tau_f, *, fluid: str = "newtonian",
                     tau_c=None, mu_ratio=None, m=None, rtol: float = 1e-10,
                     backend: str = "numpy") -> tuple[np.ndarray, np.ndarray]:
    """(RED over the first quarter, error estimate), vectorized (benchmark entry)."""
    e = sine_energy(eta, theta0, amplitude, omega, K_s, fluid=fluid, tau_f=tau_f, tau_c=tau_c,
                    mu_ratio=mu_ratio, m=m, rtol=rtol, backend=backend)
    return e.RED_quarter, e.RED_quarter_error


# ---------------------------------------------------------------- published method
def _matlab_heaviside(x):
    return np.where(x > 0, 1.0, np.where(x == 0, 0.5, 0.0))


def published_trapezoid_red(eta, theta0, K_s, tau_f, *, kind: str = "ramp", psidot=1.0,
                            psi_end=None, amplitude=None, omega=None, fluid: str = "newtonian",
                            tau_c=None, mu_ratio=None, m=None, points: int | None = None,
                            backend: str = "numpy") -> np.ndarray:
    """The authors' RED: trapz(ψ, M̄_fluid)/trapz(ψ, M̄_total) on uniform samples.

    Ramp: ψ = linspace(0, ψ_end, points=100).  Sine (first quarter): t = linspace(0, T/4,
    points=200), ψ = A sin(Ωt), ψ̇ = AΩ cos(Ωt).  MATLAB's heaviside(0) = 0.5 is used.
    Vectorized: parameters broadcast, samples run along a trailing axis.
    """
    be = get_backend(backend)
    if kind == "ramp":
        n = points or 100
        e = np.asarray(eta, float)
        pe = 0.9 / e if psi_end is None else np.asarray(psi_end, float)
        s = np.linspace(0.0, 1.0, n)
        psi = np.asarray(pe)[..., None] * s
        pdot = np.asarray(psidot, float)[..., None] * np.ones_like(psi)
    elif kind == "sine":
        n = points or 200
        e = np.asarray(eta, float)
        A = 0.9 / e if amplitude is None else np.asarray(amplitude, float)
        om = np.asarray(omega, float)
        T = 2 * np.pi / om
        t = (T / 4)[..., None] * np.linspace(0.0, 1.0, n)
        psi = np.asarray(A)[..., None] * np.sin(om[..., None] * t)
        pdot = np.asarray(A)[..., None] * om[..., None] * np.cos(om[..., None] * t)
    else:
        raise ValueError(f"kind must be 'ramp' or 'sine', got {kind!r}")
    ex = lambda v: np.asarray(v, float)[..., None]  # noqa: E731
    eta_, th0 = ex(eta), ex(theta0)
    Hv = _matlab_heaviside(be.theta(psi, eta_) - th0)
    if fluid == "newtonian":
        Mf = be.Mbar_fluid_newtonian(psi, eta_, pdot, ex(tau_f))
    else:
        Mf = be.Mbar_fluid_carreau(psi, eta_, pdot, ex(tau_f), ex(tau_c), ex(mu_ratio), ex(m))
    Mf = Mf * Hv
    Mt = be.Mbar_bending(psi) + be.Mbar_scales(psi, eta_, th0, ex(K_s)) * Hv + Mf
    return np.trapezoid(Mf, psi, axis=-1) / np.trapezoid(Mt, psi, axis=-1)


__all__ = ["RampEnergy", "SineEnergy", "engagement", "stored_energy", "ramp_geometry_integral",
           "ramp_energy", "red_ramp", "sine_energy", "red_sine_quarter",
           "published_trapezoid_red", "carreau_branch_distance", "FLUID_MODELS"]
