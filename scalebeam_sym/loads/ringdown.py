"""Ring-down of a free vibration, its decay, and the quasi-static comparison.

``ring_down(scene, values)`` integrates the Galerkin equations of
:mod:`scalebeam_sym.numerics.vibration` with DOP853 (scipy's ``solve_ivp``) from rest in
the first mode's shape with mid-span ψ = ``amplitude``, for ``periods`` periods
T_n = 2π/Ω_n; every extremum of the mid-span ψ is an event of the integrator (located on
its dense output).  The dissipated energy is a state of the ODE, so the energy balance
kinetic + stored + dissipated = initial is an independent check of the run.  Given a
``progress`` factory it reports the simulated periods t/T_n done (:class:`_Watch`).
:class:`scalebeam_sym.loads.free.FreeLoad` turns it into a Result, or into the scalars
of a sweep, one ring-down per point.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..errors import CannotRun, InputError, ModelDomainError
from ..numerics import decay
from ..numerics import energy as en
from ..numerics.vibration import DOMAIN_MARGIN, ModalModel, RhsBudgetExceeded
from ..numerics.vibration_state import StateModalModel, state_effect

#: samples of the curves per period when the scene does not set output.points
SAMPLES_PER_PERIOD = 40
#: reruns with twice the panels when the quadrature estimate missed rtol during a run
MAX_RERUNS = 3
#: right-hand-side evaluations between two looks at the simulated time for the progress
#: (a few milliseconds of a run; the printer throttles what it shows further)
PROGRESS_EVERY = 64


#: right-hand-side evaluations of DOP853 per period of the first mode at rtol 1e-10, per
#: k_max**2 (the highest mode's frequency over the first's): 1330 measured for one mode,
#: 240 to 900 per k_max**2 for 4 to 8 modes; an estimate of the order of the work, for a
#: refusal before it starts (the count during the run is the exact bound)
RHS_PER_PERIOD = 1400.0
#: the most evaluations a ring-down may take (about 15 minutes at 0.1 ms each, what one
#: evaluation of the modal sums costs on this toolkit's backends on a laptop core)
MAX_RHS_EVALUATIONS = 1e7
BUDGET_TIME = "about 15 minutes"
#: about the same time on the compiled path, per mode: an evaluation there costs 1 to 2
#: µs with 1 to 3 modes and the film (measured; the bench's vibration section), and its
#: modal sums grow with the modes
MAX_COMPILED_RHS_EVALUATIONS = 5e8


def rhs_budget(scene, backend: str = "auto", modes: int | None = None,
               state: bool = False) -> float:
    """The most right-hand-side evaluations a ring-down of ``scene`` may take: the
    compiled path's (MAX_COMPILED_RHS_EVALUATIONS / modes) where it runs there, else
    the Python path's — always with ``state`` (an effect's state has no compiled
    path)."""
    from ..evaluators.backends import get_backend
    from ..numerics.compiled import modal as cm

    modes = modes or scene_int(scene, "load.modes")
    be = get_backend(scene.backend(backend))
    return (compiled_budget(modes) if not state and cm.runs_compiled(be, scene.infos)
            else MAX_RHS_EVALUATIONS)


def compiled_budget(modes: int) -> float:
    """The compiled path's budget of a ring-down with ``modes`` modes."""
    return MAX_COMPILED_RHS_EVALUATIONS / max(1, int(modes))


#: a free vibration is converged when its energy balance (kinetic + stored + dissipated =
#: initial) holds to this many times rtol over the whole run
ENERGY_ERROR_FACTOR = 10.0


#: the integrator's step tolerance is the run's rtol divided by periods/DRIFT_PERIODS
#: (at least 1): DOP853 keeps rtol per step, and its energy drift grows about linearly
#: with the run (0.35 to 1.2 rtol per period measured on bending alone, the least damped
#: case), so that a run of any length keeps its balance within ENERGY_ERROR_FACTOR x rtol
#: at a cost that grows only as (periods/DRIFT_PERIODS)**(1/8)
DRIFT_PERIODS = 4.0
#: the tightest step tolerance used: rounding of the state, about 1e-16 a step, is of
#: its order over a run; a run that needs less is judged by its balance as always
MIN_STEP_RTOL = 1e-14


#: and divided by this for a rate law that is not linear in the rate: its kinks at rest
#: (|γ̇|^n, a yield stress) and at rates of its own (a floor) left the peaks of three
#: periods 20 to 90 rtol off with the step tolerance at rtol (six laws of the shelf in
#: docs/laws.md), 2 to 3 rtol at rtol/10
NONLINEAR_RATE_FACTOR = 10.0


def step_rtol(rtol: float, periods: float, nonlinear_rate: bool = False) -> float:
    """The integrator's step tolerance for a run of ``periods`` periods asked for
    ``rtol`` (see DRIFT_PERIODS and NONLINEAR_RATE_FACTOR)."""
    step = float(rtol) / max(1.0, float(periods) / DRIFT_PERIODS)
    if nonlinear_rate:
        step /= NONLINEAR_RATE_FACTOR
    return max(step, min(MIN_STEP_RTOL, float(rtol)))


def integrated(rd: "RingDown") -> bool:
    """Whether the integrator reached the end of the run."""
    return _reached(rd.status)


def _reached(status: str) -> bool:
    return not status or "success" in status.lower() or "reached" in status


