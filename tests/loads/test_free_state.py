"""Free vibration with a film that has state: the state at the span's fixed nodes joins
the modal ODE (numerics/vibration_state.py).

The checks: the energy balance of a ring-down (kinetic + beam, scales and film stored +
dissipated = initial) holds to ENERGY_ERROR_FACTOR x rtol — the film's moment, stored
energy and dissipation each enter it, so a wrong one breaks it; λ_M → 0 gives the
viscous film's ring-down to 1e-8; a long memory
(De ~ 0.7) dissipates less per cycle than the viscous film (the Maxwell element's loss
modulus Gλω/(1 + λ²ω²) falls below μω); the structure film runs too.
"""
from __future__ import annotations

import numpy as np
import pytest

from scalebeam_sym.loads.ringdown import ENERGY_ERROR_FACTOR, ring_down
from scalebeam_sym.numerics import vibration_state as vs
from scalebeam_sym.scene.scene import load_scene

RTOL = 1e-6


def _scene(fluid: dict, periods: int = 2, rtol: float = RTOL):
    return load_scene({"effects": ["bending", "scales", "fluid"],
                       "fluid": {"model": "newtonian", **fluid},
                       "load": {"kind": "free", "amplitude": 0.15, "periods": periods},
                       "rtol": rtol})


def _ring(fluid: dict, **kw):
    s = _scene(fluid, **kw)
    return ring_down(s, s.resolve({}), "numpy")


@pytest.fixture(scope="module")
def viscous():
    return _ring({}, rtol=1e-8)


@pytest.fixture(scope="module")
def maxwell():
    return _ring({"lambda_M": 0.3})


def test_a_ring_down_with_memory_keeps_its_energy_balance(maxwell):
    assert isinstance(maxwell.model, vs.StateModalModel)
    assert "success" in maxwell.status
    assert maxwell.peak_psi.size >= 4
    assert maxwell.energy_error <= ENERGY_ERROR_FACTOR * RTOL
    # the film stores energy while it is sheared: a part of E_stored that the viscous
    # film does not have
    assert np.all(np.isfinite(maxwell.stored))


def test_the_span_quadrature_meets_its_tolerance_with_state(maxwell, monkeypatch):
    """The balance cannot see the span quadrature's error (the run is consistent with
    the force it integrated), so a run with state is run again with twice the panels
    while the K15 - G7 estimate misses a tenth of the step's rtol, as one without state
    is.  Tamper: with no rerun allowed the first run's estimate misses it."""
    from scalebeam_sym.loads import ringdown

    assert maxwell.model.max_quad_error <= 0.1 * RTOL
    monkeypatch.setattr(ringdown, "MAX_RERUNS", 0)
    assert _ring({"lambda_M": 0.3}).model.max_quad_error > 0.1 * RTOL


def test_the_balance_sees_the_film_s_stored_energy(maxwell, monkeypatch):
    # tamper: the film's stored energy left out of the balance breaks it
    monkeypatch.setattr(vs.StateModalModel, "film_stored", lambda self, y: 0.0)
    rd = _ring({"lambda_M": 0.3})
    assert rd.energy_error > ENERGY_ERROR_FACTOR * RTOL


def test_a_long_memory_dissipates_less_than_the_viscous_film(maxwell, viscous):
    # De = 0.3 s x 2.19 rad/s: the film's loss falls below the viscous μω, so the peaks
    # decay more slowly, by more than any run's error (1e-5 of the amplitude here)
    n = min(maxwell.peak_psi.size, viscous.peak_psi.size)
    assert np.all(np.abs(maxwell.peak_psi[2:n]) > np.abs(viscous.peak_psi[2:n]) + 1e-4)
    assert maxwell.dissipated[-1] < viscous.dissipated[-1]


