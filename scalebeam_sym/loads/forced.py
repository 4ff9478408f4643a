"""The forced response: a distributed load in the first mode's shape at frequency Ω, its periodic steady state over a range of Ω/Ω_n (``[load] kind = "forced"``).

The load q(x, t) ∝ sin(πx/L_B) cos(Ωt) acts on the first mode alone (the odd modes are
orthogonal): in τ = Ω_n t its Galerkin equation is the ring-down's (numerics/vibration.py)
plus f cos(rτ), r = Ω/Ω_n.  ``force`` = F is the mid-span ψ the same load gives
statically on the bare beam: f = K₁ F/s₁, with K₁ = c₁ ∂F₁/∂a₁ the bare beam's modal
stiffness (its always-present stored terms through the modal force factor c₁; 1 for
M̄ = ψ) and s₁ = sin(π/2) the mode's mid-span value, so the linear response at Ω → 0 is
F.  The input power is 2κ₁ f cos(rτ) a₁' (κ₁ the modal kinetic factor), in the energy
scale of the ring-down.

**Shooting.** The periodic state z = (a, a') is the root of z_T(z) − z over one forcing
period T = 2π/r (the dissipated energy D is integrated beside it but is not part of the
periodic state: it grows by W_cycle every period).  The flow is the ring-down's
integration (``ringdown._integrate``: DOP853, restarted at every engagement switch and
the step that found it redone up to it, so no accepted step straddles the kink) with the
forcing added and, as more states, the input work, the mean and the harmonics 1..3 of
the mid-span ψ.  Newton, the continuation and the Floquet multipliers are
:mod:`scalebeam_sym.numerics.periodic`: the monodromy is by central differences of the
flow map with the step rtol^(1/3) (the integration's error rtol/h against the
truncation h², balanced; variational equations would need ∂M̄/∂ψ, which the generated
terms do not give, and a saltation matrix at every switch, which differences of the flow
take in by themselves).  The curve is continued in Ω by pseudo-arclength, so it passes the
folds, and each point's stability is from its multipliers.

**With state** (a film's memory or structure, numerics/vibration_state.py): the state at
the span's nodes joins the flow's vector, and is slaved to each mechanical start
(numerics/periodic_state.py: the state the period returns with, at that start), so the
shooting and the continuation run on (a, a') alone, on the Python path.

Results, one entry per point of the curve (the run's curves): ``omega_ratio``,
``amplitude`` (first harmonic of mid-span ψ), ``phase`` (its lag behind the forcing, rad),
``psi_max``, ``psi_min``, ``mean``, ``harmonic_2``, ``harmonic_3``, ``W_cycle``
(dissipated per cycle), ``W_input`` (the forcing's work per cycle), ``zeta_eq`` =
W_cycle/(4π U_max) (U_max the stored energy at the larger extremum of ψ_mid),
``U_max``, ``multiplier`` (the largest |Floquet multiplier|), ``stable`` (|μ| ≤ 1 +
10 × the monodromy's error estimate: closer to the circle the differences cannot tell a
lightly damped orbit from a fold), ``residual`` (of the
periodic state, relative), ``energy_error`` (|W_cycle − W_input|/W_input) and
``converged``; the summary in the scalars.
"""
from __future__ import annotations

import math
from typing import Any, ClassVar, Mapping

import numpy as np

from ..errors import InputError
from ..evaluators.backends import get_backend
from ..evaluators.model import law_notes
from ..evaluators.registry import builtin_effects
from ..numerics import decay
from ..numerics.periodic import FlowFailed, continuation, first_harmonics
from ..numerics.periodic_state import SlavedFlow
from ..numerics import rig_sweeps
from ..numerics.compiled.modal import available as compiled_available
from ..numerics.vibration import DOMAIN_MARGIN, ModalModel, RhsBudgetExceeded
from ..numerics.vibration_state import StateModalModel, state_effect
from ..results.result import Result
from ..results.schema import BOTH, RUN, Quantity, Schema
from ..symbols import Key
from .base import Load
from .free import MODES
from .ringdown import (BUDGET_TIME, MAX_RHS_EVALUATIONS, _check_state_engagement,
                       _engagement_curvature, _integrate, compiled_budget, rhs_budget,
                       ring_down, ring_down_cost, scene_int)

