"""Stored energy U_el, dissipated work W_D, RED = W_D/(U_el + W_D) and β = U_el/W_D.

Every function takes the model as a list of registry effects and the values of their
arguments by name (arrays broadcast together: one entry per parameter point), and reads
everything else from the manifest: U_el is the sum of the stored effects' energies,
W_D the sum over every dissipated effect of ∫ M̄_effect dψ (``W_parts`` per effect).
Nothing loops over points in Python and nothing names an effect.

* Ramp (constant ψ̇ from 0 to ψ_end): engaged terms are integrated from ψ_e, the others
  from 0, so no integral straddles the engagement jump.  Where derive has shown a term to
  be a plain product of some arguments (``linear_in``: τ_f and ψ̇ for a film linear in
  its rate), the integral of the rest is taken once per distinct remaining row and
  scaled: a sweep of such terms over α_L, δ_L, μ0, E_B or ψ̇ costs one geometry integral
  in total.
* Sine ψ = A sin(Ωt): with φ = Ωt, the loading quarter dissipates
  ∫_{φ_e}^{π/2} M̄(A sin φ, AΩ cos φ)·A cos φ dφ; the unloading quarter is the same with
  ψ̇ → −ψ̇, equal to the loading one wherever derive has shown the term odd in ψ̇ (the
  manifest's ``odd_in``; then it is not integrated again).  RED_quarter is the paper's
  Fig. 7 quantity, RED_cycle = W_cycle/(U_el(A) + W_cycle).

Meshes are graded toward the locking singularity (W_D grows like 1/(1 − ψ/ψ_lock)) and,
where derive has found the term's rate law to branch at r̄' = ±i/c (the manifest's
``branch``: a rate law with a non-integer power), toward those branch points near ψ_e
(and near the quarter point of a sine, where ψ̇ → 0), so a sweep at rtol 1e-10 usually
needs one integrand call (one C call with the C backend), with |K15 − G7| plus the
rounding floor as the reported, conservative error; ``converged`` is judged on the
reported sums (:func:`meets`).  A non-finite or negative dissipated work is a one-line
:class:`ModelDomainError`.  Scales that never engage give engaged terms W = 0 exactly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..evaluators.backends import get_backend
from ..errors import ModelDomainError
from ..evaluators.registry import (DEFAULT_VARIANT, EffectInfo, args_for, call, infos_of,
                        effects as registry_effects)
from .geometry import Geometry, geometry, kinematic_values
from .memory_paths import ramp_state, sine_state
from .phase import phase_integrand
from .points import common_shape, distinct_points, on_varying_axes, unique_rows
from .quadrature import FIRST_SHARE, QuadResult, graded_panels, integrate, integrate_graded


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
    #: W of each dissipated effect (by effect name) and its error estimate
    W_parts: dict = field(default_factory=dict)
    W_parts_error: dict = field(default_factory=dict)
    #: the energy stored in effects with state at psi_end (a film's memory), in U_el too
    U_film: np.ndarray | float = 0.0
    U_film_error: np.ndarray | float = 0.0
    #: at one point with samples asked for: each stateful effect's ψ, state and M̄
    state_curves: dict = field(default_factory=dict)
    #: the worst relative energy-balance error of the state runs (0: none)
    state_balance: float = 0.0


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
    #: whole-cycle W of each dissipated effect (by effect name) and its error estimate
    W_parts: dict = field(default_factory=dict)
    W_parts_error: dict = field(default_factory=dict)
    #: the energy stored in effects with state at the peak (t = T/4), in U_peak too
    U_film: np.ndarray | float = 0.0
    U_film_error: np.ndarray | float = 0.0
    #: each stateful effect's periodic cycle (memory_paths.SineStateTerm), by name
    state_terms: dict = field(default_factory=dict)


def _infos(effects: Sequence[str], backend) -> list[EffectInfo]:
    """The effects of the backend's model (a scene's own law included)."""
    return infos_of(effects, get_backend(backend))


def _arrays(values: Mapping[str, Any]) -> dict[str, np.ndarray]:
    return {k: np.asarray(v, float) for k, v in values.items() if v is not None}


def _red(U, W, W_err):
    total = U + W
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        red = np.where(W > 0, W / total, 0.0)
        beta = np.where(W > 0, U / W, np.inf)
        # dRED/dW = U/(U+W)², formed as two ratios so that huge W cannot overflow
        red_err = np.where(W > 0, (U / total) * (W_err / total), 0.0)
    return red, beta, red_err


def grid_call(be, name: str, values: Mapping[str, Any], **given: Any) -> np.ndarray:
    """registry.call of an elementwise generated function on a grid of values, evaluated
    once per point of the grid axes its arguments vary along (points.on_varying_axes)
    and broadcast over the others."""
    args = args_for(be, name, values, **given)
    shape = common_shape([np.asarray(x) for x in args])
    return np.asarray(on_varying_axes(getattr(be, name), shape, *args), float)


def stored_energy_of(effects: Sequence[str], values: Mapping[str, Any], psi,
                     engaged_at: np.ndarray | None = None, backend: str = "numpy"):
    """U_el(ψ) = Σ of the stored effects' Ū, engaged ones only where ``engaged_at``."""
    be = get_backend(backend)
    u = np.zeros(np.shape(psi))
    for info in _infos(effects, be):
        if not info.stored:
            continue
        term = grid_call(be, info.energy, values, psi=psi)  # once per θ0, not per ψ̇
        if info.engaged_only:
            term = np.where(engaged_at, term, 0.0)
        u = u + term
    return u


