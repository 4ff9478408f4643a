"""The plug of a path with an ideal yield stress (a Bingham film, τ = τ_y sign(γ̇) + μ_p γ̇):
its ends against an independent construction of the film's moment at rest, from the
Newtonian film's generated M̄ (the same lever arm, a drag a_c μ0 v/h where the Bingham
film's is a_c τ_y sign(v) at rest, so M̄_rest = M̄_Newtonian·τ_y/(μ0 γ̇)) and the kinematics'
r̄′, on a ramp, a sine and a free vibration; no plug for a regularized or a viscous film."""
import numpy as np
import pytest

from scalebeam_sym.analysis.run import run
from scalebeam_sym.evaluators.backends import get_backend
from scalebeam_sym.evaluators.registry import call
from scalebeam_sym.scene.scene import load_scene

pytestmark = pytest.mark.slow  # a law derived and compiled once for the module

FILM = {"alpha_L": 0.01, "delta_L": 2e-4}
BINGHAM = "mu_p + tau_y/gamma_dot"
SCALES = {"theta0_deg": 10.0}


def _bingham(tau_y, **load):
    return {"fluid": {"model": "custom", "viscosity": BINGHAM, "mu_p": 0.125,
                      "tau_y": tau_y, **FILM},
            "effects": ["bending", "scales", "fluid"], "scales": SCALES,
            **({"load": load} if load else {})}


def _rest_and_stored(tau_y):
    """M̄ the film carries at rest and M̄ of the springs, as functions of ψ, built from
    the Newtonian film and the springs' generated terms (not from the plug's code)."""
    newt = load_scene({"fluid": {"model": "newtonian", "mu0": 1.0, **FILM},
                       "effects": ["bending", "scales", "fluid"], "scales": SCALES})
    v = newt.resolve()
    be = get_backend("numpy")
    h = v["delta_L"] * v["d"]

    def rest(psi):
        rate = v["l"] * abs(float(call(be, "drbar_dpsi", v, psi=psi))) / h  # at ψ̇ = 1
        return float(call(be, "Mbar_fluid_newtonian", v, psi=psi, psidot=1.0)) * tau_y / (
            v["mu0"] * rate)

    def stored(psi):
        return sum(float(call(be, f"Mbar_{e}", v, psi=psi)) for e in ("bending", "scales"))
    return rest, stored, v


@pytest.mark.parametrize("tau_y", [5e4, 1e5])
def test_the_plug_runs_from_engagement_to_where_the_springs_outgrow_the_yield_moment(
        law_cache, tau_y):
    import scalebeam_sym as sb

    r = run(_bingham(tau_y))
    rest, stored, v = _rest_and_stored(tau_y)
    [[a, b]] = r.scalars["plug"]
    psi_e = float(sb.psi_engage({"eta": v["eta"]}, v["theta0"]))
    assert a == pytest.approx(psi_e, abs=1e-10)
    assert 0.0 < a < b < v["psi_end"]
    # at b the yield moment balances the springs, held below and slipping above
    assert rest(b) == pytest.approx(stored(b), rel=1e-9)
    assert rest(b - 1e-6) > stored(b - 1e-6) and rest(b + 1e-6) < stored(b + 1e-6)
    assert any("plug" in n and f"{b:.6g}" in n for n in r.notes)
    # the sine over [−A, A] finds the same stretch (nothing holds on the side that opens)
    sine = run(_bingham(tau_y, kind="sine", omega_ratio=0.5, amplitude=v["psi_end"]))
    [[sa, sb_]] = sine.scalars["plug"]
    assert sa == pytest.approx(a, abs=1e-10) and sb_ == pytest.approx(b, abs=1e-10)



def test_a_free_vibration_reports_the_plug_its_span_reaches(law_cache):
    # from mid-span ψ = A at rest, over the curvatures its span reaches: the ramp's stretch
    tau_y = 5e4
    [[a, b]] = run(_bingham(tau_y)).scalars["plug"]
    _, _, v = _rest_and_stored(tau_y)
    free = run(_bingham(tau_y, kind="free", amplitude=v["psi_end"], periods=2))
    [[fa, fb]] = free.scalars["plug"]
    assert fa == pytest.approx(a, abs=1e-10) and fb == pytest.approx(b, abs=1e-10)
    assert any("plug" in n for n in free.notes)


