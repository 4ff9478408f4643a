"""Quadrature vectorized over parameter points: fixed Gauss–Legendre and adaptive Gauss–Kronrod.

Every integral here is a batch: P intervals [a_p, b_p] with P parameter sets, and the
integrand is called once per refinement round on a (intervals × nodes) array, never in a
Python loop over points.  The integrand signature is ``f(x, *args)`` where ``x`` has shape
(K, n) and each ``args[i]`` has shape (K, 1): the parameters of the interval's owner
(a float where every point shares the parameter, which spares the per-node gather).

:func:`integrate` is the adaptive, tolerance-driven integrator (Gauss–Kronrod 7–15 with
bisection).  Its starting mesh is graded geometrically toward ``b`` when a singularity of
the integrand is known to sit a distance ``c`` beyond ``b`` (W_D grows like
1/(1 − ψ/ψ_lock) toward locking), so that each sub-interval is a fixed fraction of its
distance to the singularity and Kronrod converges geometrically.  Callers put the
engagement point ψ_e at ``a``: no interval ever straddles the Heaviside jump.

:func:`graded_panels` builds a starting mesh graded toward both ends for an integrand
whose rate law branches: geometric panels from ``a`` scaled by the distance of its
branch points (≈ 1/(c r̄''(ψ_e)) for the branch rate c, close to the axis where r̄'
vanishes at ψ_e) and geometric panels toward the lock beyond ``b``; its panel counts
follow from rtol, and :func:`integrate` takes it through ``panels`` and refines only the
points that miss their tolerance.

:func:`integrate_graded` is the sweep entry point: that mesh and the adaptive rule in one
call.  Where the integrand is a generated C function it carries a C panel kernel
(``f.gk15``, used by :func:`integrate` for every round) and a driver (``f.graded``) that
builds the same mesh point by point and sums per point in C, so a sweep costs one call;
the points that miss their tolerance are then refined by :func:`integrate`.

Error estimate: Σ|K15 − G7| over the sub-intervals plus the conditioning floor of
:func:`conditioning` (what rounding the nodes costs, eps·Σ|x|·|Δf|, which both rules share
and so their difference cannot see; it dominates within ~1e-6 of locking).  |K15 − G7| is
the error of the 7-point Gauss rule, so it bounds the (much smaller) error of the returned
15-point Kronrod value from above; refinement is driven by it alone, and ``converged``
says whether the sum met ``max(atol, rtol·|value|)``.  ``error="quadpack"`` selects QUADPACK's qk15 estimate
instead (|K15 − G7| scaled down by (200|K15 − G7|/resasc)^1.5), which is closer to the
K15 error but a heuristic rather than a bound.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np

from .rules.gauss_kronrod import GAUSS7_WEIGHTS, KRONROD_NODES, KRONROD_WEIGHTS

#: indices of the 7 Gauss nodes inside the 15 Kronrod nodes, and their weights
_GAUSS_IDX = np.array([1, 3, 5, 7, 9, 11, 13])
#: columns: K15 weights and G7 weights on the 15 nodes (one matrix product gives both)
_KG_WEIGHTS = np.zeros((15, 2))
_KG_WEIGHTS[:, 0] = KRONROD_WEIGHTS
_KG_WEIGHTS[_GAUSS_IDX, 1] = GAUSS7_WEIGHTS
_KG_WEIGHTS_T = np.ascontiguousarray(_KG_WEIGHTS.T)


@dataclass
class QuadResult:
    """Integrals of a batch: value, error estimate, whether each met its tolerance."""

    value: np.ndarray
    error: np.ndarray
    converged: np.ndarray
    n_intervals: np.ndarray
    #: integrand calls (one per refinement round) and integrand evaluations in total
    n_calls: int
    n_evals: int

    @property
    def all_converged(self) -> bool:
        return bool(np.all(self.converged))


@lru_cache(maxsize=64)
def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights of the n-point Gauss–Legendre rule on [-1, 1]."""
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    x, w = np.polynomial.legendre.leggauss(n)
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


