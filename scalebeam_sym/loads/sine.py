"""The sine: ψ = A sin(Ωt) imposed for whole cycles, Ω = (Ω/Ω_n)·Ω_n (the paper's Fig. 7).

Results: the M̄ curves in time, U_el at the peak, the damping measures of a steady cycle
(loss factor, tan δ, ζ_eq, SDC, the loop), and with a dissipated effect W over the first
quarter and the whole cycle, RED_quarter and RED_cycle, and W_D(t) accumulated along the
run, each with its error estimate; with a film that has a yield stress, its plug
(loads/plug.py).
"""
from __future__ import annotations

import math
from typing import Any, ClassVar, Mapping

import numpy as np

from ..errors import InputError
from ..evaluators.backends import get_backend
from ..evaluators.registry import call
from ..numerics import damping
from ..numerics import energy as en
from ..numerics.geometry import geometry
from ..numerics.gradients import ratio_gradient, sine_gradient
from ..numerics.paths import Sine as SinePath
from ..numerics.published import default_end, sine_quarter_samples
from ..numerics.quadrature import integrate
from ..results.result import Result
from ..results.schema import (BOTH, CONVERGED, ERRORS, ESTIMATE, RUN, Quantity, Schema,
                              Values)
from ..symbols import Key
from .base import (AMPLITUDE, Load, assemble, convergence_notes, moment_parts,
                   never_engaged_note, ratio_error, red, rel)
from .loop import loop_curves, loop_phases
from .plug import report_plug

#: points of a chunk below which two threads stop paying for a sine load whose every
#: point integrates a rate law through the adaptive phase integrals (a term with ψ̇ other
#: than as a factor): about 40 µs a point, so 2 048 points carry some 80 ms against a
#: chunk's fixed 5 ms.  On the bench's 100×50 sine map with a rate law, 2 threads: 189 ms
#: in one chunk, 119 ms in two, 126 ms in four; with ψ̇ as a factor, 7.7 ms in one and
#: 14.7 ms in two
COSTLY_POINT_MIN_CHUNK = 2048

#: a damping measure of the cycle (numerics.damping.MEASURES), shown with its error
_measure = lambda name, meaning, **kw: Quantity(name, meaning=meaning, error=BOTH, **kw)  # noqa: E731