#: harmonics of the mid-span ψ integrated beside the state (1 is the amplitude)
HARMONICS = 3
#: the shooting's Newton stops when its correction is below this many rtol of the state
NEWTON_TOL_FACTOR = 100.0
#: a multiplier counts as outside the unit circle beyond this many times the
#: monodromy's error estimate
STABILITY_MARGIN = 10.0
#: the largest Ω/Ω_n of the range (the first mode's response; mode k is at k²Ω_n)
OMEGA_RATIO_MAX = 100.0
#: flows of one point of the curve besides its differences: the corrector's, measured
#: 2 to 3 on the built-in scene, and the points the adaptive step adds near a peak
FLOWS_PER_POINT = 4.0

#: no default: a scale beam's response has superharmonic loops and folds (the default
#: scene's main peak near 1.37 Omega_n), whose cost depends on the range, so the scene
#: says where to look
RANGE = Key("load", "omega_ratio_range", "range", lower=0.0, upper=OMEGA_RATIO_MAX,
            upper_open=False,
            meaning="[lower, upper] Omega/Omega_n of a forced response curve")
FORCE = Key("load", "force", "float", unit="rad", lower=0.0,
            meaning="forcing F: the mid-span psi the distributed load (first mode's shape) "
                    "gives statically on the bare beam")
POINTS = Key("load", "curve_points", "int", lower=3, upper=2000, lower_open=False,
             upper_open=False, default=40, source="scene",
             meaning="nominal points of a forced response curve (more near its folds)")

#: a quantity of the run (per point: a curve; else a scalar of the summary)
_q = lambda name, unit, meaning: Quantity(name, unit, meaning, shown=(RUN,))  # noqa: E731
SCHEMA = Schema(
    quantities=(
        Quantity("omega_n", "rad/s", "natural frequency of the first mode"),
        Quantity("T_n", "s", "natural period 2 pi/Omega_n", shown=(RUN,)),
        _q("force", "rad", "forcing F (static mid-span psi on the bare beam)"),
        _q("omega_ratio", "1", "Omega/Omega_n of each point of the curve"),
        _q("amplitude", "rad", "first harmonic of mid-span psi"),
        _q("phase", "rad", "lag of the first harmonic behind the forcing"),
        _q("psi_max", "rad", "largest mid-span psi of the cycle"),
        _q("psi_min", "rad", "smallest mid-span psi of the cycle"),
        _q("mean", "rad", "mean of mid-span psi over the cycle"),
        _q("harmonic_2", "rad", "second harmonic of mid-span psi"),
        _q("harmonic_3", "rad", "third harmonic of mid-span psi"),
        _q("W_cycle", "1", "energy dissipated per cycle (E_B I_B L_B/d^2)"),
        _q("W_input", "1", "work of the forcing per cycle (E_B I_B L_B/d^2)"),
        _q("zeta_eq", "1", "W_cycle/(4 pi U_max), U_max at the larger extremum"),
        _q("U_max", "1", "stored energy at the larger extremum (E_B I_B L_B/d^2)"),
        _q("multiplier", "1", "largest |Floquet multiplier|"),
        _q("stable", "1", "all Floquet multipliers inside the unit circle (to the "
           "monodromy's accuracy)"),
        _q("residual", "1", "|z(T) - z(0)| of the periodic state, relative"),
        _q("energy_error", "1", "|W_cycle - W_input|/W_input"),
        _q("point_converged", "1", "the periodic state met its tolerance"),
        _q("points", "1", "points of the curve"),
        Quantity("folds", "1", "points where Omega turns (saddle-node folds)", shown=BOTH),
        Quantity("peak_amplitude", "rad", "largest amplitude on the curve", shown=BOTH),
        Quantity("peak_omega_ratio", "1", "Omega/Omega_n of the largest amplitude", shown=BOTH),
        _q("jumps_up", "1", "Omega/Omega_n where a slow upward sweep jumps (at a fold)"),
        _q("jumps_down", "1", "Omega/Omega_n where a slow downward sweep jumps"),
        _q("harmonics", "1", "harmonics of mid-span psi kept (0 to this)"),
        _q("flows", "1", "integrations over one period"),
        _q("state_cycles", "1", "periods integrated to settle an effect's state at the "
           "mechanical starts (with state)"),
        _q("rhs_evaluations", "1", "evaluations of the ODE's right-hand side"),
        _q("quadrature_error", "1", "largest estimate of the modal quadrature"),
        _q("panels", "1", "panels of the modal quadrature"),
        _q("modes", "1", "the odd modes k of the model"),
        _q("psi_engage", "rad", "curvature at which the scales engage"),
        _q("psi_lock", "rad", "locking curvature"),
    ),
)
#: the columns of a sweep: one response curve per point, summarized
SWEPT = ("peak_amplitude", "peak_omega_ratio", "folds", "omega_n")
#: the per-point results, which the run holds as curves (the rest, its scalars, are the
#: summary)
CURVES = ("omega_ratio", "amplitude", "phase", "psi_max", "psi_min", "mean", "harmonic_2",
          "harmonic_3", "W_cycle", "W_input", "zeta_eq", "U_max", "multiplier", "stable",
          "residual", "energy_error", "point_converged")