def test_a_larger_yield_stress_holds_longer_and_a_small_one_nowhere(law_cache):
    ends = [run(_bingham(t)).scalars["plug"] for t in (1e3, 5e4, 1e5, 1e6)]
    assert ends[0] == []  # the film has a yield stress, too small to hold the springs
    highs = [p[0][1] for p in ends[1:]]
    assert highs[0] < highs[1] <= highs[2]
    assert not any("plug" in n for n in run(_bingham(1e3)).notes)


@pytest.mark.parametrize("fluid", [
    {"model": "newtonian"}, {"model": "carreau", "m": 0.5},
    {"model": "custom", "viscosity": "mu_p + tau_y*(1 - exp(-M_fl*gamma_dot))/gamma_dot",
     "mu_p": 0.125, "tau_y": 1e5, "M_fl": 100.0}])
def test_a_film_whose_stress_vanishes_at_rest_has_no_plug(law_cache, fluid):
    r = run({"fluid": {**fluid, **FILM}, "effects": ["bending", "scales", "fluid"],
             "scales": SCALES})
    assert "plug" not in r.scalars


def test_a_swing_stopped_by_the_yield_stress_rests_inside_its_plug_on_both_paths(
        law_cache):
    # τ_y = 1e5 stops the first swing inside the plug: there the steps cannot reach the
    # velocity's zero (each across the kink fails its error test), and the stop where
    # |ψ_mid'| falls to its tolerance, held by the film, ends the run at rest
    from scalebeam_sym.loads import ringdown

    scene = load_scene(_bingham(1e5, kind="free", amplitude=0.18, periods=2))
    v = scene.resolve()
    be = scene.backend("auto")
    [[a, b]] = run(_bingham(1e5, kind="free", amplitude=0.18, periods=2)).scalars["plug"]
    ends, steps = [], []
    for compiled in (True, False):
        rd = ringdown.ring_down(scene, v, be, compiled=compiled)
        assert "came to rest" in rd.status and ringdown.integrated(rd), rd.status
        assert ringdown.balanced(rd, scene.rtol)
        assert a < rd.psi_mid[-1] < b and rd.psi_mid[-1] == rd.psi_mid[-2]
        ends.append((rd.peak_t[-1], rd.psi_mid[-1]))
        # DOP853 spends 12 evaluations a step (rejected ones too: more steps than taken)
        steps.append(rd.model.n_rhs / 12)
    (t_c, p_c), (t_p, p_p) = ends
    # At the stick the steps across the kink pass or fail their error test by a rounding,
    # so the paths' step sequences may part there: they then agree to their integration
    # error, not to rounding.  Each path's velocity error is at most its local tolerances
    # summed over its steps (a dissipative run does not amplify them), and a velocity
    # error δv moves the stop, where ψ_mid' meets its tolerance at the slope ψ_mid'', by
    # δv / |ψ_mid''| (the smaller of the slopes on the two sides of rest: the larger time)
    A, om = v["amplitude"], rd.model.omega_n
    step = ringdown.step_rtol(scene.rtol, 2, rd.model.nonlinear_rate)
    v_max = float(np.sqrt(np.max(rd.kinetic) / rd.model.kappa[0]))
    local = step * A + step * v_max  # the velocity's atol and rtol share, a step
    slope = min(abs(x) for x in ringdown._rest_accelerations(
        rd.model, np.array([p_p / rd.model.s_mid[0], 0.0, 0.0])))
    assert abs(t_c - t_p) <= sum(steps) * local / slope / om
    # the rest position is where the film holds the springs: insensitive to the stop time
    assert p_c == pytest.approx(p_p, rel=1e-9)


def test_without_the_slow_stop_that_swing_takes_the_evaluation_budget(law_cache,
                                                                     monkeypatch):
    # the tamper check of the test above (on the Python path, with a small budget)
    from scalebeam_sym.loads import ringdown

    monkeypatch.setattr(ringdown, "SLOW_STOP", False)
    monkeypatch.setattr(ringdown, "MAX_RHS_EVALUATIONS", 2e4)
    scene = load_scene(_bingham(1e5, kind="free", amplitude=0.18, periods=2))
    with pytest.raises(Exception, match="evaluations"):
        ringdown.ring_down(scene, scene.resolve(), scene.backend("auto"), compiled=False)
