"""Run a scene: compose M̄ from the called effects, integrate the energies, build a Result.

``run(scene)`` is the Python twin of ``scalebeam run``; ``scene`` is a :class:`Scene`, a
path, a dict or None (the built-in default).  Each called effect contributes its own
generated M̄ term (``Mbar_bending``, ``Mbar_scales``, ``Mbar_fluid_newtonian`` or
``Mbar_fluid_carreau``); engaged terms are multiplied by H(θ − θ0) with H(0) = 1, and an
effect that is not called is never evaluated.  Energies come from
:mod:`scalebeam_sym.numerics.energy` (tolerance ``scene.rtol``, error estimates attached).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .backends import backend_name, get_backend
from .numerics import energy as en
from .numerics.loads import Ramp, Sine
from .numerics.quadrature import integrate
from .result import Result
from .scene import Scene, load_scene

#: effect (registry name) → Result curve holding its M̄ part
PART_NAMES = {"bending": "Mbar_bending", "scales": "Mbar_scales",
              "fluid_newtonian": "Mbar_fluid", "fluid_carreau": "Mbar_fluid"}


def moment_term(be, effect: str, psi, psidot, v: Mapping[str, Any]) -> np.ndarray:
    """One effect's M̄ term (engaged form, no Heaviside factor) from the generated code."""
    if effect == "bending":
        return np.broadcast_to(np.asarray(be.Mbar_bending(psi), float), np.shape(psi))
    if effect == "scales":
        return be.Mbar_scales(psi, v["eta"], v["theta0"], v["K_s"])
    if effect == "fluid_newtonian":
        return be.Mbar_fluid_newtonian(psi, v["eta"], psidot, v["tau_f"])
    if effect == "fluid_carreau":
        return be.Mbar_fluid_carreau(psi, v["eta"], psidot, v["tau_f"], v["tau_c"],
                                     v["mu_ratio"], v["m"])
    raise KeyError(f"no moment term for effect {effect!r}")


def moment_parts(scene: Scene, psi, psidot, v: Mapping[str, Any],
                 backend: str = "numpy") -> dict[str, np.ndarray]:
    """M̄ parts of the scene's effects at (ψ, ψ̇), engagement applied, and their sum."""
    be = get_backend(backend)
    psi = np.asarray(psi, float)
    parts: dict[str, np.ndarray] = {}
    engaged = None
    if scene.has_scales:
        engaged = be.theta(psi, v["eta"]) >= v["theta0"]  # H(0) = 1
    for eff in scene.model_effects:
        term = np.asarray(moment_term(be, eff, psi, psidot, v), float)
        if eff != "bending":
            # where not engaged the term is exactly zero (no evaluation noise leaks in)
            term = np.where(engaged, term, 0.0)
        parts[PART_NAMES[eff]] = term
    parts = {"Mbar": sum(parts.values()), **parts}
    return parts


def _fluid(scene: Scene) -> str | None:
    return scene.fluid_model if scene.has_fluid else None


def _groups(v: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v.get(k) for k in ("tau_f", "tau_c", "mu_ratio", "m")}


def _rel(err: float, value: float) -> float:
    return float(err / abs(value)) if value else 0.0


def run(scene: Scene | str | Path | Mapping[str, Any] | None = None,
        backend: str = "auto") -> Result:
    """Simulate a scene (ramp or sine) and return its :class:`Result`; ``backend`` is
    "auto" (C when it can be had), "c" or "numpy", and the result names the one that ran."""
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    v = scene.resolve()
    backend = backend_name(backend)
    if scene.load == "ramp":
        return _run_ramp(scene, v, backend)
    return _run_sine(scene, v, backend)


def _common(scene: Scene, v: Mapping[str, Any], load: dict, curves, scalars, notes,
            backend: str) -> Result:
    return Result(scene=scene.name, effects=list(scene.effects), load=load, curves=curves,
                  scalars=scalars, parameters=scene.describe_parameters(v),
                  assumptions=scene.assumptions(), defaults_applied=scene.defaults_applied(),
                  ignored=dict(scene.ignored), notes=list(scene.notes) + notes,
                  meta={"model_effects": list(scene.model_effects), "backend": backend,
                        "rtol": scene.rtol})