def balanced(rd: "RingDown", rtol: float) -> bool:
    """Whether the run's energy balance holds to ENERGY_ERROR_FACTOR x rtol (finite)."""
    e = float(rd.energy_error)
    return bool(np.isfinite(e) and e <= ENERGY_ERROR_FACTOR * rtol)


def ring_down_cost(periods: int, modes: int, rtol: float) -> float:
    """Estimated right-hand-side evaluations of a ring-down: the step of an explicit
    8th-order pair scales with the highest mode's period and with rtol**(1/8)."""
    k_max = 2 * int(modes) - 1
    return RHS_PER_PERIOD * int(periods) * k_max**2 * (1e-10 / float(rtol)) ** 0.125


def check_cost(scene, backend: str = "auto", v: Mapping[str, Any] | None = None) -> None:
    """Refuse, before any work, a ring-down whose estimated cost passes the budget of
    the path it would run on (:func:`rhs_budget`; the Python path's where an effect has
    state at the values ``v``)."""
    periods, modes = scene_int(scene, "load.periods"), scene_int(scene, "load.modes")
    cost = ring_down_cost(periods, modes, step_rtol(scene.rtol, periods))
    budget = rhs_budget(scene, backend, state=v is not None and scene.remembers(v))
    if cost > budget:
        raise InputError(
            f"load: a ring-down of {periods} periods with {modes} mode"
            f"{'s' if modes > 1 else ''} at rtol {scene.rtol:g} needs about {cost:.2g} "
            f"evaluations of its right-hand side; at most {budget:.0e} "
            f"({BUDGET_TIME}) are allowed", key="load.periods", value=periods,
            valid=f"periods x (2 modes - 1)^2 x {RHS_PER_PERIOD:g} <= "
                  f"{budget:.0e}", hint="fewer periods or modes, or a "
            "larger rtol")


def scene_int(scene, key: str) -> int:
    """An integer key of the scene, its default where the scene sets none."""
    return int(scene.user.get(key, scene.key(key).default))


@dataclass
class RingDown:
    """A free-vibration run in physical time (s) and energies in E_B I_B L_B/d²."""

    t: np.ndarray
    psi_mid: np.ndarray
    modal: np.ndarray  # (samples, modes): ψ amplitude of each mode
    kinetic: np.ndarray
    stored: np.ndarray
    dissipated: np.ndarray
    peak_t: np.ndarray
    peak_psi: np.ndarray
    peak_dissipated: np.ndarray
    energy0: float
    energy_error: float
    model: ModalModel
    steps: int
    status: str
    #: times (s) at which mid-span ψ crossed ψ_e, down and up alternately
    crossings: np.ndarray = field(default_factory=lambda: np.empty(0))


def _engagement_curvature(scene, v: Mapping[str, Any]) -> float | None:
    if not scene.engages:
        return None
    from ..evaluators.registry import kinematic_params
    from ..numerics.roots import psi_engage

    try:
        return float(psi_engage({n: v[n] for n in kinematic_params()}, v["theta0"]))
    except ModelDomainError:
        return float("inf")  # θ0 beyond θ(ψ_lock): the scales never engage


class _Watch:
    """The simulated periods of a ring-down, told to a progress: every PROGRESS_EVERY
    evaluations of the right-hand side it reads their time τ (τ = Ω_n t, a period is
    2π) and counts the whole periods done (the stages of a step look ahead of it by less
    than a step, and a step redone up to a switch looks back; the count only grows)."""

    def __init__(self, progress, periods: int):
        self.progress, self.periods, self._calls = progress, int(periods), 0

    def wrap(self, rhs):
        """``rhs`` that looks at its time every PROGRESS_EVERY calls (the same values)."""
        def watched(tau, y):
            self._calls += 1
            if self._calls % PROGRESS_EVERY == 0:
                self.reached(tau)
            return rhs(tau, y)
        return watched

    def reached(self, tau: float) -> None:
        done = min(self.periods, int(tau / (2 * np.pi)))
        if done > self.progress.done:
            self.progress.update(done - self.progress.done)