#: the sine's named results (energies in E_B I_B L_B/d², so "1"); the layouts are the
#: order its run's JSON and its sweep's columns have always had
SCHEMA = Schema(
    quantities=(
        Quantity("RED_quarter", meaning="W_quarter/(U_el + W_quarter)", error=BOTH,
                 exact=True),
        Quantity("RED_cycle", meaning="W_cycle/(U_el(A) + W_cycle)", error=BOTH, exact=True),
        Quantity("W_quarter", meaning="energy dissipated over the first loading quarter",
                 error=(RUN,), exact=True),
        _measure("W_cycle", "energy dissipated over one whole cycle", parts=BOTH,
                 part_errors=(RUN,), parts_key="W_parts", exact=True),
        Quantity("U_el", meaning="elastic energy stored at the peak psi = A", exact=True),
        _measure("loss_factor", "W_cycle/(2 pi U_max)", exact=True),
        Quantity("omega_n", "rad/s", "natural frequency of the first mode"),
        Quantity("T_n", "s", "natural period 2 pi/Omega_n", shown=(RUN,)),
        _measure("U_max", "elastic energy stored at the peak"),
        _measure("zeta_eq", "W_cycle/(4 pi U_max)"),
        _measure("SDC", "specific damping capacity W_cycle/U_max"),
        _measure("M_storage", "first harmonic of M in phase with psi"),
        _measure("M_loss", "first harmonic of M in phase with psidot"),
        _measure("tan_delta", "M_loss/M_storage"),
        # the run has always also listed the cycle's parts under the ramp's name
        Quantity("W_D", meaning="energy dissipated over one whole cycle, per effect",
                 shown=(), parts=(RUN,), part_errors=(RUN,)),
        Quantity("W_D_t", meaning="W_D(t) accumulated from t = 0 (a curve: its error at "
                 "the end)", shown=(), error=(RUN,)),
        Quantity("psi_engage", "rad", "curvature at which the scales engage (null: never)"),
        Quantity("psi_lock", "rad", "locking curvature", shown=(RUN,)),
        Quantity("t_engage", "s", "time of the first engagement", shown=(RUN,)),
        Quantity("plug", "rad", "intervals [a, b] of psi in [-A, A] where the film's "
                 "yield stress would hold the beam at rest (a film with one only)",
                 shown=(RUN,)),
        Quantity("U_film", meaning="energy stored in the film's memory at the peak psi = A "
                 "of the periodic cycle (a film with memory, lambda_M > 0; 0 for a structure "
                 "alone), part of U_el",
                 error=BOTH),
        Quantity("De", meaning="Deborah number of the sine: the film's longest "
                 "time (lambda_M, t_b) times Omega (a film with state only)"),
        Quantity("transient_cycles", meaning="cycles a start from rest takes to come "
                 "within rtol of the periodic cycle (a film with state only)"),
    ),
    run_order=("omega_n", "T_n", ERRORS, ESTIMATE, "U_el", "W_cycle", "U_max",
               "loss_factor", "zeta_eq", "SDC", "M_storage", "M_loss", "tan_delta",
               "W_parts", "psi_engage", "psi_lock", "t_engage", "plug", "W_quarter",
               "RED_quarter", "RED_cycle", "W_D_parts", "U_film", "De", "transient_cycles",
               CONVERGED),
    error_order=("W_quarter", "RED_quarter", "RED_cycle", "W_D_t", "W_D_parts", "W_cycle",
                 "U_max", "loss_factor", "zeta_eq", "SDC", "M_storage", "M_loss",
                 "tan_delta", "W_parts", "U_film"),
    sweep_orders=(
        # nothing dissipated: the measures of the elastic cycle alone
        ("omega_n", "U_el", "psi_engage", "W_cycle", "W_cycle_error", "U_max",
         "U_max_error", "loss_factor", "loss_factor_error", "zeta_eq", "zeta_eq_error",
         "SDC", "SDC_error", "M_storage", "M_storage_error", "M_loss", "M_loss_error",
         "tan_delta", "tan_delta_error", "W_cycle_*", CONVERGED),
        ("omega_n", "U_el", "psi_engage", "RED_quarter", "RED_cycle", "W_quarter", "W_cycle",
         "RED_quarter_error", "RED_cycle_error", CONVERGED, "W_cycle_error", "U_max",
         "U_max_error", "loss_factor", "loss_factor_error", "zeta_eq", "zeta_eq_error",
         "SDC", "SDC_error", "M_storage", "M_storage_error", "M_loss", "M_loss_error",
         "tan_delta", "tan_delta_error", "W_cycle_*", "U_film", "U_film_error", "De",
         "transient_cycles"),
    ),
)


def sine_values(scene, v: Mapping[str, Any], e, m, shape: tuple | None = None) -> Values:
    """The sine's results from its energies ``e`` and cycle measures ``m`` at the resolved
    values ``v``: at one point (``shape`` None: floats) or on a block of that shape
    (arrays, as they come); the sweep's ``converged`` judges the measures' estimates by
    the run's rule (the run also judges its W_D(t) curve)."""
    one = shape is None
    num = float if one else (lambda x: x)  # noqa: E731
    labels = {i.name: i.label for i in scene.infos}
    by_label = lambda d: {labels.get(k, k): num(x) for k, x in d.items()}  # noqa: E731
    out = SCHEMA.values()
    bc = (lambda x: float(x)) if one else (  # noqa: E731
        lambda x: np.broadcast_to(np.asarray(x, float), shape))
    out.set("omega_n", v["omega_n"] if one else bc(v["omega_n"]))
    out.set("U_el", bc(e.U_peak))
    if scene.remembers(v):
        out.set("U_film", bc(e.U_film), error=bc(e.U_film_error))
        out.set("De", bc(scene.deborah(v, v["omega"])))
        out.set("transient_cycles", bc(np.maximum.reduce(
            [np.broadcast_to(st.transient, np.shape(e.U_peak))
             for st in e.state_terms.values()])))
    if scene.engages:
        out.set("psi_engage", (float(e.psi_engage) if bool(e.engaged) else None) if one
                else e.psi_engage)
        out.set("psi_lock", v["psi_lock"])
    for k, x in m.values().items():
        out.set(k, num(x), error=num(m.errors[k]))
    out.set("W_cycle", parts=by_label(m.W_parts))
    if scene.dissipates:
        # the W_cycle of the measures, with their error: it includes the ψ_e rounding
        out.set("W_cycle", part_errors=by_label(m.W_parts_error))
        out.set("W_quarter", num(e.W_quarter), error=num(e.W_quarter_error))
        out.set("RED_quarter", num(e.RED_quarter), error=num(e.RED_quarter_error))
        out.set("RED_cycle", num(e.RED_cycle), error=num(e.RED_cycle_error))
        out.set("W_D", parts=by_label(e.W_parts), part_errors=by_label(e.W_parts_error))
    if not one:
        # the run's rule on the measures' estimates (their judged sizes), point by point;
        # a run also judges its W_D(t) curve, which a sweep does not compute
        conv = np.asarray(m.converged, bool)
        if scene.dissipates:
            for k, err in m.errors.items():
                conv = conv & en.meets(damping.judged_scale(k, out.value), err, scene.rtol,
                                       m.converged)
        out.judge(converged=conv)
    return out