def _run_ramp(scene: Scene, v: Mapping[str, Any], backend: str) -> Result:
    fluid = _fluid(scene)
    psidot = v.get("psidot", 1.0)
    ramp = Ramp(psidot, v["psi_end"])
    psi = ramp.samples(scene.points)
    curves = {"psi": psi, **moment_parts(scene, psi, psidot, v, backend)}
    load = {"kind": "ramp", "psi_end": v["psi_end"]}
    if fluid:
        load["psidot"] = psidot
    scalars: dict[str, Any] = {}
    notes: list[str] = []
    if scene.has_scales:
        e = en.ramp_energy(v["eta"], v["theta0"], psidot, v["psi_end"], v["K_s"], fluid=fluid,
                           **_groups(v), scales=True, rtol=scene.rtol, backend=backend)
        U, W, W_err = float(e.U_el), float(e.W_D), float(e.W_D_error)
        scalars["U_el"] = U
        scalars["psi_engage"] = float(e.psi_engage) if bool(e.engaged) else None
        scalars["psi_lock"] = v["psi_lock"]
        if not bool(e.engaged):
            notes.append(f"the scales never engage: theta0 = {v['theta0']:.6g} rad is at or "
                         f"beyond theta(psi_end) = "
                         f"{float(get_backend(backend).theta(v['psi_end'], v['eta'])):.6g} "
                         "rad; W_D = 0 and RED = 0 exactly")
        if fluid:
            scalars.update(W_D=W, RED=float(e.RED),
                           beta=float(e.beta) if np.isfinite(e.beta) else None)
            if scalars["beta"] is None:
                notes.append("beta = U_el/W_D is infinite (W_D = 0): reported as null")
            scalars["errors"] = {"W_D": W_err, "RED": float(e.RED_error),
                                 "beta": float(e.beta * W_err / W) if W > 0 else 0.0}
            converged = bool(e.converged)
            scalars["error_estimate"] = _rel(W_err, W)
        else:
            converged = True
            scalars["errors"] = {}
            scalars["error_estimate"] = 0.0
    else:
        scalars["U_el"] = float(en.stored_energy(v["psi_end"], scales=False, backend=backend))
        converged = True
        scalars["errors"] = {}
        scalars["error_estimate"] = 0.0
    scalars["converged"] = converged
    if not converged:
        notes.append(f"an integral did not meet rtol = {scene.rtol:g}: error_estimate = "
                     f"{scalars['error_estimate']:.3g}")
    return _common(scene, v, load, curves, scalars, notes, backend)


def dissipation_history(scene: Scene, v: Mapping[str, Any], sine: Sine, t: np.ndarray,
                        psi_e: float, backend: str = "numpy"):
    """W_D(t): dissipated energy accumulated from 0 to each t (engaged windows only).

    Returns (W_D_t, absolute error estimate of the last value, converged).
    """
    be = get_backend(backend)
    phi = sine.omega * np.asarray(t, float)  # phase φ = Ωt
    phi_e = float(sine.engagement_phase(psi_e))
    lo, hi = _engaged_pieces(phi[:-1], phi[1:], phi_e)
    A, om = sine.amplitude, sine.omega
    if scene.fluid_model == "newtonian":
        def f(x, *_):
            c = np.cos(x)
            return be.Mbar_fluid_newtonian(A * np.sin(x), v["eta"], A * om * c,
                                           v["tau_f"]) * (A * c)
    else:
        def f(x, *_):
            c = np.cos(x)
            return be.Mbar_fluid_carreau(A * np.sin(x), v["eta"], A * om * c, v["tau_f"],
                                         v["tau_c"], v["mu_ratio"], v["m"]) * (A * c)
    # One whole engaged window first: it sets the absolute tolerance of the pieces, so
    # that the accumulated W_D(t) of every cycle meets rtol relative to that cycle's W_D.
    win = integrate(f, phi_e, np.pi - phi_e, rtol=scene.rtol)
    W_win = float(win.value)
    nonempty = (hi > lo).ravel()
    per_cycle = max(np.count_nonzero(nonempty) / sine.cycles, 1.0)
    # sample intervals are short: one Kronrod panel each to start, refined if needed
    res = integrate(f, lo.ravel()[nonempty], hi.ravel()[nonempty], rtol=scene.rtol,
                    atol=scene.rtol * abs(W_win) / per_cycle, initial_intervals=1)
    values = np.zeros(lo.size)
    values[nonempty] = res.value
    pieces = values.reshape(-1, 2).sum(axis=1)
    n_whole = _whole_windows(phi[:-1], phi[1:])
    W = np.concatenate([[0.0], np.cumsum(pieces + n_whole * W_win)])
    err = float(res.error.sum() + n_whole.sum() * float(win.error))
    return W, err, bool(res.all_converged and win.all_converged)