def ring_down(scene, v: Mapping[str, Any], backend: str = "auto",
              modes: int | None = None, periods: int | None = None,
              rtol: float | None = None, samples: int | None = None,
              progress=None, compiled: bool = True, panels: int | None = None
              ) -> RingDown:
    """Integrate the free vibration of ``scene`` (values ``v`` from ``scene.resolve()``);
    the keyword arguments override the scene's.  ``progress``: None, or a factory
    ``(total, label, unit) -> scalebeam_sym.results.progress.Progress`` that is given the
    simulated periods done (closed when the run ends, fails or is interrupted).
    ``compiled``: False runs the Python reference path (see :func:`_integrate`);
    ``panels``: the fewest fixed panels of the span quadrature.

    An effect with state (numerics/vibration_state.py) carries it at the span's fixed
    nodes, on the Python path; its panels start as those the same film without state
    chooses, stay fixed over a run (the state lives on them), and are doubled for a run
    again where its quadrature or balance missed (:func:`_state_reruns`)."""
    modes = modes or scene_int(scene, "load.modes")
    periods = periods or scene_int(scene, "load.periods")
    rtol = rtol or scene.rtol
    A = float(v["amplitude"])
    if samples is None:
        samples = (scene.points if "output.points" in scene.user
                   else SAMPLES_PER_PERIOD * periods + 1)
    psi_e = _engagement_curvature(scene, v)
    model = ModalModel(scene.infos, v, modes, psi_e, backend, panels or 2)
    step = step_rtol(rtol, periods, model.nonlinear_rate)
    # the quadrature is held an order tighter than the ODE, so it does not limit it
    qtol = 0.1 * step
    model.choose_panels(A, qtol)
    stateful = state_effect(scene.infos, v) is not None
    if stateful:
        _check_state_engagement(v, psi_e, A)
        model = StateModalModel(scene.infos, v, modes, psi_e, backend, model.panels)
    om = model.omega_n
    m = modes
    tau_end = 2 * np.pi * periods
    y0 = model.initial_state(A)
    E0 = model.stored_state(y0)
    _check_resolvable(model, A, E0, step)
    atol = model.tolerances(A, E0, step)

    t_eval = np.linspace(0.0, tau_end, samples)
    from ..numerics.compiled import modal as cm

    model.rhs_budget = (compiled_budget(modes) if compiled and not stateful
                        and cm.available(model) else MAX_RHS_EVALUATIONS)
    bar = progress(periods, "ring-down", "periods") if progress else None
    try:
        watch = _Watch(bar, periods) if bar else None
        if stateful:
            model, sol = _state_reruns(model, A, tau_end, t_eval, step, atol, rtol, qtol,
                                       periods, watch)
        else:
            sol = _reruns(model, y0, tau_end, t_eval, step, atol, qtol, periods, modes,
                          watch, compiled)
        if bar and _reached(sol.message):
            bar.update(periods - bar.done)  # the last steps since the last look
    finally:
        if bar:
            bar.close()
    if stateful:  # of the model the last run had (its panels)
        E0 = model.stored_state(model.initial_state(A))
    Y = sol.y
    a, ad, D = Y[:m].T, Y[m:2 * m].T, Y[2 * m]
    kin = np.sum(model.kappa * ad**2, axis=1) if ad.size else np.empty(0)
    sto = (sol.stored if sol.stored is not None
           else np.array([model.stored_state(x) for x in Y.T]))
    total = kin + sto + D
    # the start is the first extremum (at rest); an event found at τ = 0 is that one
    te, ye = sol.t_events[0], sol.y_events[0]
    keep = te > 1e-9 * tau_end
    te, ye = te[keep], ye[keep]
    pt = np.concatenate([[0.0], te])
    pp = np.concatenate([[A], ye[:, :m] @ model.s_mid if ye.size else []])
    pd = np.concatenate([[0.0], ye[:, 2 * m] if ye.size else []])
    ek = np.sum(model.kappa * ye[:, m:2 * m]**2, axis=1) if ye.size else np.empty(0)
    if sol.stored_events is not None:
        es = sol.stored_events[keep]
    else:
        es = np.array([model.stored_state(y) for y in ye]) if ye.size else np.empty(0)
    etot = np.concatenate([total, ek + es + pd[1:]])
    err = float(np.max(np.abs(etot - E0)) / E0) if E0 > 0 else 0.0
    return RingDown(sol.t / om, a @ model.s_mid, a, kin, sto, D, pt / om, pp, pd, E0, err,
                    model, sol.segments, sol.message, sol.crossings / om)


def _budgeted(model: ModalModel, y0, tau_end, t_eval, rtol, atol, periods: int,
              watch: "_Watch | None") -> "_Solution":
    """One run on the Python path, its budget's overrun a CannotRun."""
    try:
        return _integrate(model, y0, tau_end, t_eval, rtol, atol, watch, compiled=False)
    except RhsBudgetExceeded as exc:
        raise _over_budget(model, exc, periods) from None


def _check_state_engagement(v: Mapping[str, Any], psi_e: float | None, amplitude: float
                            ) -> None:
    """Refuse a vibration with state whose engagement boundary would move inside the
    span (0 < ψ_e < amplitude; a forced response swings from 0 up: amplitude ∞): every
    fixed node's rates jump as the boundary crosses it, and the steps around each
    crossing cost hundreds of evaluations without the balance
    meeting rtol (θ0 = 10°, λ_M Ω_n = 0.2: 1.4e-5 at rtol 1e-6 with 8 panels in 210 s
    for two periods; 2.6e-4 at rtol 1e-5 with 16).  With ψ_e = 0 (θ0 = θ(0)) the whole
    span engages at once, at a switch the integrator restarts on."""
    from ..symbols import PARAMS

    if psi_e is None or not np.isfinite(psi_e) or not 0.0 < psi_e < abs(amplitude):
        return
    p = PARAMS["theta0"]
    deg = float(np.degrees(float(v["theta0"])))
    raise InputError(
        f"{p.table}.theta0_deg = {deg:g}: a vibration whose film has state needs the "
        f"whole span to engage at once (theta0 = theta(0), psi_engage = 0; here "
        f"psi_engage = {psi_e:.4g} rad, inside the swing of {abs(amplitude):g} rad): the "
        "engagement boundary moving along the span is not supported with state yet",
        key=f"{p.table}.theta0_deg", value=deg, valid="0",
        hint="theta0_deg = 0, a free swing below psi_engage, or the film without state")


