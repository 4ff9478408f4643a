"""Run a scene: compose M̄ from the called effects, integrate the energies, build a Result.

``run(scene)`` is the Python twin of ``scalebeam run``; ``scene`` is a :class:`Scene`, a
path, a dict or None (the built-in default).  Each called effect contributes its own
generated M̄ term (the registry's ``moment`` function, called by argument name); engaged
terms are multiplied by H(θ − θ0) with H(0) = 1, and an effect that is not called is
never evaluated.  Energies come from :mod:`scalebeam_sym.numerics.energy` (tolerance
``scene.rtol``, error estimates attached): U_el sums the stored effects, W_D the
dissipated ones, with ``W_D_parts`` per effect.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .backends import backend_name, get_backend
from .custom_laws import backend_notes, backend_ran
from .hysteresis import loop_curves
from .numerics import damping
from .numerics import energy as en
from .numerics.loads import Ramp, Sine
from .numerics.quadrature import integrate
from .registry import EffectInfo, call
from .result import Result
from .scene import Scene, load_scene


def part_name(info: EffectInfo) -> str:
    """The Result curve holding an effect's M̄ part (a variant effect's is its token's:
    ``Mbar_<token>`` whatever the law)."""
    return f"Mbar_{info.label}"


def moment_term(be, info: EffectInfo, psi, psidot, v: Mapping[str, Any]) -> np.ndarray:
    """One effect's M̄ term (engaged form, no Heaviside factor) from the generated code."""
    term = np.asarray(call(be, info.moment, v, psi=psi, psidot=psidot), float)
    return np.broadcast_to(term, np.shape(psi))


def moment_parts(scene: Scene, psi, psidot, v: Mapping[str, Any],
                 backend: str = "numpy") -> dict[str, np.ndarray]:
    """M̄ parts of the scene's effects at (ψ, ψ̇), engagement applied, and their sum."""
    be = get_backend(backend)
    psi = np.asarray(psi, float)
    parts: dict[str, np.ndarray] = {}
    engaged = None
    if scene.engages:
        engaged = np.asarray(call(be, "theta", v, psi=psi)) >= v["theta0"]  # H(0) = 1
    for info in scene.infos:
        term = moment_term(be, info, psi, psidot, v)
        if info.engaged_only:
            # where not engaged the term is exactly zero (no evaluation noise leaks in)
            term = np.where(engaged, term, 0.0)
        parts[part_name(info)] = term
    parts = {"Mbar": sum(parts.values()), **parts}
    return parts


def _rel(err: float, value: float) -> float:
    return float(err / abs(value)) if value else 0.0


def run(scene: Scene | str | Path | Mapping[str, Any] | None = None,
        backend: str = "auto", sensitivities: bool = False) -> Result:
    """Simulate a scene (ramp, sine or free vibration) and return its :class:`Result`;
    ``backend`` is "auto" (C when it can be had), "c" or "numpy", and the result names
    the one that ran.  ``sensitivities`` adds the exact derivatives of the energies in
    every input (scalebeam_sym.sensitivity): keys ``sensitivities``, ``elasticities``,
    ``sensitivity_errors``."""
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    v = scene.resolve()
    backend = backend_name(backend)
    if sensitivities and scene.load == "free":
        from .errors import InputError

        raise InputError("--sensitivities needs a ramp or sine load (load.kind = 'free' "
                         "has none)")
    if scene.load == "ramp":
        result = _run_ramp(scene, v, backend)
    elif scene.load == "free":
        from .free_vibration import run_free

        return run_free(scene, v, backend)
    else:
        result = _run_sine(scene, v, backend)
    if sensitivities:
        from .sensitivity import sensitivities as exact

        s = exact(scene, backend)
        result.scalars.update(sensitivities=s.sensitivities, elasticities=s.elasticities,
                              sensitivity_errors=s.errors,
                              sensitivities_converged=s.converged)
        result.notes.extend(f"sensitivities: {n}" for n in s.notes)
    return result


def _non_finite(tree, path: str = "") -> list[str]:
    """The dotted names of the non-finite numbers in a tree of scalars (None is a
    reported "not defined", not a failure)."""
    if isinstance(tree, dict):
        return [n for k, x in tree.items() for n in _non_finite(x, f"{path}{k}.")]
    if isinstance(tree, (float, int)) and not isinstance(tree, bool):
        return [] if np.isfinite(tree) else [path.rstrip(".")]
    return []


