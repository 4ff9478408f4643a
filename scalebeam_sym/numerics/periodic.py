"""Periodic orbits of a forced flow by shooting, continued in the forcing frequency by pseudo-arclength, with their Floquet multipliers.

Arrays in, arrays out: the caller gives the flow map ``flow(z, r) -> (z_T, extra)``, the
state z (size n) after one forcing period T = 2π/r started from z at the forcing's phase
0, and anything else it computed on the way (``extra``, kept with the point).  A periodic
state is a root of G(z, r) = flow(z, r) − z.

* The monodromy M = ∂z_T/∂z and ∂z_T/∂r are central differences of the flow map, with the
  step h = rtol^(1/3) × scale.  The flow is integrated to a relative accuracy of about
  rtol, so a difference quotient errs by rtol/h from the integration and by h² from the
  truncation: h = rtol^(1/3) balances the two, and M is good to about rtol^(2/3) (2e-7 at
  rtol 1e-10), which is ample for Newton (its fixed point is set by the residual, not by
  the Jacobian) and for the multipliers' distance from the unit circle.  Differences of
  the flow map (rather than variational equations) need no derivative of the right-hand
  side and take the jumps of a piecewise-smooth right-hand side (the engagement of the
  scales) through the flow itself: where the orbit crosses a switching surface
  transversally the flow map is smooth, its saltation included.
* Continuation: in the scaled variables u = (z/Z, r/R) the tangent is the null vector of
  [∂G/∂z Z, ∂G/∂r R]; a predictor step ds along it and a corrector on G = 0 with
  t·(u − u_pred) = 0, which passes folds where Ω goes back.  The corrector starts from
  the Jacobian of the predicted point (the derivative of (G/Z, t·(u − u_pred)) in u) and
  updates it by Broyden's rank-one rule at every iteration (one flow each): where the
  period is long against the natural one the monodromy turns quickly with r (by the
  free motion's phase over T = 2π/r), and the last point's Jacobian is stale within a
  step there.  The step grows after an easy corrector, shrinks after a hard one, and
  is halved and retried where the corrector fails.  Z is the largest |z| met so far, so
  the points spread evenly on the response curve as it is drawn.
* Stability: the eigenvalues of M (Floquet multipliers); stable where all lie inside the
  unit circle.
* Failures are bounded and told: a flow that cannot be evaluated at a state raises
  :class:`FlowFailed`, after which Newton halves its correction (at most
  ``NEWTON_BACKTRACKS`` times) and the continuation its step; Newton takes at most
  ``NEWTON_ITERATIONS`` iterations from each of at most ``FIRST_TRIES`` starts, and a
  step is halved at most ``MAX_HALVINGS`` times before the curve stops, with
  :attr:`Curve.stopped` saying where and why.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

Flow = Callable[[np.ndarray, float], "tuple[np.ndarray, Any]"]

#: Newton's iterations on one periodic state: it converges quadratically from a start in
#: its basin (6 to 7 iterations measured from the linear response, or from rest, on the
#: built-in scene), so more than twice that is a start outside it
NEWTON_ITERATIONS = 12
#: halvings of a Newton correction whose state the flow cannot take (past a bound of the
#: right-hand side's domain): 1/16 of a correction that overshoots by that much is a
#: start that Newton does not bring nearer anyway
NEWTON_BACKTRACKS = 4
#: starts tried for the first point of a curve (the caller's, in its order)
FIRST_TRIES = 2
#: halvings of one continuation step before the curve stops: each costs a Jacobian and
#: up to 7 corrector flows, and a step 1/2^8 of the last one that still fails is a curve
#: the continuation cannot follow at this accuracy, not a step too long
MAX_HALVINGS = 8


class FlowFailed(Exception):
    """The flow map cannot be evaluated from this state (e.g. outside the domain of the
    right-hand side, or the integration stopped short of the period); the message says
    why."""


@dataclass
class OrbitPoint:
    """One periodic state on the curve."""

    z: np.ndarray
    r: float
    extra: Any
    #: the monodromy matrix ∂z_T/∂z and ∂z_T/∂r at the point
    monodromy: np.ndarray
    dr: np.ndarray
    #: |G| after the last correction, relative to the state's scale
    residual: float
    iterations: int
    converged: bool

    @property
    def multipliers(self) -> np.ndarray:
        return np.linalg.eigvals(self.monodromy)

    @property
    def stable(self) -> bool:
        return bool(np.max(np.abs(self.multipliers)) < 1.0)


@dataclass
class Curve:
    points: list[OrbitPoint] = field(default_factory=list)
    #: why the continuation stopped ("" when it reached the end of the range)
    stopped: str = ""
    flows: int = 0


class _Counted:
    def __init__(self, flow: Flow):
        self.flow, self.calls = flow, 0

    def __call__(self, z, r):
        self.calls += 1
        return self.flow(np.asarray(z, float), float(r))


def jacobian(flow: Flow, z: np.ndarray, r: float, zscale: float, step: float,
             with_r: bool = True):
    """(M, ∂z_T/∂r) by central differences of the flow map, steps ``step`` × zscale in z
    and ``step`` × r in r (see the module's note on the step); ∂z_T/∂r is None unless
    ``with_r``."""
    n = z.size
    M = np.empty((n, n))
    hz = step * zscale
    for j in range(n):
        e = np.zeros(n)
        e[j] = hz
        M[:, j] = (flow(z + e, r)[0] - flow(z - e, r)[0]) / (2 * hz)
    if not with_r:
        return M, None
    hr = step * r
    dr = (flow(z, r + hr)[0] - flow(z, r - hr)[0]) / (2 * hr)
    return M, dr


def shoot(flow: Flow, z0: np.ndarray, r: float, tol: float, step: float,
          max_iter: int | None = None) -> OrbitPoint:
    """The periodic state at fixed ``r`` by Newton on G(z) = flow(z, r) − z from ``z0``;
    converged when the correction and the residual are below ``tol`` × the state's
    scale.  At most ``max_iter`` (default ``NEWTON_ITERATIONS``) iterations; a correction
    the flow cannot take is halved up to ``NEWTON_BACKTRACKS`` times, and then Newton
    stops (not converged, at the last state it could take).  Raises :class:`FlowFailed`
    where the flow fails at ``z0`` itself or in the differences of the last state."""
    max_iter = NEWTON_ITERATIONS if max_iter is None else int(max_iter)
    z = np.asarray(z0, float).copy()
    zT, extra = flow(z, r)
    scale = max(float(np.max(np.abs(zT))), 1e-300)
    it, ok = 0, False
    for it in range(1, max_iter + 1):
        G = zT - z
        scale = max(float(np.max(np.abs(zT))), 1e-300)
        res = float(np.max(np.abs(G))) / scale
        M, _ = jacobian(flow, z, r, scale, step, with_r=False)
        try:
            dz = np.linalg.solve(M - np.eye(z.size), -G)
        except np.linalg.LinAlgError:
            break
        if not np.all(np.isfinite(dz)):
            break
        for _ in range(NEWTON_BACKTRACKS + 1):
            try:
                zT_new, extra_new = flow(z + dz, r)
                break
            except FlowFailed:
                dz = 0.5 * dz
        else:
            break
        z = z + dz
        zT, extra = zT_new, extra_new
        if float(np.max(np.abs(dz))) <= tol * scale and res <= 1e3 * tol:
            ok = True
            break
    res = float(np.max(np.abs(zT - z))) / scale
    M, dr = jacobian(flow, z, r, scale, step)
    finite = bool(np.all(np.isfinite(z)) and np.all(np.isfinite(M)))
    return OrbitPoint(z, float(r), extra, M, dr, res, it, ok and finite and res <= 10 * tol)


def _tangent(p: OrbitPoint, Z: float, R: float, previous: np.ndarray | None) -> np.ndarray:
    """The unit tangent in the scaled variables (z/Z, r/R), oriented along ``previous``
    (a physical (dz, dr) direction), else towards larger r."""
    n = p.z.size
    A = np.hstack([(p.monodromy - np.eye(n)) * Z, (p.dr * R)[:, None]])
    t = np.linalg.svd(A)[2][-1]
    if previous is not None:
        prev = np.concatenate([previous[:n] / Z, [previous[n] / R]])
        if t @ prev < 0:
            t = -t
    elif t[-1] < 0:
        t = -t
    return t / np.linalg.norm(t)


def continuation(flow: Flow, z0, r0: float, r_end: float, *, points: int,
                 tol: float, step: float, max_points: int | None = None,
                 on_point: Callable[[OrbitPoint], None] | None = None) -> Curve:
    """The curve of periodic states from r0 to r_end (> r0) by pseudo-arclength.

    ``z0``: the first point's start, or a sequence of starts tried in turn until Newton
    converges (at most ``FIRST_TRIES``).  ``points``: the curve's nominal number of
    points (the largest step is 3/points of the scaled curve, whose flanks are about 1
    long and whose peak is about 2); at most ``max_points`` (default 6 × points) are
    computed.  The last point is solved at r_end exactly.  ``on_point`` is told each
    point as it is found.  Where the first point does not converge, or a step still fails
    after ``MAX_HALVINGS`` halvings, the curve ends there with ``stopped`` saying why."""
    f = _Counted(flow)
    max_points = max_points or 6 * points
    curve = Curve()
    R = float(r_end - r0)

    def told(q: OrbitPoint) -> None:
        curve.points.append(q)
        if on_point:
            on_point(q)

    starts = [np.asarray(z0, float)] if np.ndim(z0) == 1 else [np.asarray(z, float)
                                                                 for z in z0]
    first, best, why = None, None, []
    for k, z in enumerate(starts[:FIRST_TRIES], 1):
        try:
            q = shoot(f, z, r0, tol, step)
        except FlowFailed as exc:
            why.append(f"start {k}: {exc}")
            continue
        if q.converged:
            first = q
            break
        why.append(f"start {k}: residual {q.residual:.3g} after {q.iterations} Newton "
                   f"iteration{'s' if q.iterations != 1 else ''}")
        if best is None or not q.residual >= best.residual:
            best = q
    if first is None:
        if best is not None:
            told(best)
        curve.stopped = (f"the periodic state at Omega/Omega_n = {r0:.6g} did not converge "
                         f"({'; '.join(why)})")
        curve.flows = f.calls
        return curve
    told(first)
    ds_max, ds_min = 3.0 / points, 1e-4 / points
    ds = 1.0 / points
    Z = max(float(np.max(np.abs(first.z))), 1e-300)
    direction = None
    p = first
    n = p.z.size
    while len(curve.points) < max_points:
        Z = max(Z, float(np.max(np.abs(p.z))))
        t = _tangent(p, Z, R, direction)
        u0 = np.concatenate([p.z / Z, [p.r / R]])
        new, halvings, failure = None, 0, ""
        while True:
            up = u0 + ds * t
            u = up.copy()
            ok, it = False, 0
            failure = "the corrector did not converge"
            try:
                # the Jacobian at the predicted point: the last point's is stale within a
                # step where the period is long (the monodromy turns quickly with r there)
                Mp, drp = jacobian(f, up[:n] * Z, up[n] * R, Z, step)
                Jk = np.vstack([np.hstack([Mp - np.eye(n), (drp * R / Z)[:, None]]),
                                t[None, :]])
                last = None
                for it in range(1, 8):
                    zT, _ = f(u[:n] * Z, u[n] * R)
                    G = (zT - u[:n] * Z) / Z
                    if last is not None:
                        # Broyden's update of the rows of G, one flow per iteration
                        du_prev, G_prev = last
                        Jk[:n] += np.outer(G - G_prev - Jk[:n] @ du_prev, du_prev) / (
                            du_prev @ du_prev)
                    H = np.concatenate([G, [t @ (u - up)]])
                    du = np.linalg.solve(Jk, -H)
                    last = (du, G)
                    u = u + du
                    if not np.all(np.isfinite(u)) or u[n] <= 0:
                        failure = "the corrector left the finite states of positive Omega"
                        break
                    if np.max(np.abs(du)) <= tol and np.max(np.abs(G)) <= 1e3 * tol:
                        ok = True
                        break
            except (FlowFailed, np.linalg.LinAlgError) as exc:
                failure = f"the flow failed: {exc}"
            if ok:
                new = (u, it)
                break
            if halvings >= MAX_HALVINGS or ds * 0.5 < ds_min:
                break
            ds *= 0.5
            halvings += 1
        if new is None:
            curve.stopped = (f"the continuation could not take a step beyond Omega/Omega_n "
                             f"= {p.r:.6g} ({failure} at a step of {ds:.2g}, after "
                             f"{halvings} halvings)")
            break
        u, it = new
        r = u[n] * R
        if r >= r_end:
            # the last point at the end of the range, predicted on the secant
            frac = (r_end - p.r) / (r - p.r)
            zg = p.z + frac * (u[:n] * Z - p.z)
            try:
                q = shoot(f, zg, r_end, tol, step)
            except FlowFailed as exc:
                curve.stopped = (f"the last point at Omega/Omega_n = {r_end:.6g} could not "
                                 f"be computed: {exc}")
                break
            told(q)
            if not q.converged:
                curve.stopped = f"the last point at Omega/Omega_n = {r_end:.6g} did not converge"
            break
        z = u[:n] * Z
        try:
            zT, extra = f(z, r)
            scale = max(float(np.max(np.abs(zT))), 1e-300)
            M, dr = jacobian(f, z, r, scale, step)
        except FlowFailed as exc:
            curve.stopped = (f"the monodromy at Omega/Omega_n = {r:.6g} could not be "
                             f"computed: {exc}")
            break
        res = float(np.max(np.abs(zT - z))) / scale
        finite = bool(np.all(np.isfinite(M)) and np.all(np.isfinite(dr)))
        q = OrbitPoint(z, float(r), extra, M, dr, res, it, finite and res <= 1e3 * tol)
        direction = np.concatenate([q.z - p.z, [q.r - p.r]])
        told(q)
        if not finite:
            curve.stopped = f"the monodromy at Omega/Omega_n = {r:.6g} is not finite"
            break
        if r <= r0 - 0.5 * R:
            curve.stopped = f"the curve turned back below Omega/Omega_n = {r0:.6g}"
            break
        p = q
        ds = min(ds_max, ds * 1.5) if it <= 4 else (ds * 0.6 if it >= 6 else ds)
    else:
        curve.stopped = (f"the curve used its {max_points} points before Omega/Omega_n = "
                         f"{r_end:.6g} (more points, or a shorter range)")
    curve.flows = f.calls
    return curve


def first_harmonics(c: np.ndarray, s: np.ndarray, period: float):
    """(amplitude, phase lag) of x ≈ A cos(hrτ − φ) from c = ∫x cos, s = ∫x sin over one
    period."""
    C, S = 2 * np.asarray(c) / period, 2 * np.asarray(s) / period
    return np.hypot(C, S), np.arctan2(S, C)


__all__ = ["OrbitPoint", "Curve", "FlowFailed", "continuation", "shoot", "jacobian",
           "first_harmonics"]
