"""U_el, W_D, RED, β against an independent mpmath evaluation of the paper's formulas."""
import math

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

from scalebeam_sym.evaluators.backends import get_backend
from scalebeam_sym.numerics import energy as en
from scalebeam_sym.loads.published import published_trapezoid_red
from scalebeam_sym.numerics.roots import psi_lock

#: pinned to the paper's model (its printed formulas and values): after a model change,
#: `pytest -m "not paper"` runs the consistency tests alone
pytestmark = pytest.mark.paper

K_S = 0.1781497318203026   # d = H = 5 mm, L = 1 mm, D = 0.1 mm, C_B = 0.66, n = 1.75
TAU_F = 0.22058823529411764  # mu0 = 1 Pa s, E_B = 0.34 MPa, alpha_L = 0.01, delta_L = 2e-4


# -- independent reference: the paper's printed closed forms, differentiated by mpmath
def _theta(psi, eta):
    return mp.asin(eta * psi * mp.cos(psi / 2)) - psi / 2


def _rbar(psi, eta):
    th = _theta(psi, eta)
    return mp.sqrt((1 / eta - mp.cos(th - psi)) ** 2 + (psi / (2 * eta) + mp.sin(th - psi)) ** 2)


def _drbar(psi, eta):
    return mp.diff(lambda p: _rbar(p, eta), psi)


def _psi_e(eta, theta0):
    if theta0 == 0:
        return mp.mpf(0)
    return mp.findroot(lambda p: _theta(p, eta) - theta0, (mp.mpf("1e-6"), 0.9 / eta),
                       solver="anderson")


def _breaks(a, b, pl):
    # geometric toward the lock, plus fine points near a (Carreau transition at small r̄')
    pts = [a] + [a + (b - a) * x for x in (1e-4, 1e-3, 1e-2, 0.1)]
    c = pl - b
    pts += [pl - c - (b - a) * r for r in (0.3, 0.1, 0.03, 0.01) if pl - c - (b - a) * r > a]
    return sorted(set(pts + [b]))


def mp_ramp_WD(eta, theta0, psi_end, psidot, tau_f, carreau=None):
    mp.mp.dps = 25
    eta, psi_end = mp.mpf(eta), mp.mpf(psi_end)
    a = _psi_e(eta, mp.mpf(theta0))
    pl = mp.findroot(lambda p: eta * p * mp.cos(p / 2) - 1, 1 / eta)

    def f(p):
        dr = _drbar(p, eta)
        g = tau_f * psidot * dr**2
        if carreau:
            tau_c, mr, m = carreau
            g *= mr + (1 - mr) * (1 + (tau_c * psidot * dr) ** 2) ** ((m - 1) / 2)
        return g
    return mp.quad(f, _breaks(a, psi_end, pl))


def test_fluid_term_is_linear_in_tau_f_psidot():
    """The Newtonian separability W_D = τ_f ψ̇ G is a property of the derived M̄."""
    from scalebeam_sym.model.groups import tau_f
    from scalebeam_sym.model.moment import moment_term
    from scalebeam_sym.symbols import psidot

    term = moment_term("fluid_newtonian")
    rest = sp.simplify(term / (tau_f * psidot))
    assert tau_f not in rest.free_symbols and psidot not in rest.free_symbols


@pytest.mark.parametrize("eta,theta0_deg,frac", [(5.0, 0.0, None), (3.0, 30.0, None),
                                                (7.0, 0.0, 0.999)])
def test_newtonian_ramp_WD_matches_mpmath(eta, theta0_deg, frac):
    th0 = math.radians(theta0_deg)
    pe = 0.9 / eta if frac is None else frac * psi_lock(eta)
    e = en.ramp_energy(eta, th0, 1.0, pe, K_S, fluid="newtonian", tau_f=TAU_F, rtol=1e-10)
    ref = float(mp_ramp_WD(eta, th0, pe, 1.0, TAU_F))
    assert e.converged
    assert abs(float(e.W_D) - ref) <= 1e-10 * ref
    assert float(e.W_D_error) <= 1e-10 * ref


