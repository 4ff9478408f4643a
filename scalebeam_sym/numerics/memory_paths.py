"""Effects with state on the load paths, point by point of a batch: a ramp's from rest,
a sine's on its periodic cycle.

A point whose switches are all 0 (λ_M = t_b = 0: no state) keeps the viscous term's quadrature; the
others integrate their state (numerics.memory) along the path, with the engagement as a
segment boundary: a ramp from rest and relaxed; a sine on the cycle its state repeats,
found by shooting (Newton on the cycle map, whose largest multiplier gives the length of
the transient from rest).  The term's energies and their error estimates come back on
the batch's shape.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..evaluators.registry import EffectInfo, MemoryInfo
from ..errors import ModelDomainError
from .memory import (COMPANION, EPS, StateRun, StateTerms, advance, checked,
                     companion_resolves, run_state, tolerances)


@dataclass
class StateTerm:
    """A term with state over a batch: where it has state (``active``), its dissipated
    work, stored energy at the end, their errors, whether both met the tolerance, and
    the worst relative energy-balance error of its runs."""

    active: np.ndarray
    W: np.ndarray
    W_error: np.ndarray
    U: np.ndarray
    U_error: np.ndarray
    converged: np.ndarray
    balance: float
    #: at one point with samples asked for: ψ, the state and M̄ of the term there
    curve: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)


#: a point whose error estimate misses RETRY_SHARE × rtol runs once more with its
#: integrations at RETIGHTEN × rtol, judged against rtol still: the estimate is the
#: difference from a companion at rtol/10, which bounds the looser run's error and lands
#: near rtol itself (a scene's own thinning law on a ramp at λ_M = 0.1 s and rtol 1e-8:
#: 1.29 rtol); the load adds the other terms' estimates to it, so the state's part keeps
#: room for them.  Only where the tighter pair still differs in tolerance (LSODA above
#: its floor: memory.companion_resolves, rtol > 1e-10): else they differ in their
#: absolute tolerances alone, and their difference does not measure the tighter rtol's error.
RETIGHTEN, RETRY_SHARE = 1e-1, 0.5


def _passes(rtol: float) -> tuple[float, ...]:
    """The tolerances a point's state may be integrated at, in turn (see RETIGHTEN)."""
    tight = rtol * RETIGHTEN
    return (rtol, tight) if companion_resolves(tight) else (rtol,)


def _point(vals: Mapping[str, np.ndarray], shape, idx) -> dict[str, float]:
    return {k: float(np.broadcast_to(x, shape)[idx]) for k, x in vals.items()}


def path_scales(be, memory: MemoryInfo, v, psi, psidot, duration) -> tuple[np.ndarray, float]:
    """The state's scale (its rate from rest times the shorter of the path's duration
    and the state's own time, a switch's, or its value at rest where that is larger or
    where the rate drives the state from it toward 0: a structure's 1) and the
    energies' (the power at that state over the duration), from the path's samples
    ``psi``."""
    terms = StateTerms(be, memory, v)
    initial = np.asarray(memory.initial, float)
    rest = np.broadcast_to(initial[:, None], (terms.n, psi.size))
    rates, _ = terms(psi, np.full(psi.size, psidot), rest)
    horizon = min(duration, memory.time(v))
    scale = np.array([np.max(np.abs(r)) * horizon for r in rates])
    # a state that starts away from 0 and is driven toward it (a structure broken down
    # by the shear) stays within its start: its rate times the horizon is no scale of it
    decays = np.array([np.all(np.asarray(r) * x0 <= 0) for r, x0 in zip(rates, initial)])
    scale = np.where(decays & (initial != 0), np.abs(initial), np.maximum(scale,
                                                                          np.abs(initial)))
    scale = np.where(scale > 0, scale, 1.0)
    _, at = terms(psi, np.full(psi.size, psidot), np.broadcast_to(scale[:, None],
                                                                  (terms.n, psi.size)))
    energy = float(np.max(np.abs(np.asarray(at[memory.moment]) * psidot)) * duration)
    return scale, (energy if energy > 0 else 1.0)