def _common(scene: Scene, v: Mapping[str, Any], load: dict, curves, scalars, notes,
            backend: str) -> Result:
    # the last line of defence: a NaN or an infinity is never reported as converged
    # (β = U/W is infinite by definition when W = 0; it is reported as null already)
    bad = [n for n in _non_finite(scalars) if n not in ("beta", "errors.beta")]
    if bad and scalars.get("converged"):
        scalars["converged"] = False
        notes = list(notes) + [f"an integral did not meet rtol = {scene.rtol:g}: "
                               f"{', '.join(bad[:3])} not finite, so the result is not "
                               "converged (an extreme parameter combination)"]
    ran = get_backend(backend).name
    return Result(scene=scene.name, effects=list(scene.effects), load=load, curves=curves,
                  scalars=scalars, parameters=scene.describe_parameters(v),
                  assumptions=scene.assumptions(), defaults_applied=scene.defaults_applied(),
                  ignored=dict(scene.ignored),
                  notes=list(scene.notes) + notes + backend_notes(ran, scene.model_effects),
                  meta={"model_effects": list(scene.model_effects),
                        "backend": backend_ran(ran, scene.model_effects), "rtol": scene.rtol})


def _parts(scene: Scene, values: Mapping[str, Any]) -> dict[str, float]:
    """Per-effect values by the effect's part name (EffectInfo.label)."""
    reg = {i.name: i for i in scene.infos}
    return {reg[k].label: float(np.asarray(x)) for k, x in values.items()}


def _never_engaged_note(v, end_name: str, theta_end: float) -> str:
    return (f"the scales never engage: theta0 = {v['theta0']:.6g} rad is at or beyond "
            f"theta({end_name}) = {theta_end:.6g} rad; W_D = 0 and RED = 0 exactly")


def _run_ramp(scene: Scene, v: Mapping[str, Any], backend: str) -> Result:
    psidot = v.get("psidot", 1.0)
    vals = {**v, "psidot": psidot}
    ramp = Ramp(psidot, v["psi_end"])
    psi = ramp.samples(scene.points)
    curves = {"psi": psi, **moment_parts(scene, psi, psidot, vals, backend)}
    rate_dependent = any(i.rate_dependent for i in scene.infos)
    load = {"kind": "ramp", "psi_end": v["psi_end"]}
    if rate_dependent:
        load["psidot"] = psidot
    scalars: dict[str, Any] = {}
    notes: list[str] = []
    e = en.ramp(scene.model_effects, vals, v["psi_end"], rtol=scene.rtol, backend=backend)
    U, W, W_err = float(e.U_el), float(e.W_D), float(e.W_D_error)
    scalars["U_el"] = U
    if scene.engages:
        scalars["psi_engage"] = float(e.psi_engage) if bool(e.engaged) else None
        scalars["psi_lock"] = v["psi_lock"]
        if not bool(e.engaged):
            th = float(call(get_backend(backend), "theta", v, psi=v["psi_end"]))
            notes.append(_never_engaged_note(v, "psi_end", th))
    converged = True
    scalars["errors"] = {}
    scalars["error_estimate"] = 0.0
    if scene.dissipates:
        scalars.update(W_D=W, RED=float(e.RED),
                       beta=float(e.beta) if np.isfinite(e.beta) else None)
        scalars["W_D_parts"] = _parts(scene, e.W_parts)
        if scalars["beta"] is None:
            notes.append("beta = U_el/W_D is infinite (W_D = 0): reported as null")
        scalars["errors"] = {"W_D": W_err, "RED": float(e.RED_error),
                             "beta": float(e.beta * W_err / W) if W > 0 else 0.0,
                             "W_D_parts": _parts(scene, e.W_parts_error)}
        converged = bool(e.converged)
        scalars["error_estimate"] = _rel(W_err, W)
    scalars["converged"] = converged
    notes += _convergence_notes(scene, scalars, {"W_D": scalars["error_estimate"]})
    return _common(scene, v, load, curves, scalars, notes, backend)


def _convergence_notes(scene: Scene, scalars: Mapping[str, Any],
                       estimates: Mapping[str, float]) -> list[str]:
    """Why a result is not converged (the quantity whose estimate misses rtol), or why a
    converged one reports an estimate above rtol (it is at the round-off floor)."""
    worst = max(estimates, key=lambda k: estimates[k]) if estimates else None
    est = scalars["error_estimate"]
    if not scalars["converged"]:
        return [f"an integral did not meet rtol = {scene.rtol:g}: error_estimate = {est:.3g}"
                f" (relative, of {worst}; it includes what rounding alone costs, which grows "
                "like eps/(1 - psi/psi_lock) near locking)"]
    if est > scene.rtol:
        return [f"error_estimate = {est:.3g} is above rtol = {scene.rtol:g} but at the "
                "round-off floor of the sums, which no refinement can lower"]
    return []


def dissipation_history(scene: Scene, v: Mapping[str, Any], sine: Sine, t: np.ndarray,
                        psi_e: float, backend: str = "numpy"):
    """W_D(t): dissipated energy accumulated from 0 to each t, summed over the dissipated
    effects (engaged terms over their engaged windows only).

    Returns (W_D_t, absolute error estimate of the last value, converged).
    """
    total = np.zeros(np.shape(t))
    err_total, ok = 0.0, True
    for info in scene.infos:
        if info.dissipated:
            W, err, conv = _term_history(scene, info, v, sine, t, psi_e, backend)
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


