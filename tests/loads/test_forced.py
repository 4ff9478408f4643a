"""The forced response (``[load] kind = "forced"``): the linear oscillator's closed form,
the periodic state against a long time integration, the energy balance per cycle, a fold
passed with its unstable middle branch, the first point near the bare beam's resonance,
the early stops, the keys, the cost refusal and the figure."""
from __future__ import annotations

import numpy as np
import pytest

import scalebeam_sym as sb
from scalebeam_sym.errors import InputError, UserError
from scalebeam_sym.loads import forced
from scalebeam_sym.loads.forced import ForcedFlow, NEWTON_TOL_FACTOR, _initial_guess
from scalebeam_sym.loads.ringdown import MAX_RHS_EVALUATIONS, _engagement_curvature, _integrate
from scalebeam_sym.numerics import periodic
from scalebeam_sym.numerics.periodic import FlowFailed, continuation, shoot
from scalebeam_sym.numerics.vibration import ModalModel
from scalebeam_sym.scene.scene import load_scene

TAU_B = 0.02
KV = {"effects": ["bending", "kelvin_voigt"], "beam": {"tau_B": TAU_B},
      "load": {"kind": "forced", "force": 0.01, "omega_ratio_range": [0.9, 1.1],
               "curve_points": 4}}


@pytest.fixture(scope="module")
def kv():
    return sb.run(KV)


def test_bending_and_kelvin_voigt_is_the_linear_oscillator(kv):
    # a₁'' + C a₁' + K a₁ = K F cos(rτ): K = c₁ ∫₀¹ sin²(πξ) dξ = c₁/2 for M̄ = ψ, and the
    # substrate's M̄ = τ_B ψ̇ = τ_B Ω_n ψ' gives C = K τ_B Ω_n (c₁ the modal force factor)
    scene = load_scene(KV)
    v = scene.resolve()
    c1 = float(ModalModel(scene.infos, v, 1, None, "numpy").c[0])
    K, C = c1 / 2, c1 / 2 * v["tau_B"] * v["omega_n"]
    assert v["tau_B"] == TAU_B
    c = kv.curves
    r = c["omega_ratio"]
    H = K / np.sqrt((K - r**2) ** 2 + (C * r) ** 2)
    # the shooting's fixed point is the integrator's, to about rtol = 1e-10 per period;
    # 1e-8 is the bound, and two decades above what it measures (2e-10)
    assert np.max(np.abs(c["amplitude"] / (0.01 * H) - 1)) < 1e-8
    assert np.max(np.abs(c["phase"] - np.arctan2(C * r, K - r**2))) < 1e-8
    # zeta_eq = W/(4 pi U_max) = (C/2K) r for a viscous oscillator
    assert np.max(np.abs(c["zeta_eq"] / (C / (2 * K) * r) - 1)) < 1e-8
    assert r[0] == 0.9 and r[-1] == 1.1 and np.all(np.diff(r) > 0)
    assert c["stable"].all() and kv.scalars["folds"] == 0 and kv.scalars["converged"]
    # a linear orbit: no mean, no higher harmonics (to the integration's accuracy)
    assert np.max(np.abs(c["harmonic_2"]) + np.abs(c["mean"])) < 1e-9 * c["amplitude"].min()


def test_energy_dissipated_per_cycle_is_the_forcing_work(kv):
    # W_input − W_cycle is the change of the beam's energy over the cycle: the periodic
    # state's residual (relative, of the state) moves a quadratic energy by about twice
    # that, plus the integrals' own rtol
    c = kv.curves
    bound = (4 * c["residual"] + 100 * kv.meta["rtol"]) * c["U_max"]
    assert np.all(np.abs(c["W_cycle"] - c["W_input"]) <= bound)
    assert np.max(c["energy_error"]) < 1e-7


# ---------------------------------------------------------------- scales and a film

def _flow(raw):
    scene = load_scene(raw)
    v = scene.resolve()
    model = ModalModel(scene.infos, v, 1, _engagement_curvature(scene, v),
                       scene.backend("auto"))
    model.choose_panels(0.15, 0.1 * scene.rtol)
    return ForcedFlow(model, v["force"], scene.rtol), scene.rtol


