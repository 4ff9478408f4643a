"""An effect with state along an imposed path: its rate equations integrated in time.

The state (a Maxwell film's stress) follows its generated rates (registry.MemoryInfo);
beside it the integrator carries the energy the effect dissipates, ∫ D dt, and the work
done on it, ∫ M̄ ψ̇ dt, so that work = Δ(stored) + dissipated is a check of the run, not
an identity of it.  A path is cut into segments at the engagement switches (and a
caller's other events); no step straddles one: within a disengaged segment the film is
not sheared (ψ̇ = 0 in its rates, M̄ = 0) and its state relaxes.

Each run is made twice, at ``rtol`` and at ``rtol``/10, and reports the tighter one with
the difference, plus a rounding floor of one ulp per evaluation, as its error estimate
(the looser run's error bounds the tighter one's truncation; the floor, the rounding of
its sums, which both runs share).
The integrator is implicit (Radau), which keeps λ_M → 0 cheap: the state then follows
its viscous value within a relaxation time, and no step is spent resolving that.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..errors import ModelDomainError
from ..evaluators.registry import MemoryInfo, bind, function

#: the factor between the tolerances of a run and of its companion
COMPANION = 1e-1
EPS = float(np.finfo(float).eps)


@dataclass
class StateRun:
    """One state history along a path, with its energies (normalized like M̄'s)."""

    #: times of the samples asked for, and the state and the effect's M̄ there
    t: np.ndarray
    state: np.ndarray
    moment: np.ndarray
    #: the state at the path's end
    state_end: np.ndarray
    #: energy dissipated, work done on the effect, stored energy at the start and end
    W: float
    work: float
    U_start: float
    U_end: float
    #: error estimates of W and of U_end (the companion run's difference)
    W_error: float
    U_error: float
    steps: int
    success: bool
    message: str = ""

    @property
    def balance_error(self) -> float:
        """|work − ΔU − W|, relative to the work's scale: the run's own energy check."""
        scale = max(abs(self.work), abs(self.W), abs(self.U_end), abs(self.U_start), 1e-300)
        return abs(self.work - (self.U_end - self.U_start) - self.W) / scale


class StateTerms:
    """The generated function of an effect's state bound at one point's values: its
    outputs by name at (ψ, ψ̇, state), a call costing what the function costs."""

    def __init__(self, be, memory: MemoryInfo, values: Mapping[str, Any]):
        self.memory = memory
        self.n = len(memory.state)
        self._fn = bind(be, memory.function, values, ("psi", "psidot") + memory.state)
        outs = function(memory.function, be)["outputs"]
        self._rates = [outs.index(r) for r in memory.rates]
        self._at = {k: outs.index(k) for k in (memory.moment, memory.stored,
                                               memory.dissipation)}

    def __call__(self, psi, psidot, state) -> tuple[list, dict]:
        """(the state's rates, {term name: value}) at ψ, ψ̇ and the state (rows)."""
        out = self._fn(psi, psidot, *(state[i] for i in range(self.n)))
        return [out[k] for k in self._rates], {k: out[i] for k, i in self._at.items()}

    def stored(self, psi: float, state) -> float:
        return float(self(psi, 0.0, np.asarray(state, float))[1][self.memory.stored])


def _one(terms: StateTerms, psi_of, psidot_of, segments, y0, rtol, atol, t_eval):
    from scipy.integrate import solve_ivp  # here: scipy.integrate costs start-up time

    memory, n = terms.memory, terms.n
    y = np.concatenate([np.asarray(y0, float), [0.0, 0.0]])
    ts, states, moments, evals = [], [], [], 0
    for i, (ta, tb, engaged) in enumerate(segments):
        if not tb > ta:
            continue
        last = i == len(segments) - 1

        def rhs(t, yy, engaged=engaged):
            # vectorized: the columns of yy are states at the one time t (the Jacobian's
            # finite differences in one call)
            rate = float(psidot_of(t))
            rates, at = terms(float(psi_of(t)), rate if engaged else 0.0, yy[:n])
            work = at[memory.moment] * rate if engaged else 0.0
            cols = yy.shape[1:]
            rows = [np.broadcast_to(np.asarray(r, float), cols) for r in rates]
            rows += [np.broadcast_to(np.asarray(at[memory.dissipation], float), cols),
                     np.broadcast_to(np.asarray(work, float), cols)]
            return np.stack(rows)

        inside = (t_eval[(t_eval >= ta) & ((t_eval < tb) | last) & (t_eval <= tb)]
                  if t_eval is not None else None)
        # Radau: implicit, so a state that relaxes fast (λ_M → 0) costs no tiny steps
        sol = solve_ivp(rhs, (ta, tb), y, method="Radau", rtol=rtol, atol=atol,
                        vectorized=True, t_eval=inside)
        evals += int(sol.nfev)
        if sol.status != 0 or not np.isfinite(sol.y).all():
            return None, evals, f"the state's integrator: {sol.message}"
        if inside is not None and inside.size:
            ts.append(sol.t)
            states.append(sol.y[:n].T)
            _, at = terms(psi_of(sol.t), psidot_of(sol.t), sol.y[:n])
            moments.append(np.asarray(at[memory.moment], float) * (1.0 if engaged else 0.0))
        y = sol.y[:, -1]
    return (y, ts, states, moments), evals, ""


def run_state(be, memory: MemoryInfo, values: Mapping[str, Any],
              psi_of: Callable, psidot_of: Callable,
              segments: Sequence[tuple[float, float, bool]], y0, *, rtol: float,
              state_scale: Sequence[float], energy_scale: float,
              t_eval: np.ndarray | None = None) -> StateRun:
    """The state and energies of ``memory``'s effect along ψ(t) over ``segments``
    ((t_a, t_b, engaged), in order), from the state ``y0``; absolute tolerances from
    the scales of the state and of the energies (rtol times each)."""
    atol = np.concatenate([rtol * np.asarray(state_scale, float), [rtol * energy_scale] * 2])
    t_eval = None if t_eval is None else np.asarray(t_eval, float)
    terms = StateTerms(be, memory, values)
    main, steps, msg = _one(terms, psi_of, psidot_of, segments, y0, rtol * COMPANION,
                            atol * COMPANION, t_eval)
    loose, steps2, msg2 = _one(terms, psi_of, psidot_of, segments, y0, rtol, atol, None)
    n = terms.n
    t_end = segments[-1][1]
    if main is None or loose is None:
        nan = float("nan")
        return StateRun(np.array([]), np.zeros((0, n)), np.array([]),
                        np.full(n, nan), nan, nan, nan, nan, nan, nan, steps + steps2, False,
                        msg or msg2)
    y, ts, states, moments = main
    y_loose = loose[0]
    U0 = terms.stored(psi_of(segments[0][0]), y0)
    U1 = terms.stored(psi_of(t_end), y[:n])
    U1_loose = terms.stored(psi_of(t_end), y_loose[:n])
    cat = (lambda xs, empty: np.concatenate(xs) if xs else empty)  # noqa: E731
    # the rounding of the main run's sums: one rounding per evaluation at most, which the
    # companion's difference does not see (both runs round alike)
    floor = steps * EPS
    W_err = abs(float(y[n] - y_loose[n])) + floor * abs(float(y[n]))
    U_err = abs(U1 - U1_loose) + floor * abs(U1)
    return StateRun(cat(ts, np.array([])), cat(states, np.zeros((0, n))),
                    cat(moments, np.array([])), y[:n].copy(), float(y[n]), float(y[n + 1]),
                    U0, U1, W_err, U_err, steps + steps2, True)


def checked(run: StateRun, name: str) -> StateRun:
    """The run, if its energies are finite (a one-line ModelDomainError otherwise)."""
    if not run.success or not np.isfinite([run.W, run.U_end, run.work]).all():
        raise ModelDomainError(f"{name}: the state's integration failed "
                               f"({run.message or 'a non-finite energy'})")
    return run


__all__ = ["COMPANION", "StateRun", "StateTerms", "checked", "run_state"]
