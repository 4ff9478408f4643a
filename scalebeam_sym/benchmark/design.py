"""Inverse design with exact gradients against the same design with SLSQP's 2-point
finite differences (values only), on the default scene, in one run.

The error column is the stationarity residual at the design's end point: the largest
exact gradient of the scaled objective along a design variable not held at a bound
(|∂RED/∂x|·(upper − lower)/RED), evaluated with the exact sensitivities for both.
"""
from __future__ import annotations

#: (case name, design variables and bounds) on the default scene, maximizing RED
CASES = (
    ("theta0 (1 variable)", {"theta0_deg": (0.0, 55.0)}),
    ("eta, theta0, C_B, delta_L (4 variables)",
     {"eta": (2.0, 10.0), "theta0_deg": (0.0, 55.0), "C_B": (0.3, 0.9),
      "delta_L": (1e-4, 1e-3)}),
)
METHODS = (("exact", "SLSQP, exact gradients"),
           ("2-point", "SLSQP, 2-point finite differences"))
#: design()'s ``derivatives`` of each method (the rows keep the method's own word)
DERIVATIVES = {"exact": "exact", "2-point": "difference"}


def stationarity(res) -> float:
    """The largest scaled gradient along a variable not held at a bound."""
    red = res.values[res.quantity]
    free = [n for n in res.optimum if n not in res.active_bounds]
    return max((abs(res.gradient[n]) * (res.bounds[n][1] - res.bounds[n][0]) / abs(red)
                for n in free), default=0.0)


def run_design(res) -> None:
    from ..studies.design import design
    from .measure import Row, best_time, progress

    for case, vary in CASES:
        times = {}
        for gradient, method in METHODS:
            progress(f"design: maximize RED over {case}, {method}")
            t, out = best_time(lambda: design("default", maximize="RED", vary=vary,
                                              derivatives=DERIVATIVES[gradient]),
                               res.config.repeats)
            times[gradient] = t
            res.add(Row("design", case, method, f"{len(out.starts)} starts, ftol 1e-12",
                        stationarity(out), t, 1,
                        note=f"{out.n_evaluations} model evaluations, RED = "
                             f"{out.values['RED']:.10g}, converged {out.converged}"))
            res.facts[f"design_evaluations[{case}, {gradient}]"] = out.n_evaluations
        res.ratios[f"design_time_2point_vs_exact[{case}]"] = times["2-point"] / times["exact"]