def curve_range(scene) -> tuple[float, float]:
    """[lower, upper] Ω/Ω_n of the scene's curve (a key the scene must set)."""
    lo, hi = scene.user[RANGE.path]
    return float(lo), float(hi)


def forced_cost(points: int, modes: int, rtol: float, lo: float, hi: float) -> float:
    """Estimated right-hand-side evaluations of a response curve: per point, the
    corrector's flows and the 2 (2 modes + 1) of its differences, each a forcing period
    of 1/r natural periods (averaged over the range) at the ring-down's cost per
    period."""
    per_period = ring_down_cost(1, modes, rtol)
    mean_inv_r = math.log(hi / lo) / (hi - lo)
    flows = points * (FLOWS_PER_POINT + 2 * (2 * modes + 1))
    # and the free ring-down of its backbone, at its longest
    return flows * per_period * mean_inv_r + BACKBONE_PERIODS[1] * per_period


def check_cost(scene, backend: str = "auto", v: Mapping[str, Any] | None = None) -> None:
    """Refuse, before any work, a response curve whose estimated cost passes the
    ring-down's budget on the path it would run on (ringdown.rhs_budget; the Python
    path's where an effect has state at the values ``v``)."""
    points, modes = scene_int(scene, POINTS.path), scene_int(scene, MODES.path)
    lo, hi = curve_range(scene)
    cost = forced_cost(points, modes, scene.rtol, lo, hi)
    budget = rhs_budget(scene, backend, modes, state=v is not None and scene.remembers(v))
    if cost > budget:
        raise InputError(
            f"load: a forced response of {points} points over Omega/Omega_n in [{lo:g}, "
            f"{hi:g}] with {modes} mode{'s' if modes > 1 else ''} at rtol {scene.rtol:g} "
            f"needs about {cost:.2g} evaluations of its right-hand side; at most "
            f"{budget:.0e} ({BUDGET_TIME}) are allowed", key=POINTS.path,
            value=points, valid=f"the estimate <= {budget:.0e}",
            hint="fewer points or modes, a range further from 0, or a larger rtol")


def bare_stiffness(model: ModalModel) -> float:
    """K₁ = c₁ ∂F₁/∂a₁ of the bare beam: its always-present stored terms (they act with
    or without scales) through the modal force factor, at a₁ = 1, at rest."""
    bare = [i for i in builtin_effects().values() if i.always and i.stored]
    beam = ModalModel(bare, model.values, model.modes, None, model.backend)
    e1 = np.zeros(model.modes)
    e1[0] = 1.0
    return float(beam.c[0] * beam.forces(e1, np.zeros(model.modes))[0][0])


class _Stopped(FlowFailed):
    """An integration over one period cannot start or did not reach its end (a bound of
    the domain, a right-hand side that is not finite)."""