def _setup(effects, values, end, backend):
    infos = _infos(effects, backend)
    vals = _arrays(values)
    end = np.asarray(end, float)
    shape = common_shape([end, *vals.values()])
    engaged_terms = any(i.engaged_only for i in infos)
    geo = geometry(vals, end, shape, engagement=engaged_terms, backend=backend)
    U = stored_energy_of(effects, vals, np.broadcast_to(end, shape), geo.engaged_at_end,
                         backend)
    return infos, vals, end, shape, geo, np.broadcast_to(U, shape)


# ---------------------------------------------------------------- branch points
def _entire(exponent) -> np.ndarray:
    """The power (1 + z²)^k is a polynomial (no branch point) for k = 0, 1, 2, ..."""
    k = np.asarray(exponent, float)
    return (k >= 0) & (k == np.round(k))


def branch_distance(info: EffectInfo, psi0, values: Mapping[str, Any], backend: str = "numpy"):
    """Distance from ψ0 of the nearest branch points of the term's rate law.

    The law branches where r̄' = ±i/c (c = the manifest's ``branch`` rate, a time scale
    times |ψ̇|); linearising r̄' about ψ0 gives |ψ − ψ0| ≈ |r̄'(ψ0) ∓ i/c|/|r̄''(ψ0)|
    (≈ 1/(c r̄''(0)) at ψ0 = 0, where r̄'(0) = 0).  +inf where there is none (an integer
    exponent, c = 0, r̄''(ψ0) = 0) or the term has no branch information.
    """
    psi0 = np.asarray(psi0, float)
    if not info.branch:
        return np.full(psi0.shape, np.inf)
    be = get_backend(backend)
    kin = kinematic_values(values)
    # the kinematics' derivatives once per θ0 of a (θ0, ψ̇) chunk, the rate once per ψ̇
    d1 = grid_call(be, "drbar_dpsi", kin, psi=psi0)
    d2 = np.abs(grid_call(be, "d2rbar_dpsi2", kin, psi=psi0))
    rate = np.abs(grid_call(be, info.branch["rate"], values))
    k = call(be, info.branch["exponent"], values)
    with np.errstate(divide="ignore", invalid="ignore"):
        dist = np.asarray(np.hypot(d1, 1.0 / rate))
        dist /= d2  # in place: the one array of the grid's size here
    np.copyto(dist, np.inf, where=~np.isfinite(dist))
    off = _entire(k) | (rate == 0)  # on the rows of the rate: no pass over the grid
    return np.where(off, np.inf, dist) if off.any() else dist


