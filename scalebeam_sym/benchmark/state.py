"""Bench section "state": what a film with state costs a point of a ramp, a sine and a
ring-down, against the same film without it, in one run.

Each case is one `run` of the built-in Newtonian scene: without state (the panel
quadrature), with memory (λ_M), with structure (t_b) and with both (the state's rates
integrated along the path, and for a sine to its periodic cycle); a full run adds two
periods of a ring-down (the state at every node of the span).  A row's error is that of
its quantity (W_D on the ramp, the cycle's dissipation on the sine, the last peak of the
ring-down) against the same run at a tolerance a thousand times smaller.
"""
from __future__ import annotations

#: the loads, each with the quantity its rows compare, its tolerance and the tight one
#: (a thousand times smaller), and whether a quick run has it
LOADS = (("ramp", {"kind": "ramp"}, lambda r: r["W_D"], 1e-8, 1e-11, True),
         ("sine", {"kind": "sine", "omega_ratio": 1.0}, lambda r: r["W_cycle"], 1e-8,
          1e-11, True),
         # two periods of the free scene's ring-down: the last peak of mid-span ψ
         ("ring-down", {"kind": "free", "amplitude": 0.15, "periods": 2},
          lambda r: r["peaks"]["psi_mid"][-1], 1e-6, 1e-9, False))
#: the film's state in each case (None: the film without state)
STATES = (
    ("no state", None),
    ("memory (lambda_M = 0.1 s)", {"lambda_M": 0.1}),
    ("structure (t_b = 0.5 s)", {"structure": "moore", "t_b": 0.5, "k_b": 0.01}),
    ("memory and structure", {"lambda_M": 0.1, "structure": "moore", "t_b": 0.5,
                              "k_b": 0.01}),
)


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
    for load_name, load, quantity, rtol, tight, quick in LOADS:
        if cfg.quick and not quick:
            continue
        base = None
        for case, state in states:
            progress(f"state: a {load_name} point, {case}")
            scene = _scene(load, state, rtol)
            t, r = best_time(lambda: run(scene), cfg.repeats)
            ref = quantity(run(_scene(load, state, tight)))
            err = abs(quantity(r) - ref) / abs(ref)
            res.add(Row("state", f"{load_name} point", case, f"rtol {rtol:g}",
                        err if r["converged"] else float("inf"), t, 1,
                        note=f"against rtol {tight:g}; its estimate "
                             f"{r['error_estimate']:.1e}, backend {r.meta['backend']}"))
            if state is None:
                base = t
            else:
                res.ratios[f"state_cost_vs_viscous[{load_name}, {case}]"] = t / base


__all__ = ["LOADS", "STATES", "run_state"]
