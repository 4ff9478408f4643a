"""The forced response with a film that has state (loads/forced.py with
numerics/periodic_state.py): the state at the span's nodes slaved to each mechanical
start, the periodic orbit shot in (a, a').

The checks: the shot orbit is where a long integration of the whole vector (a, a', the
state at every node) settles, the state included; the cycle's energy balance closes
with the film's stored energy back where it started, and does not where the state is
not solved (tamper); the Maxwell film dissipates less per cycle than the viscous one at
De ~ 0.7 (its loss modulus Gλω/(1 + λ²ω²) = μω/(1 + De²)); a curve runs to a Result;
an engagement moving along the span is refused with its key."""
from __future__ import annotations

import numpy as np
import pytest

import scalebeam_sym as sb
from scalebeam_sym.errors import InputError
from scalebeam_sym.loads import forced
from scalebeam_sym.loads.forced import ForcedFlow, NEWTON_TOL_FACTOR, _initial_guess
from scalebeam_sym.loads.ringdown import _engagement_curvature, _integrate
from scalebeam_sym.numerics.periodic import shoot
from scalebeam_sym.numerics.periodic_state import SlavedFlow
from scalebeam_sym.numerics.vibration import ModalModel
from scalebeam_sym.numerics.vibration_state import StateModalModel
from scalebeam_sym.scene.scene import load_scene

RTOL = 1e-6
R = 1.3
#: scales, a film with memory (λ_M Ω_n = 0.66) and a substrate damping that makes the
#: orbit attract fast (largest multiplier about 0.5 a period), so that a long integration
#: settles in tens of periods
DAMPED = {"effects": ["bending", "scales", "fluid", "kelvin_voigt"], "beam": {"tau_B": 0.1},
          "fluid": {"model": "newtonian", "lambda_M": 0.3}, "rtol": RTOL,
          "load": {"kind": "forced", "force": 0.01, "omega_ratio_range": [R, R + 0.05],
                   "curve_points": 3}}


def _flows(raw):
    scene = load_scene(raw)
    v = scene.resolve()
    base = ModalModel(scene.infos, v, 1, _engagement_curvature(scene, v), "numpy")
    base.choose_panels(0.15, 0.1 * scene.rtol)
    model = StateModalModel(scene.infos, v, 1, base.psi_e, "numpy", base.panels)
    flow = ForcedFlow(model, v["force"], scene.rtol)
    return flow, forced._slaved(flow, model, v["force"], scene.rtol)


@pytest.fixture(scope="module")
def orbit():
    flow, slaved = _flows(DAMPED)
    p = shoot(slaved, _initial_guess(flow, R), R, NEWTON_TOL_FACTOR * RTOL, RTOL ** (1 / 3))
    assert p.converged
    slaved(p.z, R)  # the orbit's own state (the shooting's last call was a difference)
    return flow, slaved, p, slaved.state.copy()


@pytest.mark.slow
def test_the_shot_orbit_is_where_a_long_integration_settles(orbit):
    # the orbit of the flow at rtol 1e-8 (from the fixture's at 1e-6, which the
    # integration's own error, about 10 rtol a period, leaves 1e-5 off the true one)
    _, slaved6, p6, state6 = orbit
    rtol = 1e-8
    flow, slaved = _flows({**DAMPED, "rtol": rtol})
    slaved._guess = state6.copy()
    p = shoot(slaved, p6.z, R, NEWTON_TOL_FACTOR * rtol, rtol ** (1 / 3))
    assert p.converged
    slaved(p.z, R)
    mu = float(np.max(np.abs(p.multipliers)))
    assert mu < 0.8
    # from rest (the state at rest too), integrate at rtol/10 until the transient has
    # decayed by the largest multiplier to 1e-8 of the orbit
    periods = int(np.ceil(np.log(1e-8) / np.log(mu))) + 5
    model, m = flow.model, flow.m
    y0 = np.zeros(flow.n0 + 2 + 2 * forced.HARMONICS)
    y0[2 * m + 1:flow.n0] = model.initial_state(0.0)[2 * m + 1:]
    T = 2 * np.pi / R
    atol = np.concatenate([flow._atol[:flow.n0], np.full(y0.size - flow.n0, np.inf)]) * 0.1
    sol = _integrate(model, y0, periods * T, np.array([periods * T]), 0.1 * rtol, atol,
                     rhs=flow.rhs(R), compiled=False)
    end = sol.y[:, -1]
    # the orbit's own error: its residual over 1 - mu, and the flow's ~10 rtol a period
    assert np.max(np.abs(end[:2 * m] - p.z)) / np.max(np.abs(p.z)) < 1e-6, periods
    # the film's state too, at every node: the slaved state is the orbit's
    st = end[2 * m + 1:flow.n0]
    assert np.max(np.abs(st - slaved.state)) / np.max(np.abs(slaved.state)) < 1e-6


@pytest.mark.slow  # the orbit's fixture shoots with state: 50 s
def test_the_cycle_s_energy_balance_closes_with_the_film_s_state(orbit):
    flow, _, p, state = orbit
    e = p.extra
    assert e["W_cycle"] > 0
    bound = (4 * p.residual + 100 * RTOL) * e["U_max"]
    assert abs(e["W_cycle"] - e["W_input"]) <= bound
    # tamper: the state not solved but set to its scale at the forcing's swing at every
    # node (a film stressed at the start as a swing of F stresses it) — it ends the
    # period with stored energy it did not start with, and the same balance misses
    scale = flow.model.state_scales(DAMPED["load"]["force"])
    wrong = np.repeat(scale, flow.model.nodes_count)
    _, bad = flow(np.concatenate([p.z, wrong]), R)
    assert abs(bad["W_cycle"] - bad["W_input"]) > bound


@pytest.mark.slow  # the orbit's fixture shoots with state: 50 s
def test_memory_dissipates_less_per_cycle_than_the_viscous_film(orbit):
    _, _, p, _ = orbit
    viscous = {**DAMPED, "fluid": {"model": "newtonian"}}
    r = sb.run({**viscous, "load": {**DAMPED["load"], "omega_ratio_range": [R, R + 0.01]}})
    z_visc = float(r.curves["zeta_eq"][0])
    # both include the same substrate's share; the film's falls by 1/(1 + De^2) ~ 0.7
    assert p.extra["W_cycle"] / (4 * np.pi * p.extra["U_max"]) < z_visc


@pytest.mark.slow
def test_a_curve_with_memory_runs_to_a_result():
    r = sb.run(DAMPED)
    assert r.scalars["converged"]
    assert r.scalars["state_cycles"] >= r.scalars["flows"] - 1
    assert any("slaved" in n or "solved at every mechanical start" in n for n in r.notes)
    c = r.curves
    assert c["omega_ratio"][0] == R and c["omega_ratio"][-1] == R + 0.05
    assert np.all(np.isfinite(c["amplitude"])) and np.all(c["W_cycle"] > 0)


def test_an_engagement_moving_along_the_span_is_refused_with_its_key():
    raw = {**DAMPED, "scales": {"theta0_deg": 10.0}}
    with pytest.raises(InputError) as exc:
        sb.run(raw)
    assert exc.value.key == "scales.theta0_deg"


def test_the_slaved_flow_is_the_one_a_state_run_takes(monkeypatch):
    seen = []
    real = forced.continuation

    def spy(flow, *a, **kw):
        seen.append(flow)
        raise forced._Stopped("spied")
    monkeypatch.setattr(forced, "continuation", spy)
    sb.run(DAMPED)
    monkeypatch.setattr(forced, "continuation", real)
    assert isinstance(seen[0], SlavedFlow)