def _state_reruns(model: StateModalModel, amplitude: float, tau_end, t_eval, step, atol,
                  rtol: float, qtol: float, periods: int, watch: "_Watch | None"):
    """(model, run) of a ring-down with state, run again with twice the panels (at most
    MAX_RERUNS times) while the span quadrature's estimate missed ``qtol`` during the
    run, as a run without state is, or its energy balance at the samples missed
    ENERGY_ERROR_FACTOR x ``rtol`` and a cut panel's state was interpolated: the balance
    sees the interpolation's error, which the K15 - G7 estimate does not; the estimate
    sees the quadrature's, which the balance does not (the run is consistent with the
    force it integrated, however coarse)."""
    for attempt in range(MAX_RERUNS + 1):
        y0 = model.initial_state(amplitude)
        sol = _budgeted(model, y0, tau_end, t_eval, step, atol, periods, watch)
        coarse = model.max_quad_error > qtol and model.panels < 256
        if attempt == MAX_RERUNS or not _reached(sol.message) or not coarse and (
                not model.interpolated
                or _sampled_balance(model, sol, y0) <= ENERGY_ERROR_FACTOR * rtol):
            return model, sol
        finer = StateModalModel(model.infos, model.values, model.modes, model.psi_e,
                                model.backend, 2 * model.panels)
        finer.n_rhs, finer.rhs_budget = model.n_rhs, model.rhs_budget
        atol = finer.tolerances(amplitude, finer.stored_state(finer.initial_state(
            amplitude)), step)
        model = finer
        if watch:
            missed = "span quadrature" if coarse else "energy balance"
            watch.progress.restart(f"rerun with {model.panels} panels (the {missed} "
                                   "missed its tolerance)")
    return model, sol


def _sampled_balance(model: ModalModel, sol: "_Solution", y0) -> float:
    """The largest drift of kinetic + stored + dissipated at the run's samples,
    relative to the initial energy."""
    m = model.modes
    E0 = model.stored_state(y0)
    if sol.y.size == 0 or E0 <= 0:
        return 0.0
    total = np.array([model.kinetic(y[m:2 * m]) + model.stored_state(y) + y[2 * m]
                      for y in sol.y.T])
    return float(np.max(np.abs(total - E0)) / E0)


def _over_budget(model: ModalModel, exc: RhsBudgetExceeded, periods: int) -> CannotRun:
    modes = model.modes
    return CannotRun(
        f"load: the ring-down passed {model.rhs_budget:.0e} evaluations of its "
        f"right-hand side ({BUDGET_TIME}) at t = {exc.tau / (2 * np.pi):.3g} T_n "
        f"of {periods} periods, with {modes} mode{'s' if modes > 1 else ''} and "
        f"{model.panels} panels", key="load.periods", value=periods,
        hint="fewer periods or modes, or a larger rtol")


def _reruns(model: ModalModel, y0, tau_end, t_eval, rtol, atol, qtol, periods: int,
            modes: int, watch: "_Watch | None", compiled: bool = True) -> "_Solution":
    """The ring-down, run again with twice the panels while the span quadrature's
    estimate missed ``qtol`` during the run (at most MAX_RERUNS times)."""
    for _ in range(MAX_RERUNS + 1):
        model.max_quad_error = 0.0
        try:
            sol = _integrate(model, y0, tau_end, t_eval, rtol, atol, watch,
                             compiled=compiled)
        except RhsBudgetExceeded as exc:
            raise _over_budget(model, exc, periods) from None
        if model.max_quad_error <= qtol or model.panels >= 256:
            return sol
        model.set_panels(2 * model.panels)
        if watch:
            watch.progress.restart(f"rerun with {model.panels} panels (the span quadrature "
                                   "missed its tolerance)")
    return sol


#: the smallest rtol x (state or energy) the step control resolves: below it the scales
#: of the error norm are subnormal floats and lose the digits rtol asks for
_RESOLVABLE = np.finfo(float).tiny / np.finfo(float).eps


def _check_resolvable(model: ModalModel, amplitude: float, energy: float, rtol: float) -> None:
    """Refuse an amplitude whose state (∝ A) or energy (∝ A², in E_B I_B L_B/d²) is too
    small for float64 at ``rtol``, naming the smallest amplitude that is not."""
    if rtol * amplitude >= _RESOLVABLE and rtol * energy >= _RESOLVABLE:
        return
    a0 = 1e-6  # below any engagement: the stored energy is quadratic there
    c = model.stored(model.initial_state(a0)[:model.modes]) / a0**2
    a_min = max(_RESOLVABLE / rtol, np.sqrt(_RESOLVABLE / (rtol * c)) if c > 0 else 0.0)
    raise InputError(f"load.amplitude = {amplitude:.3g} is too small for a ring-down in "
                     f"float64 at rtol {rtol:g} (its energy {energy:.3g} E_B I_B L_B/d^2 "
                     f"leaves no digits for rtol): valid range >= {a_min:.2g} rad",
                     key="load.amplitude", value=amplitude, valid=f">= {a_min:.2g}")


@dataclass
class _Solution:
    t: np.ndarray
    y: np.ndarray
    t_events: list
    y_events: list
    segments: int
    message: str
    #: times at which ψ_mid crossed ψ_e (the first switch), down and up alternately
    crossings: np.ndarray
    #: the stored energy at the samples and at the events, where the run computed them
    stored: np.ndarray | None = None
    stored_events: np.ndarray | None = None