# ---------------------------------------------------------------- ramp
def _factor(info: EffectInfo, vals: Mapping[str, np.ndarray], skip=()) -> tuple[list, Any]:
    """(plain factors of the term, their product) among its arguments."""
    names = [n for n in info.linear_in if n not in skip]
    prod = 1.0
    for n in names:
        prod = prod * vals[n]
    return names, prod


def _ramp_term(be, info: EffectInfo, vals, shape, a, b, lock, rtol, backend):
    """∫_a^b M̄_info dψ per point: (value, error, converged, stats)."""
    fn = getattr(be, info.moment)
    rest = list(info.moment_args[1:])
    lin, prod = _factor(info, vals)
    pars = [1.0 if n in lin else vals[n] for n in rest]
    pars = [np.asarray(p, float) for p in pars]
    if info.branch:
        # on the grid, before its distinct rows are taken, where the factors of the
        # distance that depend on the geometry alone are evaluated once per geometry row;
        # it is a function of the integrand's arguments, so it splits no row
        near = np.broadcast_to(branch_distance(
            info, a, {**vals, **dict(zip(rest, pars))}, backend), shape)
        cols, inv = distinct_points(shape, a, b, lock, near, *pars)
        ua, ub, uc, unear, *upars = cols
        res = integrate_graded(fn, ua, ub, unear, uc, args=tuple(upars), rtol=rtol)
    else:
        cols, inv = distinct_points(shape, a, b, lock, *pars)
        ua, ub, uc, *upars = cols
        res = integrate(fn, ua, ub, args=tuple(upars), rtol=rtol, singular_distance=uc)

    def back(x):
        x = np.asarray(x).reshape(-1)
        return (x if inv is None else x[inv]).reshape(shape)
    W, err, conv = (back(v) for v in (res.value, res.error, res.converged))
    stats = {"distinct_points": int(np.size(res.value)), "integrand_calls": res.n_calls,
             "integrand_evals": res.n_evals}
    return W * prod, err * np.abs(prod), conv, stats


def _row_values(vals, names, row_pars) -> dict:
    """Values for evaluating helper functions on the distinct rows: the rows' own columns
    where they vary, the shared values otherwise."""
    out = {k: v for k, v in vals.items() if np.size(v) == 1}
    out.update(dict(zip(names, row_pars)))
    return out


def ramp(effects: Sequence[str], values: Mapping[str, Any], psi_end, *,
         rtol: float = 1e-10, backend: str = "numpy", samples=None) -> RampEnergy:
    """U_el, W_D (and W_parts), RED, β of ramps from 0 to ``psi_end`` at the rate
    ``values["psidot"]``, vectorized over the broadcast values; an effect with state
    (a film's memory, where its switch is nonzero) is integrated with it, its stored
    energy at the end in U_el (``samples``: its curves at those ψ, one point only)."""
    be = get_backend(backend)
    infos, vals, end, shape, geo, U = _setup(effects, values, psi_end, backend)
    W = np.zeros(shape)
    W_err = np.zeros(shape)
    conv = np.ones(shape, bool)
    parts, part_errs, stats = {}, {}, {}
    U_film, U_film_err, curves, balance = np.zeros(shape), np.zeros(shape), {}, 0.0
    lock = geo.psi_lock - end
    for info in infos:
        if not info.dissipated:
            continue
        a = geo.start(end) if info.engaged_only else np.zeros(shape)
        w, e, c, st = _ramp_term(be, info, vals, shape, a, np.broadcast_to(end, shape),
                                 np.broadcast_to(lock, shape), rtol, backend)
        if info.memory is not None and info.memory.active(vals):
            s = ramp_state(be, info, vals, shape, a, np.broadcast_to(end, shape), rtol,
                           samples)
            w, e, c = (np.where(s.active, x, y) for x, y in
                       ((s.W, w), (s.W_error, e), (s.converged, c)))
            u, ue = (np.where(geo.engaged, x, 0.0) for x in (s.U, s.U_error))
            U_film, U_film_err = U_film + u, U_film_err + ue
            curves[info.name] = s.curve
            balance = max(balance, s.balance)
            st = {**st, **s.stats}
        if info.engaged_only:
            w, e = np.where(geo.engaged, w, 0.0), np.where(geo.engaged, e, 0.0)
        _check_finite(info.name, w, e, end, geo.psi_lock)
        parts[info.name], part_errs[info.name] = w, e
        W, W_err, conv = W + w, W_err + e, conv & c
        stats = st if not stats else _merge(stats, st)
    conv = meets(W, W_err, rtol, conv)
    U = np.asarray(U, float) + U_film
    red, beta, red_err = _red(U, W, W_err)
    return RampEnergy(U, W, red, beta, geo.psi_e, geo.engaged,
                      W_err, red_err, conv, stats, parts, part_errs, U_film, U_film_err,
                      curves, balance)