class SineLoad(Load):
    kind: ClassVar[str] = "sine"
    meaning: ClassVar[str] = "psi = A sin(Omega t) for whole cycles at Omega/Omega_n"
    keys: ClassVar[tuple[Key, ...]] = (
        Key("load", "omega_ratio", "float", lower=0.0, upper=1e6, upper_open=False,
            meaning="Omega/Omega_n of the sine"),
        AMPLITUDE,
        Key("load", "cycles", "int", lower=1, upper=1000, lower_open=False, upper_open=False,
            default=1, source="scene", meaning="whole periods of the sine"),
    )
    end_key: ClassVar[str] = "load.amplitude"
    required: ClassVar[tuple[str, ...]] = ("load.omega_ratio",)
    example: ClassVar[Mapping[str, Any]] = {"load.omega_ratio": 1.0}
    needs_natural_frequency: ClassVar[bool] = True
    schema: ClassVar[Schema] = SCHEMA
    figure: ClassVar[str] = "moment_vs_time"
    cyclic: ClassVar[bool] = True
    signed_rate: ClassVar[bool] = True
    with_state: ClassVar[bool] = True
    # a film with state: M̄ on the periodic cycle at the data's times and frequencies
    fit_data_with_state: ClassVar[str | None] = "cycle"

    def assumptions(self, scene) -> list[str]:
        out = []
        if scene.dissipates:
            out.append("RED_quarter = W_D/(U_el + W_D) over the first loading quarter "
                       "(t in [0, T/4], the paper's Fig. 7); RED_cycle = W_cycle/(U_el(A) + "
                       "W_cycle) with the dissipation of one whole cycle and the peak stored "
                       "energy U_el(A) (every cycle dissipates the same: the model has no "
                       "memory)")
        if any(i.memory is not None for i in scene.infos):
            out.append("an effect with state (a film with memory) is taken on its periodic "
                       "cycle, found by shooting from t = 0 (psi = 0, rising): the quarter, "
                       "the cycle, the harmonics and the loop are that cycle's, its stored "
                       "energy at the peak in U_el(A)")
        return out

    def derive_values(self, vals: dict[str, Any], natural_frequency) -> None:
        super().derive_values(vals, natural_frequency)
        om = np.asarray(vals["omega_ratio"]) * np.asarray(vals["omega_n"])
        vals["omega"] = float(om) if np.ndim(om) == 0 else om

    def energies(self, scene, v: Mapping[str, Any], backend: str):
        """U_el at the peak and the quarter's and cycle's W (with parts, RED, errors)."""
        backend = scene.backend(backend)  # the scene's model, its own law included
        return en.sine(scene.model_effects, v, v["amplitude"], v["omega"], rtol=scene.rtol,
                       backend=backend)

    def published_samples(self, values: Mapping[str, Any], end, omega=None,
                          points: int | None = None):
        """(ψ, ψ̇) of the authors' scripts for this load: the first loading quarter."""
        return sine_quarter_samples(default_end(values, end), omega, points or 200)

    def peak_rate(self, vals: Mapping[str, Any], natural_frequency) -> np.ndarray:
        om_n = vals["omega_n"] if "omega_n" in vals else natural_frequency(vals)
        return (np.asarray(vals["amplitude"], float) * np.asarray(vals["omega_ratio"]) *
                np.asarray(om_n, float))

    def check_sensitivities(self, scene) -> None:
        if not scene.dissipates:
            raise InputError("sensitivities of a sine load need a dissipated effect")

    def min_chunk_points(self, scene, default: int) -> int:
        costly = any(i.dissipated and not i.rate_separable for i in scene.infos)
        return COSTLY_POINT_MIN_CHUNK if costly else default

    def run(self, scene, v: Mapping[str, Any], backend: str, progress=None) -> Result:
        # a sine's cycles take well under a second: no progress (reports_progress is False)
        backend = scene.backend(backend)  # the scene's model, its own law included
        sine = SinePath(v["amplitude"], v["omega"], scene.cycles)
        t = sine.samples(scene.points)
        psi, psidot = sine.psi(t), sine.psidot_at(t)
        curves: dict[str, np.ndarray] = {"t": t, "t_over_Tn": t / v["T_n"], "psi": psi,
                                         "psidot": psidot}
        load = {"kind": self.kind, "amplitude": v["amplitude"], "omega_ratio": v["omega_ratio"],
                "omega": v["omega"], "cycles": scene.cycles, "period": sine.period}
        notes: list[str] = []
        at = _StateSamples(scene, v, sine, t, backend) if scene.remembers(v) else None
        e = en.sine(scene.model_effects, v, v["amplitude"], v["omega"], rtol=scene.rtol,
                    backend=backend, samples=at.times if at else None)
        curves.update(moment_parts(scene, psi, psidot, v, backend,
                                   at.moments(e) if at else None))
        m = damping.cycle_measures(scene.model_effects, v, v["amplitude"], v["omega"],
                                   rtol=scene.rtol, backend=backend, energy=e)
        out = sine_values(scene, v, e, m).set("T_n", v["T_n"])
        engaged = bool(e.engaged)
        if scene.engages:
            if engaged:
                phi_e = float(sine.engagement_phase(e.psi_engage))
                out.set("t_engage", phi_e / sine.omega)
            else:
                th = float(call(get_backend(backend), "theta", v, psi=v["amplitude"]))
                notes.append(never_engaged_note(v, "amplitude", th))
        converged, estimates = True, {}
        if scene.dissipates:
            Wq, Wc = out.value["W_quarter"], out.value["W_cycle"]
            if engaged or not scene.engages:
                W_t, W_t_err, conv_t = dissipation_history(
                    scene, v, sine, t, float(e.psi_engage) if engaged else 0.0, backend,
                    at.histories(e) if at else None)
            else:
                W_t, W_t_err, conv_t = np.zeros_like(t), 0.0, True
            curves["W_D_t"] = W_t
            out.set("W_D_t", error=W_t_err)
            estimates = {"W_quarter": rel(e.W_quarter_error, Wq),
                         "W_cycle": rel(e.W_cycle_error, Wc),
                         "W_D_t": rel(W_t_err, float(W_t[-1]))}
            # judged on the reported estimates (each piece of W_D(t) has its own absolute
            # tolerance, and one piece missing it says nothing about the sum's error)
            converged = bool(e.converged) and bool(
                en.meets(float(W_t[-1]), W_t_err, scene.rtol, conv_t))
        # the damping measures are judged by the same rule, on their own reported estimates
        # (a harmonic's component and tan δ against the harmonic's size: one can be zero
        # to rounding where the harmonic is not)
        measures = {k: (damping.judged_scale(k, out.value), out.error[k]) for k in m.errors
                    if isinstance(out.value.get(k), float)} if scene.dissipates else {}
        estimates.update({k: rel(err, val) for k, (val, err) in measures.items()})
        converged = converged and all(bool(en.meets(val, err, scene.rtol, bool(m.converged)))
                                      for val, err in measures.values())
        out.judge(converged=converged,
                  error_estimate=max(estimates.values()) if estimates else 0.0)
        report_plug(out, notes, scene, v, -v["amplitude"], v["amplitude"], backend)
        scalars = SCHEMA.nested(out)
        notes += convergence_notes(scene, scalars, estimates)
        result = assemble(scene, v, load, curves, scalars, notes, backend)
        result.tables["loop"] = loop_curves(scene, v, scalars.get("psi_engage"), scene.points,
                                            backend, at.loop_moments(e) if at else None)
        return result

    def batch(self, scene, v: Mapping[str, Any], shape: tuple, backend: str
              ) -> dict[str, Any]:
        backend = scene.backend(backend)  # the scene's model, its own law included
        e = self.energies(scene, v, backend)
        m = damping.cycle_measures(scene.model_effects, v, v["amplitude"], v["omega"],
                                   rtol=scene.rtol, backend=backend, energy=e)
        results = SCHEMA.flat(sine_values(scene, v, e, m, shape))
        results["_stats"] = dict(e.stats)
        return results

    def gradient(self, scene, v: Mapping[str, Any], backend: str, per_point: bool = False):
        backend = scene.backend(backend)  # the scene's model, its own law included
        self.check_sensitivities(scene)
        g = sine_gradient(scene.model_effects, v, v["amplitude"], v["omega"],
                          rtol=scene.rtol, backend=backend)
        U, Wq, Wc = g.values["U_peak"], g.values["W_quarter"], g.values["W_cycle"]
        values = {"RED_quarter": red(U, Wq), "RED_cycle": red(U, Wc),
                  "W_quarter": Wq, "W_cycle": Wc, "U_el": U}
        dU = g.d["U_peak"]
        d = {"W_quarter": g.d["W_quarter"], "W_cycle": g.d["W_cycle"], "U_el": dU,
             "RED_quarter": ratio_gradient(U, Wq, dU, g.d["W_quarter"]),
             "RED_cycle": ratio_gradient(U, Wc, dU, g.d["W_cycle"])}
        err = {"W_quarter": g.error["W_quarter"], "W_cycle": g.error["W_cycle"],
               "U_el": g.error["U_peak"],
               "RED_quarter": ratio_error(U, Wq, g.error["W_quarter"]),
               "RED_cycle": ratio_error(U, Wc, g.error["W_cycle"])}
        if np.all(np.asarray(U) > 0) and np.size(U):
            # loss factor η = W_cycle/(2π U_max): (U ∂W − W ∂U)/(2π U²)
            values["loss_factor"] = Wc / (2 * math.pi * U)
            keys = sorted(set(dU) | set(g.d["W_cycle"]))
            d["loss_factor"] = {k: (np.asarray(g.d["W_cycle"].get(k, 0.0)) * U -
                                    Wc * np.asarray(dU.get(k, 0.0))) /
                                (2 * math.pi * U**2) for k in keys}
            err["loss_factor"] = {k: np.asarray(x) / (2 * math.pi * U)
                                  for k, x in g.error["W_cycle"].items()}
        return values, d, err, g