def _switches(model: ModalModel) -> list:
    """Event functions of the states where the generalized force is not smooth: the
    engagement boundary enters the span at mid-span (ψ_mid = ψ_e) or, for ψ_e = 0, at
    the supports (the slope of ψ there changes sign); and, for a rate law not linear in
    the rate (ModalModel.nonlinear_rate), mid-span ψ' = 0, where with one mode the
    whole span comes to rest (its ``rest`` attribute is True: each is an extremum)."""
    m = model.modes
    out = []
    if model.engaged_terms and np.isfinite(model.psi_e):
        pe = float(model.psi_e)
        out.append(lambda tau, y: float(model.s_mid @ y[:m]) - pe)
        if pe == 0.0 and m > 1:
            out.append(lambda tau, y: float(model.k @ y[:m]))
    if model.nonlinear_rate:
        def rest(tau, y):
            return float(model.s_mid @ y[m:2 * m])
        rest.rest = True
        out.append(rest)
    return out


def _domain_event(model: ModalModel):
    """A terminal event where ψ somewhere on the span comes to a bound of the domain its
    active terms are defined on (ModalModel.domain), or None where they have none."""
    lower, upper = model.domain()
    if not (np.isfinite(lower) or np.isfinite(upper)):
        return None
    m = model.modes
    lo, hi = lower * (1 - DOMAIN_MARGIN), upper * (1 - DOMAIN_MARGIN)

    def g(tau, y):
        pmin, pmax = model.span_extremes(y[:m])
        return min(pmin - lo, hi - pmax)
    g.terminal, g.direction = True, -1.0
    return g


def _compiled(model: ModalModel, y0, tau_end, t_eval, rtol, atol,
              watch: "_Watch | None", forcing: Mapping[str, float] | None = None
              ) -> "_Solution | None":
    """The run of :func:`_integrate` in C, or None where the model has no compiled path."""
    from ..numerics.compiled import modal as cm

    # the same stop as the Python path's: where _domain_event has none, none
    bounds = model.domain() if _domain_event(model) is not None else (-np.inf, np.inf)
    run = cm.integrate(model, y0, tau_end, t_eval, rtol, atol, model.rhs_budget - model.n_rhs,
                       on_time=watch.reached if watch else None, domain=bounds,
                       want_stored=forcing is None, **dict(forcing or {}))
    if run is None:
        return None
    model.n_rhs += run.n_rhs
    model.max_quad_error = max(model.max_quad_error, run.max_quad)
    if run.status == cm.BUDGET:
        raise RhsBudgetExceeded(run.t_stop, model.n_rhs)
    if run.status == cm.DOMAIN:
        msg = _domain_message(model, run.y_stop[:model.modes], run.t_stop)
    elif run.status == cm.SMALL_STEP:
        msg = "Required step size is less than spacing between numbers."
    elif run.status == cm.STUCK:
        msg = _stuck_message(model, run.t_stop)
        after = t_eval[t_eval > (run.t[-1] if run.t.size else -np.inf)]
        if after.size:  # at rest for good: the rest of the run is that state
            rest = _at_rest(run.y_stop, model.modes)
            u = model.stored(rest[:model.modes])
            return _Solution(np.concatenate([run.t, after]),
                             np.concatenate([run.y, np.repeat(rest[:, None], after.size, 1)],
                                            axis=1),
                             [run.t_events], [run.y_events], run.segments, msg,
                             run.crossings, np.concatenate([run.stored, np.full(after.size, u)]),
                             run.stored_events)
    else:
        msg = "The solver successfully reached the end of the integration interval."
    stored = (run.stored, run.stored_events) if forcing is None else (None, None)
    return _Solution(run.t, run.y, [run.t_events], [run.y_events], run.segments, msg,
                     run.crossings, *stored)


#: a run that comes to rest STICK_RESTARTS times in a row within STICK_SPAN of τ (a
#: thousandth of a period) is held at rest by its film's yield stress: the velocity
#: returns to zero at once after each restart, and integrating on would take ever shorter
#: segments (a Zeno sequence); a free vibration held at rest stays there (the same
#: numbers as numerics/compiled/ringdown.c)
STICK_RESTARTS = 50
STICK_SPAN = 2 * np.pi * 1e-3
#: one mode with a yield stress and no load: a stop where |ψ_mid'| falls to its absolute
#: tolerance held by the film (_integrate), as the compiled path has it
SLOW_STOP = True


def _held(model: ModalModel, y: np.ndarray) -> bool:
    """Whether one mode at rest at ``y`` is held there by its film's yield stress: the
    accelerations just above and just below zero velocity both point back to it (the
    sliding set of a Filippov system; the stress at a rate of 1e-200 is its limit at
    rest).  Several modes are not judged (their velocities vanish at different places)."""
    if model.modes != 1 or not model.nonlinear_rate:
        return False
    up, down = _rest_accelerations(model, y)
    return bool(up < 0.0 < down)


def _rest_accelerations(model: ModalModel, y: np.ndarray) -> tuple[float, float]:
    """One mode's accelerations at ``y`` with ψ̇ = +0 and −0 (a rate of ±1e-200, where a
    film's stress is its limit at rest)."""
    z = np.array(y, float)  # the whole vector: a film's state, where it has one, too
    z[1] = 1e-200
    up = model.rhs(0.0, z)[1]
    z[1] = -1e-200
    return float(up), float(model.rhs(0.0, z)[1])