def _merge(a: dict, b: dict) -> dict:
    return {k: a.get(k, 0) + b.get(k, 0) for k in set(a) | set(b)
            if isinstance(a.get(k, 0), int) and isinstance(b.get(k, 0), int)}


#: a relative error estimate this small is at the round-off floor of a sum of positive
#: panel values (the integrator stops at 50 eps·Σ|panel|; doubled for sums over the parts
#: and quarters), where no refinement can lower it
ROUNDOFF = 100 * np.finfo(float).eps


def meets(value, error, rtol: float, parts_converged=True) -> np.ndarray:
    """Whether an error estimate meets ``rtol``·|value| or, where the integrators stopped
    at the round-off floor (``parts_converged``), is within that floor: the one rule that
    makes ``converged`` and the reported estimate agree."""
    v = np.abs(np.asarray(value, float))
    e = np.asarray(error, float)
    with np.errstate(invalid="ignore", over="ignore"):
        ok = (e <= rtol * v) | (np.asarray(parts_converged, bool) & (e <= ROUNDOFF * v))
    return ok & np.isfinite(v) & np.isfinite(e)  # inf <= rtol·inf must not pass


def _check_finite(name: str, w, e, end=None, psi_lock=None, end_name: str = "psi_end") -> None:
    """A non-finite or negative dissipated work is a one-line error naming the cause,
    never a converged NaN: an end within rounding of ψ_lock (where the integrand is not
    finite in float64), an overflow of float64, or a law dissipating negative work."""
    w, e = np.asarray(w, float), np.asarray(e, float)
    bad = ~np.isfinite(w) | ~np.isfinite(e)
    n, size = int(np.count_nonzero(bad)), bad.size
    if n:
        where = f" at {n} of {size} points" if size > 1 else ""
        if end is not None and psi_lock is not None:
            with np.errstate(all="ignore"):
                gap = np.broadcast_to(1 - np.asarray(end, float) / psi_lock, bad.shape)[bad]
            if gap.size and np.nanmin(gap) < 1e-13:
                raise ModelDomainError(
                    f"the dissipated work of {name} is not finite{where}: {end_name} is "
                    f"within rounding of psi_lock (1 - {end_name}/psi_lock = "
                    f"{float(np.nanmin(gap)):.3g}); keep 1 - {end_name}/psi_lock >= 1e-13")
        kind = ("overflows float64 (above 1.8e308)" if np.all(np.isinf(w[bad]) |
                                                          np.isinf(e[bad]))
                else "is NaN (overflow or underflow of an intermediate of the rate law)")
        raise ModelDomainError(f"the dissipated work of {name} {kind}{where}")
    with np.errstate(invalid="ignore"):
        neg = w < -np.abs(e)
    if np.any(neg):
        raise ModelDomainError(
            f"the dissipated work of {name} is negative ({float(w[neg].min()):.3g}) at "
            f"{int(neg.sum())} of {neg.size} points: its law dissipates negative work for "
            "these parameters (outside the law's physical domain)")


# ---------------------------------------------------------------- sine
def lock_phase_distance(psi_lock, A):
    # A sin φ = ψ_lock at φ = π/2 ± i·acosh(ψ_lock/A): the singularity's distance from π/2
    # (+inf for an amplitude so small that the ratio overflows: no grading needed)
    with np.errstate(over="ignore", divide="ignore"):
        return np.arccosh(np.maximum(psi_lock / A, 1.0))


