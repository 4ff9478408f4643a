"""A thixotropic (Moore) film, [fluid] t_b > 0, with and without memory: its structure
relaxes along its closed form at a constant rate, the structure-free film comes back as
t_b -> 0, the energy balances close on a ramp and over a sine's periodic cycle, and the
loads that cannot carry state refuse it by its key."""
from __future__ import annotations

import math

import numpy as np
import pytest

import scalebeam_sym as sb
from scalebeam_sym.evaluators.registry import call
from scalebeam_sym.numerics import energy as en
from scalebeam_sym.numerics import memory as mem

RTOL = 1e-10
SINE = {"kind": "sine", "omega_ratio": 1.0}


def _film(scene):
    (info,) = [i for i in scene.infos if i.memory is not None]
    return info


@pytest.mark.parametrize("lam", [0.0, 0.05], ids=["structure", "memory_structure"])
def test_at_a_constant_rate_the_structure_relaxes_along_its_exponential(lam):
    """ψ and ψ̇ held (a constant γ̇ = l r̄'(ψ) ψ̇ / h): λ_s = λ_eq + (1 − λ_eq) e^(−t/t*),
    1/t* = 1/t_b + k_b γ̇, λ_eq = t*/t_b, whatever the stress does beside it."""
    scene = sb.load_scene({"fluid": {"structure": "moore", "t_b": 0.5, "k_b": 2e-3,
                                       "lambda_M": lam}})
    v = scene.resolve()
    be = sb.get_backend("numpy")
    law = _film(scene).memory.at(v)
    assert law.form == ("memory_structure" if lam else "structure")
    psi0, rate = 0.12, 0.8
    gamma = v["l"] * abs(float(call(be, "drbar_dpsi", v, psi=psi0))) * rate / (
        v["delta_L"] * v["d"])
    t_star = 1.0 / (1.0 / v["t_b"] + v["k_b"] * gamma)
    eq = t_star / v["t_b"]
    t = np.linspace(0.0, 3.0, 31)
    run = mem.run_state(be, law, v, lambda s: np.full(np.shape(s), psi0),
                        lambda s: np.full(np.shape(s), rate), [(0.0, 3.0, True)],
                        law.initial, rtol=RTOL, state_scale=[1.0] * len(law.state),
                        energy_scale=1.0, t_eval=t)
    i = law.state.index("lambda_s")
    exact = eq + (1.0 - eq) * np.exp(-t / t_star)
    assert 0.05 < eq < 0.95  # a relaxation of its own scale, not a constant
    np.testing.assert_allclose(run.state[:, i], exact, rtol=0, atol=RTOL)


def _ramp(fluid: dict, backend="numpy"):
    scene = sb.load_scene({"fluid": dict(fluid)})
    v = scene.resolve()
    return en.ramp(scene.model_effects, v, v["psi_end"], rtol=RTOL, backend=backend), v


def test_as_t_b_goes_to_zero_the_structure_free_film_comes_back(backend):
    """From λ_s = 1 the structure stays above its equilibrium at the largest rate,
    1 − λ_s ≤ k_b t_b γ̇_max, so the viscosity, and with it W_D, is within that share of
    the structure-free film's (plus the runs' tolerances)."""
    free, v = _ramp({}, backend)
    be = sb.get_backend("numpy")
    psi = np.linspace(0.0, v["psi_end"], 201)
    gamma = np.max(v["l"] * np.abs(np.asarray(call(be, "drbar_dpsi", v, psi=psi), float))
                   * abs(v["psidot"]) / (v["delta_L"] * v["d"]))
    k_b = 1.0
    for t_b in (1e-5, 1e-7):
        near, _ = _ramp({"structure": "moore", "t_b": t_b, "k_b": k_b}, backend)
        w, w0 = float(near.W_D), float(free.W_D)
        share = k_b * t_b * gamma
        assert share < 0.5
        assert 0 < w0 - w <= share * w0 + 2 * RTOL * w0, (t_b, w, w0, share)
        assert bool(near.converged) and float(near.U_film) == 0.0


@pytest.mark.parametrize("fluid", [{"structure": "moore", "t_b": 0.3, "k_b": 1e-3},
                                   {"structure": "moore", "t_b": 0.3, "k_b": 1e-3,
                                    "lambda_M": 0.05}],
                         ids=["structure", "memory_structure"])
def test_on_a_ramp_work_is_stored_plus_dissipated(fluid):
    e, _ = _ramp(fluid)
    assert e.state_balance <= 10 * RTOL
    assert bool(e.converged)
    viscous, _ = _ramp({})
    # broken down under the shear, the film is less viscous: it dissipates less
    assert float(e.W_D) < float(viscous.W_D)
    assert (float(e.U_film) > 0) == ("lambda_M" in fluid)