class ForcedFlow:
    """One forcing period of the Galerkin equations plus f cos(rτ) on the first mode: the
    flow map z → z(T) of the periodic state z = (a, a', and an effect's state at the
    span's nodes where the model has one), with the cycle's integrals."""

    def __init__(self, model: ModalModel, force: float, rtol: float, compiled: bool = True):
        self.model, self.rtol = model, float(rtol)
        # an effect's state runs on the Python path only
        self.compiled = bool(compiled) and not isinstance(model, StateModalModel)
        m = model.modes
        self.m = m
        self.K1 = bare_stiffness(model)
        self.f = self.K1 * float(force) / float(model.s_mid[0])
        self.h = np.arange(1, HARMONICS + 1)
        self.calls = 0
        scale = max(float(force), 1e-300)
        E = max(model.stored(model.initial_state(scale)[:m]), 1e-300)
        #: the model's own vector (a, a', D and an effect's state at the span's nodes),
        #: then W_in, the mean and the harmonics of ψ over a period
        self.n0 = n0 = model.size()
        self._atol = np.concatenate([model.tolerances(scale, E, rtol), [rtol * E],
                                     np.full(1 + 2 * HARMONICS, rtol * scale)])
        self._extras = slice(n0 + 1, None)
        lower, upper = model.domain()
        self._bounds = (lower * (1 - DOMAIN_MARGIN), upper * (1 - DOMAIN_MARGIN))

    def rhs(self, r: float):
        m, model, f, h, n0 = self.m, self.model, self.f, self.h, self.n0
        k1 = 2.0 * float(model.kappa[0])

        def rhs(tau, y):
            out = np.empty_like(y)
            out[:n0] = model.rhs(tau, y[:n0])
            c = math.cos(r * tau)
            out[m] += f * c
            psi = float(model.s_mid @ y[:m])
            out[n0] = k1 * f * c * y[m]
            out[n0 + 1] = psi
            out[n0 + 2::2] = psi * np.cos(h * r * tau)
            out[n0 + 3::2] = psi * np.sin(h * r * tau)
            return out
        return rhs

    def __call__(self, z: np.ndarray, r: float):
        m, model = self.m, self.model
        self.calls += 1
        T = 2.0 * np.pi / r
        self._check_start(z)
        # z: (a, a') and the effect's state at the span's nodes where it has one
        y0 = np.concatenate([z[:2 * m], [0.0], z[2 * m:], np.zeros(2 + 2 * HARMONICS)])
        rhs = self.rhs(r)
        # DOP853 from a state whose right-hand side is NaN takes a NaN first step, and its
        # time then never reaches T: it runs until the budget is spent (a start past
        # psi_lock did, 1e7 evaluations for one period); one evaluation refuses it
        if not np.all(np.isfinite(rhs(0.0, y0))):
            raise _Stopped("the right-hand side is not finite at the start of the period")
        atol = self._atol.copy()
        atol[self._extras] *= T
        # the same right-hand side in one compiled call where the model has one
        forcing = {"force": self.f, "ratio": float(r), "harmonics": HARMONICS,
                   "k1": 2.0 * float(model.kappa[0])}
        sol = _integrate(model, y0, T, np.array([T]), self.rtol, atol, rhs=rhs,
                         compiled=self.compiled, forcing=forcing)
        if sol.t.size == 0 or sol.t[-1] < T:
            raise _Stopped(sol.message)
        y = sol.y[:, -1]
        if not np.all(np.isfinite(y)):
            raise _Stopped("the state after one period is not finite")
        n0 = self.n0
        amp, phase = first_harmonics(y[n0 + 2::2], y[n0 + 3::2], T)
        ye = sol.y_events[0]
        psi_e = ye[:, :m] @ model.s_mid if ye.size else np.empty(0)
        psi = np.concatenate([[float(model.s_mid @ z[:m])], psi_e])
        # the stored energy of every effect, the state's film included
        ends = [ye[int(np.argmax(psi_e))][:n0], ye[int(np.argmin(psi_e))][:n0]] \
            if ye.size else [y0[:n0]]
        U_max = max(model.stored_state(x) for x in ends)
        extra = {"amplitude": float(amp[0]), "phase": float(phase[0]),
                 "harmonic_2": float(amp[1]), "harmonic_3": float(amp[2]),
                 "mean": float(y[n0 + 1] / T), "psi_max": float(psi.max()),
                 "psi_min": float(psi.min()), "W_cycle": float(y[2 * m]),
                 "W_input": float(y[n0]), "U_max": float(U_max)}
        return np.concatenate([y[:2 * m], y[2 * m + 1:n0]]), extra

    def _check_start(self, z: np.ndarray) -> None:
        """Refuse a start the right-hand side is not defined at (not finite, or ψ past a
        bound of the terms' domain): the integration's bound is an event it meets on the
        way out, not a start already beyond it."""
        if not np.all(np.isfinite(z)):
            raise _Stopped("the state is not finite")
        lo, hi = self._bounds
        pmin, pmax = self.model.span_extremes(z[:self.m])
        if pmin <= lo or pmax >= hi:
            psi, bound = (pmin, lo) if pmin <= lo else (pmax, hi)
            raise _Stopped(f"a period cannot start at psi = {psi:.6g} rad, past {bound:.6g} "
                           "rad, where the scales' kinematics end (|psi| < psi_lock)")