class _StateSamples:
    """The times of the periodic cycle a sine run asks an effect with state for (its
    samples modulo the period and the loop's phases), and its curves read back there:
    the run's later cycles repeat the periodic one."""

    def __init__(self, scene, v, sine: SinePath, t: np.ndarray, backend):
        self.T, self.om, self.t = sine.period, sine.omega, np.asarray(t, float)
        g = geometry(v, v["amplitude"], (), engagement=scene.engages, backend=backend)
        psi_e = float(g.psi_e) if scene.engages and bool(g.engaged) else None
        if not scene.engages:
            psi_e = 0.0
        self.phi_loop, _ = loop_phases(scene, float(v["amplitude"]), psi_e, scene.points)
        self.cycle = np.mod(self.t, self.T)
        self.times = np.unique(np.concatenate([self.cycle, self.phi_loop / self.om]))
        self.times = self.times[self.times <= self.T]

    def _at(self, curve, key, times):
        return np.asarray(curve[key], float)[np.searchsorted(curve["t"], times)]

    def moments(self, e) -> dict:
        return {n: {"psi": None, "Mbar": self._at(st.curve, "Mbar", self.cycle)}
                for n, st in e.state_terms.items()}

    def loop_moments(self, e) -> dict:
        return {n: self._at(st.curve, "Mbar_engaged", self.phi_loop / self.om)
                for n, st in e.state_terms.items()}

    def histories(self, e) -> dict:
        out = {}
        for n, st in e.state_terms.items():
            whole = np.floor(self.t / self.T)
            W = whole * float(st.W_cycle) + self._at(st.curve, "dissipated", self.cycle)
            out[n] = (W, float(st.W_cycle_error) * max(float(whole[-1]), 1.0),
                      bool(st.converged))
        return out