def test_carreau_ramp_WD_matches_mpmath():
    eta, m = 5.0, 1.25
    tau_c = 0.05 * eta / 2e-4
    e = en.ramp_energy(eta, 0.0, 1.0, 0.18, K_S, fluid="carreau", tau_f=TAU_F, tau_c=tau_c,
                       mu_ratio=0.01, m=m, rtol=1e-10)
    ref = float(mp_ramp_WD(eta, 0.0, 0.18, 1.0, TAU_F, carreau=(tau_c, 0.01, m)))
    assert abs(float(e.W_D) - ref) <= 1e-10 * ref


def test_U_el_closed_form():
    be = get_backend()
    eta, th0, pe = 5.0, math.radians(20), 0.17
    e = en.ramp_energy(eta, th0, 1.0, pe, K_S, fluid="newtonian", tau_f=TAU_F)
    th = float(be.theta(pe, eta))
    assert float(e.U_el) == pytest.approx(pe**2 / 2 + K_S * (th - th0) ** 2 / 2, rel=1e-14)
    red = float(e.W_D) / (float(e.U_el) + float(e.W_D))
    assert float(e.RED) == pytest.approx(red, rel=1e-15)
    assert float(e.beta) == pytest.approx(float(e.U_el) / float(e.W_D), rel=1e-15)
    assert float(e.RED) == pytest.approx(1 / (1 + float(e.beta)), rel=1e-14)


def test_newtonian_separable_path_equals_generic_carreau_m1():
    eta = np.array([3.0, 5.0, 7.0])
    dl = np.array([2e-5, 2e-4, 2e-3])[:, None]
    tf = TAU_F * (eta / 5) ** 3 * (2e-4 / dl)
    a = en.ramp_energy(eta, 0.0, 1.0, 0.9 / eta, K_S, fluid="newtonian", tau_f=tf)
    b = en.ramp_energy(eta, 0.0, 1.0, 0.9 / eta, K_S, fluid="carreau", tau_f=tf,
                       tau_c=0.05 * eta / dl, mu_ratio=0.01, m=1.0)
    np.testing.assert_allclose(a.RED, b.RED, rtol=1e-12)
    assert a.stats["distinct_points"] == 3  # G once per η, shared by every δ_L


def test_never_engaged_gives_exact_zero():
    be = get_backend()
    eta, pe = 5.0, 0.1
    th_end = float(be.theta(pe, eta))
    for th0 in (th_end, th_end + 0.1):
        e = en.ramp_energy(eta, th0, 1.0, pe, K_S, fluid="newtonian", tau_f=TAU_F)
        assert float(e.W_D) == 0.0 and float(e.RED) == 0.0 and not bool(e.engaged)
        assert math.isinf(float(e.beta))
        assert float(e.U_el) == pe**2 / 2


def test_sine_quarter_matches_mpmath_and_cycle_is_two_quarters():
    eta, A, om = 5.0, 0.18, 2.1944702718943883
    e = en.sine_energy(eta, 0.0, A, om, K_S, fluid="newtonian", tau_f=TAU_F)
    mp.mp.dps = 25
    g = mp.quad(lambda ph: mp.cos(ph) ** 2 * _drbar(A * mp.sin(ph), mp.mpf(eta)) ** 2,
                [0, 0.5, 1.0, 1.3, 1.5, mp.pi / 2])
    ref = float(TAU_F * om * A**2 * g)
    assert abs(float(e.W_quarter) - ref) <= 1e-10 * ref
    # ψ̇ enters as ψ̇²: loading and unloading dissipate the same
    assert float(e.W_cycle) == pytest.approx(2 * float(e.W_quarter), rel=1e-12)
    c = en.sine_energy(eta, 0.0, A, om, K_S, fluid="carreau", tau_f=TAU_F, tau_c=1250.0,
                       mu_ratio=0.01, m=1.0)
    assert float(c.RED_quarter) == pytest.approx(float(e.RED_quarter), rel=1e-12)


def test_trapezoid_port_converges_to_accurate_value_at_second_order():
    eta = 5.0
    acc = float(en.ramp_energy(eta, 0.0, 1.0, 0.18, K_S, fluid="newtonian", tau_f=TAU_F).RED)
    e100 = abs(float(published_trapezoid_red(eta, 0.0, K_S, TAU_F, points=100)) - acc)
    e1000 = abs(float(published_trapezoid_red(eta, 0.0, K_S, TAU_F, points=1000)) - acc)
    # trapezoid error ∝ h²: 10x finer mesh → ~100x smaller error (h = 1/(N−1))
    assert 70 < e100 / e1000 < 130