def _engaged_pieces(lo, hi, phi_e):
    """Parts of [lo, hi] inside the engaged windows [2πk + φ_e, 2πk + π − φ_e] of the
    first and the last cycle the interval touches, as phases reduced to that cycle
    (in [φ_e, π − φ_e], so sin and cos lose no digits late in a long run): arrays
    (intervals, 2), empty pieces with lo = hi."""
    two_pi = 2 * np.pi
    k0, k1 = np.floor(lo / two_pi), np.floor(hi / two_pi)
    out_lo, out_hi = [], []
    for k in (k0, k1):
        a = np.clip(lo - k * two_pi, phi_e, np.pi - phi_e)
        b = np.clip(hi - k * two_pi, a, np.pi - phi_e)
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
    fluid = _fluid(scene)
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
    if scene.has_scales:
        e = en.sine_energy(v["eta"], v["theta0"], v["amplitude"], v["omega"], v["K_s"],
                           fluid=fluid, **_groups(v), scales=True, rtol=scene.rtol,
                           backend=backend)
        scalars["U_el"] = float(e.U_peak)
        engaged = bool(e.engaged)
        scalars["psi_engage"] = float(e.psi_engage) if engaged else None
        scalars["psi_lock"] = v["psi_lock"]
        if engaged:
            phi_e = float(sine.engagement_phase(e.psi_engage))
            scalars["t_engage"] = phi_e / sine.omega
        else:
            notes.append(f"the scales never engage: theta0 = {v['theta0']:.6g} rad is at or "
                         "beyond theta(amplitude); W_D = 0 and RED = 0 exactly")
        if fluid:
            Wq, Wc = float(e.W_quarter), float(e.W_cycle)
            scalars.update(W_quarter=Wq, W_cycle=Wc, RED_quarter=float(e.RED_quarter),
                           RED_cycle=float(e.RED_cycle))
            if engaged:
                W_t, W_t_err, conv_t = dissipation_history(scene, v, sine, t,
                                                           float(e.psi_engage), backend)
            else:
                W_t, W_t_err, conv_t = np.zeros_like(t), 0.0, True
            curves["W_D_t"] = W_t
            scalars["errors"] = {"W_quarter": float(e.W_quarter_error),
                                 "W_cycle": float(e.W_cycle_error),
                                 "RED_quarter": float(e.RED_quarter_error),
                                 "RED_cycle": float(e.RED_cycle_error), "W_D_t": W_t_err}
            scalars["error_estimate"] = max(_rel(e.W_quarter_error, Wq),
                                            _rel(e.W_cycle_error, Wc),
                                            _rel(W_t_err, float(W_t[-1])))
            converged = bool(e.converged) and conv_t
    else:
        scalars["U_el"] = float(en.stored_energy(v["amplitude"], scales=False,
                                                 backend=backend))
    scalars["converged"] = converged
    if not converged:
        notes.append(f"an integral did not meet rtol = {scene.rtol:g}: error_estimate = "
                     f"{scalars['error_estimate']:.3g}")
    return _common(scene, v, load, curves, scalars, notes, backend)


__all__ = ["run", "moment_parts", "moment_term", "dissipation_history", "PART_NAMES"]
