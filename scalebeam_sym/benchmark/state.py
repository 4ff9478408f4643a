"""Bench section "state": what a film with state costs a point of a ramp and of a sine,
against the same film without it, in one run.

Each case is one `run` of the built-in Newtonian scene: without state (the panel
quadrature), with memory (λ_M), with structure (t_b) and with both (the state's rates
integrated along the path, and for a sine to its periodic cycle).  A row's error is
that of its energy (W_D on the ramp, the cycle's dissipation on the sine) against the
same run at a tolerance a thousand times smaller.
"""
from __future__ import annotations

#: the loads, each with the energy its rows compare
LOADS = (("ramp", {"kind": "ramp"}, "W_D"),
         ("sine", {"kind": "sine", "omega_ratio": 1.0}, "W_cycle"))
#: the film's state in each case (None: the film without state)
STATES = (
    ("no state", None),
    ("memory (lambda_M = 0.1 s)", {"lambda_M": 0.1}),
    ("structure (t_b = 0.5 s)", {"structure": "moore", "t_b": 0.5, "k_b": 0.01}),
    ("memory and structure", {"lambda_M": 0.1, "structure": "moore", "t_b": 0.5,
                              "k_b": 0.01}),
)
RTOL, TIGHT = 1e-8, 1e-11


def _scene(load: dict, state: dict | None, rtol: float):
    from ..scene.scene import load_scene

    return load_scene({"fluid": dict(state or {}), "load": dict(load), "rtol": rtol})


def run_state(res) -> None:
    """Rows per load and state; ratios state_cost_vs_viscous[load, state]."""
    from ..analysis.run import run
    from .measure import Row, best_time, progress

    cfg = res.config
    # a quick run: the memory alone beside the film without state
    states = STATES[:2] if cfg.quick else STATES
    for load_name, load, energy in LOADS:
        base = None
        for case, state in states:
            progress(f"state: a {load_name} point, {case}")
            scene = _scene(load, state, RTOL)
            t, r = best_time(lambda: run(scene), cfg.repeats)
            ref = run(_scene(load, state, TIGHT))
            err = abs(r[energy] - ref[energy]) / abs(ref[energy])
            res.add(Row("state", f"{load_name} point", case, f"rtol {RTOL:g}",
                        err if r["converged"] else float("inf"), t, 1,
                        note=f"{energy} against rtol {TIGHT:g}; its estimate "
                             f"{r['error_estimate']:.1e}, backend {r.meta['backend']}"))
            if state is None:
                base = t
            else:
                res.ratios[f"state_cost_vs_viscous[{load_name}, {case}]"] = t / base


__all__ = ["LOADS", "STATES", "run_state"]
