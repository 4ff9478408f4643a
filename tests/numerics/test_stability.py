"""Stability of the hard cases: generated evaluators and the default integration against
50-digit mpmath references, with bounds from the conditioning, never loosened to pass.

Pointwise bound (the convention of test_generated_accuracy):
    |f̂ − f| ≤ C_ULP·eps·(|f| + Σ_i |x_i ∂f/∂x_i|),
the second term being what rounding the inputs costs any algorithm, the first a few
roundings of the result; C_ULP = 8.

Integrated bound (W_D, and β = U_el/W_D):
    |Ŵ − W| ≤ RTOL·|W| + C_ULP·eps·F,
RTOL = 1e-10 the tolerance the default integration promises, F the conditioning floor of
the integral (benchmark.reference.ramp_WD_floor): the integral of the integrand's input
sensitivities plus the end-point terms (ψ_end, and ψ_e moving with θ0 and η).  Near
locking F grows like 1/(1 − ψ_end/ψ_lock), so there the floor, not RTOL, is the bound.
"""
from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from scalebeam_sym.evaluators import reference as ref
from scalebeam_sym.benchmark import reference as R
from scalebeam_sym.numerics import energy
from scalebeam_sym.numerics.roots import ModelDomainError, psi_engage, psi_lock

#: pinned to the paper's model (its printed formulas and values): after a model change,
#: `pytest -m "not paper"` runs the consistency tests alone
pytestmark = [pytest.mark.paper, pytest.mark.slow]

EPS = np.finfo(np.float64).eps
C_ULP = 8.0
RTOL = 1e-10

K_S, TAU_F, TAU_C, MU_R = 0.17814973182030255, 0.2205882352941177, 1250.0, 0.01


# ---------------------------------------------------------------- pointwise


def _check_point(backend, name, args, sens_dps=50):
    """Assert the generated ``name`` at ``args`` is finite and within the bound.

    The values are 50-digit references; the sensitivities only scale the bound, so the
    property test takes them at ``sens_dps`` = 20 digits (two would do)."""
    got = getattr(backend, name)(*args)
    got = got if isinstance(got, tuple) else (got,)
    vals = ref.reference(name, *args)
    sens = ref.sensitivity(name, *args, dps=sens_dps)
    vals = vals if isinstance(vals, tuple) else (vals,)
    sens = sens if isinstance(sens, tuple) else (sens,)
    for out, g, v, s in zip(ref.outputs(name), got, vals, sens):
        g = float(g)
        assert not mpmath.isnan(v), f"{name}.{out}{args}: the reference is undefined"
        assert math.isfinite(g), f"{name}.{out}{args}: {g!r} where the exact value is " \
                                 f"{mpmath.nstr(v, 17)}"
        bound = C_ULP * EPS * (abs(v) + s)
        err = abs(mpmath.mpf(g) - v)
        assert err <= bound, (f"{name}.{out}{args}: {g!r} vs {mpmath.nstr(v, 17)}, "
                              f"error/bound = {float(err / bound) if bound else math.inf:.3g}")


LOCK_GAPS = (1e-3, 1e-6, 1e-9, 1e-12)


@pytest.mark.parametrize("gap", LOCK_GAPS)
@pytest.mark.parametrize("eta", (1.0 + 1e-8, 5.0, 50.0))
def test_kinematics_approaching_lock(backend, eta, gap):
    # cancellation in 1 − η²ψ²cos²(ψ/2) and asin near 1
    _check_point(backend, "kinematics", ((1 - gap) * psi_lock(eta), eta))


@pytest.mark.parametrize("psi,of_lock", [(1e-12, False), (-1e-12, False), (1e-9, False),
                                          (-0.3, True), (-(1 - 1e-9), True)])
@pytest.mark.parametrize("eta", (1.0 + 1e-8, 5.0, 50.0))
def test_kinematics_small_and_negative_curvature(backend, eta, psi, of_lock):
    # ψ → 0 (1e-12) and ψ < 0, the latter as fractions of ψ_lock down to the negative lock
    _check_point(backend, "kinematics", (psi * psi_lock(eta) if of_lock else psi, eta))


@pytest.mark.parametrize("eta", (1.0 + 1e-8, 50.0))
def test_rbar_at_the_origin_is_one_minus_one_over_eta(backend, eta):
    # η → 1+ leaves a vanishing r̄(0) = 1 − 1/η; large η leaves r̄' ≈ 0 at ψ = 0
    got = float(backend.rbar(0.0, eta))
    exact = 1 - mpmath.mpf(1) / mpmath.mpf(eta)
    assert abs(got - exact) <= C_ULP * EPS * (abs(exact) + float(ref.sensitivity("rbar", 0.0, eta)))
    assert float(backend.drbar_dpsi(0.0, eta)) == 0.0


