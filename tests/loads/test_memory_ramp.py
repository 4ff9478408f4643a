"""A ramp with a film with memory (a Maxwell film, [fluid] lambda_M > 0): the viscous
film's results as lambda_M -> 0, its energy balance, its lag, the scene's results."""
from __future__ import annotations

import numpy as np
import pytest

import scalebeam_sym as sb
from scalebeam_sym.numerics import energy as en
from scalebeam_sym.numerics import memory as mem

RTOL = 1e-10


def _ramp(fluid: dict, lam: float, backend, psi_end=None, samples=None):
    scene = sb.load_scene({"fluid": dict(fluid)})
    v = {**scene.resolve(), "lambda_M": lam}
    return en.ramp(scene.model_effects, v, v["psi_end"] if psi_end is None else psi_end,
                   rtol=RTOL, backend=backend, samples=samples)


FLUIDS = [{"model": "newtonian"}, {"model": "carreau", "m": 0.5}]


@pytest.mark.parametrize("fluid", FLUIDS, ids=lambda f: f["model"])
def test_no_memory_is_the_viscous_film_to_1e_8(fluid, backend):
    """The Maxwell film's lag is λ_M times the rate's relative change, 1/(ψ_lock − ψ)
    near the end: at λ_M = 1e-13 s about 1e-11 of W_D, well inside 1e-8."""
    viscous = _ramp(fluid, 0.0, backend)
    near = _ramp(fluid, 1e-13, backend)
    for q in ("W_D", "U_el", "RED"):
        a, b = float(getattr(viscous, q)), float(getattr(near, q))
        assert abs(b - a) <= 1e-8 * abs(a), (q, a, b)
    assert float(near.U_film) < 1e-10 * float(near.U_el)
    assert bool(near.converged)


def test_the_difference_from_the_viscous_film_shrinks_with_lambda(backend):
    """W_D(λ_M) − W_D(0) is O(λ_M): a tenfold smaller λ_M, a tenfold smaller change (a
    test that the limit is approached, not only reached at one point)."""
    w0 = float(_ramp(FLUIDS[0], 0.0, backend).W_D)
    d = [abs(float(_ramp(FLUIDS[0], lam, backend).W_D) - w0) for lam in (1e-7, 1e-8)]
    assert 8.0 < d[0] / d[1] < 12.0, d


@pytest.mark.parametrize("lam", [1e-3, 0.1, 3.0])
def test_work_on_the_film_is_its_stored_plus_dissipated_energy(lam, backend):
    e = _ramp(FLUIDS[1], lam, backend)
    assert e.state_balance <= 10 * RTOL
    assert bool(e.converged)
    # more memory, less dissipated: the film stores what it does not dissipate
    assert float(e.U_film) > 0


def test_the_balance_check_sees_a_wrong_stored_energy(monkeypatch):
    """Tamper: a stored energy 0.1 % off breaks the run's own work = ΔU + W check."""
    real = mem.StateTerms.__call__

    def off(self, psi, psidot, state):
        rates, at = real(self, psi, psidot, state)
        at[self.memory.stored] = at[self.memory.stored] * 1.001
        return rates, at

    monkeypatch.setattr(mem.StateTerms, "__call__", off)
    e = _ramp(FLUIDS[0], 0.1, "numpy")
    assert e.state_balance > 1e-5


def test_from_rest_the_stress_lags_the_viscous_one():
    """On a ramp the film's rate only grows (r̄' increases toward locking), so a Maxwell
    stress relaxing toward μ0 γ̇ stays below it: the film's M̄ is below the viscous
    film's at every sample, and the gap grows with λ_M."""
    psi = np.linspace(0.0, 0.17, 35)
    scene = sb.load_scene({})
    v = scene.resolve()
    viscous = sb.get_backend("numpy")
    from scalebeam_sym.evaluators.registry import call

    info = scene.infos[-1]
    ref = np.asarray(call(viscous, info.moment, v, psi=psi, psidot=1.0), float)
    prev = np.zeros_like(psi)
    for lam in (1e-3, 1e-2, 1e-1):
        e = _ramp({}, lam, "numpy", psi_end=0.17, samples=psi)
        curve = e.state_curves[info.name]
        np.testing.assert_allclose(curve["psi"], psi, rtol=0, atol=1e-15)
        m = curve["Mbar"]
        assert np.all(m[1:] < ref[1:])
        gap = ref - m
        assert np.all(gap[1:] > prev[1:])
        prev = gap


def test_a_scene_reports_its_stored_film_energy_and_deborah_number():
    load = {"kind": "ramp", "psidot": 2.0}
    viscous = sb.run({"load": load})
    r = sb.run({"fluid": {"lambda_M": 0.1}, "load": load})
    s = r.scalars
    assert s["converged"] is True
    assert s["De"] == pytest.approx(0.2, rel=1e-15)
    assert 0 < s["U_film"] < s["U_el"]
    # the springs store what they did; the film's share comes on top
    v2 = viscous.scalars
    assert s["U_el"] - s["U_film"] == pytest.approx(v2["U_el"], rel=1e-12)
    assert s["RED"] == pytest.approx(s["W_D"] / (s["U_el"] + s["W_D"]), rel=1e-14)
    assert "U_film" not in v2 and "De" not in v2
    # the curve's film part is the state's (not the viscous film's, which is larger)
    assert r.curves["Mbar_fluid"][-1] < viscous.curves["Mbar_fluid"][-1]


def test_a_sweep_over_lambda_m_and_sensitivities_by_differences():
    r = sb.sweep({}, vary={"lambda_M": [0.0, 0.05]})
    W = np.asarray(r.results["W_D"])
    assert W[1] < W[0]
    assert np.all(np.asarray(r.results["converged"]))
    # the state's derivatives are differences of runs, said so (never the viscous ones:
    # ∂W_D/∂λ_M is there, and it is negative, as the sweep's W_D falls with λ_M)
    s = sb.sensitivities({"fluid": {"lambda_M": 0.05}})
    assert s.sensitivities["lambda_M"]["W_D"] < 0
    assert any("differences of runs" in n for n in s.notes)


def test_a_load_without_state_refuses_memory_instead_of_running_the_viscous_film(
        monkeypatch):
    # every load runs with state now: a load class that declares none stands in for a
    # new load kind before its state is built
    kind = "forced"
    monkeypatch.setattr(sb.LOADS[kind], "with_state", False)
    load = {"kind": kind, **{k.partition(".")[2]: x for k, x in sb.LOADS[kind].example.items()}}
    viscous = sb.load_scene({"load": load})
    viscous.resolve()   # the load runs without memory
    with pytest.raises(sb.errors.InputError) as exc:
        sb.load_scene({"fluid": {"lambda_M": 0.2}, "load": load}).resolve()
    assert exc.value.key == "fluid.lambda_M" and exc.value.value == 0.2


def test_a_fit_to_moment_data_with_memory_is_refused_not_fitted_viscous():
    data = {"psi": np.linspace(0.02, 0.15, 6), "Mbar": np.linspace(0.1, 1.0, 6)}
    sb.fit({}, data, ["mu0"])   # without memory it fits
    with pytest.raises(sb.errors.InputError) as exc:
        sb.fit({"fluid": {"lambda_M": 0.1}}, data, ["mu0"])
    assert exc.value.key == "fluid.lambda_M"