def _sine_branch_distances(be, info, phi_e, A, om, row_vals):
    """Distances in φ of the branch points from φ_e and from π/2.

    The law's argument g(φ) = c(AΩ) cos φ · r̄'(A sin φ) (c ∝ |ψ̇|) vanishes at φ = π/2
    (ψ̇ = 0) and, for ψ_e = 0, at φ_e = 0; it branches where g = ±i, at
    |φ − φ0| ≈ |g(φ0) ∓ i|/|g'(φ0)| to first order.  +inf where there is no branch point.
    """
    rate = np.abs(np.asarray(call(be, info.branch["rate"], row_vals, psidot=A * om), float))
    k = call(be, info.branch["exponent"], row_vals)
    kin = kinematic_values(row_vals)
    ends = []
    for phi0 in (phi_e, np.full_like(phi_e, np.pi / 2)):
        sn, cs = np.sin(phi0), np.cos(phi0)
        psi0 = A * sn
        d1 = np.asarray(call(be, "drbar_dpsi", kin, psi=psi0), float)
        d2 = np.asarray(call(be, "d2rbar_dpsi2", kin, psi=psi0), float)
        g = rate * cs * d1
        dg = rate * (A * cs**2 * d2 - sn * d1)
        with np.errstate(divide="ignore", invalid="ignore"):
            dist = np.hypot(g, 1.0) / np.abs(dg)
        off = _entire(k) | (rate == 0) | ~np.isfinite(dist)
        ends.append(np.where(off, np.inf, dist))
    return ends


def sine_panels(be, info: EffectInfo, phi_e, A, om, c, row_vals, rtol: float):
    """Starting panels (lo, hi, owner) over [φ_e, π/2] for a term whose rate law branches:
    graded toward the branch points near φ_e and near π/2 and toward the lock's phase
    distance ``c``."""
    near_a, near_b = _sine_branch_distances(be, info, phi_e, A, om, row_vals)
    L = np.pi / 2 - phi_e
    # Toward π/2 the integrand vanishes like cos^(m+1) φ (ψ̇ → 0): the branch points
    # there need resolving only down to the panel whose share of W is below rtol;
    # the lock's (complex) distance c limits the grading too.
    share = np.abs(L) * rtol ** (1 / 3) * FIRST_SHARE
    far = np.minimum(c, np.clip(share, near_b, 10 * near_b))
    far = np.where(np.isfinite(near_b), far, c)
    return graded_panels(phi_e, np.pi / 2, near_a, far, rtol)