CARREAU = [
    # (ψ fraction of ψ_lock, ψ̇, τ_c, μ∞/μ0, m): Λṙ/h = τ_c ψ̇ r̄' up to ~1e300
    (0.5, 1.0, 1e300, 0.01, 0.5),
    (0.5, 1.0, 1e300, 0.01, 1.5),
    (0.5, -1.0, 1e300, 0.0, 0.05),
    (0.9, 1.0, 1e150, 0.01, 3.0),
    (0.5, 1.0, 1e3, 0.01, 0.05),
    (0.5, 1.0, 1e3, 0.01, 3.0),
    (0.5, 1.0, 1e3, 1.0, 1.25),   # μ∞ = μ0: Newtonian whatever m
    (0.5, 1.0, 1e3, 0.0, 1.25),   # μ∞ = 0
    (0.5, 1e-200, 1e3, 0.01, 0.5),
]


@pytest.mark.parametrize("frac,psidot,tau_c,mu_ratio,m", CARREAU)
def test_carreau_extreme_arguments(backend, frac, psidot, tau_c, mu_ratio, m):
    psi = frac * psi_lock(5.0)
    _check_point(backend, "Mbar_fluid_carreau", (psi, 5.0, psidot, TAU_F, tau_c, mu_ratio, m))
    _check_point(backend, "viscosity_ratio_carreau", (psi, 5.0, psidot, tau_c, mu_ratio, m))


def test_sine_quarter_point_and_zero_crossings(backend):
    # ψ = A sin(Ωt): at the quarter point ψ̇ = 0, the fluid term vanishes exactly;
    # at the zero crossings ψ = 0 (θ0 = 0: engaged, H(0) = 1), and for ψ < 0 M̄ = ψ exactly
    A, eta = 0.9 / 5.0, 5.0
    args = (eta, 0.0)
    assert float(backend.Mbar_fluid_carreau(A, eta, 0.0, TAU_F, TAU_C, MU_R, 1.25)) == 0.0
    _check_point(backend, "Mbar_total_carreau", (A, *args, 0.0, K_S, TAU_F, TAU_C, MU_R, 1.25))
    for pdot in (A * 2.19, -A * 2.19):
        _check_point(backend, "Mbar_total_carreau",
                     (0.0, *args, pdot, K_S, TAU_F, TAU_C, MU_R, 1.25))
    for psi in (-1e-12, -0.5 * A, -A):
        got = float(backend.Mbar_total_carreau(psi, eta, 0.0, -1.0, K_S, TAU_F, TAU_C, MU_R,
                                               1.25))
        assert got == psi


def test_beyond_lock_is_nan_not_a_number(backend):
    eta = 5.0
    psi = psi_lock(eta) * (1 + 1e-9)
    for name in ("theta", "dtheta_dpsi", "rbar", "drbar_dpsi"):
        assert np.isnan(getattr(backend, name)(psi, eta)), name


def test_clear_errors_where_the_mathematics_is_singular():
    with pytest.raises(ModelDomainError, match="eta"):
        psi_lock(1.0)
    # θ(ψ_lock) = π/2 − ψ_lock/2 ≈ 1.47 at η = 5: θ0 = 1.2 engages, 1.5 never does
    assert 0 < psi_engage(5.0, 1.2) < psi_lock(5.0)
    with pytest.raises(ModelDomainError, match="theta0"):
        psi_engage(5.0, 1.5)


# property-based, over the valid domain (reproducible: derandomized, no example database)
_domain = st.tuples(
    st.floats(1.0 + 1e-6, 50.0),                 # η
    st.floats(-(1 - 1e-9), 1 - 1e-9),            # ψ/ψ_lock, subnormal ψ included
    st.floats(0.0, 0.9),                         # θ0 as a fraction of θ(ψ_lock)
    st.floats(-2.0, 2.0),                        # ψ̇
    st.floats(-3.0, 300.0),                      # log10 τ_c
    st.floats(0.0, 1.0),                         # μ∞/μ0
    st.floats(0.05, 3.0),                        # m
)