def _yields(model: ModalModel, y: np.ndarray) -> bool:
    """Whether one mode's acceleration at ``y`` jumps between ψ̇ = +0 and −0: a film with a
    stress at rest (a yield stress), which alone can hold the beam (a film whose stress
    vanishes at rest, a regularized law, has a kink there and no jump)."""
    if model.modes != 1 or not model.nonlinear_rate:
        return False
    up, down = _rest_accelerations(model, y)
    return bool(abs(up - down) > 1e-12 * (abs(up) + abs(down)))


def _at_rest(y: np.ndarray, modes: int) -> np.ndarray:
    """The state ``y`` with its velocities exactly 0 (held at rest)."""
    out = np.array(y, float)
    out[modes:2 * modes] = 0.0
    return out


def _stuck_message(model: ModalModel, tau: float) -> str:
    """Why a run with a yield stress ends at rest before its end (the integrator reached
    its end in the sense that the rest of the run is known)."""
    return (f"The solver reached the end: the beam came to rest at t = "
            f"{tau / model.omega_n:.6g} s and stays there, held by the film's yield stress "
            "(its moment at rest holds the springs' there, or mid-span psi' returns to zero "
            "at once after each restart); the rest of the run is that state")


def _domain_message(model: ModalModel, a: np.ndarray, tau: float) -> str:
    """Why the run stopped at a bound of the domain (the integrator's status)."""
    pmin, pmax = model.span_extremes(a)
    lower, upper = model.domain()
    low = abs(pmin - lower) < abs(upper - pmax)
    psi, bound = (pmin, lower) if low else (pmax, upper)
    terms = ", ".join(model.bounded_labels(low))
    return (f"stopped at t = {tau / model.omega_n:.6g} s, where the swing came to psi = "
            f"{psi:.6g} rad: the scales' kinematics, which {terms} uses, are defined for "
            f"|psi| < psi_lock = {abs(bound):.6g} rad only; the result covers the run up "
            "to there")


def _never(tau, y) -> float:
    """An event that never happens (solve_ivp's events keep their places)."""
    return 1.0


def _first_directions(switches, y0, rhs) -> list[float]:
    """The direction in which each switch is crossed next from the state ``y0`` at τ = 0:
    downward from above it, upward from below; on it, away from where ``rhs`` moves."""
    out = []
    for g in switches:
        g0 = g(0.0, y0)
        if g0 == 0.0:
            f = rhs(0.0, y0)
            g0 = g(0.0, y0 + 1e-8 * f / max(float(np.max(np.abs(f))), 1e-300))
        out.append(-1.0 if g0 >= 0.0 else 1.0)
    return out


