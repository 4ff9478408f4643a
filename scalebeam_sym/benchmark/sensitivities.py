"""Exact sensitivities against the value alone and against central differences.

For each scene: the value (the load's energies, as ``run`` computes them), the full
sensitivity vector (``sensitivity.sensitivities``: values, every derivative, the chain to
the inputs) and central differences of the values in every input (2 evaluations per
input, step 1e-6 relative).  Errors: the largest relative difference of the central
differences from the exact vector (the exact one is checked against Richardson
differences and the 50-digit reference by the tests).
"""
from __future__ import annotations

import numpy as np

from ..evaluators.backends import backend_name
from ..scene.scene import load_scene
from ..analysis.sensitivity import sensitivities

SCENES = {"ramp, Carreau": "ramp_carreau", "sine, Newtonian": "sine"}


def _value(scene, over, backend):
    return scene.loading.energies(scene, scene.resolve(over), backend)


def run_sensitivities(res) -> None:
    from .measure import Row, best_time, progress

    backend = backend_name("auto")
    reps = res.config.repeats
    for case, name in SCENES.items():
        progress(f"sensitivities: {case}")
        scene = load_scene(name)
        t_val, _ = best_time(lambda: _value(scene, {}, backend), reps)
        t_sens, s = best_time(lambda: sensitivities(scene, backend), reps)
        n = len(s.inputs)

        def central():
            out = {}
            for p, row in s.inputs.items():
                h = 1e-6 * abs(row["value"]) if row["value"] else 1e-6
                lo = row["value"] - h if row["value"] else row["value"]
                up = _value(scene, {p: row["value"] + h}, backend)
                dn = _value(scene, {p: lo}, backend)
                out[p] = (up, dn, (row["value"] + h) - lo)
            return out
        t_fd, fd = best_time(central, max(1, reps // 2))
        q = next(iter(s.values))
        attr = {"RED": "RED", "RED_quarter": "RED_quarter"}[q]
        errs = []
        for p, (up, dn, width) in fd.items():
            d = float((np.asarray(getattr(up, attr)) - np.asarray(getattr(dn, attr))) / width)
            exact = s.sensitivities[p][q]
            scale = max(abs(exact), 1e-300)
            errs.append(abs(d - exact) / scale)
        res.add(Row("sensitivities", case, "value alone", f"rtol {scene.rtol:g}", 0.0, t_val, 1,
                    note=f"backend {backend}"))
        res.add(Row("sensitivities", case, "exact sensitivity vector",
                    f"{n} inputs, all quantities", 0.0, t_sens, 1,
                    note="values + every derivative + the chain to the inputs"))
        res.add(Row("sensitivities", case, "central differences", f"{n} inputs, step 1e-6",
                    float(np.median(errs)), t_fd, 1,
                    note=f"median relative difference of d{q}/dp from the exact vector; "
                         f"largest {max(errs):.1e}"))
        key = case.split(",")[0]
        res.ratios[f"sensitivities_cost_vs_value[{key}]"] = t_sens / t_val
        res.ratios[f"central_differences_cost_vs_value[{key}]"] = t_fd / t_val
        res.ratios[f"inputs[{key}]"] = n


__all__ = ["run_sensitivities"]