#: the first guess's swing is at most this fraction of the way to the nearest bound of
#: the domain (psi_lock on the engaged side): the guess is only Newton's start, a start
#: past the bound cannot be integrated at all, and half the way leaves the orbit room to
#: grow (the scales harden) before its first period meets the bound
GUESS_SWING = 0.5


def _small_swing(model: ModalModel, amplitude: float, rate: float) -> tuple[float, float]:
    """(K, C): the first mode's stiffness and viscous damping of the scene's own model
    at a swing ``amplitude`` of a₁ and a rate ``rate`` of a₁' (secants).  The scales act
    on one side only: K is the bilinear oscillator's, whose free period is the sum of the
    half periods π/√K± of its two sides; C is the mean of the two sides' (each acts for
    about half the cycle)."""
    e1 = np.zeros(model.modes)
    e1[0] = 1.0
    c1 = float(model.c[0])
    K, C = [], []
    for side in (1.0, -1.0):
        a = side * amplitude * e1
        at_rest = model.forces(a, np.zeros_like(e1))[0][0]
        K.append(c1 * at_rest / (side * amplitude))
        C.append(c1 * (model.forces(a, rate * e1)[0][0] - at_rest) / rate)
    if min(K) <= 0:
        return float("nan"), float("nan")
    w = 2.0 / (1.0 / math.sqrt(K[0]) + 1.0 / math.sqrt(K[1]))
    return w * w, 0.5 * (C[0] + C[1])


def _initial_guess(flow: ForcedFlow, r: float) -> np.ndarray:
    """The first point's start: the linear response a₁ = Re[A e^{irτ}], A = f/(K − r² +
    iCr), of the scene's own model at the forcing's scale (:func:`_small_swing` at the
    static swing), at τ = 0, its swing capped at GUESS_SWING of the way to the domain's
    bound.

    Why not the bare beam's response f/(K₁ − r²): the scales stiffen the beam (the
    default scene's small swings resonate at 1.364 Ω_n, not 1), and at r = 1 that guess
    was 1000 F, past ψ_lock.  Why not a few periods of time integration first: the film
    barely damps small swings (multipliers 0.999998 at F = 0.001), so a transient would
    not decay in any affordable number of periods; Newton, from the linear response or
    even from rest, converges in 6 to 7 iterations there."""
    model, m = flow.model, flow.m
    s1 = float(model.s_mid[0])
    swing = max(abs(flow.f / flow.K1), 1e-300)
    K, C = _small_swing(model, swing, swing * r)
    if not (np.isfinite(K) and np.isfinite(C)):
        K, C = flow.K1, 0.0  # the bare beam (the model's terms do not reach this swing)
    den = complex(K - r * r, C * r)
    A = flow.f / den if den != 0 else complex(np.inf)
    lo, hi = model.domain()
    bound = GUESS_SWING * min(abs(lo), abs(hi)) / abs(s1)
    if not abs(A) <= bound:
        A = A / abs(A) * bound if np.isfinite(abs(A)) else complex(bound)
    z = np.zeros(2 * m)
    z[0], z[m] = A.real, -r * A.imag
    return z


def _folds(r: np.ndarray) -> int:
    d = np.sign(np.diff(r))
    d = d[d != 0]
    return int(np.count_nonzero(d[1:] != d[:-1]))


#: the free vibration a response curve is drawn against (its backbone): released at
#: BACKBONE_MARGIN times the curve's largest peak of mid-span ψ, and run until the free
#: decay at the damping the curve measured at that peak brings it to BACKBONE_DECAY of it,
#: within BACKBONE_PERIODS
BACKBONE_MARGIN = 1.02
BACKBONE_DECAY = 0.6
BACKBONE_PERIODS = (4, 40)


