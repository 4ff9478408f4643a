"""Effects with state on the load paths: a ramp's, point by point of a batch.

A point whose switch is 0 (λ_M = 0: no memory) keeps the viscous term's quadrature; the
others integrate their state (numerics.memory) along the path, from rest and relaxed,
with the engagement as a segment boundary.  The term's dissipated work, its stored
energy at the end and their error estimates come back on the batch's shape.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..evaluators.registry import EffectInfo, MemoryInfo
from .memory import StateRun, StateTerms, checked, run_state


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


def _point(vals: Mapping[str, np.ndarray], shape, idx) -> dict[str, float]:
    return {k: float(np.broadcast_to(x, shape)[idx]) for k, x in vals.items()}


def _scales(be, memory: MemoryInfo, v, psi, psidot, duration) -> tuple[np.ndarray, float]:
    """The state's scale (its rate from rest times the shorter of the path's duration
    and the state's own time, the switch) and the energies' (the power at that state
    over the duration), from the path's samples ``psi``."""
    terms = StateTerms(be, memory, v)
    rest = np.zeros((terms.n, psi.size))
    rates, _ = terms(psi, np.full(psi.size, psidot), rest)
    horizon = min(duration, float(v[memory.switch]))
    scale = np.array([np.max(np.abs(r)) * horizon for r in rates])
    scale = np.where(scale > 0, scale, 1.0)
    _, at = terms(psi, np.full(psi.size, psidot), np.broadcast_to(scale[:, None],
                                                                  (terms.n, psi.size)))
    energy = float(np.max(np.abs(np.asarray(at[memory.moment]) * psidot)) * duration)
    return scale, (energy if energy > 0 else 1.0)


def ramp_state(be, info: EffectInfo, vals: Mapping[str, np.ndarray], shape: tuple,
               start: np.ndarray, end: np.ndarray, rtol: float,
               samples: np.ndarray | None = None) -> StateTerm:
    """The term ``info`` with its state on ramps at ``vals["psidot"]`` from 0 to ``end``,
    engaged from ``start``; ``samples`` (ψ, at a single point) asks for its curve."""
    memory = info.memory
    active = np.broadcast_to(np.asarray(vals[memory.switch], float) != 0.0, shape)
    W = np.zeros(shape)
    W_err, U, U_err = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    conv = np.ones(shape, bool)
    worst, steps, curve = 0.0, 0, {}
    for idx in np.ndindex(shape):
        if not active[idx]:
            continue
        v = _point(vals, shape, idx)
        rate = v["psidot"]
        a = max(float(np.broadcast_to(start, shape)[idx]), 0.0)
        b = float(np.broadcast_to(end, shape)[idx])
        speed = abs(rate)
        duration = b / speed
        psi_of = (lambda t: speed * np.asarray(t, float))  # noqa: E731
        psidot_of = (lambda t: np.full(np.shape(t), rate))  # noqa: E731
        scale, energy = _scales(be, memory, v, np.linspace(a, b, 9), rate, duration)
        t_eval = None if samples is None else np.asarray(samples, float) / speed
        run: StateRun = checked(run_state(
            be, memory, v, psi_of, psidot_of,
            [(0.0, a / speed, False), (a / speed, duration, True)], memory.initial,
            rtol=rtol, state_scale=scale, energy_scale=energy, t_eval=t_eval),
            info.name)
        W[idx], W_err[idx], U[idx], U_err[idx] = run.W, run.W_error, run.U_end, run.U_error
        conv[idx] = run.W_error <= rtol * max(abs(run.W), 1e-300) \
            and run.U_error <= rtol * max(abs(run.U_end) + abs(run.W), 1e-300)
        worst = max(worst, run.balance_error)
        steps += run.steps
        if samples is not None:
            curve = {"psi": speed * run.t, "state": run.state, "Mbar": run.moment}
    return StateTerm(active, W, W_err, U, U_err, conv, worst, curve,
                     {"state_points": int(np.count_nonzero(active)), "state_rhs_evals": steps})


__all__ = ["StateTerm", "ramp_state"]