#: scales, film and a light substrate damping: the curve folds at 1.4216 and 1.4028, and
#: the multipliers of its stable states stay below 0.994, so a transient decays within
#: a few thousand periods
FOLDING = {"effects": ["bending", "scales", "fluid", "kelvin_voigt"], "beam": {"tau_B": 0.002},
           "rtol": 1e-9, "load": {"kind": "forced", "force": 0.01,
                                  "omega_ratio_range": [1.2, 1.6]}}


@pytest.fixture(scope="module")
def folding_curve():
    flow, rtol = _flow(FOLDING)
    curve = continuation(flow, [_initial_guess(flow, 1.2), np.zeros(2)], 1.2, 1.6,
                         points=40, tol=NEWTON_TOL_FACTOR * rtol, step=rtol ** (1 / 3))
    r = np.array([q.r for q in curve.points])
    d = np.sign(np.diff(r))
    turns = np.flatnonzero(d[1:] != d[:-1]) + 1
    assert len(turns) == 2 and not curve.stopped
    return flow, rtol, curve.points, r, turns


def _pick(points, r, idx, at):
    i = idx[int(np.argmin(np.abs(r[idx] - at)))]
    return points[i]


@pytest.mark.parametrize("where", ["below", "upper branch, between the folds",
                                   "lower branch, between the folds", "above", "far above"])
def test_the_periodic_state_is_where_a_long_integration_settles(folding_curve, where):
    flow, rtol, points, r, turns = folding_curve
    n = len(points)
    upper, lower = np.arange(0, turns[0]), np.arange(turns[1] + 1, n)
    mid = 0.5 * (r[turns[0]] + r[turns[1]])
    p = {"below": lambda: _pick(points, r, upper, 1.3),
         "upper branch, between the folds": lambda: _pick(points, r, upper, mid),
         "lower branch, between the folds": lambda: _pick(points, r, lower, mid),
         "above": lambda: _pick(points, r, lower, 1.45),
         "far above": lambda: _pick(points, r, lower, 1.58)}[where]()
    assert p.converged
    mu = float(np.max(np.abs(p.multipliers)))
    assert mu < 1  # a stable state: the one a long integration settles on
    # start 1 % off the periodic state and integrate in one run until the transient has
    # decayed by the largest multiplier per period to 1e-8 of the state (1e-6 of 1e-2)
    periods = int(np.ceil(np.log(1e-6) / np.log(mu))) + 10
    m = flow.m
    T = 2 * np.pi / p.r
    y0 = np.concatenate([p.z * 1.01, np.zeros(3 + 2 * 3)])
    atol = np.full(y0.size, rtol * 1e-3)
    forcing = {"force": flow.f, "ratio": p.r, "harmonics": 3,
               "k1": 2 * float(flow.model.kappa[0])}
    sol = _integrate(flow.model, y0, periods * T, np.array([periods * T]), rtol, atol,
                     rhs=flow.rhs(p.r), forcing=forcing)
    end = sol.y[:2 * m, -1]
    assert np.max(np.abs(end - p.z)) / np.max(np.abs(p.z)) < 1e-6, (where, p.r, periods)
    # the cycle's energy balance with the scales and the film
    e = p.extra
    assert abs(e["W_cycle"] - e["W_input"]) <= (4 * p.residual + 100 * rtol) * e["U_max"]
    assert e["psi_max"] > 0 > e["psi_min"] and e["harmonic_2"] > 0


def test_between_the_folds_two_stable_states_coexist(folding_curve):
    flow, rtol, points, r, turns = folding_curve
    n = len(points)
    mid = 0.5 * (r[turns[0]] + r[turns[1]])
    a = _pick(points, r, np.arange(0, turns[0]), mid).extra["amplitude"]
    b = _pick(points, r, np.arange(turns[1] + 1, n), mid).extra["amplitude"]
    assert a > 2 * b  # the upper and the lower branch at one Omega


@pytest.fixture(scope="module")
def folded():
    # the scales stiffen the engaged side more as the swing grows (hardening): at
    # F = 0.002 the curve of the default scene leans right and folds twice
    return sb.run({"rtol": 1e-8, "load": {"kind": "forced", "force": 0.002,
                                           "omega_ratio_range": [1.3, 1.45],
                                           "curve_points": 6}})