def free_backbone(scene, v: Mapping[str, Any], backend: str, top: float, zeta: float,
                  modes: int) -> dict[str, np.ndarray]:
    """The backbone of the scene's free vibration through the curve's peak: per cycle of
    the ring-down released at ``top`` (rad, a little above the largest forced peak), the
    mean of its two positive peaks ``psi_max`` (rad) and its frequency ``omega_ratio``
    (Ω/Ω_n) — the curve the forced peaks follow as the damping goes to zero.  Empty
    where the release would pass ψ_lock."""
    empty = {"psi_max": np.empty(0), "omega_ratio": np.empty(0)}
    start = BACKBONE_MARGIN * top
    if not (start > 0 and start < float(v.get("psi_lock", np.inf))):
        return empty
    lo, hi = BACKBONE_PERIODS
    need = math.log(1.0 / BACKBONE_DECAY) / (2 * math.pi * zeta) if zeta > 0 else hi
    periods = int(min(max(math.ceil(need), lo), hi))
    rd = ring_down(scene, {**v, "amplitude": start}, backend, modes=modes,
                   periods=periods, samples=8 * periods + 1)
    (tp, vp), _ = decay.split_peaks(rd.peak_t, rd.peak_psi)
    c = decay.cycles(tp, vp)
    return {"psi_max": c.amplitude, "omega_ratio": c.frequency / float(v["omega_n"])}


#: the progress of a response curve: the share of its range of Ω/Ω_n passed, in percent
#: (the number of points is not known before: they crowd near folds)
PROGRESS_STEPS = 100