def _as_batch(a, b, args, keep_scalars: bool = False
              ) -> tuple[np.ndarray, np.ndarray, list, tuple]:
    arrays = [np.asarray(x, float) for x in (a, b, *args)]
    shape = np.broadcast_shapes(*(x.shape for x in arrays))
    size = math.prod(shape)
    flat = []
    for i, x in enumerate(arrays):
        if keep_scalars and i >= 2 and x.size == 1:
            # a parameter shared by every point travels as a scalar: no gather per node
            flat.append(float(x.reshape(-1)[0]))
        elif x.shape == shape:
            flat.append(np.ascontiguousarray(x).reshape(-1))
        else:
            flat.append(np.ascontiguousarray(np.broadcast_to(x, shape)).reshape(size))
    return flat[0], flat[1], flat[2:], shape


def _points(*values) -> tuple[tuple, list[np.ndarray]]:
    """(batch shape, values as 1-D arrays of size 1 or P): a sweep over the fluid keeps its
    shared values (a, b, the lock distance, the geometry) single, which spares copies and
    most of the work per point; other broadcastable shapes are broadcast and flattened."""
    arrays = [np.asarray(v, float) for v in values]
    sizes = {x.size for x in arrays if x.size != 1}
    if not sizes:
        return np.broadcast_shapes(*(x.shape for x in arrays)), [x.reshape(1) for x in arrays]
    if len(sizes) == 1 and all(x.size == 1 or x.ndim == 1 for x in arrays):
        return (sizes.pop(),), [x.reshape(-1) for x in arrays]
    shape = np.broadcast_shapes(*(x.shape for x in arrays))  # raises if incompatible
    return shape, [np.broadcast_to(x, shape).reshape(-1) for x in arrays]


def _check_rtol(rtol: float) -> None:
    if not (1e-15 <= rtol < 1):
        raise ValueError(f"rtol must be in [1e-15, 1), got {rtol!r}")


def fixed_gauss(f: Callable, a, b, n: int = 20, args: tuple = ()) -> np.ndarray:
    """∫_a^b f with the n-point Gauss–Legendre rule, one call on a (points × n) array."""
    a, b, pars, shape = _as_batch(a, b, args)
    x, w = gauss_legendre(n)
    mid, half = 0.5 * (a + b), 0.5 * (b - a)
    vals = f(mid[:, None] + half[:, None] * x, *(p[:, None] for p in pars))
    vals = np.broadcast_to(vals, (a.size, n))
    return (half * (vals @ w)).reshape(shape)


def graded_mesh(a, b, c, n: int) -> np.ndarray:
    """Break points (points × n+1) from a to b, geometric in the distance to b + c.

    ``c`` > 0 is the distance beyond ``b`` of the nearest singularity; c = inf gives a
    uniform mesh.  Each sub-interval then spans the same fraction of its distance to the
    singularity.
    """
    a, b, c = np.broadcast_arrays(*(np.asarray(v, float).reshape(-1) for v in (a, b, c)))
    k = np.arange(n + 1) / n
    uniform = a[:, None] + (b - a)[:, None] * k
    with np.errstate(divide="ignore", invalid="ignore"):
        s_a = (b - a) + c
        ratio = c / s_a
        geometric = (b + c)[:, None] - s_a[:, None] * ratio[:, None] ** k
    use_geo = np.isfinite(c) & (c > 0) & (ratio < 0.5)
    mesh = np.where(use_geo[:, None], geometric, uniform)
    mesh[:, 0], mesh[:, -1] = a, b
    return mesh


#: scale of the first panel's length relative to L·rtol^(1/3) (see graded_panels)
FIRST_SHARE = 10.0
#: panel growth away from the branch points and shrink factor toward the lock, at rtol 1e-10
PANEL_RATIO_NEAR = 8.0
PANEL_RATIO_LOCK = 0.5


def driver_options(rtol: float) -> tuple[float, ...]:
    """The options of a generated graded driver at ``rtol``: :func:`grading`'s, then the
    factor COND_FACTOR·eps of the round-off floor it computes from the end values,
    COND_FACTOR·eps·max(|a|, |b|)·(|f(a)| + |f(b)|) (see :func:`conditioning`)."""
    return (*grading(rtol), COND_FACTOR * np.finfo(float).eps)


def grading(rtol: float, first: float = 10.0, split: float = 0.25
            ) -> tuple[float, float, float, float, float]:
    """The options of graded_panels' mesh at ``rtol``: (q, r, first, split, share), q the
    growth away from the branch points, r the shrink toward the lock and share the first
    panel's length relative to the interval (the C mesh takes them in this order)."""
    digits = max(1.0, -math.log10(rtol))
    q = min(max(PANEL_RATIO_NEAR ** (10.0 / digits), 2.0), 1e3)
    r = min(max(PANEL_RATIO_LOCK ** (10.0 / digits), 0.05), 0.8)
    return q, r, float(first), float(split), rtol ** (1 / 3) * FIRST_SHARE