def _integrate(model: ModalModel, y0, tau_end, t_eval, rtol, atol,
               watch: "_Watch | None" = None, rhs=None, compiled: bool = True,
               forcing: Mapping[str, float] | None = None) -> _Solution:
    """DOP853 from 0 to ``tau_end`` with every extremum of ψ_mid as an event, restarted
    at every switch.  The step in which a switch is found straddled it, and its stages
    (and dense output) saw the kink: that step is redone from its start up to the switch,
    so no accepted step crosses one.  ``watch`` is told the simulated time as it goes.
    ``rhs``: the right-hand side (default ``model.rhs``; a forced one adds to it, and its
    state may extend (a, a', D) with more integrals, which the events do not read).

    With ``compiled`` (the default) the model's own right-hand side runs in one compiled
    call (numerics.compiled: the same steps, events and restarts in C), where it can;
    this Python path is the reference the tests hold it to.  A forced ``rhs`` runs
    compiled too when ``forcing`` describes it to the C side: ``force`` f and ``ratio``
    r of f cos(rτ) on the first mode, the ``harmonics`` of ψ_mid it integrates and
    ``k1`` (2κ₁, the input power's factor), the state of loads.forced.ForcedFlow."""
    from scipy.integrate import solve_ivp

    if compiled and (rhs is None or forcing is not None):
        fast = _compiled(model, y0, tau_end, t_eval, rtol, atol, watch, forcing)
        if fast is not None:
            return fast
    m = model.modes
    # a forced run is driven: a rest there is not held for good
    driven = rhs is not None
    rhs = model.rhs if rhs is None else rhs
    rhs = watch.wrap(rhs) if watch else rhs

    def extremum(tau, y):
        return float(model.s_mid @ y[m:2 * m])

    domain = _domain_event(model)
    switches = _switches(model)
    engagement = [i for i, g in enumerate(switches) if not getattr(g, "rest", False)][:1]
    rest = [i for i, g in enumerate(switches) if getattr(g, "rest", False)]
    # with the rest switch the extrema are its restarts, recorded here (the plain event
    # would see a restart's own zero again, and a redo ends on one)
    extrema = [] if rest else [extremum]
    # a switch is crossed first in the direction the start is away from it (a ring-down
    # starts at ψ_mid = A > ψ_e, at rest with a positive slope at the supports: downward);
    # then the direction alternates, and a restart never sees its own crossing again
    t0, y = 0.0, np.asarray(y0, float)
    directions = _first_directions(switches, y, rhs)
    rests: list[float] = []  # the recent restarts at rest (a yield stress's stick)
    stop = None
    # one mode with a yield stress and no load: |ψ_mid'| falling to its tolerance is a
    # stick where the steps cannot reach the rest switch (each across its kink fails the
    # error test); held there, the run is at rest for good (numerics/compiled/ringdown.c)
    slow_on = SLOW_STOP and bool(rest) and not driven and m == 1 and _yields(model, y0)
    v_tol = float(np.asarray(atol, float).reshape(-1)[m]) if slow_on else 0.0

    def slow(tau, yy):
        return abs(float(model.s_mid @ yy[m:2 * m])) - v_tol
    slow.terminal, slow.direction = True, -1.0
    slow_armed = slow_on
    ts, ys, te, ye, segments, msg, cross = [], [], [], [], 0, "", []
    if rest and not driven and _held(model, y):  # held from the start
        msg, stop = _stuck_message(model, 0.0), (0.0, y.copy())
        ts.append(t_eval[:1])
        ys.append(y[:, None].copy())

    def keep(sol, upto):
        sel = t_eval[(t_eval >= sol.t[0]) & (t_eval <= upto)]
        if sel.size:
            ts.append(sel)
            ys.append(sol.sol(sel))
        e = sol.t_events[0]
        take = e <= upto
        if np.any(take):
            te.append(e[take])
            ye.append(sol.y_events[0][take])

    while stop is None:
        events = [extremum] if extrema else [_never]
        for g, d in zip(switches, directions):
            def ev(tau, yy, g=g):
                return g(tau, yy)
            ev.terminal, ev.direction = True, d
            events.append(ev)
        i_domain = len(events) if domain is not None else None
        if domain is not None:
            events.append(domain)
        i_slow = len(events) if slow_armed else None
        if slow_armed:
            events.append(slow)
        sol = solve_ivp(rhs, (t0, tau_end), y, method=model.method, rtol=rtol, atol=atol,
                        dense_output=True, events=events)
        segments += 1
        msg = sol.message
        if sol.status != 1:
            keep(sol, tau_end)
            break
        hit = [i for i in range(len(switches)) if sol.t_events[i + 1].size]
        t_switch = min((float(sol.t_events[i + 1][0]) for i in hit), default=np.inf)
        t_slow = (float(sol.t_events[i_slow][0]) if i_slow is not None
                  and sol.t_events[i_slow].size else np.inf)
        if domain is not None and sol.t_events[i_domain].size and \
                sol.t_events[i_domain][0] <= min(t_switch, t_slow):
            t_out = float(sol.t_events[i_domain][0])
            keep(sol, t_out)
            msg = _domain_message(model, sol.y_events[i_domain][0][:m], t_out)
            break
        at_slow = t_slow < t_switch
        if at_slow:
            hit = []
        t_hit = min(t_switch, t_slow)
        for i in hit:
            directions[i] = -directions[i]
        if engagement and engagement[0] in hit:
            cross.append(float(sol.t_events[1 + engagement[0]][0]))
        t_prev = float(sol.sol.ts[-2]) if sol.sol.ts.size > 1 else t0
        keep(sol, np.nextafter(t_prev, -np.inf))
        if t_hit > t_prev:
            redo = solve_ivp(rhs, (t_prev, t_hit), sol.sol(t_prev), method=model.method,
                             rtol=rtol, atol=atol, dense_output=True,
                             events=extrema or [_never])
            keep(redo, t_hit)
            y = redo.y[:, -1].copy()
        else:
            y = sol.sol(t_hit)
        # at a slow point held there: at rest for good (its extremum); else on, the slow
        # event off until the next restart (it sits at its own root)
        slow_stop = at_slow and _held(model, y)
        slow_armed = slow_on and not at_slow
        at_rest = bool(rest) and rest[0] in hit
        if at_rest or slow_stop:  # the extremum the restart or the stop sits on
            te.append(np.array([t_hit]))
            ye.append(y[None, :].copy())
        if slow_stop:
            msg, stop = _stuck_message(model, t_hit), (t_hit, y.copy())
            break
        if at_rest:
            rests = [t for t in rests if t_hit - t <= STICK_SPAN] + [t_hit]
            if len(rests) >= STICK_RESTARTS or (not driven and _held(model, y)):
                msg, stop = _stuck_message(model, t_hit), (t_hit, y.copy())
                break
        if t_hit >= tau_end:
            break
        t0 = t_hit
    if stop is not None:  # at rest for good: the rest of the run is that state
        after = t_eval[t_eval > (ts[-1][-1] if ts and ts[-1].size else -np.inf)]
        if after.size:
            ts.append(after)
            ys.append(np.repeat(_at_rest(stop[1], m)[:, None], after.size, axis=1))
    t = np.concatenate(ts)
    Y = np.concatenate(ys, axis=1)
    t, idx = np.unique(t, return_index=True)
    te_all = np.concatenate(te) if te else np.empty(0)
    ye_all = np.concatenate(ye) if ye else np.empty((0, y.size))
    return _Solution(t, Y[:, idx], [te_all], [ye_all], segments, msg, np.array(cross))