def _run_sine(scene: Scene, v: Mapping[str, Any], backend: str) -> Result:
    sine = Sine(v["amplitude"], v["omega"], scene.cycles)
    t = sine.samples(scene.points)
    psi, psidot = sine.psi(t), sine.psidot_at(t)
    curves: dict[str, np.ndarray] = {"t": t, "t_over_Tn": t / v["T_n"], "psi": psi,
                                     "psidot": psidot}
    curves.update(moment_parts(scene, psi, psidot, v, backend))
    load = {"kind": "sine", "amplitude": v["amplitude"], "omega_ratio": v["omega_ratio"],
            "omega": v["omega"], "cycles": scene.cycles, "period": sine.period}
    scalars: dict[str, Any] = {"omega_n": v["omega_n"], "T_n": v["T_n"]}
    notes: list[str] = []
    converged = True
    scalars["errors"] = {}
    scalars["error_estimate"] = 0.0
    e = en.sine(scene.model_effects, v, v["amplitude"], v["omega"], rtol=scene.rtol,
                backend=backend)
    scalars["U_el"] = float(e.U_peak)
    m = damping.cycle_measures(scene.model_effects, v, v["amplitude"], v["omega"],
                               rtol=scene.rtol, backend=backend, energy=e)
    scalars.update({k: float(x) for k, x in m.values().items()})
    scalars["W_parts"] = _parts(scene, m.W_parts)
    engaged = bool(e.engaged)
    if scene.engages:
        scalars["psi_engage"] = float(e.psi_engage) if engaged else None
        scalars["psi_lock"] = v["psi_lock"]
        if engaged:
            phi_e = float(sine.engagement_phase(e.psi_engage))
            scalars["t_engage"] = phi_e / sine.omega
        else:
            th = float(call(get_backend(backend), "theta", v, psi=v["amplitude"]))
            notes.append(_never_engaged_note(v, "amplitude", th))
    if scene.dissipates:
        Wq, Wc = float(e.W_quarter), float(e.W_cycle)
        scalars.update(W_quarter=Wq, W_cycle=Wc, RED_quarter=float(e.RED_quarter),
                       RED_cycle=float(e.RED_cycle))
        scalars["W_D_parts"] = _parts(scene, e.W_parts)
        if engaged or not scene.engages:
            W_t, W_t_err, conv_t = dissipation_history(
                scene, v, sine, t, float(e.psi_engage) if engaged else 0.0, backend)
        else:
            W_t, W_t_err, conv_t = np.zeros_like(t), 0.0, True
        curves["W_D_t"] = W_t
        scalars["errors"] = {"W_quarter": float(e.W_quarter_error),
                             "RED_quarter": float(e.RED_quarter_error),
                             "RED_cycle": float(e.RED_cycle_error), "W_D_t": W_t_err,
                             "W_D_parts": _parts(scene, e.W_parts_error),
                             # the measures' W_cycle error includes the ψ_e rounding
                             **{k: float(x) for k, x in m.errors.items()},
                             "W_parts": _parts(scene, m.W_parts_error)}
        estimates = {"W_quarter": _rel(e.W_quarter_error, Wq),
                     "W_cycle": _rel(e.W_cycle_error, Wc),
                     "W_D_t": _rel(W_t_err, float(W_t[-1]))}
        scalars["error_estimate"] = max(estimates.values())
        # judged on the reported estimates (each piece of W_D(t) has its own absolute
        # tolerance, and one piece missing it says nothing about the sum's error)
        converged = bool(e.converged) and bool(
            en.meets(float(W_t[-1]), W_t_err, scene.rtol, conv_t))
    else:
        scalars["errors"] = {k: float(x) for k, x in m.errors.items()}
        estimates = {}
    # the damping measures are judged by the same rule, on their own reported estimates
    measures = {k: (scalars[k], float(x)) for k, x in m.errors.items()
                if isinstance(scalars.get(k), float)} if scene.dissipates else {}
    estimates.update({k: _rel(err, val) for k, (val, err) in measures.items()})
    if estimates:
        scalars["error_estimate"] = max(estimates.values())
    converged = converged and all(bool(en.meets(val, err, scene.rtol, bool(m.converged)))
                                  for val, err in measures.values())
    scalars["converged"] = converged
    notes += _convergence_notes(scene, scalars, estimates)
    result = _common(scene, v, load, curves, scalars, notes, backend)
    result.tables["loop"] = loop_curves(scene, v, scalars.get("psi_engage"), scene.points,
                                        backend)
    return result


__all__ = ["run", "moment_parts", "moment_term", "dissipation_history", "part_name"]