def test_low_level_red_functions_are_vectorized():
    eta = np.linspace(3, 10, 8)
    red, err = en.red_ramp(eta, 0.0, 1.0, 0.9 / eta, K_S, TAU_F * (eta / 5) ** 3)
    assert red.shape == (8,) and np.all(err < 1e-9 * red)
    red_q, err_q = en.red_sine_quarter(eta, 0.0, 0.9 / eta, 2.19, K_S, TAU_F * (eta / 5) ** 3)
    assert red_q.shape == (8,) and np.all(np.diff(red_q) > 0)


try:
    from hypothesis import given, settings
    from hypothesis import strategies as st
except ImportError:  # pragma: no cover - hypothesis is a test dependency
    given = None

if given is not None:
    @settings(max_examples=40, deadline=None)
    @given(eta=st.floats(1.2, 20.0), theta0_deg=st.floats(0.0, 89.0),
           frac=st.floats(0.05, 0.999), log_dl=st.floats(-6.0, -1.0),
           m=st.sampled_from([None, 0.5, 1.0, 1.5]))
    def test_ramp_energy_properties(eta, theta0_deg, frac, log_dl, m):
        pe = frac * psi_lock(eta)
        dl = 10.0**log_dl
        tf = 12 / 0.34e6 * (0.01 / dl) * eta**3
        kw = dict(fluid="newtonian", tau_f=tf) if m is None else dict(
            fluid="carreau", tau_f=tf, tau_c=0.05 * eta / dl, mu_ratio=0.01, m=m)
        e = en.ramp_energy(eta, math.radians(theta0_deg), 1.0, pe, K_S, **kw)
        red, W, U = float(e.RED), float(e.W_D), float(e.U_el)
        assert bool(e.converged)
        assert 0.0 <= red < 1.0 and W >= 0.0 and U > 0.0
        if bool(e.engaged):
            assert W > 0 and red == pytest.approx(1 / (1 + float(e.beta)), rel=1e-12)
            assert float(e.W_D_error) <= 1e-10 * W
        else:
            assert W == 0.0 and red == 0.0


def test_negative_theta0_is_refused_with_the_reason():
    # a load path starts at ψ = 0 (θ = 0): with θ0 < 0 the scales would start engaged and
    # pre-stressed; integrating from the (negative) ψ_e would count dissipation off the path
    from scalebeam_sym.numerics.roots import ModelDomainError

    with pytest.raises(ModelDomainError, match=r"theta0 = -0.1 rad is below theta\(0\) = 0"):
        en.ramp_energy(5.0, -0.1, 1.0, 0.18, K_S, fluid="newtonian", tau_f=TAU_F)
    with pytest.raises(ModelDomainError, match=r"theta0 = -0.2 rad is below theta\(0\)"):
        en.sine_energy(5.0, np.array([0.0, -0.2]), 0.18, 2.19, K_S, fluid="carreau",
                       tau_f=TAU_F, tau_c=1.0, mu_ratio=0.01, m=1.2)
    # without scales θ0 plays no part
    e = en.ramp_energy(5.0, -0.1, 1.0, 0.18, K_S, fluid=None, scales=False)
    assert float(e.W_D) == 0.0


def test_carreau_sweep_over_tau_f_alone_integrates_every_point(backend):
    # only τ_f varies: the branch distance (from τ_c, m, ψ̇) is one shared value, yet every
    # point needs its own mesh; W_D is linear in τ_f for a fixed rheology
    tf = np.array([0.1, 0.2, 0.3])
    kw = dict(fluid="carreau", tau_c=100.0, mu_ratio=0.01, m=1.25, backend=backend.name)
    e = en.ramp_energy(5.0, 0.0, 1.0, 0.18, K_S, tau_f=tf, **kw)
    one = en.ramp_energy(5.0, 0.0, 1.0, 0.18, K_S, tau_f=1.0, **kw)
    assert e.converged.all() and float(one.W_D) > 0
    np.testing.assert_allclose(e.W_D, tf * float(one.W_D), rtol=1e-14)