@settings(derandomize=True, database=None, max_examples=30, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(_domain)
def test_state_carreau_property(point):
    from scalebeam_sym.evaluators.backends import get_backend

    eta, s, t0, pdot, ltc, mr, m = point
    pl = psi_lock(eta)
    psi = s * pl
    theta0 = t0 * (math.pi / 2 - pl / 2)
    args = (psi, eta, theta0, pdot, K_S, TAU_F, 10.0 ** ltc, mr, m)
    th = ref.reference("theta", psi, eta)
    if mpmath.isnan(th):
        return  # ψ = s·ψ_lock rounded past the exact lock: outside the domain
    if th != theta0 and abs(th - theta0) < 1e-9:
        return  # within rounding of the engagement switch: M̄ is ill-posed there
    vals = ref.reference("state_carreau", *args)
    if any(not mpmath.isfinite(v) or abs(v) > 1e300 for v in vals):
        return  # the exact M̄ itself is beyond double range (m > 1 at huge τ_c ψ̇ r̄')
    for name in ("numpy", "c"):
        _check_point(get_backend(name), "state_carreau", args, sens_dps=20)


# ---------------------------------------------------------------- integrated quantities


def _carreau(m=1.25, tau_f=TAU_F, tau_c=TAU_C, mu_ratio=MU_R):
    return dict(tau_f=tau_f, tau_c=tau_c, mu_ratio=mu_ratio, m=m)


def _check_ramp(eta, theta0, psi_end, fl, psidot=1.0, K_s=K_S):
    e = energy.ramp_energy(eta, theta0, psidot, psi_end, K_s, fluid="carreau", **fl,
                           rtol=RTOL, backend="c")
    fluid = R.Fluid(fl["tau_f"], fl["tau_c"], fl["mu_ratio"], fl["m"])
    W, _ = R.ramp_WD(eta, theta0, psi_end, psidot, fluid)
    floor = R.ramp_WD_floor(eta, theta0, psi_end, psidot, fluid)
    got = float(e.W_D)
    assert math.isfinite(got) and math.isfinite(float(e.RED))
    bound = RTOL * abs(W) + C_ULP * EPS * floor
    err = abs(mpmath.mpf(got) - W)
    assert err <= bound, (f"W_D = {got!r}, exact {mpmath.nstr(W, 17)}, error/bound "
                          f"{float(err / bound):.3g} (floor/|W| = {float(floor / W):.3g})")
    return e, W, floor


@pytest.mark.parametrize("gap", LOCK_GAPS)
def test_ramp_to_near_lock(gap):
    eta = 5.0
    _check_ramp(eta, 0.0, (1 - gap) * psi_lock(eta), _carreau())


@pytest.mark.parametrize("eta", (1.0 + 1e-8, 50.0))
def test_ramp_extreme_overlap(eta):
    _check_ramp(eta, 0.0, 0.9 / eta, _carreau())


def test_ramp_engaging_within_1e_9_of_the_end():
    from scalebeam_sym.evaluators.backends import get_backend

    eta, psi_end = 5.0, 0.18
    theta0 = float(get_backend("numpy").theta(psi_end - 1e-9, eta))
    e, W, _ = _check_ramp(eta, theta0, psi_end, _carreau())
    assert 0 < float(e.W_D) and e.engaged


@pytest.mark.parametrize("kind", ("ramp", "sine"))
def test_no_engagement_gives_exactly_zero(kind):
    from scalebeam_sym.evaluators.backends import get_backend

    eta, end = 5.0, 0.18
    theta0 = float(get_backend("numpy").theta(end, eta)) + 1e-3
    if kind == "ramp":
        e = energy.ramp_energy(eta, theta0, 1.0, end, K_S, fluid="carreau", **_carreau())
        assert e.W_D == 0.0 and e.RED == 0.0 and not e.engaged
    else:
        e = energy.sine_energy(eta, theta0, end, 2.19, K_S, fluid="carreau", **_carreau())
        assert e.W_quarter == 0.0 and e.W_cycle == 0.0 and e.RED_quarter == 0.0


def test_tiny_gap_red_to_one_with_accurate_beta():
    # δ_L = 1e-9: τ_f and τ_c grow by 2e-4/1e-9; RED → 1 and β = U_el/W_D carries the news
    scale = 2e-4 / 1e-9
    fl = _carreau(tau_f=TAU_F * scale, tau_c=TAU_C * scale)
    e, W, floor = _check_ramp(5.0, 0.0, 0.18, fl)
    U = R.elastic_energy(5.0, 0.0, 0.18, K_S)
    beta_exact = U / W
    rel = abs(mpmath.mpf(float(e.beta)) - beta_exact) / beta_exact
    assert float(e.RED) < 1.0 and 1 - float(e.RED) > 0
    # β = U/W: its relative error is W's plus a few roundings of U and the division
    assert rel <= RTOL + C_ULP * EPS * (floor / W + 1)


@pytest.mark.parametrize("m", (0.05, 0.5, 3.0))
def test_ramp_power_index_range(m):
    _check_ramp(5.0, 0.0, 0.18, _carreau(m=m))


@pytest.mark.parametrize("mu_ratio", (0.0, 1.0))
def test_ramp_viscosity_ratio_limits(mu_ratio):
    _check_ramp(5.0, 0.0, 0.18, _carreau(mu_ratio=mu_ratio))


@pytest.mark.parametrize("theta0", (0.0, math.radians(40)))
def test_sine_quarter_and_cycle(theta0):
    eta, A, om = 5.0, 0.9 / 5.0, 2.1945
    fl = _carreau()
    e = energy.sine_energy(eta, theta0, A, om, K_S, fluid="carreau", **fl, rtol=RTOL,
                           backend="c")
    fluid = R.Fluid(TAU_F, TAU_C, MU_R, 1.25)
    Wq, _ = R.sine_WD(eta, theta0, A, om, fluid, "quarter")
    Wc, _ = R.sine_WD(eta, theta0, A, om, fluid, "cycle")
    floor = R.sine_WD_floor(eta, theta0, A, om, fluid)
    for got, W, f in ((e.W_quarter, Wq, floor), (e.W_cycle, Wc, 2 * floor)):
        # the falling arc is the rising one with ψ̇ → −ψ̇: the same floor again
        bound = RTOL * abs(W) + C_ULP * EPS * f
        assert abs(mpmath.mpf(float(got)) - W) <= bound


# ---------------------------------------------------------------- honest error estimates
# The reported estimate must bound the true error (against the 50-digit reference, whose
# own error estimate is added: ~1e-40, it never decides), and `converged` must say
# exactly whether that estimate met rtol (or the round-off floor, energy.meets).  No
# slack: the estimate is a bound by construction (Σ|K15 − G7| plus the conditioning floor
# eps·Σ|x|·|Δf|, see quadrature.conditioning); measured margins are 3x–1e6x.

HARD_RAMPS = {
    # the case: 2.6e-7 reported, 1.2e-6 true before the conditioning floor
    "eta50-newtonian-gap1e-12": dict(eta=50.0, gap=1e-12, newtonian=True),
    "eta50-carreau-gap1e-12": dict(eta=50.0, gap=1e-12),
    "eta5-carreau-gap1e-6": dict(eta=5.0, gap=1e-6),
    "eta5-carreau-gap1e-9": dict(eta=5.0, gap=1e-9),
    # ψ_e within 1e-9 of ψ_end: the rounding of ψ_e costs ~1e-8 relative
    "theta0-near-theta-end": dict(eta=5.0, theta0_gap=1e-9),
    "tau_c-1e12-thinning": dict(eta=5.0, tau_c=1e12, m=0.5),
    "tau_c-1e-3": dict(eta=5.0, tau_c=1e-3, m=0.5),
}


def _consistent(converged, W, est) -> bool:
    return bool(converged) == bool(energy.meets(W, est, RTOL))


@pytest.mark.parametrize("case", list(HARD_RAMPS))
def test_ramp_error_estimate_bounds_the_true_error(case):
    from scalebeam_sym.evaluators.backends import get_backend

    c = dict(HARD_RAMPS[case])
    eta = c["eta"]
    newtonian = c.get("newtonian", False)
    psi_end = (1 - c.get("gap", 0.0)) * psi_lock(eta) if "gap" in c else 0.9 / eta
    theta0 = 0.0
    if "theta0_gap" in c:
        theta0 = float(get_backend("numpy").theta(psi_end - c["theta0_gap"], eta))
    fl = _carreau(m=c.get("m", 1.25), tau_c=c.get("tau_c", TAU_C))
    fluid = R.Fluid(TAU_F, fl["tau_c"], fl["mu_ratio"], fl["m"], newtonian)
    W, W_ref_err = R.ramp_WD(eta, theta0, psi_end, 1.0, fluid)
    for be in ("numpy", "c"):
        if newtonian:
            e = energy.ramp_energy(eta, theta0, 1.0, psi_end, K_S, fluid="newtonian",
                                   tau_f=TAU_F, rtol=RTOL, backend=be)
        else:
            e = energy.ramp_energy(eta, theta0, 1.0, psi_end, K_S, fluid="carreau", **fl,
                                   rtol=RTOL, backend=be)
        got, est = float(e.W_D), float(e.W_D_error)
        err = abs(mpmath.mpf(got) - W)
        assert err <= est + W_ref_err, (f"{be}: true error {mpmath.nstr(err, 3)} > "
                                        f"estimate {est:.3g} (W = {mpmath.nstr(W, 17)})")
        assert _consistent(e.converged, got, est), (be, bool(e.converged), est / got)


def test_sine_near_locking_error_estimate_bounds_the_true_error():
    eta, om = 50.0, 2.1945
    A = (1 - 1e-12) * psi_lock(eta)
    fl = _carreau()
    fluid = R.Fluid(TAU_F, TAU_C, MU_R, 1.25)
    Wq, eq_ref = R.sine_WD(eta, 0.0, A, om, fluid, "quarter")
    Wc, ec_ref = R.sine_WD(eta, 0.0, A, om, fluid, "cycle")
    for be in ("numpy", "c"):
        e = energy.sine_energy(eta, 0.0, A, om, K_S, fluid="carreau", **fl, rtol=RTOL,
                               backend=be)
        for got, est, W, ref_err in ((e.W_quarter, e.W_quarter_error, Wq, eq_ref),
                                     (e.W_cycle, e.W_cycle_error, Wc, ec_ref)):
            err = abs(mpmath.mpf(float(got)) - W)
            assert err <= float(est) + ref_err, (be, float(err), float(est))
        both = energy.meets(e.W_quarter, e.W_quarter_error, RTOL) & energy.meets(
            e.W_cycle, e.W_cycle_error, RTOL)
        assert bool(e.converged) == bool(both)


@pytest.mark.parametrize("load,gap,cycles", [("sine", 1e-12, 3), ("sine", 1e-12, 1),
                                             ("ramp", 1e-12, 1), ("ramp", 1e-6, 1)])
def test_run_converged_agrees_with_its_error_estimate(load, gap, cycles):
    # the sine near locking (η = 50, 3 cycles) was flagged with an estimate of
    # 7e-11 < rtol: one piece of W_D(t) missed its own absolute tolerance.  Now converged
    # iff the largest relative estimate meets rtol (or sits at the round-off floor,
    # which then has its note)
    from scalebeam_sym.analysis import run as simulate

    eta = 50.0
    end = (1 - gap) * psi_lock(eta)
    ld = ({"kind": "ramp", "psi_end": end} if load == "ramp" else
          {"kind": "sine", "amplitude": end, "omega_ratio": 1.0, "cycles": cycles})
    sc = {"effects": ["bending", "scales", "fluid"], "scales": {"eta": eta},
          "fluid": {"model": "carreau", "m": 1.25}, "load": ld}
    s = simulate.run(sc, backend="c").scalars
    est = s["error_estimate"]
    assert s["converged"] == (est <= RTOL or est <= energy.ROUNDOFF), (s["converged"], est)


@pytest.mark.parametrize("points", (200,))
def test_sine_history_estimate_bounds_its_error_near_locking(points):
    # W_D(t) at the end of one cycle is the cycle's work: its estimate (pieces' errors,
    # without the telescoping end terms, plus the whole window's once) must bound the
    # error against the reference and agree with converged
    from scalebeam_sym.analysis import run as simulate
    from scalebeam_sym.scene.scene import load_scene

    A = (1 - 1e-12) * psi_lock(50.0)
    scene = load_scene({"effects": ["bending", "scales", "fluid"], "scales": {"eta": 50.0},
                        "fluid": {"model": "carreau", "m": 1.25},
                        "load": {"kind": "sine", "amplitude": A, "omega_ratio": 1.0},
                        "output": {"points": points}})
    v = scene.resolve()
    r = simulate.run(scene, backend="c")
    _, cycle = ref.sine_work_reference("fluid_carreau", v, A, v["omega"], dps=30)
    err = abs(mpmath.mpf(float(r.curves["W_D_t"][-1])) - cycle)
    est = r.scalars["errors"]["W_D_t"]
    assert err <= est
    # converged needs every reported estimate (W_D(t)'s among them) to meet rtol
    if r.scalars["converged"]:
        assert bool(energy.meets(cycle, est, RTOL))
    e = r.scalars["error_estimate"]
    assert r.scalars["converged"] == (e <= RTOL or e <= energy.ROUNDOFF)