def test_a_fold_is_passed_and_the_branch_between_folds_is_unstable(folded):
    res = folded
    c = res.curves
    r, stable = c["omega_ratio"], c["stable"]
    assert res.scalars["converged"] and res.scalars["folds"] == 2
    d = np.sign(np.diff(r))
    turns = np.flatnonzero(d[1:] != d[:-1]) + 1  # the points where Omega turns
    assert len(turns) == 2 and d[0] > 0 and d[turns[0]] < 0  # Omega goes back
    inner = np.arange(turns[0] + 1, turns[1])
    assert inner.size and not stable[inner].any()
    assert (c["multiplier"][inner] > 1).all()
    outer = np.r_[0:turns[0], turns[1] + 1:len(r)]
    assert stable[outer].all()
    # three coexisting states between the folds: one curve, one Omega, three amplitudes
    mid = r[inner[0]]
    crossings = np.flatnonzero(np.diff(np.sign(r - mid)) != 0)
    assert len(crossings) >= 2


def test_slow_sweeps_up_and_down_jump_at_the_two_folds(folded):
    c = folded.curves
    r = c["omega_ratio"]
    d = np.sign(np.diff(r))
    turns = np.flatnonzero(d[1:] != d[:-1]) + 1
    # up: along the upper branch to the fold where it ends (the larger Omega), then down;
    # down: along the lower branch to the other fold, then up (hysteresis)
    (up,), (down,) = folded.scalars["jumps_up"], folded.scalars["jumps_down"]
    assert up == r[turns[0]] and down == r[turns[1]] and down < up
    su, sd = folded.tables["sweep_up"], folded.tables["sweep_down"]
    assert np.all(np.diff(su["omega_ratio"]) >= 0) and np.all(np.diff(sd["omega_ratio"]) <= 0)
    i = int(np.flatnonzero(np.diff(su["omega_ratio"]) == 0)[0])
    assert su["amplitude"][i + 1] < su["amplitude"][i]  # the up-sweep jumps down
    j = int(np.flatnonzero(np.diff(sd["omega_ratio"]) == 0)[0])
    assert sd["amplitude"][j + 1] > sd["amplitude"][j]  # the down-sweep jumps up
    # neither path visits the branch between the folds (the unstable one; its ends are
    # the folds, which the outer branches share)
    inner = c["amplitude"][turns[0] + 1:turns[1]]
    for path in (su, sd):
        assert not np.isin(path["amplitude"], inner).any()


def test_the_forced_peak_lies_on_the_free_backbone(folded):
    # at small damping the peak of the response curve sits on the backbone of the free
    # vibration (the frequency of each amplitude); the free backbone resolves it to the
    # change of its frequency over one cycle, whose amplitude decays by 2 pi zeta in it
    c, bb = folded.curves, folded.tables["backbone"]
    j = int(np.argmax(c["psi_max"]))
    zeta = c["zeta_eq"][j]
    assert 0 < zeta < 0.01  # lightly damped: the comparison's premise
    order = np.argsort(bb["psi_max"])
    a, w = bb["psi_max"][order], bb["omega_ratio"][order]
    assert a[0] < c["psi_max"][j] < a[-1]  # the backbone spans the peak
    on = np.interp(c["psi_max"][j], a, w)
    k = int(np.searchsorted(a, c["psi_max"][j]))
    resolution = abs(w[k] - w[k - 1]) / on  # one cycle's change of frequency
    assert resolution < 2 * np.pi * zeta  # (its scale: a hardening of order one)
    assert abs(c["omega_ratio"][j] - on) / on < resolution
    # and it is the backbone that says so: the linear natural frequency is far off
    assert abs(c["omega_ratio"][j] - 1.0) > 100 * resolution
    fig = sb.figure(folded)
    assert any("backbone" in ln.get_label() for ln in fig.axes[0].get_lines())


# ---------------------------------------------------------------- keys, cost, figure
@pytest.mark.parametrize("rng", [[1.5, 1.0], [0.5], ["a", 1.0], [0.0, 1.0], [1.0, 200.0]])
def test_a_bad_range_is_a_one_line_error(rng):
    with pytest.raises(UserError, match="load.omega_ratio_range"):
        load_scene({"load": {"kind": "forced", "force": 0.001, "omega_ratio_range": rng}})


