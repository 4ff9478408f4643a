"""The state integration's evaluation count is the calls its right-hand side had.

LSODA (odeint) reports its evaluations cumulatively at each output time; summed over the
outputs, a run sampled at 200 points counted them about a hundred times over, and the
rounding floor of its error estimate (one rounding per evaluation) grew with the count:
sines sampled for their curves were reported not converged at rtol 1e-10.
"""
from __future__ import annotations

import numpy as np

import scalebeam_sym as sb
from scalebeam_sym.numerics import energy as en
from scalebeam_sym.numerics import memory as mem


def test_a_sampled_ramps_count_is_its_right_hand_sides_calls(monkeypatch):
    calls = []
    real = mem.StateTerms.__call__

    def counted(self, psi, psidot, state):
        calls.append(1)
        return real(self, psi, psidot, state)

    monkeypatch.setattr(mem.StateTerms, "__call__", counted)
    scene = sb.load_scene({"fluid": {"lambda_M": 0.1}})
    v = scene.resolve()
    samples = np.linspace(0.0, v["psi_end"], 200)
    e = en.ramp(scene.model_effects, v, v["psi_end"], rtol=1e-8, backend="numpy",
                samples=samples)
    counted_evals = e.stats["state_rhs_evals"]
    # the calls beyond the integrations' own: the path's scales (2), the samples' terms
    # (one vectorized call per segment with samples, at most 2) and the stored energy at
    # the start and at both runs' ends (3); the count summed over outputs was 28 000 more
    extra = len(calls) - counted_evals
    assert 0 <= extra <= 7, (len(calls), counted_evals)
    assert counted_evals > 100