def _met(run: StateRun, rtol: float) -> bool:
    """Whether a ramp's run met rtol: its work, and its stored energy against the work
    done on the film."""
    return bool(run.W_error <= rtol * max(abs(run.W), 1e-300)
                and run.U_error <= rtol * max(abs(run.U_end) + abs(run.W), 1e-300))


def ramp_state(be, info: EffectInfo, vals: Mapping[str, np.ndarray], shape: tuple,
               start: np.ndarray, end: np.ndarray, rtol: float,
               samples: np.ndarray | None = None) -> StateTerm:
    """The term ``info`` with its state on ramps at ``vals["psidot"]`` from 0 to ``end``,
    engaged from ``start``; ``samples`` (ψ, at a single point) asks for its curve."""
    active = info.memory.mask(vals, shape)
    W = np.zeros(shape)
    W_err, U, U_err = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    conv = np.ones(shape, bool)
    worst, steps, curve = 0.0, 0, {}
    for idx in np.ndindex(shape):
        if not active[idx]:
            continue
        v = _point(vals, shape, idx)
        memory = info.memory.at(v)
        rate = v["psidot"]
        a = max(float(np.broadcast_to(start, shape)[idx]), 0.0)
        b = float(np.broadcast_to(end, shape)[idx])
        speed = abs(rate)
        duration = b / speed
        psi_of = (lambda t: speed * np.asarray(t, float))  # noqa: E731
        psidot_of = (lambda t: np.full(np.shape(t), rate))  # noqa: E731
        scale, energy = path_scales(be, memory, v, np.linspace(a, b, 9), rate, duration)
        t_eval = None if samples is None else np.asarray(samples, float) / speed
        for tight in _passes(rtol):
            run: StateRun = checked(run_state(
                be, memory, v, psi_of, psidot_of,
                [(0.0, a / speed, False), (a / speed, duration, True)], memory.initial,
                rtol=tight, state_scale=scale, energy_scale=energy, t_eval=t_eval),
                info.name)
            steps += run.steps
            conv[idx] = _met(run, rtol)
            if _met(run, RETRY_SHARE * rtol):
                break
        W[idx], W_err[idx], U[idx], U_err[idx] = run.W, run.W_error, run.U_end, run.U_error
        worst = max(worst, run.balance_error)
        if samples is not None:
            curve = {"psi": speed * run.t, "state": run.state, "Mbar": run.moment}
    return StateTerm(active, W, W_err, U, U_err, conv, worst, curve,
                     {"state_points": int(np.count_nonzero(active)), "state_rhs_evals": steps})




@dataclass
class SineStateTerm:
    """A term with state on sines ψ = A sin Ωt over a batch, on its periodic cycle
    (t = 0 at ψ = 0 rising): where it has state (``active``), the first quarter's and the
    cycle's dissipated work, its stored energy at the peak (t = T/4), the cycle's
    ∫ M̄ sin φ dφ and ∫ M̄ cos φ dφ (``S``, ``L``), each with its error; the cycles a
    start from rest takes to come within rtol of the cycle (``transient``) and the
    cycle map's largest multiplier."""

    active: np.ndarray
    W_quarter: np.ndarray
    W_quarter_error: np.ndarray
    W_cycle: np.ndarray
    W_cycle_error: np.ndarray
    U_peak: np.ndarray
    U_peak_error: np.ndarray
    S: np.ndarray
    S_error: np.ndarray
    L: np.ndarray
    L_error: np.ndarray
    transient: np.ndarray
    multiplier: np.ndarray
    converged: np.ndarray
    balance: float
    #: at one point with samples asked for: {"t", "Mbar", "dissipated"} at those times of
    #: the cycle
    curve: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)


#: Newton steps of the periodic state after the first, at most (the map of a linear
#: state is affine: the first step lands on it, and the cycle's own run confirms it)
SHOOTING_STEPS = 8


