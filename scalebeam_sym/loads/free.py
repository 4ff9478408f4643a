"""Free vibration of a scale-covered beam as a Result (``[load] kind = "free"``).

The ring-down, the decay analysis and the quasi-static comparison are in
:mod:`scalebeam_sym.loads.ringdown`; this module assembles the result: curves ``t``,
``t_over_Tn``, ``psi_mid``, ``psi_mode_<k>`` and the energies as fractions of the
initial one; scalars ``omega_n``, ``peaks``, per cycle ``amplitude``,
``log_decrement``, ``zeta``, ``frequency`` (each for the positive and the negative
peaks), ``asymmetry``, ``energy_error``, ``quadrature_error`` and ``quasi_static``.
"""
from __future__ import annotations

from typing import Any, ClassVar, Mapping

import numpy as np

from ..evaluators.backends import get_backend
from ..evaluators.model import law_notes
from ..numerics import decay
from .ringdown import comparison, ring_down, scene_int, sweep_point_results
from ..results.result import Result
from ..symbols import Key
from .base import AMPLITUDE, Load, non_finite


#: a free vibration is converged when its energy balance (kinetic + stored + dissipated =
#: initial) holds to this many times rtol over the whole run
ENERGY_ERROR_FACTOR = 10.0


# ---------------------------------------------------------------- the Result
def run_free(scene, v: Mapping[str, Any], backend: str = "auto") -> Result:
    """Run a ``[load] kind = "free"`` scene and return its Result."""

    rd = ring_down(scene, v, backend)
    (tp, vp), (tn, vn) = decay.split_peaks(rd.peak_t, rd.peak_psi)
    pos, neg = decay.cycles(tp, vp), decay.cycles(tn, vn)
    om_n = float(v["omega_n"])
    m = rd.model.modes
    curves: dict[str, np.ndarray] = {"t": rd.t, "t_over_Tn": rd.t * om_n / (2 * np.pi),
                                     "psi_mid": rd.psi_mid}
    for j, k in enumerate(rd.model.k):
        curves[f"psi_mode_{int(k)}"] = rd.modal[:, j]
    curves.update(E_kinetic=rd.kinetic / rd.energy0, E_stored=rd.stored / rd.energy0,
                  E_dissipated=rd.dissipated / rd.energy0)
    per_sign = {"positive": pos, "negative": neg}
    scalars: dict[str, Any] = {
        "omega_n": om_n, "T_n": float(v["T_n"]),
        "peaks": {"t": rd.peak_t, "psi_mid": rd.peak_psi},
        **{name: {s: getattr(c, name) for s, c in per_sign.items()}
           for name in ("amplitude", "log_decrement", "zeta", "frequency")},
        "frequency_over_omega_n": {s: c.frequency / om_n for s, c in per_sign.items()},
        "asymmetry": decay.asymmetry(pos, neg),
        "energy_error": rd.energy_error,
        "quadrature_error": rd.model.max_quad_error,
        "panels": rd.model.panels, "rhs_evaluations": rd.model.n_rhs,
        "modes": [int(k) for k in rd.model.k],
    }
    if rd.model.psi_e is not None and np.isfinite(rd.model.psi_e):
        scalars["psi_engage"] = rd.model.psi_e
        scalars["psi_lock"] = float(v["psi_lock"])
    notes: list[str] = []
    if scene.dissipates and pos.zeta.size:
        scalars["quasi_static"] = comparison(scene, v, rd, pos, neg, backend)
    if rd.model.psi_e is not None and not np.isfinite(rd.model.psi_e):
        notes.append("the scales never engage: theta0 is at or beyond theta(psi_lock)")
    integrated = not rd.status or "success" in rd.status.lower() or "reached" in rd.status
    if not integrated:
        notes.append(f"integrator: {rd.status}")
    # judged by the energy balance, an independent check of the whole run: the ODE keeps
    # rtol per step, and the balance over the run may drift to a few rtol
    bound = ENERGY_ERROR_FACTOR * scene.rtol
    bad = non_finite({k: x for k, x in scalars.items() if k in ("energy_error", "omega_n")})
    scalars["error_estimate"] = rd.energy_error
    scalars["converged"] = bool(integrated and not bad and rd.energy_error <= bound)
    if not scalars["converged"] and integrated and not bad:
        notes.append(f"the energy balance misses its bound: energy_error = "
                     f"{rd.energy_error:.3g} > {ENERGY_ERROR_FACTOR:g} rtol = {bound:.3g} "
                     "(a smaller rtol, or fewer periods, meets it)")
    load = {"kind": FreeLoad.kind, "amplitude": float(v["amplitude"]), "periods":
            scene_int(scene, "load.periods"), "modes": m, "rtol": scene.rtol}
    assumptions = list(scene.assumptions())
    if "load.amplitude" not in scene.user:
        assumptions.append("amplitude = 0.9/eta (the paper's 'psi_lock = 0.9/eta'), below the "
                           "true locking curvature")
    assumptions.append("simply supported beam, odd modes sin(k pi x/L_B); starts at rest in "
                       "the first mode's shape; the section moment is the toolkit's M(psi, "
                       "psidot) at every x (no rotary inertia, no shear deformation)")
    be = get_backend(backend)
    return Result(scene=scene.name, effects=list(scene.effects), load=load, curves=curves,
                  scalars=scalars, parameters=scene.describe_parameters(v),
                  assumptions=assumptions, defaults_applied=scene.defaults_applied(),
                  ignored=dict(scene.ignored),
                  notes=list(scene.notes) + notes + law_notes(be),
                  meta={"model_effects": list(scene.model_effects),
                        "backend": be.name, "rtol": scene.rtol})


class FreeLoad(Load):
    kind: ClassVar[str] = "free"
    meaning: ClassVar[str] = ("free vibration from rest in the first mode's shape, mid-span "
                              "psi = amplitude at t = 0")
    keys: ClassVar[tuple[Key, ...]] = (
        AMPLITUDE,
        Key("load", "periods", "int", lower=1, upper=100_000, lower_open=False,
            upper_open=False, default=20, source="scene",
            meaning="length of a free vibration in periods T_n = 2 pi/Omega_n"),
        Key("load", "modes", "int", lower=1, upper=50, lower_open=False, upper_open=False,
            default=1, source="scene", meaning="odd modes k = 1, 3, ... of a free vibration"),
    )
    end_key: ClassVar[str] = "load.amplitude"
    needs_natural_frequency: ClassVar[bool] = True
    pointwise: ClassVar[bool] = True
    result_units: ClassVar[Mapping[str, str]] = {"omega_n": "rad/s"}
    figure: ClassVar[str] = "ringdown"
    files: ClassVar[str] = "vibration"

    def end_assumption(self, scene) -> list[str]:
        # the run adds the amplitude's default itself, after the model's assumptions
        return []

    def peak_rate(self, vals: Mapping[str, Any], natural_frequency) -> np.ndarray:
        om_n = vals["omega_n"] if "omega_n" in vals else natural_frequency(vals)
        return np.asarray(vals["amplitude"], float) * np.asarray(om_n, float)

    def run(self, scene, v: Mapping[str, Any], backend: str) -> Result:
        backend = scene.backend(backend)  # the scene's model, its own law included
        return run_free(scene, v, backend)

    def batch(self, scene, v: Mapping[str, Any], shape: tuple, backend: str
              ) -> dict[str, Any]:
        backend = scene.backend(backend)  # the scene's model, its own law included
        return sweep_point_results(scene, v, shape, backend)


__all__ = ["FreeLoad", "run_free", "ENERGY_ERROR_FACTOR"]