def graded_panels(a, b, near, far, rtol: float = 1e-10, first: float = 10.0,
                   split: float = 0.25) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Starting panels (lo, hi, owner) graded toward both ends of every [a_p, b_p].

    ``near`` is the distance from ``a`` of complex singularities close to the real axis
    (a rate law's branch points, ≈ 1/(c r̄''(ψ_e)) when r̄'(ψ_e) = 0), ``far`` the
    distance beyond ``b`` of a singularity on the axis (the lock).  Where ``first``·near
    < ``split``·(b − a), [a, a + split·L] is cut into a first panel [a, a + x0] and
    geometric panels of ratio ≤ q, so every panel sees the branch points at a fixed
    relative distance; x0 = L·rtol^(1/3)·FIRST_SHARE clipped to [near, first·near] (the
    first panel holds a share ≈ (x0/L)³ of the integral, so it may be coarse).  The rest,
    [a + split·L, b], is graded geometrically toward b + far, each panel ≥ r times the
    previous one's distance to it.  q and r follow from ``rtol`` (PANEL_RATIO_NEAR = 8 and
    PANEL_RATIO_LOCK = 0.5 at 1e-10, tuned so that Gauss-7 — whose error bounds the
    reported Kronrod-15 value — meets 1e-10 on the benchmark's ramp sweeps without
    refinement), so fewer digits cost fewer panels.  Panel counts differ per point: the
    result is flat, owner = point index.
    """
    shape, (a, b, near, far) = _points(a, b, near, far)
    P = math.prod(shape)
    if P == 0:
        return np.zeros(0), np.zeros(0), np.zeros(0, np.intp)
    q, r, first, split, share = grading(rtol, first, split)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        L = b - a
        positive = L > 0
        abs_L = np.abs(L)
        z = a + split * L
        # the first panel [a, a + x0] sees the branch points at relative distance
        # near/x0; it may be long (up to first·near) only while its share of the
        # integral (≈ (x0/L)³, r̄'² ∝ ψ²) keeps its error below rtol
        first_near = first * near
        x0 = np.minimum(np.maximum(abs_L * share, near), first_near)
        x0 = np.maximum(x0, split * 1e-10 * abs_L)
        graded = (first_near < split * abs_L) & positive  # False where near is inf or NaN
        span = split * L / x0
        n_left = np.where(graded, np.ceil(np.log(span) * (1 / math.log(q))), 0.0)
        s = b - z + far
        t = far / s
        to_lock = (far > 0) & (t < 0.5) & positive  # False where far is inf or NaN
        n_right = np.where(to_lock, np.maximum(1.0, np.ceil(np.log(t) * (1 / math.log(r)))),
                           1.0)
        # Flat breakpoints, point by point: a; a + x0·ratio^(k−1), k = 1 … n_l − 1
        # (graded points only); z; the lock side z_i, i = 1 … n_r − 1 (geometric toward
        # b + far, or uniform); each panel's hi is the next lo, and b ends the point.
        # The lock side depends on the geometry alone: one row when the sweep shares it.
        n_l = np.empty(P, np.intp)
        n_l[:] = n_left
        n_l += 1
        n_r = n_right.astype(np.intp)
        n_p = n_l + n_r
        start = np.cumsum(n_p) - n_p
        lo = np.empty(int(start[-1] + n_p[-1]))
        W = int(n_l.max())
        k = np.arange(W)
        # powers as exp(k·log): numpy's pow is scalar per element, exp is vectorized
        left = a[:, None] + x0[:, None] * np.exp(np.multiply.outer(
            np.log(span) / np.maximum(n_left, 1.0), k - 1.0))
        on = k < n_l[:, None]
        lo[(start[:, None] + k)[on]] = np.broadcast_to(left, on.shape)[on]
        lo[start] = a
        R = int(n_r.max())
        jr = np.arange(R)
        frac = jr / n_r[:, None]
        geometric = (b + far)[:, None] - s[:, None] * np.exp(np.log(t)[:, None] * frac)
        if to_lock.all():
            right = geometric
        else:
            right = np.where(to_lock[:, None], geometric, z[:, None] + (b - z)[:, None] * frac)
        right[:, 0] = z
        pos = (start + n_l)[:, None] + jr
        if R > 1 and n_r.size > 1 and not np.all(n_r == R):
            on_r = jr < n_r[:, None]
            lo[pos[on_r]] = np.broadcast_to(right, pos.shape)[on_r]
        else:
            lo[pos] = right
    hi = np.empty_like(lo)
    hi[:-1] = lo[1:]
    hi[start + n_p - 1] = b
    owner = np.repeat(np.arange(P), n_p)
    return lo, hi, owner


#: sub-intervals per integrand call: bounds the temporaries of the generated code
#: (~1e6 nodes) while keeping every call a large vectorized batch
CHUNK = 65536


#: error models of one Kronrod panel (see :func:`integrate`)
ERROR_MODELS = ("gauss", "quadpack")


def _per_row(p, owner: np.ndarray):
    """The owners' parameter as a column, or a scalar when all points share it (sweeps
    hold most groups fixed; a scalar spares the gather and the evaluator's broadcast)."""
    if isinstance(p, float):
        return p
    if p.size and p[0] == p[-1] and np.all(p == p[0]):
        return float(p[0])
    return p[owner][:, None]