def _sine_quarters(be, info, phi_e, A, om, c, rest, pars, row_vals, rtol, falling):
    """(rising, falling) quarter integrals of one term on the distinct rows: M̄ ψ̇ dt in
    the phase, ψ = A sin φ and ψ̇ = s A Ω cos φ, weighted by s A cos φ."""
    f = phase_integrand(be, info, rest)

    def quarter(s):  # the phase form's arguments after φ for the quarter of sign s
        return (A, om, 1.0, s, 0.0, s * A, *pars)
    if info.branch:
        lo, hi, owner = sine_panels(be, info, phi_e, A, om, c, row_vals, rtol)
        P = phi_e.size
        if not falling:
            res = integrate(f, phi_e, np.pi / 2, args=quarter(1.0), rtol=rtol,
                            panels=(lo, hi, owner), error="gauss")
            return res, res
        signs = np.concatenate([np.ones(P), -np.ones(P)])
        panels = (np.concatenate([lo, lo]), np.concatenate([hi, hi]),
                  np.concatenate([owner, owner + P]))
        two = tuple(np.concatenate([np.broadcast_to(p, (P,)), np.broadcast_to(p, (P,))])
                    for p in (A, om, *pars))
        A2, om2, *pars2 = two
        res = integrate(f, np.concatenate([phi_e, phi_e]), np.pi / 2,
                        args=(A2, om2, 1.0, signs, 0.0, signs * A2, *pars2),
                        rtol=rtol, panels=panels, error="gauss")
        halves = []
        for part in (slice(0, P), slice(P, 2 * P)):
            halves.append(QuadResult(res.value[part], res.error[part], res.converged[part],
                                     res.n_intervals[part], res.n_calls, res.n_evals // 2))
        return halves[0], halves[1]
    up = integrate(f, phi_e, np.pi / 2, args=quarter(1.0), rtol=rtol, singular_distance=c)
    down = (integrate(f, phi_e, np.pi / 2, args=quarter(-1.0), rtol=rtol,
                      singular_distance=c) if falling else up)
    return up, down


def falling_mirrors_rising(info: EffectInfo) -> bool:
    """Whether the term is odd in ψ̇ (derive shows it symbolically and records it in the
    manifest): then M̄(ψ, −ψ̇)·(−ψ̇) = M̄(ψ, ψ̇)·ψ̇, and a sine load's falling quarter
    dissipates exactly what its rising quarter does."""
    return "psidot" in info.odd_in


def sine(effects: Sequence[str], values: Mapping[str, Any], amplitude, omega, *,
         rtol: float = 1e-10, backend: str = "numpy", mirror: bool = True,
         samples=None) -> SineEnergy:
    """Energies of ψ = A sin(Ωt): first-quarter and whole-cycle W_D, RED, per point.
    ``mirror=False`` integrates every falling quarter, even of a term odd in ψ̇ (a check
    of the symmetry the default relies on).  An effect with state is taken on its
    periodic cycle, its stored energy at the peak in U_peak (``samples``: times of the
    cycle for its curves, one point only)."""
    be = get_backend(backend)
    # The stored energy and engagement are those of the peak curvature A (ψ_end = A).
    infos, vals, A, shape, geo, U = _setup(effects, values, amplitude, backend)
    om = np.asarray(omega, float)
    shape = np.broadcast_shapes(shape, om.shape)
    A_b = np.broadcast_to(A, shape)
    Wq = np.zeros(shape)
    Wc = np.zeros(shape)
    eq = np.zeros(shape)
    ec = np.zeros(shape)
    conv = np.ones(shape, bool)
    parts, part_errs, stats = {}, {}, {}
    U_film, U_film_err, state_terms = np.zeros(shape), np.zeros(shape), {}
    for info in infos:
        if not info.dissipated:
            continue
        rest = [n for n in info.moment_args[1:] if n != "psidot"]
        lin, prod = _factor(info, vals, skip=("psidot",))
        rate_linear = "psidot" in info.linear_in
        pars = [1.0 if n in lin else vals[n] for n in rest]
        psi_e = (np.where(geo.engaged, geo.psi_e, A) if info.engaged_only
                 else np.zeros(np.shape(A)))
        om_col = np.ones(()) if info.rate_separable else om
        cols, inv = distinct_points(shape, A_b, np.broadcast_to(psi_e, shape),
                                    np.broadcast_to(geo.psi_lock, shape),
                                    om_col, *(np.asarray(p, float) for p in pars))
        cols = [np.atleast_1d(np.asarray(x, float)) for x in cols]
        P = max(x.size for x in cols)
        uA, upe, upl, uom, *upars = (np.broadcast_to(x, (P,)) for x in cols)
        phi_e = np.where(upe < uA, np.arcsin(np.clip(np.nan_to_num(upe) / uA, 0.0, 1.0)),
                         np.pi / 2)
        c = lock_phase_distance(upl, uA)
        falling = not (mirror and falling_mirrors_rising(info))
        full_rest = list(info.moment_args[1:])
        row_vals = _row_values(vals, rest, upars)
        # the integrand's own argument list: psidot in its manifest slot, filled per node
        ipars = []
        it = iter(upars)
        for n in full_rest:
            ipars.append(np.zeros(P) if n == "psidot" else next(it))
        up, down = _sine_quarters(be, info, phi_e, uA, uom, c, full_rest, ipars, row_vals,
                                  rtol, falling)
        if not info.engaged_only:
            # a term active on both sides of ψ = 0 dissipates in the negative half too
            # (ψ = −A sin φ'), which the engaged terms never reach
            nu, nd = _sine_quarters(be, info, phi_e, -uA, uom, c, full_rest, ipars,
                                    row_vals, rtol, falling)
            up_neg = nu.value + nd.value
            up_neg_err = nu.error + nd.error
            neg_conv = nu.converged & nd.converged
        else:
            up_neg, up_neg_err, neg_conv = 0.0, 0.0, True

        def back(x):
            x = np.asarray(x).reshape(-1)
            return (x[inv] if inv is not None else x).reshape(shape)
        scale = prod * (om if rate_linear else 1.0)
        wq = back(up.value) * scale
        wu = back(down.value + up_neg) * scale
        e_q = back(up.error) * np.abs(scale)
        e_u = back(down.error + up_neg_err) * np.abs(scale)
        cv = back(up.converged & down.converged & neg_conv)
        if info.memory is not None and info.memory.active(vals):
            # on its periodic cycle: the quarter from t = 0 (ψ = 0 rising) to the peak,
            # the falling part the rest of the cycle (the state breaks the mirror)
            s = sine_state(be, info, vals, shape, A_b, np.broadcast_to(om, shape),
                           np.where(geo.engaged, geo.psi_e, np.inf) if info.engaged_only
                           else np.zeros(shape), rtol, samples)
            on = s.active
            wq, e_q = np.where(on, s.W_quarter, wq), np.where(on, s.W_quarter_error, e_q)
            wu = np.where(on, s.W_cycle - s.W_quarter, wu)
            e_u = np.where(on, s.W_cycle_error, e_u)
            cv = np.where(on, s.converged, cv)
            U_film, U_film_err = U_film + s.U_peak, U_film_err + s.U_peak_error
            state_terms[info.name] = s
        if info.engaged_only:
            on = np.broadcast_to(geo.engaged, shape)
            wq, wu, e_q, e_u = (np.where(on, x, 0.0) for x in (wq, wu, e_q, e_u))
        _check_finite(info.name, wq + wu, e_q + e_u, A, geo.psi_lock, "amplitude")
        parts[info.name], part_errs[info.name] = wq + wu, e_q + e_u
        Wq, Wc, eq, ec = Wq + wq, Wc + wq + wu, eq + e_q, ec + e_q + e_u
        conv &= cv
        st = {"distinct_points": int(P),
              "integrand_calls": up.n_calls + (down.n_calls if falling else 0),
              "integrand_evals": up.n_evals + (down.n_evals if falling else 0)}
        stats = st if not stats else _merge(stats, st)
        stats["falling_quarter"] = ("integrated" if falling else "mirrors the rising one")
    # judged on the reported sums, as ramp() does: the quarters' own flags may disagree
    # with the estimate of their sum
    conv = meets(Wq, eq, rtol, conv) & meets(Wc, ec, rtol, conv)
    Ub = np.broadcast_to(U, shape) + U_film
    red_q, _, red_q_err = _red(Ub, Wq, eq)
    red_c, _, red_c_err = _red(Ub, Wc, ec)
    return SineEnergy(np.asarray(Ub, float).copy(), Wq, Wc, red_q, red_c,
                      np.broadcast_to(geo.psi_e, shape).copy(),
                      np.broadcast_to(geo.engaged, shape).copy(), eq, ec, red_q_err,
                      red_c_err, conv, stats, parts, part_errs, U_film, U_film_err,
                      state_terms)


# ---------------------------------------------------------------- the paper's composition
#: ``fluid`` of the paper-signature wrappers: the registry's default variant of the film
DEFAULT_FLUID = DEFAULT_VARIANT


def paper_effects(fluid: str | None, scales: bool = True) -> tuple[str, ...]:
    """The paper's compositions by their scene names: the default stored effects (only
    those not needing engagement without ``scales``), plus the dissipated effect that is
    the variant ``fluid`` of its token (None: dry; DEFAULT_FLUID: the default variant)."""
    reg = registry_effects()
    out = [e.name for e in reg.values() if e.stored and e.default and
           (scales or not e.engaged_only)]
    if fluid is not None:
        match = [e.name for e in reg.values() if e.dissipated and e.variant and (
            e.variant == fluid or (fluid == DEFAULT_FLUID and e.default))]
        if not match:
            variants = [e.variant for e in reg.values() if e.dissipated and e.variant]
            raise ValueError(f"fluid must be None or one of {variants}, got {fluid!r}")
        out.append(match[0])
    return tuple(out)


def ramp_energy(eta, theta0, psidot, psi_end, K_s, *, fluid: str | None = DEFAULT_FLUID,
                scales: bool = True, rtol: float = 1e-10, backend: str = "numpy",
                **groups) -> RampEnergy:
    """:func:`ramp` of the paper's composition with the paper's arguments (η, θ0, ψ̇,
    ψ_end, K_s and the fluid's groups by name)."""
    vals = {"eta": eta, "theta0": theta0, "psidot": psidot, "K_s": K_s,
            **{k: v for k, v in groups.items() if v is not None}}
    return ramp(paper_effects(fluid, scales), vals, psi_end, rtol=rtol, backend=backend)


def sine_energy(eta, theta0, amplitude, omega, K_s, *, fluid: str | None = DEFAULT_FLUID,
                scales: bool = True, rtol: float = 1e-10, backend: str = "numpy",
                **groups) -> SineEnergy:
    """:func:`sine` of the paper's composition with the paper's arguments."""
    vals = {"eta": eta, "theta0": theta0, "K_s": K_s,
            **{k: v for k, v in groups.items() if v is not None}}
    return sine(paper_effects(fluid, scales), vals, amplitude, omega, rtol=rtol,
                backend=backend)


def stored_energy(psi, eta=None, theta0=None, K_s=None, scales: bool = True,
                  backend: str = "numpy") -> np.ndarray:
    """U_el(ψ) of the paper's stored effects, engaged terms where θ(ψ) ≥ θ0."""
    effects = paper_effects(None, scales)
    vals = {k: v for k, v in (("eta", eta), ("theta0", theta0), ("K_s", K_s)) if v is not None}
    on = None
    if scales:
        on = np.asarray(call(get_backend(backend), "theta", vals, psi=psi)) >= theta0
    return stored_energy_of(effects, vals, psi, on, backend)


def red_ramp(eta, theta0, psidot, psi_end, K_s, tau_f, *, fluid: str = DEFAULT_FLUID,
             rtol: float = 1e-10, backend: str = "numpy", **groups):
    """(RED, error estimate) of ramps, vectorized over group arrays (benchmark entry)."""
    e = ramp_energy(eta, theta0, psidot, psi_end, K_s, fluid=fluid, tau_f=tau_f, rtol=rtol,
                    backend=backend, **groups)
    return e.RED, e.RED_error


def red_sine_quarter(eta, theta0, amplitude, omega, K_s, tau_f, *, fluid: str = DEFAULT_FLUID,
                     rtol: float = 1e-10, backend: str = "numpy", **groups):
    """(RED over the first quarter, error estimate), vectorized (benchmark entry)."""
    e = sine_energy(eta, theta0, amplitude, omega, K_s, fluid=fluid, tau_f=tau_f, rtol=rtol,
                    backend=backend, **groups)
    return e.RED_quarter, e.RED_quarter_error


def engagement(eta, theta0, psi_end, backend: str = "numpy"):
    """(engaged, ψ_e): engaged iff θ0 < θ(ψ_end); ψ_e = NaN where never engaged."""
    vals = {"eta": np.asarray(eta, float), "theta0": np.asarray(theta0, float)}
    shape = common_shape([np.asarray(psi_end, float), *vals.values()])
    g = geometry(vals, psi_end, shape, engagement=True, backend=backend)
    return g.engaged, g.psi_e


__all__ = ["RampEnergy", "SineEnergy", "ramp", "sine", "meets", "ROUNDOFF", "stored_energy_of",
           "branch_distance", "DEFAULT_FLUID", "sine_panels", "lock_phase_distance",
           "falling_mirrors_rising", "paper_effects", "ramp_energy", "sine_energy",
           "stored_energy", "red_ramp", "red_sine_quarter", "engagement", "Geometry",
           "unique_rows"]