def test_the_force_and_the_range_are_required():
    with pytest.raises(UserError, match="load.force"):
        load_scene({"load": {"kind": "forced", "omega_ratio_range": [0.9, 1.1]}})
    with pytest.raises(UserError, match="load.omega_ratio_range"):
        load_scene({"load": {"kind": "forced", "force": 0.001}})


def test_a_curve_too_costly_is_refused_before_any_work():
    with pytest.raises(InputError, match="evaluations of its right-hand side"):
        sb.run({"load": {"kind": "forced", "force": 0.001, "curve_points": 2000,
                         "modes": 5, "omega_ratio_range": [0.01, 0.02]}})


def test_a_sweep_over_the_force_is_one_curve_per_point(kv):
    # each point of the sweep is the run of its scene: the same curve, summarized
    forces = [0.005, 0.01]
    sw = sb.sweep(KV, vary={"force": forces}, workers=1)
    res = sw.results
    assert set(res) >= {"peak_amplitude", "peak_omega_ratio", "folds", "omega_n",
                        "converged"}
    i = forces.index(0.01)
    for n in ("peak_amplitude", "peak_omega_ratio", "folds"):
        assert res[n][i] == kv.scalars[n], n
    assert bool(res["converged"][i]) is kv.scalars["converged"]
    # linear: the response grows with the force, and no fold appears
    assert res["peak_amplitude"][0] < res["peak_amplitude"][1]
    assert list(res["folds"]) == [0, 0]


def test_the_figure_draws_the_response_curve(kv, tmp_path):
    fig = sb.figure(kv)
    assert len(fig.axes) == 2
    assert "amplitude" in fig.axes[0].get_ylabel()
    written = sb.save(kv, tmp_path)
    assert {p.suffix for p in written} == {".json", ".csv", ".png"}


# ---------------------------------------------------------------- the first point, stops
#: the default scene driven at the bare beam's resonance: the scales stiffen it (its small
#: swings resonate near 1.364 Omega_n), and the bare beam's undamped response, the former
#: first guess, was 1000 F there, past psi_lock, from where one period spent the budget
NEAR = {"load": {"kind": "forced", "force": 0.001, "omega_ratio_range": [1.0, 1.3],
                 "curve_points": 3}}


def test_the_first_guess_at_the_bare_resonance_is_near_the_periodic_state():
    flow, rtol = _flow(NEAR)
    guess = _initial_guess(flow, 1.0)
    p = shoot(flow, guess, 1.0, NEWTON_TOL_FACTOR * rtol, rtol ** (1 / 3))
    assert p.converged and p.iterations < periodic.NEWTON_ITERATIONS
    # the scene's own small-swing response: 36 % off the periodic state here (the bilinear
    # swing's mean and harmonics are not in it), where the bare beam's was 1000 times it
    assert np.max(np.abs(guess - p.z)) / np.max(np.abs(p.z)) < 0.5


def test_a_period_past_the_lock_is_refused_before_any_evaluation():
    flow, _ = _flow(NEAR)
    lock = flow.model.values["psi_lock"]
    for z in (np.array([1.01 * lock, 0.0]), np.array([np.nan, 0.0])):
        before = flow.model.n_rhs
        with pytest.raises(FlowFailed):
            flow(z, 1.0)
        assert flow.model.n_rhs == before


@pytest.fixture(scope="module")
def near():
    # the run, and the flow and points its continuation computed (to integrate them anew)
    seen = {}

    def recorded(flow, *args, **kwargs):
        curve = continuation(flow, *args, **kwargs)
        seen.update(flow=flow, curve=curve)
        return curve
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(forced, "continuation", recorded)
        res = sb.run(NEAR)
    return res, seen["flow"], seen["curve"]