@pytest.mark.parametrize("fluid", [{"structure": "moore", "t_b": 0.5, "k_b": 1e-3},
                                   {"structure": "moore", "t_b": 0.5, "k_b": 1e-3,
                                    "lambda_M": 0.1}],
                         ids=["structure", "memory_structure"])
def test_under_a_sine_the_loop_area_is_the_dissipation(fluid):
    """πA² M_loss = ∮ M̄ dψ (the loop's area, from the cycle's harmonic) = W_cycle (the
    dissipation integrated apart), on the periodic cycle the structure repeats."""
    r = sb.run({"load": SINE, "fluid": fluid}).scalars
    A = sb.load_scene({"load": SINE}).resolve()["amplitude"]
    err = r["errors"]
    assert r["converged"] is True and r["W_cycle"] > 0
    assert math.pi * A**2 * r["M_loss"] == pytest.approx(
        r["W_cycle"], abs=math.pi * A**2 * err["M_loss"] + err["W_cycle"])
    viscous = sb.run({"load": SINE}).scalars
    assert r["W_cycle"] < viscous["W_cycle"]
    # its longest time, t_b, at the sine's frequency
    assert r["De"] == pytest.approx(fluid["t_b"] * r["omega_n"], rel=1e-15)


def test_a_load_without_state_refuses_structure_by_its_key(monkeypatch):
    kind = "forced"  # a load class declaring no state stands in for a new load kind
    monkeypatch.setattr(sb.LOADS[kind], "with_state", False)
    load = {"kind": kind, **{k.partition(".")[2]: x for k, x in sb.LOADS[kind].example.items()}}
    with pytest.raises(sb.errors.InputError) as exc:
        sb.load_scene({"fluid": {"structure": "moore", "t_b": 0.4}, "load": load}).resolve()
    assert exc.value.key == "fluid.t_b" and exc.value.value == 0.4


@pytest.mark.slow
def test_sensitivities_of_structure_by_differences_and_a_sweep_runs_over_t_b():
    s = sb.sensitivities({"fluid": {"structure": "moore", "t_b": 0.4}})
    assert any("differences of runs" in n for n in s.notes)
    # a faster breakdown (k_b up) leaves a thinner film on the same path: less dissipated
    assert s.sensitivities["k_b"]["W_D"] < 0
    assert np.isfinite(s.sensitivities["t_b"]["W_D"])
    r = sb.sweep({"fluid": {"structure": "moore", "t_b": 0.0, "k_b": 1e-3}},
                 vary={"t_b": [0.0, 0.3]})
    W = np.asarray(r.results["W_D"])
    assert W[1] < W[0] and np.all(np.asarray(r.results["converged"]))


def test_the_structures_keys_need_their_choice_and_its_time():
    with pytest.raises(sb.errors.InputError) as exc:
        sb.load_scene({"fluid": {"t_b": 0.4}})
    assert exc.value.key == "fluid.t_b" and exc.value.value == 0.4
    assert "fluid.structure = 'moore'" in str(exc.value)
    with pytest.raises(sb.errors.InputError) as exc:
        sb.load_scene({"fluid": {"structure": "none", "k_b": 2.0}})
    assert exc.value.key == "fluid.k_b"
    with pytest.raises(sb.errors.InputError) as exc:
        sb.load_scene({"fluid": {"structure": "moore"}})
    assert exc.value.key == "fluid.t_b" and "missing required key" in str(exc.value)
    with pytest.raises(sb.errors.InputError, match="structure"):
        sb.load_scene({"fluid": {"structure": "thixo"}})
    scene = sb.load_scene({"fluid": {"structure": "moore", "t_b": 0.4}})
    assert "fluid.structure" in scene.used and scene.remembers(scene.resolve())
    # t_b = 0 is the structure-free film: the scene has no state there
    scene = sb.load_scene({"fluid": {"structure": "moore", "t_b": 0.0}})
    assert not scene.remembers(scene.resolve())


def test_a_structure_broken_down_at_once_keeps_its_error_and_its_estimate_small():
    """At k_b = 1 the film's rate (~1e4 1/s) breaks the structure down in ~1e-4 s of a
    0.2 s ramp, to λ_s ~ 1e-4: the state's tolerance must be scaled by its start (1), not
    by its rate from rest times the path (~1e3: a state a thousand times too loose, W_D
    3.8e-6 off at rtol 1e-8 with an estimate of 3.9e-5).  A run a thousand times tighter
    is within the run's estimate, and that estimate, the companion run's difference, is
    within the few rtol LSODA's global error runs to against its local tolerance."""
    fluid = {"structure": "moore", "t_b": 0.5}
    r = sb.run({"fluid": fluid, "rtol": 1e-8})
    tight = sb.run({"fluid": fluid, "rtol": 1e-11})
    assert abs(r["W_D"] - tight["W_D"]) <= r["errors"]["W_D"]
    assert abs(r["W_D"] - tight["W_D"]) <= 1e-8 * r["W_D"]
    assert r["errors"]["W_D"] <= 1e-7 * r["W_D"]