def _kronrod(f, lo, hi, pars, owner, error: str = "gauss"):
    if lo.size > CHUNK:
        parts = [_kronrod(f, lo[i:i + CHUNK], hi[i:i + CHUNK], pars, owner[i:i + CHUNK],
                          error)
                 for i in range(0, lo.size, CHUNK)]
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
    kernel = getattr(f, "gk15", None)
    if kernel is not None and error == "gauss":
        # the generated C kernel: the same rule and error, without per-node arrays
        return kernel(lo, hi, owner, *pars)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    x = np.multiply.outer(half, KRONROD_NODES)
    x += mid[:, None]
    vals = f(x, *(_per_row(p, owner) for p in pars))
    vals = np.asarray(vals, float)
    if vals.shape != x.shape:
        vals = np.broadcast_to(vals, x.shape)
    # einsum, not matmul: a BLAS product this small wakes BLAS worker threads, whose
    # spinning afterwards costs more than the product itself on a loaded machine
    kg = np.einsum("ij,kj->ik", vals, _KG_WEIGHTS_T)
    k15 = half * kg[:, 0]
    g7 = half * kg[:, 1]
    with np.errstate(invalid="ignore"):  # inf − inf: set to inf below
        err = np.abs(k15 - g7)
    if error == "quadpack":
        # QUADPACK qk15: scale |K15 − G7| by (200|K15 − G7|/resasc)^1.5 ≤ 1, resasc the
        # K15 integral of |f − mean f| (a smoothness measure); K15 converges about 3/2
        # times faster than G7, which this power models.  Floor: 50 eps ∫|f|.
        mean = 0.5 * (vals @ KRONROD_WEIGHTS)
        resasc = np.abs(half) * (np.abs(vals - mean[:, None]) @ KRONROD_WEIGHTS)
        resabs = np.abs(half) * (np.abs(vals) @ KRONROD_WEIGHTS)
        with np.errstate(divide="ignore", invalid="ignore"):
            scaled = resasc * np.minimum(1.0, (200.0 * err / resasc) ** 1.5)
        err = np.where((resasc > 0) & (err > 0), scaled, err)
        err = np.maximum(err, 50 * np.finfo(float).eps * resabs)
    # A non-finite integrand value is an unbounded error: the interval keeps splitting
    # and, if it never becomes finite, the owner is reported as not converged.
    bad = ~np.isfinite(k15)
    if bad.any():
        err[bad] = np.inf
    return k15, err


def panel_share(lo, hi, owner, length) -> np.ndarray:
    """Each panel's length as a share of its owner's interval (1 for an empty interval)."""
    own = length[owner]
    return np.where(own > 0, np.abs(hi - lo) / np.where(own > 0, own, 1.0), 1.0)


def splittable(lo, hi) -> np.ndarray:
    """Panels wider than the resolution of floating point (64 ulp): the others stay."""
    return np.abs(hi - lo) > 64 * np.finfo(float).eps * np.maximum(np.abs(lo), np.abs(hi))


