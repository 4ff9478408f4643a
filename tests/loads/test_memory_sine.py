"""A sine with a film with memory: its periodic cycle (by shooting), the viscous film's
results as lambda_M -> 0, the Maxwell element's moduli in the linear limit, the first
harmonic against the dissipation, and the scene's results."""
from __future__ import annotations

import math

import numpy as np
import pytest

import scalebeam_sym as sb
from scalebeam_sym.evaluators import reference as ref
from scalebeam_sym.numerics.memory_paths import periodic_cycle

SINE = {"kind": "sine", "omega_ratio": 1.0}
QUANTITIES = ("W_quarter", "W_cycle", "U_el", "loss_factor", "M_storage", "M_loss",
              "tan_delta", "RED_cycle")


def test_no_memory_is_the_viscous_film_to_1e_8(backend):
    viscous = sb.run({"load": SINE}, backend=backend).scalars
    near = sb.run({"load": SINE, "fluid": {"lambda_M": 1e-12}}, backend=backend).scalars
    for q in QUANTITIES:
        assert near[q] == pytest.approx(viscous[q], rel=1e-8, abs=0), q
    # relaxed within the disengaged half: a start from rest is already periodic
    assert near["converged"] is True and near["transient_cycles"] == 0


def test_the_first_harmonic_carries_the_dissipated_energy():
    """πA² M_loss = ∮ M̄ dψ = W_cycle on the periodic cycle: the harmonic (∫ M̄ cos φ) and
    the dissipation (∫ τ²/μ dt) are integrated apart; the film's stored energy returns."""
    r = sb.run({"load": SINE, "fluid": {"lambda_M": 0.2}}).scalars
    A = sb.load_scene({"load": SINE}).resolve()["amplitude"]
    err = r["errors"]
    assert math.pi * A**2 * r["M_loss"] == pytest.approx(
        r["W_cycle"], abs=math.pi * A**2 * err["M_loss"] + err["W_cycle"])
    assert r["converged"] is True
    viscous = sb.run({"load": SINE}).scalars
    # memory moves the loss into storage: less loss, more storage, smaller tan δ
    assert r["W_cycle"] < viscous["W_cycle"] and r["tan_delta"] < viscous["tan_delta"]
    assert r["U_film"] > 0 and r["De"] == pytest.approx(0.2 * r["omega_n"], rel=1e-15)


@pytest.mark.parametrize("lam_omega", [pytest.param(0.3, marks=pytest.mark.slow), 1.0,
                                       pytest.param(4.0, marks=pytest.mark.slow)])
def test_small_cycles_about_an_engaged_state_are_the_maxwell_elements(lam_omega):
    """ψ = ψ0 + a sin ωt with the scales engaged throughout, a ≪ ψ0: the film's first
    harmonic is the lever K_s(ψ0) times the Maxwell element's stress on the strain
    γ = (η/δ_L) r̄'(ψ0) a sin ωt, G' = Gλ²ω²/(1 + λ²ω²), G'' = Gλω/(1 + λ²ω²), to
    1e-8 (the linearization's error is O(a²)); tan δ = 1/(λω)."""
    scene = sb.load_scene({})
    info = scene.infos[-1]
    lam, omega, psi0, a = 0.3, lam_omega / 0.3, 0.1, 1e-7
    v = {**scene.resolve(), "lambda_M": lam}
    law = info.memory.at(v)
    names = ref.arguments(law.function)
    outs = ref.outputs(law.function)

    def at(**given):
        vals = {**v, **given}
        return dict(zip(outs, ref.reference(law.function, *(vals[k] for k in names))))
    K_s = float(at(psi=psi0, psidot=0.0, tau_film=1.0)["Mbar"])
    G = v["mu0"] / lam
    rate = float(at(psi=psi0, psidot=1.0, tau_film=0.0)["dtau_film_dt"]) / G  # γ̇_s/ψ̇
    strain = rate * a
    x = lam * omega
    storage = K_s * G * x**2 / (1 + x**2) * strain
    loss = K_s * G * x / (1 + x**2) * strain

    T = 2 * math.pi / omega
    run, mult, _, _ = periodic_cycle(
        sb.get_backend("auto"), law, v,
        lambda t: psi0 + a * np.sin(omega * np.asarray(t, float)),
        lambda t: a * omega * np.cos(omega * np.asarray(t, float)),
        [(0.0, T, True)], rtol=1e-11, state_scale=[v["mu0"] * rate * a * omega],
        energy_scale=K_s * G * strain * a * omega * T,
        weights=(lambda t: omega * math.sin(omega * t), lambda t: omega * math.cos(omega * t)))
    n = len(law.state)
    S, L = run.ends[-1][n + 2] / math.pi, run.ends[-1][n + 3] / math.pi
    assert S == pytest.approx(storage, rel=1e-8)
    assert L == pytest.approx(loss, rel=1e-8)
    assert L / S == pytest.approx(1 / x, rel=1e-8)
    # the cycle map's multiplier by differences: to its absolute accuracy, rtol/1e-3
    assert mult == pytest.approx(math.exp(-T / lam), abs=1e-7)


def test_a_sweep_of_the_loss_factor_with_memory():
    r = sb.sweep({"load": SINE, "fluid": {"lambda_M": 0.05}},
                 vary={"omega_ratio": [0.5, 2.0]})
    memory = np.asarray(r.results["loss_factor"])
    viscous = np.asarray(sb.sweep({"load": SINE}, vary={"omega_ratio": [0.5, 2.0]})
                         .results["loss_factor"])
    assert np.all(np.asarray(r.results["converged"]))
    # the memory costs more loss the faster the cycle (De = λ_M Ω grows)
    assert np.all(memory < viscous)
    assert memory[1] / viscous[1] < memory[0] / viscous[0]


@pytest.mark.parametrize("lam", [0.02, 0.5])
def test_over_the_periodic_cycle_work_is_stored_plus_dissipated(lam):
    """The run's own accumulations: the work done on the film over the cycle equals what
    it dissipated plus what its stored energy changed (≈ 0 on the periodic cycle)."""
    from scalebeam_sym.numerics import energy as en

    scene = sb.load_scene({"load": SINE})
    v = {**scene.resolve(), "lambda_M": lam}
    e = en.sine(scene.model_effects, v, v["amplitude"], v["omega"], rtol=1e-10,
                backend="numpy")
    (st,) = e.state_terms.values()
    assert st.balance <= 10 * 1e-10
    assert bool(st.converged) and float(st.W_cycle) > 0
