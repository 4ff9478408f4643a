"""Bench section "fit": one least-squares fit with the exact Jacobian (generated gradient
kernels through the scene's input chain) against the same fit with scipy's '2-point'
finite-difference Jacobian: same data, same start, same tolerances, in one run.

The data are noise-free M̄ curves at two rates from the 50-digit reference, so each row's
error is the largest relative error of the estimates against the parameters that made
the data.
"""
from __future__ import annotations

import numpy as np

#: (case, scene, true values, start) of the timed fits
CASES = (
    ("m, Lambda (2 rates)", "ramp_carreau", {"m": 0.8, "Lambda": 0.03},
     {"m": 1.3, "Lambda": 0.1}),
    ("m, l, mu0 (2 rates)", "ramp_carreau", {"m": 0.8, "l": 0.03, "mu0": 2.0},
     {"m": 1.2, "l": 0.025, "mu0": 1.0}),
)
#: fit()'s ``derivatives`` of each Jacobian the rows name (scipy's words)
DERIVATIVES = {"exact": "exact", "2-point": "difference"}


def _data(scene, true, points: int) -> dict:
    from ..evaluators import reference as R
    from ..evaluators import registry

    name = registry.composition_function(scene.model_effects)
    v = scene.resolve(true)
    psi = np.tile(np.linspace(0.0, 0.95 * v["psi_lock"], points), 2)
    rate = np.repeat([0.5, 1.0], points)
    args = [psi if a == "psi" else rate if a == "psidot" else v[a]
            for a in R.arguments(name)]
    return {"psi": psi, "Mbar": R.reference_array(name, *args), "psidot": rate}


def run_fit(res) -> None:
    """Rows per case and Jacobian; ratio fit_time_2point_vs_exact[case]."""
    from ..analysis.fitting import fit
    from ..scene.scene import load_scene
    from .measure import Row, best_time, progress

    cfg = res.config
    points = 30 if cfg.quick else 100
    for case, scene_name, true, start in CASES:
        scene = load_scene(scene_name)
        progress(f"fit: {case}, {2 * points} points, 50-digit data")
        data = _data(scene, true, points)
        times = {}
        for jac in ("exact", "2-point"):
            t, r = best_time(lambda: fit(scene, data, list(true), start=start,
                                         derivatives=DERIVATIVES[jac]), cfg.repeats)
            err = max(abs(r.estimates[n] - x) / abs(x) for n, x in true.items())
            res.add(Row("fit", case, f"least_squares, {jac} Jacobian", f"{2 * points} points",
                        err if r.converged else float("inf"), t, 1,
                        note=f"{r.n_evals} residual and {r.n_jacobian_evals} Jacobian "
                             f"evaluations, backend {r.backend}"))
            times[jac] = t
        res.ratios[f"fit_time_2point_vs_exact[{case}]"] = times["2-point"] / times["exact"]