def dissipation_history(scene, v: Mapping[str, Any], sine: SinePath, t: np.ndarray,
                        psi_e: float, backend: str = "numpy", given=None):
    """W_D(t): dissipated energy accumulated from 0 to each t, summed over the dissipated
    effects (engaged terms over their engaged windows only); an effect with state takes
    its history from ``given`` (by effect name: (W(t), error, converged)).

    Returns (W_D_t, absolute error estimate of the last value, converged).
    """
    total = np.zeros(np.shape(t))
    err_total, ok = 0.0, True
    for info in scene.infos:
        if info.dissipated:
            W, err, conv = ((given or {}).get(info.name) or
                            _term_history(scene, info, v, sine, t, psi_e, backend))
            total, err_total, ok = total + W, err_total + err, ok and conv
    return total, err_total, ok


def _term_history(scene, info, v, sine, t, psi_e, backend):
    be = get_backend(backend)
    phi = sine.omega * np.asarray(t, float)  # phase φ = Ωt
    A, om = sine.amplitude, sine.omega
    fn = getattr(be, info.moment)
    names = info.moment_args[1:]

    def f(x, *_):
        c = np.cos(x)
        args = [A * om * c if n == "psidot" else v[n] for n in names]
        return fn(A * np.sin(x), *args) * (A * c)
    if info.engaged_only:
        phi_e = float(sine.engagement_phase(psi_e))
        window = (phi_e, np.pi - phi_e)
    else:
        window = (0.0, 2 * np.pi)
    lo, hi = _engaged_pieces(phi[:-1], phi[1:], window)
    # One whole window first: it sets the absolute tolerance of the pieces, so that the
    # accumulated W_D(t) of every cycle meets rtol relative to that cycle's W_D.
    win = integrate(f, window[0], window[1], rtol=scene.rtol)
    W_win = float(win.value)
    nonempty = (hi > lo).ravel()
    per_cycle = max(np.count_nonzero(nonempty) / sine.cycles, 1.0)
    # sample intervals are short: one Kronrod panel each to start, refined if needed
    # the pieces tile the path: the rounding of their shared ends telescopes in W_D(t),
    # so their floors leave the end terms out and the whole window's floor is counted
    # once per cycle below instead
    res = integrate(f, lo.ravel()[nonempty], hi.ravel()[nonempty], rtol=scene.rtol,
                    atol=scene.rtol * abs(W_win) / per_cycle, initial_intervals=1,
                    floor_ends=False)
    values = np.zeros(lo.size)
    values[nonempty] = res.value
    pieces = values.reshape(-1, 2).sum(axis=1)
    n_whole = _whole_windows(phi[:-1], phi[1:])
    W = np.concatenate([[0.0], np.cumsum(pieces + n_whole * W_win)])
    err = float(res.error.sum() + max(n_whole.sum(), sine.cycles) * float(win.error))
    return W, err, bool(res.all_converged and win.all_converged)


