"""The ramp: curvature raised at a constant rate ψ̇ from 0 to ψ_end (the paper's Sec. III).

Results: the M̄ curves against ψ, U_el at ψ_end, and with a dissipated effect W_D, its
parts per effect, RED = W_D/(U_el + W_D) and β = U_el/W_D with their error estimates.
"""
from __future__ import annotations

from typing import Any, ClassVar, Mapping

import numpy as np

from ..evaluators.backends import get_backend
from ..evaluators.registry import call
from ..numerics import energy as en
from ..numerics.gradients import ramp_gradient, ratio_gradient
from ..numerics.paths import Ramp as RampPath
from ..numerics.published import default_end, ramp_samples
from ..results.result import Result
from ..symbols import Key
from .base import (Load, assemble, by_label, convergence_notes, moment_parts,
                   never_engaged_note, ratio_error, red, rel)


class RampLoad(Load):
    kind: ClassVar[str] = "ramp"
    meaning: ClassVar[str] = "curvature raised at constant rate psidot from 0 to psi_end"
    keys: ClassVar[tuple[Key, ...]] = (
        Key("load", "psi_end", "float", unit="rad", lower=0.0, meaning="final curvature of "
            "the ramp (default 0.9/eta; must stay below psi_lock)"),)
    rate_key: ClassVar[str] = "load.psidot"
    end_key: ClassVar[str] = "load.psi_end"
    quantities: ClassVar[tuple[str, ...]] = ("RED", "W_D", "U_el")
    figure: ClassVar[str] = "moment_vs_psi"

    def energies(self, scene, v: Mapping[str, Any], backend: str):
        """U_el and W_D (with their parts, RED, β, errors) at every point of ``v``."""
        backend = scene.backend(backend)  # the scene's model, its own law included
        return en.ramp(scene.model_effects, {**v, "psidot": v.get("psidot", 1.0)},
                       v["psi_end"], rtol=scene.rtol, backend=backend)

    def published_samples(self, values: Mapping[str, Any], end, omega=None,
                          points: int | None = None):
        """(ψ, ψ̇) of the authors' scripts for this load (their trapezoid rule's grid)."""
        return ramp_samples(default_end(values, end), values.get("psidot", 1.0),
                            points or 100)

    def peak_rate(self, vals: Mapping[str, Any], natural_frequency) -> np.ndarray:
        return np.abs(np.asarray(vals.get("psidot", 1.0), float))

    def run(self, scene, v: Mapping[str, Any], backend: str) -> Result:
        backend = scene.backend(backend)  # the scene's model, its own law included
        psidot = v.get("psidot", 1.0)
        vals = {**v, "psidot": psidot}
        ramp = RampPath(psidot, v["psi_end"])
        psi = ramp.samples(scene.points)
        curves = {"psi": psi, **moment_parts(scene, psi, psidot, vals, backend)}
        load = {"kind": self.kind, "psi_end": v["psi_end"]}
        if any(i.rate_dependent for i in scene.infos):
            load["psidot"] = psidot
        scalars: dict[str, Any] = {}
        notes: list[str] = []
        e = en.ramp(scene.model_effects, vals, v["psi_end"], rtol=scene.rtol,
                    backend=backend)
        U, W, W_err = float(e.U_el), float(e.W_D), float(e.W_D_error)
        scalars["U_el"] = U
        if scene.engages:
            scalars["psi_engage"] = float(e.psi_engage) if bool(e.engaged) else None
            scalars["psi_lock"] = v["psi_lock"]
            if not bool(e.engaged):
                th = float(call(get_backend(backend), "theta", v, psi=v["psi_end"]))
                notes.append(never_engaged_note(v, "psi_end", th))
        converged = True
        scalars["errors"] = {}
        scalars["error_estimate"] = 0.0
        if scene.dissipates:
            scalars.update(W_D=W, RED=float(e.RED),
                           beta=float(e.beta) if np.isfinite(e.beta) else None)
            scalars["W_D_parts"] = by_label(scene, e.W_parts)
            if scalars["beta"] is None:
                notes.append("beta = U_el/W_D is infinite (W_D = 0): reported as null")
            scalars["errors"] = {"W_D": W_err, "RED": float(e.RED_error),
                                 "beta": float(e.beta * W_err / W) if W > 0 else 0.0,
                                 "W_D_parts": by_label(scene, e.W_parts_error)}
            converged = bool(e.converged)
            scalars["error_estimate"] = rel(W_err, W)
        scalars["converged"] = converged
        notes += convergence_notes(scene, scalars, {"W_D": scalars["error_estimate"]})
        return assemble(scene, v, load, curves, scalars, notes, backend)

    def batch(self, scene, v: Mapping[str, Any], shape: tuple, backend: str
              ) -> dict[str, Any]:
        backend = scene.backend(backend)  # the scene's model, its own law included
        labels = {i.name: i.label for i in scene.infos}
        e = self.energies(scene, v, backend)
        results: dict[str, Any] = {"U_el": np.broadcast_to(np.asarray(e.U_el, float), shape)}
        if scene.engages:
            results["psi_engage"] = e.psi_engage
        if scene.dissipates:
            results.update(RED=e.RED, W_D=e.W_D, beta=e.beta, RED_error=e.RED_error,
                           W_D_error=e.W_D_error, converged=e.converged)
            results.update({f"W_D_{labels[k]}": w for k, w in e.W_parts.items()})
        results["_stats"] = dict(e.stats)
        return results

    def gradient(self, scene, v: Mapping[str, Any], backend: str, per_point: bool = False):
        backend = scene.backend(backend)  # the scene's model, its own law included
        vals = {**v, "psidot": v.get("psidot", 1.0)}
        g = ramp_gradient(scene.model_effects, vals, v["psi_end"], rtol=scene.rtol,
                          backend=backend)
        U, W = g.values["U_el"], g.values["W_D"]
        values = {"RED": red(U, W), "W_D": W, "U_el": U}
        d = {"W_D": g.d["W_D"], "U_el": g.d["U_el"],
             "RED": ratio_gradient(U, W, g.d["U_el"], g.d["W_D"])}
        err = {"W_D": g.error["W_D"], "U_el": g.error["U_el"],
               "RED": ratio_error(U, W, g.error["W_D"])}
        return values, d, err, g


__all__ = ["RampLoad"]