def _cycle_map(terms: StateTerms, psi_of, psidot_of, segments, rtol, atol):
    """The cycle map P (the state at t = T from the state at t = 0), counting its
    evaluations in ``P.evals``."""
    def P(y):
        out, k, msg = advance(terms, psi_of, psidot_of, segments, y, rtol, atol)
        P.evals += k
        if out is None:
            raise _Failed(msg)
        return out[0][-1][:terms.n]
    P.evals = 0
    return P


def _newton(P, y, p, scale):
    """One Newton step of P(y) − y = 0 from y with P(y) = p, its Jacobian by differences
    (exact for an affine map, a linear state's), and the largest multiplier |eig P'|."""
    n = y.size
    J = np.empty((n, n))
    for i in range(n):
        h = 1e-3 * scale[i]
        J[:, i] = (P(y + h * np.eye(n)[i]) - p) / h
    step = np.linalg.solve(J - np.eye(n), -(p - y))
    return y + step, J, float(np.max(np.abs(np.linalg.eigvals(J)))) if n else 0.0


class _Failed(Exception):
    pass


def periodic_cycle(be, memory: MemoryInfo, values: Mapping[str, Any], psi_of, psidot_of,
                   segments, *, rtol: float, state_scale, energy_scale: float,
                   t_eval=None, weights=(), name: str = "") -> tuple[StateRun, float, int]:
    """The run (numerics.memory.run_state) of the periodic cycle of a path periodic over
    ``segments``, by shooting on its state at the start: (the run, the cycle map's
    largest multiplier, evaluations, the periodic state at the start).  Newton's first
    step from the state at rest lands on an affine map's fixed point; the cycle's own run
    then says whether its end came back to its start (within rtol of the state's scale),
    else Newton goes on."""
    terms = StateTerms(be, memory, values)
    n, scale = terms.n, np.asarray(state_scale, float)
    P = _cycle_map(terms, psi_of, psidot_of, segments, rtol,
                   tolerances(rtol, scale, energy_scale))
    y = np.asarray(memory.initial, float)
    steps = 0
    try:
        y, J, a = _newton(P, y, P(y), scale)
        for _ in range(SHOOTING_STEPS):
            run: StateRun = checked(run_state(
                be, memory, values, psi_of, psidot_of, segments, y, rtol=rtol,
                state_scale=scale, energy_scale=energy_scale, t_eval=t_eval,
                weights=weights), name)
            steps += run.steps
            miss = run.state_end - y
            if np.all(np.abs(miss) <= rtol * scale):
                break
            y = y - np.linalg.solve(J - np.eye(n), miss)
    except _Failed as exc:
        raise ModelDomainError(f"{name}: the periodic state's integration failed "
                               f"({exc})") from None
    return run, a, steps + P.evals, y


def _parts_met(run: StateRun, n: int, rtol: float) -> bool:
    """Whether the cycle's other parts a load judges met rtol too: the quarter's work, and
    the first harmonic's components against the harmonic's size."""
    quarter, quarter_err = run.ends[1], run.ends_error[1]
    end, end_err = run.ends[-1], run.ends_error[-1]
    size = max(math.hypot(end[n + 2], end[n + 3]), 1e-300)
    return bool(quarter_err[n] <= rtol * max(abs(quarter[n]), 1e-300)
                and max(end_err[n + 2], end_err[n + 3]) <= rtol * size)


def transient_cycles(start, periodic, multiplier: float, scale, rtol: float) -> float:
    """The whole cycles a start at ``start`` takes to come within rtol (of the state's
    scale) of the periodic state, its distance shrinking by ``multiplier`` a cycle."""
    d0 = float(np.max(np.abs(np.asarray(periodic) - np.asarray(start)) /
                      np.asarray(scale, float))) if np.size(start) else 0.0
    if d0 <= rtol:
        return 0.0
    if multiplier >= 1:
        return math.inf
    if multiplier == 0:
        return 1.0
    return float(max(1.0, math.ceil(math.log(rtol / d0) / math.log(multiplier))))