@pytest.mark.slow
def test_the_curve_from_the_bare_resonance_converges_on_periodic_states(near):
    from scipy.integrate import solve_ivp

    res, flow, curve = near
    c = res.curves
    assert res.scalars["converged"] and c["point_converged"].all()
    assert c["omega_ratio"][0] == 1.0 and c["omega_ratio"][-1] == 1.3
    assert all(np.all(np.isfinite(x)) for x in c.values())
    # below the small swings' resonance (1.364) the amplitude grows towards it
    assert np.all(np.diff(c["amplitude"]) > 0) and c["stable"].all()
    assert [p.r for p in curve.points] == list(c["omega_ratio"])
    # each point is a periodic state of a plain DOP853 integration, 100 times tighter and
    # without the flow's restarts at the engagement: the flow's fixed point is its own
    # integrator's, whose map over a period errs by about rtol (relative), and 100 rtol
    # allows for its accumulation over the period's ~1400 evaluations (measured: at most
    # 3.3e-10 at rtol 1e-10); a state 1 % off is 1e-2 off
    rtol = res.meta["rtol"]
    m = flow.m
    for p in curve.points:
        T = 2 * np.pi / p.r
        Z = np.max(np.abs(p.z))
        y0 = np.concatenate([p.z, np.zeros(3 + 2 * forced.HARMONICS)])
        sol = solve_ivp(flow.rhs(p.r), (0.0, T), y0, method="DOP853", rtol=rtol / 100,
                        atol=rtol / 100 * Z)
        assert sol.success
        assert np.max(np.abs(sol.y[:2 * m, -1] - p.z)) / Z <= p.residual + 100 * rtol


def test_a_first_point_that_does_not_converge_stops_at_once_with_a_note(monkeypatch):
    # one Newton iteration is too few from any start (the kink at the engagement takes 6):
    # both starts fail, and the run ends there
    monkeypatch.setattr(periodic, "NEWTON_ITERATIONS", 1)
    res = sb.run(NEAR)
    s = res.scalars
    assert not s["converged"] and not res.curves["point_converged"].any()
    note = " ".join(res.notes)
    assert "stops early" in note and "Omega/Omega_n = 1 did not converge" in note
    assert "start 2" in note
    # each start: its flow, the differences (2 per component of the state (a, a')), one
    # corrected flow, and the last state's differences in the state and in r
    n = 2 * len(s["modes"])
    assert s["flows"] == periodic.FIRST_TRIES * (1 + 2 * n + 1 + 2 * n + 2)
    assert s["rhs_evaluations"] < 1e-2 * MAX_RHS_EVALUATIONS
    assert "backbone" not in res.tables  # no converged point to release it from


class _Toy:
    """A flow map with the fixed point z*(r) = (1/r, r), contracting by ½ towards it, that
    fails (raises FlowFailed) farther than ``reach`` from r = 1, or gives NaN."""

    def __init__(self, reach=np.inf, nan=False):
        self.reach, self.nan, self.calls, self.failed = reach, nan, 0, 0

    def __call__(self, z, r):
        self.calls += 1
        if abs(r - 1.0) > self.reach:
            self.failed += 1
            raise FlowFailed(f"no flow at r = {r:.6g}")
        star = np.array([1.0 / r, r])
        zT = star + 0.5 * (z - star)
        return (np.full(2, np.nan) if self.nan else zT), {}


def test_a_step_that_keeps_failing_is_halved_a_bounded_number_of_times(monkeypatch):
    monkeypatch.setattr(periodic, "MAX_HALVINGS", 3)
    flow = _Toy(reach=1e-3)  # the first point and its differences only
    curve = continuation(flow, np.array([0.9, 1.1]), 1.0, 2.0, points=4, tol=1e-10,
                         step=1e-4)
    assert len(curve.points) == 1 and curve.points[0].converged
    assert "could not take a step beyond Omega/Omega_n = 1" in curve.stopped
    assert "after 3 halvings" in curve.stopped and "no flow at r" in curve.stopped
    # a try and three halvings, each ended by the first flow of its Jacobian
    assert flow.failed == 4
    # and without the failures the toy's curve reaches the end of the range
    whole = continuation(_Toy(), np.array([0.9, 1.1]), 1.0, 2.0, points=4, tol=1e-10,
                         step=1e-4)
    assert not whole.stopped and whole.points[-1].r == 2.0
    assert all(p.converged for p in whole.points)


def test_a_nan_flow_is_never_a_converged_point():
    curve = continuation(_Toy(nan=True), [np.array([0.9, 1.1]), np.zeros(2)], 1.0, 2.0,
                         points=4, tol=1e-10, step=1e-4)
    assert curve.stopped and "did not converge" in curve.stopped
    assert not any(p.converged for p in curve.points)