# ---------------------------------------------------------------- the quasi-static view
def _stiffness_exponent(model: ModalModel, amplitude: float) -> float:
    """d ln U/d ln p of the stored energy in the first mode's shape at mid-span ψ = p
    (2 for a linear beam; larger where the scales stiffen it)."""
    h = 1e-4
    m = model.modes
    u = [model.stored(model.initial_state(amplitude * (1 + s * h))[:m]) for s in (-1, 1)]
    return float(np.log(u[1] / u[0]) / np.log((1 + h) / (1 - h)))


def quasi_static(scene, v: Mapping[str, Any], amplitude: float, omega: float,
                 model: ModalModel, backend: str = "auto") -> dict:
    """ζ = loss factor/2 = W_cycle/(4π U_max) of the sine cycle ψ = A sin(ωt): of the
    mid-span section alone, and of the whole span in the first mode's shape (each
    section at its own amplitude A sin(πξ), W and U integrated over the span)."""
    sec = en.sine(scene.model_effects, v, amplitude, omega, rtol=1e-10, backend=backend)
    xi, wk, _ = model.nodes(np.zeros(model.modes))
    amps = amplitude * np.sin(np.pi * xi.ravel())
    span = en.sine(scene.model_effects, v, amps, omega, rtol=1e-10, backend=backend)
    W = float(np.sum(wk.ravel() * span.W_cycle))
    U = float(np.sum(wk.ravel() * span.U_peak))
    return {"zeta_section": float(sec.W_cycle) / (4 * np.pi * float(sec.U_peak)),
            "zeta_span": W / (4 * np.pi * U)}


COMPARISON_NOTE = (
    "zeta_energy = dissipated energy per cycle/(4 pi E) is the loss-factor definition; "
    "zeta from the negative peaks matches it where the negative side is linear "
    "(stiffness exponent 2), and zeta from the positive peaks is smaller by 2/n with "
    "n = dlnU/dlnA of the stiffer positive side. The quasi-static sine cycle at the "
    "vibration's mean frequency (zeta_span) underestimates the film's dissipation: the "
    "engaged half-cycle runs faster than the mean (the scales stiffen it), and the film's "
    "work grows with the rate; at the engaged half-cycle's own frequency "
    "(zeta_span_engaged) the two agree closely. zeta_section is the mid-span section "
    "alone (no averaging over the mode shape)")


def engaged_half_frequency(rd: RingDown, t_peak: float) -> float | None:
    """π/(duration of the engaged half-cycle around the positive peak at ``t_peak``): the
    frequency of a sine whose positive half lasts as long as the vibration's does."""
    c = rd.crossings
    up = c[1::2]  # ψ_mid rising through ψ_e (the first crossing is downward)
    down = c[0::2]
    before = up[up < t_peak]
    after = down[down > t_peak]
    if not before.size or not after.size:
        return None
    return float(np.pi / (after[0] - before[-1]))


def comparison(scene, v: Mapping[str, Any], rd: RingDown, pos: decay.CycleDecay,
               neg: decay.CycleDecay, backend: str = "auto", cycles: int = 3) -> dict:
    """ζ of the first ``cycles`` cycles: from the positive peaks, from the energy
    dissipated per cycle (ΔD/(4πE)), and of the quasi-static sine cycle (loss factor/2)
    at the same amplitude and the vibration's own frequency ω, and at the frequency
    ω_engaged of its engaged half-cycle (where the engaged effects dissipate)."""
    (tp, vp), _ = decay.split_peaks(rd.peak_t, rd.peak_psi)
    dp = np.interp(tp, rd.peak_t, rd.peak_dissipated)  # D at exactly those peaks
    rows = []
    for i in range(min(cycles, pos.zeta.size)):
        A, om = float(pos.amplitude[i]), float(pos.frequency[i])
        e_start, e_end = rd.energy0 - dp[i], rd.energy0 - dp[i + 1]
        z_energy = (dp[i + 1] - dp[i]) / (4 * np.pi * 0.5 * (e_start + e_end))
        qs = quasi_static(scene, v, A, om, rd.model, backend)
        om_e = engaged_half_frequency(rd, float(tp[i + 1]))
        if om_e is not None:
            qe = quasi_static(scene, v, A, om_e, rd.model, backend)
            qs.update(frequency_engaged=om_e, zeta_span_engaged=qe["zeta_span"])
        rows.append({"amplitude": A, "frequency": om, "zeta_positive": float(pos.zeta[i]),
                     "zeta_negative": (float(neg.zeta[i]) if i < neg.zeta.size
                                                        else None), "zeta_energy": float(z_energy), **qs,
                     "stiffness_exponent_positive": _stiffness_exponent(rd.model, A),
                     "stiffness_exponent_negative": _stiffness_exponent(rd.model, -A)})
    return {"cycles": rows, "explanation": COMPARISON_NOTE}


__all__ = ["RingDown", "ring_down", "quasi_static", "comparison", "engaged_half_frequency",
           "scene_int", "COMPARISON_NOTE", "MAX_RHS_EVALUATIONS", "MAX_COMPILED_RHS_EVALUATIONS",
           "rhs_budget", "compiled_budget",
           "RHS_PER_PERIOD", "ring_down_cost", "check_cost", "ENERGY_ERROR_FACTOR", "integrated",
           "balanced", "step_rtol", "DRIFT_PERIODS", "MIN_STEP_RTOL", "NONLINEAR_RATE_FACTOR"]
