"""The ramp: curvature raised at a constant rate ψ̇ from 0 to ψ_end (the paper's Sec. III).

Results: the M̄ curves against ψ, U_el at ψ_end, and with a dissipated effect W_D, its
parts per effect, RED = W_D/(U_el + W_D) and β = U_el/W_D with their error estimates;
with a film that has a yield stress, its plug (loads/plug.py).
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
from ..results.schema import (BOTH, CONVERGED, ERRORS, ESTIMATE, RUN, Quantity, Schema,
                              Values)
from ..symbols import Key
from .base import (Load, assemble, convergence_notes, moment_parts,
                   never_engaged_note, ratio_error, red, rel)
from .plug import report_plug

#: the ramp's named results (energies in E_B I_B L_B/d², so "1"); the layouts are the
#: order its run's JSON and its sweep's columns have always had
SCHEMA = Schema(
    quantities=(
        Quantity("RED", meaning="W_D/(U_el + W_D) at psi_end", error=BOTH, exact=True),
        Quantity("W_D", meaning="energy dissipated by the ramp", error=BOTH, parts=BOTH,
                 part_errors=(RUN,), exact=True),
        Quantity("U_el", meaning="elastic energy stored at psi_end (a film with memory's "
                 "U_film included)", exact=True),
        Quantity("U_film", meaning="energy stored in the film's memory at psi_end (a "
                 "film with memory, lambda_M > 0; 0 for a structure alone), part of U_el",
                 error=BOTH),
        Quantity("De", meaning="Deborah number of the ramp: the film's longest "
                 "time (lambda_M, t_b) times psidot (a film with state only)"),
        Quantity("beta", meaning="U_el/W_D (null where W_D = 0)", error=(RUN,)),
        Quantity("psi_engage", "rad", "curvature at which the scales engage (null: never)"),
        Quantity("psi_lock", "rad", "locking curvature", shown=(RUN,)),
        Quantity("plug", "rad", "intervals [a, b] of psi on the path where the film's "
                 "yield stress would hold the beam at rest (a film with one only)",
                 shown=(RUN,)),
    ),
    run_order=("U_el", "U_film", "De", "psi_engage", "psi_lock", "plug", ERRORS, ESTIMATE, "W_D", "RED", "beta",
               "W_D_parts", CONVERGED),
    error_order=("W_D", "RED", "beta", "U_film", "W_D_parts"),
    sweep_orders=(("U_el", "psi_engage", "RED", "W_D", "beta", "RED_error", "W_D_error",
                   CONVERGED, "W_D_*", "U_film", "U_film_error", "De"),),
)


def ramp_values(scene, v: Mapping[str, Any], e, shape: tuple | None = None) -> Values:
    """The ramp's results from its energies ``e`` at the resolved values ``v``: at one
    point (``shape`` None: floats, null for what is not defined) or on a block of that
    shape (arrays, as the energies give them)."""
    one = shape is None
    num = float if one else (lambda x: x)  # noqa: E731
    labels = {i.name: i.label for i in scene.infos}
    out = SCHEMA.values()
    out.set("U_el", float(e.U_el) if one else
            np.broadcast_to(np.asarray(e.U_el, float), shape))
    if scene.remembers(v):
        out.set("U_film", num(e.U_film), error=num(e.U_film_error))
        out.set("De", scene.deborah(v, v.get("psidot", 1.0)) if one else
                np.broadcast_to(scene.deborah(v, v.get("psidot", 1.0)), shape))
    if scene.engages:
        out.set("psi_engage", (float(e.psi_engage) if bool(e.engaged) else None) if one
                else e.psi_engage)
        out.set("psi_lock", v["psi_lock"])
    if scene.dissipates:
        W, W_err = num(e.W_D), num(e.W_D_error)
        out.set("W_D", W, error=W_err,
                parts={labels[k]: num(x) for k, x in e.W_parts.items()},
                part_errors={labels[k]: num(x) for k, x in e.W_parts_error.items()})
        out.set("RED", num(e.RED), error=num(e.RED_error))
        if one:
            out.set("beta", float(e.beta) if np.isfinite(e.beta) else None,
                    error=float(e.beta * W_err / W) if W > 0 else 0.0)
        else:
            out.set("beta", e.beta)
        out.judge(converged=bool(e.converged) if one else e.converged)
        if one:
            out.judge(error_estimate=rel(W_err, W))
    elif one:
        out.judge(converged=True, error_estimate=0.0)
    return out


class RampLoad(Load):
    kind: ClassVar[str] = "ramp"
    meaning: ClassVar[str] = "curvature raised at constant rate psidot from 0 to psi_end"
    keys: ClassVar[tuple[Key, ...]] = (
        Key("load", "psi_end", "float", unit="rad", lower=0.0, meaning="final curvature of "
            "the ramp (default 0.9/eta; must stay below psi_lock)"),)
    rate_key: ClassVar[str] = "load.psidot"
    end_key: ClassVar[str] = "load.psi_end"
    schema: ClassVar[Schema] = SCHEMA
    figure: ClassVar[str] = "moment_vs_psi"
    with_state: ClassVar[bool] = True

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

    def run(self, scene, v: Mapping[str, Any], backend: str, progress=None) -> Result:
        # a ramp takes milliseconds: no progress (reports_progress is False)
        backend = scene.backend(backend)  # the scene's model, its own law included
        psidot = v.get("psidot", 1.0)
        vals = {**v, "psidot": psidot}
        ramp = RampPath(psidot, v["psi_end"])
        psi = ramp.samples(scene.points)
        load = {"kind": self.kind, "psi_end": v["psi_end"]}
        if any(i.rate_dependent for i in scene.infos):
            load["psidot"] = psidot
        notes: list[str] = []
        e = en.ramp(scene.model_effects, vals, v["psi_end"], rtol=scene.rtol,
                    backend=backend, samples=psi)
        curves = {"psi": psi, **moment_parts(scene, psi, psidot, vals, backend,
                                             e.state_curves)}
        values = ramp_values(scene, v, e)
        report_plug(values, notes, scene, vals, 0.0, v["psi_end"], backend)
        scalars = SCHEMA.nested(values)
        if scene.engages and not bool(e.engaged):
            th = float(call(get_backend(backend), "theta", v, psi=v["psi_end"]))
            notes.append(never_engaged_note(v, "psi_end", th))
        if scene.dissipates and scalars["beta"] is None:
            notes.append("beta = U_el/W_D is infinite (W_D = 0): reported as null")
        notes += convergence_notes(scene, scalars, {"W_D": scalars["error_estimate"]})
        return assemble(scene, v, load, curves, scalars, notes, backend)

    def batch(self, scene, v: Mapping[str, Any], shape: tuple, backend: str
              ) -> dict[str, Any]:
        backend = scene.backend(backend)  # the scene's model, its own law included
        e = self.energies(scene, v, backend)
        results = SCHEMA.flat(ramp_values(scene, v, e, shape))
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


__all__ = ["RampLoad", "SCHEMA", "ramp_values"]