def bisect(lo, hi, owner, split):
    """(keep, new lo, new hi, new owner): the ``split`` panels cut in two halves."""
    mid = 0.5 * (lo[split] + hi[split])
    return (~split, np.concatenate([lo[split], mid]), np.concatenate([mid, hi[split]]),
            np.concatenate([owner[split], owner[split]]))


def refine(lo, hi, owner, val, err, split, kronrod: Callable):
    """One refinement round: the ``split`` panels bisected and their halves integrated by
    ``kronrod(lo, hi, owner) -> (values, errors)``, kept panels first; ``val`` and ``err``
    hold the panels along their last axis (one row per output for several).  Returns the
    new (lo, hi, owner, val, err) and the number of new panels."""
    keep, new_lo, new_hi, new_owner = bisect(lo, hi, owner, split)
    nv, ne = kronrod(new_lo, new_hi, new_owner)
    return (np.concatenate([lo[keep], new_lo]), np.concatenate([hi[keep], new_hi]),
            np.concatenate([owner[keep], new_owner]),
            np.concatenate([val[..., keep], nv], axis=-1),
            np.concatenate([err[..., keep], ne], axis=-1)), new_lo.size


def integrate(f: Callable, a, b, *, args: tuple = (), rtol: float = 1e-10,
              atol: float = 0.0, singular_distance=None, initial_intervals: int = 4,
              max_rounds: int = 60, max_intervals: int = 4000, panels=None,
              error: str = "gauss", floor_ends: bool = True) -> QuadResult:
    """Adaptive ∫_a^b f(x, *args) dx for a batch of intervals, to max(atol, rtol·|value|).

    ``a``, ``b`` and ``args`` broadcast to one batch shape; ``singular_distance`` (same
    shape, or None) grades the starting mesh toward ``b`` (see :func:`graded_mesh`).
    Each round evaluates the Kronrod rule on all new sub-intervals in one call of ``f``
    (in blocks of :data:`CHUNK` sub-intervals for very large batches) and bisects, for
    every owner not yet within tolerance, the sub-intervals whose error exceeds their
    length's share of that tolerance.

    ``panels`` = (lo, hi, owner), flat arrays of a starting mesh (e.g. from
    :func:`graded_panels`), replaces the graded start.  ``error`` "gauss" reports
    Σ|K15 − G7| (an upper bound of the returned K15 value's error as long as K15 beats
    G7); "quadpack" reports QUADPACK's qk15 estimate (|K15 − G7| scaled by
    (200|K15 − G7|/resasc)^1.5), closer to the K15 error itself.  Both add the
    conditioning floor (:func:`conditioning`); ``floor_ends=False`` leaves out its end
    terms, for intervals that are consecutive pieces of one path (their shared ends'
    rounding telescopes in the path's sum).
    """
    _check_rtol(rtol)
    if error not in ERROR_MODELS:
        raise ValueError(f"error must be one of {ERROR_MODELS}, got {error!r}")
    a, b, pars, shape = _as_batch(a, b, args, keep_scalars=True)
    P = a.size
    if panels is None:
        c = np.full(P, np.inf) if singular_distance is None else np.broadcast_to(
            np.asarray(singular_distance, float), shape).reshape(-1)
        S = max(1, int(initial_intervals))
        mesh = graded_mesh(a, b, c, S)
        owner = np.repeat(np.arange(P), S)
        lo, hi = mesh[:, :-1].reshape(-1), mesh[:, 1:].reshape(-1)
    else:
        lo, hi, owner = (np.asarray(v) for v in panels)
        lo, hi = lo.astype(float, copy=False), hi.astype(float, copy=False)
        owner = owner.astype(np.intp, copy=False)
        if not (lo.shape == hi.shape == owner.shape) or (owner.size and (
                owner.min() < 0 or owner.max() >= P)):
            raise ValueError("panels must be flat (lo, hi, owner) arrays with owners in "
                             f"[0, {P})")
        # a point without panels would silently integrate to 0
        bare = (np.bincount(owner, minlength=P) == 0) & (a != b)
        if bare.any():
            raise ValueError(f"panels cover no part of [a, b] for point {int(np.argmax(bare))} "
                             f"(of {P}): give every point with a != b its panels")
    val, err = _kronrod(f, lo, hi, pars, owner, error)
    n_calls, n_evals = 1, lo.size * 15
    length = None
    for _ in range(max_rounds):
        total, total_err, converged, tol = _judge(owner, val, err, P, rtol, atol)
        if converged.all() or lo.size >= max_intervals * max(P, 1):
            break
        if length is None:
            length = np.abs(b - a)
        split = (~converged[owner]) & (err > 0.5 * tol[owner] * panel_share(lo, hi, owner,
                                                                             length))
        split &= splittable(lo, hi)
        if not split.any():
            break
        (lo, hi, owner, val, err), added = refine(
            lo, hi, owner, val, err, split,
            lambda l, h, o: _kronrod(f, l, h, pars, o, error))
        n_calls += 1
        n_evals += added * 15
    # Refinement above judged the quadrature error alone (splitting cannot lower what the
    # rounding of the nodes costs); the reported error adds that conditioning floor, and
    # convergence is judged once more on the sum.
    total, total_err, converged, _ = _judge(owner, val, err, P, rtol, atol,
                                            conditioning(owner, lo, hi, val, P,
                                                         floor_ends))
    counts = np.bincount(owner, minlength=P)
    return QuadResult(total.reshape(shape), total_err.reshape(shape),
                      converged.reshape(shape), counts.reshape(shape), n_calls, n_evals)


