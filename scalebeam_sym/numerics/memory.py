"""An effect with state along an imposed path: its rate equations integrated in time.

The state (a film's stress, where it has memory) follows its generated rates (registry.MemoryInfo);
beside it the integrator carries the energy the effect dissipates, ∫ D dt, and the work
done on it, ∫ M̄ ψ̇ dt, so that work = Δ(stored) + dissipated is a check of the run, not
an identity of it.  A path is cut into segments at the engagement switches (and a
caller's other events); no step straddles one: within a disengaged segment the film is
not sheared (ψ̇ = 0 in its rates, M̄ = 0) and its state relaxes.

Each run is made twice, at ``rtol`` and at ``rtol``/10, and reports the tighter one with
the difference, plus a rounding floor of one ulp per evaluation, as its error estimate
(the looser run's error bounds the tighter one's truncation; the floor, the rounding of
its sums, which both runs share).
The integrator is LSODA (Adams where the state is smooth, BDF where it is stiff), which
keeps λ_M → 0 cheap: the state then follows its viscous value within a relaxation time
and no step is spent resolving that; where LSODA gives up (a state relaxing in 1e-13 of
the path's time) the segment is redone with Radau.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import warnings

import numpy as np

from ..errors import ModelDomainError
from ..evaluators.registry import MemoryInfo, bind, function

#: the factor between the tolerances of a run and of its companion
COMPANION = 1e-1
EPS = float(np.finfo(float).eps)


@dataclass
class StateRun:
    """One state history along a path, with its energies (normalized like M̄'s)."""

    #: times of the samples asked for, and the state, the effect's M̄ and the energy it
    #: has dissipated since the start there
    t: np.ndarray
    state: np.ndarray
    moment: np.ndarray
    dissipated: np.ndarray
    #: the state at the path's end
    state_end: np.ndarray
    #: energy dissipated, work done on the effect, stored energy at the start and end
    W: float
    work: float
    U_start: float
    U_end: float
    #: error estimates of W and of U_end (the companion run's difference and a floor)
    W_error: float
    U_error: float
    steps: int
    success: bool
    message: str = ""
    #: the integrated vector at each segment's end (state, W, work, then ∫ M̄ w_k dt of
    #: each weight) and its error estimate
    ends: list = None
    ends_error: list = None
    #: the effect's M̄ at the samples in its engaged form (where it is not engaged too)
    engaged_moment: np.ndarray = None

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


#: LSODA's tolerances are 3e-3 of the run's (its global error runs to a hundred times
#: its local tolerance), no tighter than it can take
LSODA_SHARE, LSODA_FLOOR = 3e-3, 3e-14


def _lsoda_rtol(rtol: float) -> float:
    return max(rtol * LSODA_SHARE, LSODA_FLOOR)


def companion_resolves(rtol: float) -> bool:
    """Whether a run at ``rtol`` and its companion integrate at tolerances apart (LSODA's
    at least 3× apart, its floor taken into account): only then does their difference
    estimate the looser one's error."""
    return _lsoda_rtol(rtol) >= 3 * _lsoda_rtol(rtol * COMPANION)


class _Solution:
    def __init__(self, t, y, nfev, status=0, message=""):
        self.t, self.y, self.nfev, self.status, self.message = t, y, nfev, status, message


def _lsoda(rhs, times, y0, rtol, atol):
    """The solution at ``times`` (its first the start) by LSODA (ODEPACK: Adams where the
    state is smooth, BDF where it is stiff, switched automatically), or None where it
    fails; the Fortran loop calls only the right-hand side back."""
    from scipy.integrate import odeint

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        # its failures are read off its message below (a trial step far off the path may
        # overflow, and LSODA shortens it)
        warnings.simplefilter("ignore")
        Y, info = odeint(lambda yy, t: rhs(t, yy[:, None])[:, 0], y0, times,
                         rtol=_lsoda_rtol(rtol),
                         atol=np.asarray(atol) * LSODA_SHARE, full_output=True,
                         mxstep=MAX_STEPS)
    if info["message"] != "Integration successful." or not np.isfinite(Y).all():
        return None
    # its counts are cumulative at each output time: the run's are the last
    return _Solution(times, Y.T, int(info["nfe"][-1]))


#: the steps LSODA may take between two outputs
MAX_STEPS = 500_000


def advance(terms: StateTerms, psi_of, psidot_of, segments, y0, rtol, atol,
            t_eval=None, weights=()):
    """One integration over ``segments`` from the state ``y0``: (the vector at each
    segment's end, (times, states, moments, dissipated) at the ``t_eval`` samples),
    function evaluations, message; None for the first where the integrator failed.  The
    vector is the state, W, the work and ∫ M̄ w(t) dt for each weight w."""
    from scipy.integrate import solve_ivp  # here: scipy.integrate costs start-up time

    memory, n = terms.memory, terms.n
    y = np.concatenate([np.asarray(y0, float), np.zeros(2 + len(weights))])
    ends, ts, states, moments, dissipated, evals = [], [], [], [], [], 0
    for i, (ta, tb, engaged) in enumerate(segments):
        if not tb > ta:
            ends.append(y.copy())
            continue
        last = i == len(segments) - 1

        def rhs(t, yy, engaged=engaged):
            # vectorized: the columns of yy are states at the one time t (the Jacobian's
            # finite differences in one call)
            rate = float(psidot_of(t))
            rates, at = terms(float(psi_of(t)), rate if engaged else 0.0, yy[:n])
            m = at[memory.moment] if engaged else 0.0
            out = np.empty(yy.shape)
            for i, r in enumerate(rates):
                out[i] = r
            out[n] = at[memory.dissipation]
            out[n + 1] = m * rate
            for j, w in enumerate(weights):
                out[n + 2 + j] = m * float(w(t))
            return out

        inside = (t_eval[(t_eval >= ta) & ((t_eval < tb) | last) & (t_eval <= tb)]
                  if t_eval is not None else None)
        # the segment's end is always an output: the next segment starts from it
        times = np.unique(np.concatenate([[ta], [] if inside is None else inside, [tb]]))
        sol = _lsoda(rhs, times, y, rtol, atol)
        if sol is None:
            # Radau where LSODA gives up (a state relaxing in 1e-13 of the path's time)
            with np.errstate(over="ignore"):  # its Jacobian's differences, tiny atol
                sol = solve_ivp(rhs, (ta, tb), y, method="Radau", rtol=rtol, atol=atol,
                                vectorized=True, t_eval=times if inside is not None else None)
        evals += int(sol.nfev)
        if sol.status != 0 or not np.isfinite(sol.y).all() or sol.t[-1] != tb:
            return None, evals, f"the state's integrator: {sol.message}"
        if inside is not None and inside.size:
            keep = np.isin(sol.t, inside)
            tk, yk = sol.t[keep], sol.y[:, keep]
            ts.append(tk)
            states.append(yk[:n].T)
            dissipated.append(yk[n])
            _, at = terms(psi_of(tk), psidot_of(tk), yk[:n])
            # the engaged form (a loop's sample on the engaged side of a jump needs it),
            # with the engagement flag beside it
            moments.append(np.stack([np.broadcast_to(np.asarray(at[memory.moment], float),
                                                     tk.shape),
                                     np.full(tk.shape, 1.0 if engaged else 0.0)]))
        y = sol.y[:, -1]
        ends.append(y.copy())
    return (ends, (ts, states, moments, dissipated)), evals, ""


#: the share of a scale (the largest value along the path) an absolute tolerance is:
#: smaller values, early in a path, keep their relative accuracy
ATOL_SHARE = 1e-2


def tolerances(rtol: float, state_scale, energy_scale: float, weights=()) -> np.ndarray:
    """The absolute tolerances of the integrated vector: rtol times a share of each
    scale."""
    return ATOL_SHARE * np.concatenate([rtol * np.asarray(state_scale, float),
                                        [rtol * energy_scale] * (2 + len(weights))])


def run_state(be, memory: MemoryInfo, values: Mapping[str, Any],
              psi_of: Callable, psidot_of: Callable,
              segments: Sequence[tuple[float, float, bool]], y0, *, rtol: float,
              state_scale: Sequence[float], energy_scale: float,
              t_eval: np.ndarray | None = None, weights=()) -> StateRun:
    """The state and energies of ``memory``'s effect along ψ(t) over ``segments``
    ((t_a, t_b, engaged), in order), from the state ``y0``; absolute tolerances from
    the scales of the state and of the energies (rtol times each); ``weights``:
    functions w(t) whose ∫ M̄ w dt each segment's end carries too."""
    atol = tolerances(rtol, state_scale, energy_scale, weights)
    t_eval = None if t_eval is None else np.asarray(t_eval, float)
    terms = StateTerms(be, memory, values)
    main, steps, msg = advance(terms, psi_of, psidot_of, segments, y0, rtol * COMPANION,
                               atol * COMPANION, t_eval, weights)
    loose, steps2, msg2 = advance(terms, psi_of, psidot_of, segments, y0, rtol, atol, None,
                                  weights)
    n = terms.n
    t_end = segments[-1][1]
    if main is None or loose is None:
        nan = float("nan")
        empty = np.array([])
        return StateRun(empty, np.zeros((0, n)), empty, empty, np.full(n, nan), nan, nan,
                        nan, nan, nan, nan, steps + steps2, False, msg or msg2)
    ends, (ts, states, moments, dissipated) = main
    both = np.concatenate(moments, axis=1) if moments else np.zeros((2, 0))
    ends_loose = loose[0]
    y, y_loose = ends[-1], ends_loose[-1]
    U0 = terms.stored(psi_of(segments[0][0]), y0)
    U1 = terms.stored(psi_of(t_end), y[:n])
    U1_loose = terms.stored(psi_of(t_end), y_loose[:n])
    cat = (lambda xs, empty: np.concatenate(xs) if xs else empty)  # noqa: E731
    # the rounding of the main run's sums: one rounding per evaluation at most, which the
    # companion's difference does not see (both runs round alike)
    floor = steps * EPS
    ends_error = [np.abs(a - b) + floor * np.abs(a) for a, b in zip(ends, ends_loose)]
    U_err = abs(U1 - U1_loose) + floor * abs(U1)
    return StateRun(cat(ts, np.array([])), cat(states, np.zeros((0, n))),
                    both[0] * both[1], cat(dissipated, np.array([])),
                    y[:n].copy(), float(y[n]), float(y[n + 1]), U0, U1,
                    float(ends_error[-1][n]), U_err, steps + steps2, True, "", ends,
                    ends_error, both[0])


def checked(run: StateRun, name: str) -> StateRun:
    """The run, if its energies are finite (a one-line ModelDomainError otherwise)."""
    if not run.success or not np.isfinite([run.W, run.U_end, run.work]).all():
        raise ModelDomainError(f"{name}: the state's integration failed "
                               f"({run.message or 'a non-finite energy'})")
    return run


__all__ = ["COMPANION", "StateRun", "StateTerms", "advance", "checked",
           "companion_resolves", "run_state", "tolerances"]
