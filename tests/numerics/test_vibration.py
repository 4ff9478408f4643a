"""Free vibration: the modal model, the span quadrature, the ring-down and its decay."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from scalebeam_sym.numerics import decay
from scalebeam_sym.loads.ringdown import _engagement_curvature, _integrate, ring_down
from scalebeam_sym.numerics.vibration import ModalModel, odd_modes
from scalebeam_sym.scene.scene import load_scene

WET = ["bending", "scales", "fluid"]


def _scene(effects, rtol=1e-10, **load):
    return load_scene({"effects": effects, "rtol": rtol,
                       "load": {"kind": "free", "amplitude": 0.15, **load}})


def _model(scene, modes):
    v = scene.resolve()
    return ModalModel(scene.infos, v, modes, _engagement_curvature(scene, v), "auto"), v


def test_modal_factors_are_the_derived_ones():
    sc = _scene(["bending"])
    m, _ = _model(sc, 3)
    assert list(m.k) == [1.0, 3.0, 5.0] and list(odd_modes(2)) == [1.0, 3.0]
    # a_k'' = -c_k ∫M̄ sin: with M̄ = ψ this is a_k'' = -(c_k/2) a_k, so c_k/2 = k^4
    np.testing.assert_allclose(m.c / 2, m.k**4, rtol=1e-15)
    np.testing.assert_allclose(m.kappa * m.c, 0.5, rtol=1e-15)


@pytest.mark.slow  # three ring-downs
def test_bending_alone_each_mode_rings_at_k_squared_omega_n():
    # every odd mode is its own oscillator a_k(τ) = a_k(0) cos(k²τ) (τ = Ω_n t)
    sc = _scene(["bending"])
    m, _ = _model(sc, 3)
    y0 = np.zeros(7)
    y0[:3] = [0.1, 0.01, 0.001]
    t = np.linspace(0, 2 * np.pi * 3, 301)
    sol = _integrate(m, y0, t[-1], t, 1e-12, np.full(7, 1e-15))
    exact = y0[:3, None] * np.cos(np.outer(m.k**2, sol.t))
    err = np.abs(sol.y[:3] - exact).max(axis=1) / y0[:3]
    assert np.all(err < 1e-9), err


@pytest.mark.slow
def test_bending_alone_frequency_no_decay_energy_over_100_periods():
    sc = _scene(["bending"], rtol=1e-12, periods=100)
    rd = ring_down(sc, sc.resolve(), samples=2001)
    (tp, vp), (tn, vn) = decay.split_peaks(rd.peak_t, rd.peak_psi)
    pos, neg = decay.cycles(tp, vp), decay.cycles(tn, vn)
    om_n = rd.model.omega_n
    assert pos.zeta.size == 99 and neg.zeta.size == 99
    assert np.max(np.abs(pos.frequency / om_n - 1)) < 1e-8
    assert np.max(np.abs(neg.frequency / om_n - 1)) < 1e-8
    assert np.max(np.abs(pos.zeta)) < 1e-9 and np.max(np.abs(neg.zeta)) < 1e-9
    assert rd.energy_error < 1e-9
    assert np.all(rd.dissipated == 0.0)


def test_span_force_matches_quad_with_the_engagement_cut():
    # three modes, θ0 > 0: the film's term jumps where ψ(ξ) = ψ_e, twice on the half span
    sc = load_scene({"effects": WET, "scales": {"theta0_deg": 20.0},
                     "load": {"kind": "free", "amplitude": 0.15}})
    m, v = _model(sc, 3)
    a = np.array([0.12, -0.04, 0.01])
    ad = np.array([0.05, 0.2, -0.3])
    roots = m.engagement_roots(a)
    psi = lambda x: np.sin(np.pi * x * m.k) @ a  # noqa: E731
    assert roots.size >= 1
    np.testing.assert_allclose([psi(r) for r in roots], m.psi_e, atol=1e-15)
    m.set_panels(8)
    F, power, rel = m.forces(a, ad)
    assert rel < 1e-11

    def integrand(x, k):
        p = psi(x)
        pd = m.omega_n * (np.sin(np.pi * x * m.k) @ ad)
        M = m._terms(np.array([p]), np.array([pd]))[0][0]
        return M * np.sin(k * np.pi * x)
    for j, k in enumerate(m.k):
        ref = 2 * quad(integrand, 0, 0.5, args=(k,), points=list(roots), epsabs=1e-15,
                       epsrel=1e-13, limit=200)[0]
        assert abs(F[j] - ref) <= 1e-11 * np.max(np.abs(F)), (k, F[j], ref)


def test_wet_ring_down_balances_energy_and_decays():
    sc = _scene(WET, periods=4)
    rd = ring_down(sc, sc.resolve())
    assert rd.energy_error < 1e-8
    assert rd.model.max_quad_error <= 0.1 * sc.rtol
    (tp, vp), (tn, vn) = decay.split_peaks(rd.peak_t, rd.peak_psi)
    pos = decay.cycles(tp, vp)
    assert np.all(pos.zeta > 0) and np.all(np.diff(vp) < 0)
    assert rd.dissipated[-1] > 0 and np.all(np.diff(rd.dissipated) >= 0)


def test_theta0_engagement_inside_the_span_keeps_the_energy_balance():
    sc = load_scene({"effects": WET, "rtol": 1e-10, "scales": {"theta0_deg": 20.0},
                     "load": {"kind": "free", "amplitude": 0.15, "periods": 2}})
    rd = ring_down(sc, sc.resolve())
    assert rd.model.psi_e > 0
    assert rd.energy_error < 1e-8


@pytest.mark.slow
def test_more_modes_converge():
    # from rest in the first mode's shape: the first cycle carries the transient of the
    # higher modes; from the second on, 3 and 5 modes agree far better than 1 and 3
    zetas, freqs = {}, {}
    for modes in (1, 3, 5):
        sc = _scene(WET, rtol=1e-7, periods=2, modes=modes)
        rd = ring_down(sc, sc.resolve())
        (tp, vp), _ = decay.split_peaks(rd.peak_t, rd.peak_psi)
        c = decay.cycles(tp, vp)
        zetas[modes], freqs[modes] = c.zeta[1], c.frequency[1]
    d13 = abs(zetas[3] - zetas[1]) / zetas[5]
    d35 = abs(zetas[5] - zetas[3]) / zetas[5]
    assert d35 < d13 / 3, (zetas, d13, d35)
    assert d35 < 0.02
    assert abs(freqs[5] / freqs[3] - 1) < abs(freqs[3] / freqs[1] - 1)


def test_principal_extrema_drop_the_ripples():
    t = np.arange(7.0)
    v = np.array([1.0, 0.7, 0.9, -1.0, -0.5, -0.8, 0.6])
    tt, vv = decay.principal_extrema(t, v)
    assert list(tt) == [0.0, 3.0, 6.0] and list(vv) == [1.0, -1.0, 0.6]


def test_cycles_of_a_linear_damped_oscillator():
    zeta, om = 0.02, 3.0
    wd = om * np.sqrt(1 - zeta**2)
    t = np.arange(6) * 2 * np.pi / wd
    c = decay.cycles(t, np.exp(-zeta * om * t))
    np.testing.assert_allclose(c.zeta, zeta, rtol=1e-12)
    np.testing.assert_allclose(c.frequency, wd, rtol=1e-12)


@pytest.mark.parametrize("beyond", [0.0, 0.01])
def test_amplitude_at_or_beyond_lock_is_an_error(beyond):
    from scalebeam_sym.errors import UserError
    from scalebeam_sym.numerics.roots import psi_lock

    with pytest.raises(UserError, match="load.amplitude.*psi_lock"):
        _scene(WET, amplitude=psi_lock(5.0) + beyond)