def run_forced(scene, v: Mapping[str, Any], backend: str = "auto",
               backbone: bool = True, progress=None) -> Result:
    """The response curve of a ``[load] kind = "forced"`` scene as a Result (with the free
    backbone through its peak unless ``backbone`` is False: a sweep's points).
    ``progress``: None, or a factory ``(total, label, unit) -> Progress``, told the share
    of the range of Ω/Ω_n the curve has passed (closed when the run ends or fails)."""
    modes = scene_int(scene, MODES.path)
    points = scene_int(scene, POINTS.path)
    lo, hi = curve_range(scene)
    F = float(v["force"])
    rtol = scene.rtol
    psi_e = _engagement_curvature(scene, v)
    model = ModalModel(scene.infos, v, modes, psi_e, backend)
    qtol = 0.1 * rtol
    lock = float(v.get("psi_lock", np.inf))
    # the panels for a swing up to the lock (where the scales act) or 50 F
    model.choose_panels(min(50 * F, 0.9 * lock) if np.isfinite(lock) else 50 * F, qtol)
    stateful = state_effect(scene.infos, v) is not None
    if stateful:
        # the response swings from 0 past any psi_engage > 0
        _check_state_engagement(v, psi_e, np.inf)
        model = StateModalModel(scene.infos, v, modes, psi_e, backend, model.panels)
    model.rhs_budget = (compiled_budget(modes) if compiled_available(model) and not stateful
                        else MAX_RHS_EVALUATIONS)
    flow = ForcedFlow(model, F, rtol)
    shooting = _slaved(flow, model, F, rtol) if stateful else flow
    found = []
    notes: list[str] = []
    tol = NEWTON_TOL_FACTOR * rtol
    step = rtol ** (1.0 / 3.0)
    stopped = ""
    # then from rest: always a state the flow can take, and where the response is nearly
    # linear Newton converges from anywhere (onto the small-swing branch)
    starts = [_initial_guess(flow, lo), np.zeros(2 * modes)]
    bar = progress(PROGRESS_STEPS, "response curve", "% of the range") if progress else None

    def told(q) -> None:
        found.append(q)
        if bar is not None:
            # the furthest Ω reached: the curve goes back between folds, the count does not
            done = int(PROGRESS_STEPS * min(1.0, max(0.0, (q.r - lo) / (hi - lo))))
            if done > bar.done:
                bar.update(done - bar.done)
    try:
        stopped = continuation(shooting, starts, lo, hi, points=points, tol=tol, step=step,
                               on_point=told).stopped
    except _Stopped as exc:
        stopped = f"an integration stopped: {exc}"
    except RhsBudgetExceeded:
        stopped = (f"the curve passed {model.rhs_budget:.0e} evaluations of its "
                   f"right-hand side ({BUDGET_TIME}); fewer points or modes, or a larger rtol")
    finally:
        if bar is not None:
            if not stopped and found and found[-1].r >= hi:
                bar.update(PROGRESS_STEPS - bar.done)
            bar.close()
    if stopped:
        notes.append(f"the curve stops early: {stopped}")
    # the monodromy is good to about step² + rtol/step (numerics/periodic.py): a multiplier
    # that close to the unit circle is a lightly damped stable orbit or a fold, and is
    # reported stable
    margin = STABILITY_MARGIN * (step * step + rtol / step)
    cols: dict[str, list] = {k: [] for k in CURVES}
    for p in found:
        e = p.extra
        W, Win = e["W_cycle"], e["W_input"]
        mult = float(np.max(np.abs(p.multipliers)))
        row = {"omega_ratio": p.r, "multiplier": mult, "stable": mult <= 1.0 + margin,
               "U_max": e["U_max"],
               "residual": p.residual, "point_converged": p.converged,
               "zeta_eq": W / (4 * np.pi * e["U_max"]) if e["U_max"] > 0 else 0.0,
               "energy_error": abs(W - Win) / abs(Win) if Win else 0.0,
               **{k: e[k] for k in ("amplitude", "phase", "psi_max", "psi_min", "mean",
                                    "harmonic_2", "harmonic_3", "W_cycle")},
               "W_input": Win}
        for k in CURVES:
            cols[k].append(row[k])
    pts = SCHEMA.values()
    for k, x in cols.items():
        pts.set(k, np.asarray(x, bool if k in ("stable", "point_converged") else float))
    curves = dict(pts.value)
    om_n = float(v["omega_n"])
    out = SCHEMA.values().set("omega_n", om_n).set("T_n", float(v["T_n"])).set("force", F)
    amp = curves["amplitude"]
    out.set("points", len(found)).set("folds", _folds(curves["omega_ratio"]))
    drawn, backbone = backbone, None
    if amp.size:
        i = int(np.argmax(amp))
        out.set("peak_amplitude", float(amp[i]))
        out.set("peak_omega_ratio", float(curves["omega_ratio"][i]))
        j = int(np.argmax(curves["psi_max"]))
    # a backbone through points that did not converge would draw nothing true
    if amp.size and drawn and curves["point_converged"].any():
        backbone = free_backbone(scene, v, backend, float(curves["psi_max"][j]),
                                 float(curves["zeta_eq"][j]), modes)
    sweeps = {}
    if amp.size:
        for name, up in (("sweep_up", True), ("sweep_down", False)):
            path = rig_sweeps.sweep(curves["omega_ratio"], amp, curves["stable"], up)
            sweeps[name] = {"omega_ratio": path.omega_ratio, "amplitude": path.response}
            out.set(f"jumps_{'up' if up else 'down'}", [j[0] for j in path.jumps])
    out.set("harmonics", HARMONICS).set("rhs_evaluations", model.n_rhs)
    out.set("flows", flow.calls)
    if stateful:
        out.set("state_cycles", shooting.cycles)
        notes.append("the film's state at the span's nodes is solved at every mechanical "
                     "start for the value it returns with after one period (cycles with "
                     "a secant per node and Anderson mixing), and the periodic orbit "
                     "shot in (a, a') alone (numerics/periodic_state.py)")
    out.set("quadrature_error", model.max_quad_error).set("panels", model.panels)
    out.set("modes", [int(k) for k in model.k])
    if model.psi_e is not None and np.isfinite(model.psi_e):
        out.set("psi_engage", model.psi_e).set("psi_lock", lock)
    quad_ok = model.max_quad_error <= qtol
    if not quad_ok:
        notes.append(f"the span quadrature's estimate {model.max_quad_error:.3g} missed "
                     f"rtol/10 = {qtol:.3g} on {model.panels} panels")
    finite = all(np.all(np.isfinite(x)) for x in curves.values())
    if found and not finite:
        bad = [k for k, x in curves.items() if not np.all(np.isfinite(x))]
        notes.append(f"values of the curve are not finite: {', '.join(bad)}")
    errors = np.concatenate([[0.0], curves["residual"], curves["energy_error"]])
    estimate = float(errors.max()) if np.all(np.isfinite(errors)) else float("inf")
    converged = bool(not stopped and found and curves["point_converged"].all() and quad_ok
                     and finite)
    scalars = SCHEMA.nested(out.judge(error_estimate=estimate, converged=converged))
    load = {"kind": ForcedLoad.kind, "force": F, "omega_ratio_range": [lo, hi],
            "curve_points": points, "modes": modes, "rtol": rtol}
    assumptions = list(scene.assumptions())
    assumptions.append("simply supported beam, odd modes sin(k pi x/L_B); the load is "
                       "distributed in the first mode's shape, F cos(Omega t); the periodic "
                       "steady state of each Omega (transients decayed); the section moment "
                       "is the toolkit's M(psi, psidot) at every x")
    be = get_backend(backend)
    tables = {**({"backbone": backbone} if backbone is not None else {}), **sweeps}
    return Result(scene=scene.name, effects=list(scene.effects), load=load, curves=curves,
                  tables=tables,
                  scalars=scalars, parameters=scene.describe_parameters(v),
                  assumptions=assumptions, defaults_applied=scene.defaults_applied(),
                  ignored=dict(scene.ignored),
                  notes=list(scene.notes) + notes + law_notes(be),
                  meta={"model_effects": list(scene.model_effects),
                        "backend": be.name, "rtol": rtol},
                  units={q.name: q.unit for q in SCHEMA.quantities})


