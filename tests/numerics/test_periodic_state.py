"""The state slaved to the mechanical start (numerics/periodic_state.py), on flow maps
whose periodic states and monodromies are known in closed form: an affine map
x_T = J x + b on x = (z, s), with the state's block D relaxing.

The checks: the reduced map's fixed point is the full map's; its monodromy is the Schur
complement A + B (I − D)⁻¹ C, and it has the multiplier 1 exactly where the full map
has (a fold); the secant settles a diagonal state in two cycles where plain cycles
would need a hundred; a state that does not relax is refused, never returned."""
from __future__ import annotations

import numpy as np
import pytest

from scalebeam_sym.numerics import periodic_state as ps
from scalebeam_sym.numerics.periodic import FlowFailed, jacobian, shoot

RNG = np.random.default_rng(7)
NZ, NS = 2, 5


def _blocks(d=(0.2, 0.5, 0.7, 0.9, 0.95), coupling: float = 0.0, fold: bool = False):
    """(J, b): A a lightly damped rotation, B and C coupling z and s, D diagonal with the
    relaxations ``d`` (plus ``coupling`` off its diagonal).  ``fold``: A chosen so that
    the full map has the multiplier 1."""
    A = 0.999 * np.array([[np.cos(0.3), np.sin(0.3)], [-np.sin(0.3), np.cos(0.3)]])
    B = 0.05 * RNG.standard_normal((NZ, NS))
    C = 0.5 * RNG.standard_normal((NS, NZ))
    D = np.diag(d) + coupling * RNG.standard_normal((NS, NS))
    if fold:
        # A such that A + B(I - D)^-1 C has the eigenvalues 1 and 0.6
        A = np.array([[1.0, 0.2], [0.0, 0.6]]) - B @ np.linalg.solve(np.eye(NS) - D, C)
    J = np.block([[A, B], [C, D]])
    b = RNG.standard_normal(NZ + NS)
    return J, b


def _affine(J, b):
    def full(x, r):
        return J @ x + b, {}
    return full


def test_the_reduced_fixed_point_is_the_full_map_s():
    J, b = _blocks(coupling=0.02)
    x_star = np.linalg.solve(np.eye(NZ + NS) - J, b)
    flow = ps.SlavedFlow(_affine(J, b), NZ, np.full(NS, 1e-13), np.zeros(NS))
    p = shoot(flow, np.zeros(NZ), 1.0, tol=1e-12, step=1e-4)
    assert p.converged
    assert np.max(np.abs(p.z - x_star[:NZ])) < 1e-9
    # and the state it slaves is the full fixed point's
    assert np.max(np.abs(flow.state - x_star[NZ:])) < 1e-9


def test_the_reduced_monodromy_is_the_schur_complement_and_folds_where_the_map_does():
    J, b = _blocks(fold=True)
    A, B, C, D = J[:NZ, :NZ], J[:NZ, NZ:], J[NZ:, :NZ], J[NZ:, NZ:]
    flow = ps.SlavedFlow(_affine(J, b), NZ, np.full(NS, 1e-14), np.zeros(NS))
    M, _ = jacobian(flow, np.zeros(NZ), 1.0, 1.0, 1e-3, with_r=False)
    schur = A + B @ np.linalg.solve(np.eye(NS) - D, C)
    assert np.max(np.abs(M - schur)) < 1e-9
    # the full map has the multiplier 1, and so has the reduced one
    assert np.min(np.abs(np.linalg.eigvals(J) - 1.0)) < 1e-9
    assert np.min(np.abs(np.linalg.eigvals(M) - 1.0)) < 1e-8


def test_the_secant_settles_a_slowly_relaxing_state_in_few_cycles():
    J, b = _blocks(d=(0.9, 0.95, 0.97, 0.98, 0.99))
    flow = ps.SlavedFlow(_affine(J, b), NZ, np.full(NS, 1e-12), np.zeros(NS))
    flow(np.zeros(NZ), 1.0)
    # each component's map is affine in its own start: its secant is exact after two
    # cycles, the third confirms (plain cycles: 0.99^k < 1e-12 needs 2750)
    assert flow.cycles <= 4
    # tamper: without the secant and the mixing (plain cycles) it does not settle
    plain = ps.SlavedFlow(_affine(J, b), NZ, np.full(NS, 1e-12), np.zeros(NS))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(ps, "SLOPE_SPAN", np.inf)
        mp.setattr(ps, "MEMORY", 0)
        with pytest.raises(FlowFailed, match="did not repeat"):
            plain(np.zeros(NZ), 1.0)


def test_nodes_coupled_through_the_beam_settle_by_the_mixing():
    # the nodes' states couple through the beam's motion, a few integrals over the span:
    # D = diag + a rank-2 coupling, which the per-node secant alone does not see
    J, b = _blocks(d=(0.3, 0.6, 0.8, 0.9, 0.95))
    u, w = RNG.standard_normal((NS, 2)), RNG.standard_normal((2, NS))
    J[NZ:, NZ:] += 0.05 * u @ w
    x_star = np.linalg.solve(np.eye(NZ + NS) - J, b)
    flow = ps.SlavedFlow(_affine(J, b), NZ, np.full(NS, 1e-12), np.zeros(NS))
    flow(x_star[:NZ], 1.0)
    assert np.max(np.abs(flow.state - x_star[NZ:])) < 1e-10
    assert flow.cycles <= 10


def test_a_state_without_a_repeating_value_is_refused():
    def full(x, r):  # every period adds the same: no state repeats
        return np.concatenate([x[:NZ], x[NZ:] + 1.0]), {}
    flow = ps.SlavedFlow(full, NZ, np.full(NS, 1e-10), np.zeros(NS))
    with pytest.raises(FlowFailed, match="did not repeat within"):
        flow(np.zeros(NZ), 1.0)


def test_a_state_that_is_not_finite_is_refused():
    def full(x, r):
        return np.concatenate([x[:NZ], np.full(NS, np.nan)]), {}
    flow = ps.SlavedFlow(full, NZ, np.full(NS, 1e-10), np.zeros(NS))
    with pytest.raises(FlowFailed, match="not finite"):
        flow(np.zeros(NZ), 1.0)


def test_the_next_call_starts_from_the_last_state():
    J, b = _blocks()
    flow = ps.SlavedFlow(_affine(J, b), NZ, np.full(NS, 1e-12), np.zeros(NS))
    flow(np.zeros(NZ), 1.0)
    first = flow.cycles
    _, extra = flow(np.zeros(NZ), 1.0)
    # the same start again: the kept state repeats at once
    assert extra["state_cycles"] == 1 and flow.cycles == first + 1