def _engaged_pieces(lo, hi, window):
    """Parts of [lo, hi] inside the windows [2πk + w0, 2πk + w1] of the first and the
    last cycle the interval touches, as phases reduced to that cycle (in [w0, w1], so sin
    and cos lose no digits late in a long run): arrays (intervals, 2), empty pieces with
    lo = hi.  The engaged window of a sine is [φ_e, π − φ_e]."""
    two_pi = 2 * np.pi
    w0, w1 = window
    k0, k1 = np.floor(lo / two_pi), np.floor(hi / two_pi)
    out_lo, out_hi = [], []
    for k in (k0, k1):
        a = np.clip(lo - k * two_pi, w0, w1)
        b = np.clip(hi - k * two_pi, a, w1)
        out_lo.append(a)
        out_hi.append(b)
    same = k1 == k0  # one cycle only: do not count it twice
    out_hi[1] = np.where(same, out_lo[1], out_hi[1])
    return np.stack(out_lo, axis=1), np.stack(out_hi, axis=1)


def _whole_windows(lo, hi):
    """Number of engaged windows lying strictly between the first and last cycle."""
    two_pi = 2 * np.pi
    return np.maximum(np.floor(hi / two_pi) - np.floor(lo / two_pi) - 1, 0)



__all__ = ["SineLoad", "SCHEMA", "sine_values", "dissipation_history", "COSTLY_POINT_MIN_CHUNK"]