def sine_state(be, info: EffectInfo, vals: Mapping[str, np.ndarray], shape: tuple,
               amplitude, omega, psi_e, rtol: float,
               samples: np.ndarray | None = None) -> SineStateTerm:
    """The term ``info`` with its state on the periodic cycle of ψ = A sin Ωt, engaged
    for ψ ≥ ψ_e (``psi_e`` ≥ A: never); ``samples`` (times in [0, T], one point) asks
    for its curve."""
    active = info.memory.mask(vals, shape)
    z = lambda: np.zeros(shape)  # noqa: E731
    Wq, eWq, Wc, eWc, U, eU, S, eS, L, eL = (z() for _ in range(10))
    transient, mult = z(), z()
    conv = np.ones(shape, bool)
    worst, steps, curve = 0.0, 0, {}
    for idx in np.ndindex(shape):
        if not active[idx]:
            continue
        v = _point(vals, shape, idx)
        memory = info.memory.at(v)
        A = float(np.broadcast_to(amplitude, shape)[idx])
        om = float(np.broadcast_to(omega, shape)[idx])
        pe = float(np.broadcast_to(psi_e, shape)[idx])
        T = 2 * np.pi / om
        phi_e = float(np.arcsin(np.clip(pe / A, 0.0, 1.0))) if np.isfinite(pe) else np.pi / 2
        te = phi_e / om
        # the quarter T/4 is a boundary too: its end carries W_quarter and U at the peak
        segments = [(0.0, te, False), (te, T / 4, True), (T / 4, T / 2 - te, True),
                    (T / 2 - te, T, False)]
        psi_of = (lambda t: A * np.sin(om * np.asarray(t, float)))  # noqa: E731
        psidot_of = (lambda t: A * om * np.cos(om * np.asarray(t, float)))  # noqa: E731
        weights = (lambda t: om * np.sin(om * t), lambda t: om * np.cos(om * t))
        terms = StateTerms(be, memory, v)
        scale, energy = path_scales(be, memory, v, A * np.sin(np.linspace(phi_e, np.pi / 2, 9)),
                                A * om, T)
        n = terms.n
        for tight in _passes(rtol):
            run, a, k, y0 = periodic_cycle(be, memory, v, psi_of, psidot_of, segments,
                                           rtol=tight, state_scale=scale,
                                           energy_scale=energy, t_eval=samples,
                                           weights=weights, name=info.name)
            steps += k
            # a cycle that does not close (the periodic state to its tolerance) stores or
            # releases ΔU: counted in the cycle's error
            Wc[idx] = run.ends[-1][n]
            eWc[idx] = run.ends_error[-1][n] + abs(run.U_end - run.U_start)
            conv[idx] = a < 1 and eWc[idx] <= rtol * max(abs(Wc[idx]), 1e-300)
            share = RETRY_SHARE * rtol
            if a >= 1 or (eWc[idx] <= share * max(abs(Wc[idx]), 1e-300)
                          and _parts_met(run, n, share)):
                break
        quarter, quarter_err = run.ends[1], run.ends_error[1]
        end, end_err = run.ends[-1], run.ends_error[-1]
        Wq[idx], eWq[idx] = quarter[n], quarter_err[n]
        U[idx] = terms.stored(A, quarter[:n])
        eU[idx] = abs(U[idx] - terms.stored(A, quarter[:n] + quarter_err[:n])) + EPS * U[idx]
        S[idx], eS[idx] = end[n + 2], end_err[n + 2]
        L[idx], eL[idx] = end[n + 3], end_err[n + 3]
        mult[idx] = a
        transient[idx] = transient_cycles(memory.initial, y0, a, scale, rtol)
        worst = max(worst, run.balance_error)
        if samples is not None:
            curve = {"t": run.t, "Mbar": run.moment, "Mbar_engaged": run.engaged_moment,
                     "dissipated": run.dissipated}
    return SineStateTerm(active, Wq, eWq, Wc, eWc, U, eU, S, eS, L, eL, transient, mult,
                         conv, worst, curve,
                         {"state_points": int(np.count_nonzero(active)),
                          "state_rhs_evals": steps})


__all__ = ["SineStateTerm", "StateTerm", "path_scales", "periodic_cycle", "ramp_state",
           "sine_state", "transient_cycles"]