@pytest.mark.slow
def test_lambda_M_to_0_recovers_the_viscous_ring_down_to_1e_8():
    # λ_M = 1e-8 s (De = 2e-8, stiff: Radau) at rtol 1e-9 against the viscous film at
    # 1e-10: the peaks to 1e-8 rad and the dissipated energy to 1e-8 of the initial one
    # (measured 2.9e-10 and 1.5e-10; at λ_M = 1e-4 s the O(λ_M) difference is 2e-7)
    ref = _ring({}, rtol=1e-10)
    rd = _ring({"lambda_M": 1e-8}, rtol=1e-9)
    assert rd.model.method == "Radau"
    assert rd.peak_psi.size == ref.peak_psi.size >= 4
    assert np.max(np.abs(rd.peak_psi - ref.peak_psi)) < 1e-8
    assert abs(rd.dissipated[-1] - ref.dissipated[-1]) < 1e-8 * ref.energy0
    assert rd.energy_error <= ENERGY_ERROR_FACTOR * 1e-9


def test_an_engagement_inside_the_span_is_refused_with_its_key():
    from scalebeam_sym.errors import InputError

    s = load_scene({"effects": ["bending", "scales", "fluid"],
                    "fluid": {"model": "newtonian", "lambda_M": 0.3},
                    "scales": {"theta0_deg": 10.0},
                    "load": {"kind": "free", "amplitude": 0.15, "periods": 2}})
    with pytest.raises(InputError) as e:
        ring_down(s, s.resolve({}), "numpy")
    assert e.value.key == "scales.theta0_deg" and e.value.value == pytest.approx(10.0)
    # below the engagement the span never engages: it runs
    rd = ring_down(s, s.resolve({"amplitude": 0.03}), "numpy", periods=1)
    assert "success" in rd.status


def test_a_structure_film_rings_down_with_its_balance():
    rd = _ring({"structure": "moore", "t_b": 0.5, "k_b": 0.01})
    assert isinstance(rd.model, vs.StateModalModel)
    assert "success" in rd.status
    assert rd.energy_error <= ENERGY_ERROR_FACTOR * RTOL


def test_a_free_scene_with_memory_runs_to_a_result():
    import scalebeam_sym as sb

    r = sb.run(_scene({"lambda_M": 0.3}, periods=2))
    assert r.scalars["converged"] in (True, False)
    assert np.isfinite(r.scalars["energy_error"])
    assert any("fixed quadrature nodes" in n for n in r.notes)


@pytest.mark.slow
def test_a_sweep_over_lambda_M_runs_each_point_with_its_own_state():
    import scalebeam_sym as sb

    scene = {"effects": ["bending", "scales", "fluid"],
             "fluid": {"model": "newtonian", "lambda_M": 0.3},
             "load": {"kind": "free", "amplitude": 0.15, "periods": 2}, "rtol": RTOL}
    ds = sb.sweep(scene, vary={"lambda_M": [0.0, 0.3]}, backend="numpy").to_xarray()
    zeta = ds["zeta_positive"].values
    assert bool(ds["converged"].all())
    # the point at 0 is the viscous film (no state), the other the memory's: less damped
    viscous = _ring({}, rtol=RTOL)
    from scalebeam_sym.numerics import decay

    (tp, vp), _ = decay.split_peaks(viscous.peak_t, viscous.peak_psi)
    assert zeta[0] == pytest.approx(float(decay.cycles(tp, vp).zeta[0]), rel=1e-6)
    assert zeta[1] < 0.5 * zeta[0]


@pytest.mark.slow
def test_a_fit_of_lambda_M_to_ring_down_peaks_finds_it():
    # peaks of a ring-down with λ_M = 0.3 s, fitted from λ_M = 0.2 s (forward
    # differences, the ring-down's): the data are the model's own at the fit's rtol, so
    # λ_M comes back to the runs' error (measured 1e-12 at rtol 1e-7)
    import scalebeam_sym as sb

    scene = {"effects": ["bending", "scales", "fluid"],
             "fluid": {"model": "newtonian", "lambda_M": 0.3},
             "load": {"kind": "free", "amplitude": 0.15, "periods": 2}, "rtol": 1e-7}
    s = load_scene(scene)
    rd = ring_down(s, s.resolve({}), "numpy")
    data = {"t": rd.peak_t[1:], "psi_mid": rd.peak_psi[1:]}
    r = sb.fit(scene, data, free=("lambda_M",), start={"lambda_M": 0.2}, backend="numpy")
    assert r.estimates["lambda_M"] == pytest.approx(0.3, rel=1e-6)