def _slaved(flow: ForcedFlow, model: StateModalModel, force: float, rtol: float
            ) -> SlavedFlow:
    """The forced flow with the state slaved to each mechanical start, solved to rtol of
    each state variable's scale at the forcing's swing (the curve's smallest)."""
    m = model.modes
    tol = np.repeat(rtol * model.state_scales(max(force, 1e-300)), model.nodes_count)
    rest = model.initial_state(0.0)[2 * m + 1:]
    return SlavedFlow(flow, 2 * m, tol, rest)


class ForcedLoad(Load):
    kind: ClassVar[str] = "forced"
    meaning: ClassVar[str] = ("a distributed load in the first mode's shape at Omega: the "
                              "periodic response over a range of Omega/Omega_n")
    keys: ClassVar[tuple[Key, ...]] = (FORCE, RANGE, POINTS, MODES)
    end_key: ClassVar[str] = "load.force"
    required: ClassVar[tuple[str, ...]] = ("load.force", "load.omega_ratio_range")
    example: ClassVar[Mapping[str, Any]] = {"load.force": 0.001,
                                            "load.omega_ratio_range": [0.9, 1.2]}
    needs_natural_frequency: ClassVar[bool] = True
    pointwise: ClassVar[bool] = True
    with_state: ClassVar[bool] = True
    schema: ClassVar[Schema] = SCHEMA
    figure: ClassVar[str] = "response_curve"
    signed_rate: ClassVar[bool] = True
    reports_progress: ClassVar[bool] = True

    def end_assumption(self, scene) -> list[str]:
        return []  # the force is required

    def peak_rate(self, vals: Mapping[str, Any], natural_frequency) -> np.ndarray:
        """A bound of |ψ̇| for the check of a scene's own law: the engaged side, where the
        film acts, swings below ψ_lock, at most at the largest Ω/Ω_n a range may have
        (the load's values do not hold the scene's range)."""
        om_n = vals["omega_n"] if "omega_n" in vals else natural_frequency(vals)
        swing = np.maximum(np.asarray(vals["force"], float),
                           np.asarray(vals.get("psi_lock", 0.0), float))
        return swing * OMEGA_RATIO_MAX * np.asarray(om_n, float)

    def run(self, scene, v: Mapping[str, Any], backend: str, progress=None) -> Result:
        check_cost(scene, backend, v)
        backend = scene.backend(backend)  # the scene's model, its own law included
        return run_forced(scene, v, backend, progress=progress)

    def batch(self, scene, v: Mapping[str, Any], shape: tuple, backend: str
              ) -> dict[str, Any]:
        """One response curve per point of the block (over the force, the film, ...): its
        peak, where it lies, its folds and Ω_n; a curve does not vectorize, so the
        points run one by one (``pointwise``: on processes)."""
        check_cost(scene, backend, v)
        backend = scene.backend(backend)  # the scene's model, its own law included
        cols = {n: np.full(shape, np.nan) for n in SWEPT}
        conv = np.zeros(shape, bool)
        arrays = {k: np.broadcast_to(np.asarray(x, float), shape) for k, x in v.items()
                  if isinstance(x, (int, float, np.ndarray))}
        for idx in np.ndindex(shape):
            vi = {**v, **{k: float(a[idx]) for k, a in arrays.items()}}
            r = run_forced(scene, vi, backend, backbone=False)
            for n in SWEPT:
                x = r.scalars.get(n)
                cols[n][idx] = np.nan if x is None else float(x)
            conv[idx] = bool(r.scalars["converged"])
        out = SCHEMA.values()
        for n, x in cols.items():
            out.set(n, x)
        out.judge(converged=conv)
        return {**SCHEMA.flat(out), "_stats": {"response_curves": int(np.prod(shape))}}


__all__ = ["ForcedLoad", "SCHEMA", "ForcedFlow", "run_forced", "forced_cost", "check_cost",
           "bare_stiffness", "curve_range", "HARMONICS"]