def integrate_graded(f: Callable, a, b, near, far, *, args: tuple = (), rtol: float = 1e-10,
                     atol: float = 0.0) -> QuadResult:
    """∫_a^b f(x, *args) dx per point, from graded_panels' mesh, refined where needed.

    The same result as ``integrate(f, a, b, args=args, rtol=rtol, panels=graded_panels(a,
    b, near, far, rtol))`` with one mesh for every point of the broadcast batch.  When
    ``f`` carries a generated C driver (``f.graded``), the starting mesh is built and
    integrated point by point in one C call, and only the points that miss their
    tolerance go through :func:`integrate`.
    """
    _check_rtol(rtol)
    shape, arrays = _points(a, b, near, far, *args)
    P = math.prod(shape)
    driver = getattr(f, "graded", None)
    if driver is None:
        res = _on_panels(f, P, arrays, rtol, atol)
        return QuadResult(*(v.reshape(shape) for v in (res.value, res.error, res.converged,
                                                       res.n_intervals)),
                          res.n_calls, res.n_evals)
    value, error, abs_value, floor, panels = driver(*arrays[:4], driver_options(rtol),
                                                    *arrays[4:])
    # The driver returns sums only, and the conditioning floor from the end values (exact
    # for an integrand monotone toward a singularity beyond b); where that floor is not
    # negligible the point goes through the NumPy-driven path, which takes it from every
    # panel.
    error = error + floor
    converged, tol = _met(value, error, rtol, atol, lambda: abs_value)
    n_calls, n_evals = 2, 15 * int(panels.sum()) + 2 * P  # corrected below if a mesh did not fit
    redo_mask = ~converged | ~(floor <= 0.01 * tol)
    if redo_mask.any():
        # refine what is left on the NumPy-driven path
        redo = np.flatnonzero(redo_mask)
        n_evals += 15 * int(np.count_nonzero(panels < 0))  # the −1 of each unfitted mesh
        res = _on_panels(f, redo.size, [np.broadcast_to(x, (P,))[redo] for x in arrays],
                         rtol, atol)
        value[redo], error[redo], converged[redo] = res.value, res.error, res.converged
        panels[redo] = res.n_intervals
        n_calls += res.n_calls
        n_evals += res.n_evals
    return QuadResult(value.reshape(shape), error.reshape(shape), converged.reshape(shape),
                      panels.reshape(shape), n_calls, n_evals)


def _on_panels(f: Callable, P: int, arrays: list, rtol: float, atol: float) -> QuadResult:
    """integrate() of P points from graded_panels' mesh; ``arrays`` = (a, b, near, far,
    *args), each of size 1 or P.  near carries the batch into the mesh (one panel set per
    point even where it is shared) and a into integrate(); b and far stay shared."""
    a, b, near, far, *args = arrays
    panels = graded_panels(a, b, np.broadcast_to(near, (P,)), far, rtol)
    return integrate(f, np.broadcast_to(a, (P,)), b, args=tuple(args), rtol=rtol, atol=atol,
                     panels=panels, error="gauss")


#: factor of the conditioning floor (see :func:`conditioning`): each node is rounded by at
#: most ½ ulp and each panel's midpoint by ½ ulp more (a shift of the whole panel), and a
#: stable evaluator adds about one ulp of its input; 4 covers the three with margin
COND_FACTOR = 1.0


def conditioning(owner, lo, hi, val, P: int, ends: bool = True) -> np.ndarray:
    """Per point, the error that rounding alone costs: COND_FACTOR·eps·Σ|x|·|Δf|.

    A node is a float, so the rule integrates f at x(1 + δ), |δ| ≤ eps/2, and a stable
    evaluator of f adds about as much; the sum is ≈ eps·∫|x f'(x)| dx ≤ eps·max|x|·TV(f).
    That is what no refinement can lower and what |K15 − G7| cannot see (the two rules
    share the rounded nodes); it dominates near a singularity beyond b (the lock: f ~
    1/(b + c − x) gives ≈ eps·|b|·|f(b)|, relative eps/(1 − ψ/ψ_lock)/log).  TV(f) is
    taken from the panel means (jumps between neighbours, and |mean| at both ends for
    the rise inside the end panels and the rounding of a and b themselves; ``ends`` =
    False counts the jumps between panels only).  ``val`` may hold several integrands
    (outputs × panels on the same panels): one floor per output and point.
    """
    val = np.asarray(val)
    if lo.size == 0:
        return np.zeros(val.shape[:-1] + (P,))
    d_own, d_lo = np.diff(owner), np.diff(lo)
    if not np.all((d_own > 0) | ((d_own == 0) & (d_lo > 0))):
        order = np.lexsort((lo, owner))
        owner, lo, hi, val = owner[order], lo[order], hi[order], val[..., order]
    length = hi - lo
    with np.errstate(divide="ignore", invalid="ignore"):
        mean = np.where(length != 0, val / np.where(length != 0, length, 1.0), 0.0)
    x = np.maximum(np.abs(lo), np.abs(hi))
    first = np.ones(lo.size, bool)
    first[1:] = owner[1:] != owner[:-1]
    last = np.ones(lo.size, bool)
    last[:-1] = first[1:]
    jump = np.where(first, np.abs(mean) if ends else 0.0, 0.0)
    jump[..., 1:] = np.where(first[1:], jump[..., 1:], np.abs(mean[..., 1:] - mean[..., :-1]))
    xj = x.copy()
    xj[1:] = np.where(first[1:], x[1:], np.maximum(x[1:], x[:-1]))
    tv_x = xj * jump + (np.where(last, x * np.abs(mean), 0.0) if ends else 0.0)
    scale = COND_FACTOR * np.finfo(float).eps
    if tv_x.ndim == 1:
        return scale * np.bincount(owner, tv_x, minlength=P)
    return scale * np.stack([np.bincount(owner, t, minlength=P) for t in tv_x])


def _judge(owner, val, err, P: int, rtol: float, atol: float, floor=None):
    """Per-owner totals, error sums (plus ``floor``), tolerances and whether each met its
    tolerance."""
    total = np.bincount(owner, val, minlength=P)
    total_err = np.bincount(owner, err, minlength=P)
    if floor is not None:
        total_err = total_err + floor
    converged, tol = _met(total, total_err, rtol, atol,
                          lambda: np.bincount(owner, np.abs(val), minlength=P))
    return total, total_err, converged, tol


def _met(total, total_err, rtol: float, atol: float, abs_sum: Callable[[], np.ndarray]):
    """(converged, tol) per point: the error within max(atol, rtol·|total|), or at the
    round-off floor 50 eps·Σ|panel values| (``abs_sum``, evaluated only when needed)."""
    tol = np.maximum(atol, rtol * np.abs(total))
    converged = total_err <= tol
    if not converged.all():
        # an error at the level of summation noise cannot shrink further
        floor = 50 * np.finfo(float).eps * abs_sum()
        converged |= (total_err <= floor) & np.isfinite(total_err)
    return converged, tol


def trapezoid(y, x, axis: int = -1) -> np.ndarray:
    """The trapezoid rule (the published scripts' quadrature), for comparisons."""
    return np.trapezoid(y, x, axis=axis)


__all__ = ["QuadResult", "gauss_legendre", "fixed_gauss", "graded_mesh", "graded_panels",
           "refine",
           "grading", "integrate", "integrate_graded", "ERROR_MODELS",
           "trapezoid", "KRONROD_NODES", "KRONROD_WEIGHTS", "GAUSS7_WEIGHTS"]
