"""A scene's own law with memory ([fluid] model = "custom", lambda_M > 0): its Maxwell
film is the built-in one's form with the law's viscosity, through every load.

The law here is a Cross law, mu_inf + (mu_z - mu_inf)/(1 + Lambda*gamma_dot): finite at
rest and unlike any built-in law (its |gamma_dot| has a kink at rest, where a ring-down
restarts), so the film's functions are the scene's own; its viscosity at rest is its own
constant mu_z, not the model's mu0, so the modulus G = mu(0)/lambda_M is the law's.
"""
from __future__ import annotations

import numpy as np
import pytest

import scalebeam_sym as sb
from scalebeam_sym.errors import UserError
from scalebeam_sym.evaluators import backends
from scalebeam_sym.evaluators.registry import call
from scalebeam_sym.numerics import energy as en

#: the ramps' tolerance: at 1e-10 the Cross film's ramp at λ_M = 0.1 s misses by its
#: estimate (1.03 rtol) and cannot be rerun tighter (LSODA at its floor)
RTOL = 1e-9
PARAMS = {"mu_z": 2.0, "alpha_L": 0.01, "delta_L": 2e-4, "mu_inf": 0.01, "Lambda": 0.05}
CROSS = "mu_inf + (mu_z - mu_inf)/(1 + Lambda*gamma_dot)"
CARREAU = "mu_inf + (mu0 - mu_inf)*(1 + (Lambda*gamma_dot)**2)**((m - 1)/2)"


@pytest.fixture(scope="module")
def laws(law_cache):
    return law_cache


def _scene(lam: float, load: dict | None = None, law: str = CROSS, rtol=None, **extra):
    fluid = {"model": "custom", "viscosity": law, **PARAMS, "lambda_M": lam, **extra}
    return sb.load_scene({"fluid": fluid, **({"load": load} if load else {}),
                          **({"rtol": rtol} if rtol else {})})


def _ramp(scene, rtol=RTOL):
    v = scene.resolve()
    return en.ramp(scene.model_effects, v, v["psi_end"], rtol=rtol,
                   backend=scene.backend("numpy"))


def test_its_state_is_the_maxwell_stress_at_the_laws_viscosity(laws):
    """The generated function against the Maxwell equation put together from the law's
    own generated μ and the built-in film's rate: τ̇ = G (γ̇_s − τ/μ(γ̇)), G = μ(0)/λ_M,
    and dissipation/stored = 2G/μ(γ̇) (τ²/μ against τ²/2G per unit volume)."""
    lam = 0.1
    scene = _scene(lam)
    v, be = scene.resolve(), scene.backend("numpy")
    memory = scene.infos[-1].memory.at(v)
    assert memory is not None and memory.state == ("tau_film",)
    law_fn = scene.custom[0][3]
    rng = np.random.default_rng(7)
    psi = rng.uniform(0.01, 0.9 * v["psi_lock"], 40)
    psidot = rng.choice([-1.0, 1.0], 40) * 10.0 ** rng.uniform(-1, 1, 40)
    tau = rng.uniform(-50.0, 50.0, 40)
    out = call(be, memory.function, v, psi=psi, psidot=psidot, tau_film=tau)
    rates = dict(zip(be.entry(memory.function)["outputs"], out))
    gamma = np.asarray(call(be, backends.model_section()["film_lever"]["rate"], v, psi=psi,
                            psidot=psidot), float)
    mu = np.asarray(call(be, law_fn, v, gamma_dot=gamma), float)
    G = float(call(be, law_fn, v, gamma_dot=0.0)) / lam
    assert G == pytest.approx(PARAMS["mu_z"] / lam, rel=1e-15)
    expected = G * (np.sign(psidot) * gamma - tau / mu)
    assert np.allclose(rates["dtau_film_dt"], expected, rtol=1e-12, atol=0)
    assert np.allclose(rates["dissipation"] / rates["stored"], 2 * G / mu, rtol=1e-12)
    # the same with the law's μ at rest for its μ misses (the law thins with the rate)
    newtonian = G * (np.sign(psidot) * gamma - tau / PARAMS["mu_z"])
    assert np.max(np.abs(rates["dtau_film_dt"] - newtonian) / np.abs(expected)) > 1e-3
    # and the model's μ0 (its default, the scene does not set it) is no part of it
    assert "mu0" not in memory.args and "fluid.mu0" not in scene.used


def test_a_law_written_like_a_builtin_one_has_its_memory(laws):
    """The Carreau law written in the scene and the built-in Carreau film, both with
    λ_M = 0.1 s: the same ramp to 1e-12."""
    carreau = {"mu0": 1.0, "alpha_L": 0.01, "delta_L": 2e-4, "mu_inf": 0.01, "Lambda": 0.05,
               "m": 0.5, "lambda_M": 0.1}
    own = _ramp(sb.load_scene({"fluid": {"model": "custom", "viscosity": CARREAU,
                                         **carreau}}))
    builtin = sb.load_scene({"fluid": {"model": "carreau", **carreau}})
    ref = _ramp(builtin)
    for q in ("W_D", "U_film", "U_el", "RED"):
        a, b = float(getattr(own, q)), float(getattr(ref, q))
        assert b > 0 and abs(a - b) <= 1e-12 * b, (q, a, b)


def test_no_memory_is_the_laws_viscous_film_to_1e_8(laws):
    viscous, near = _ramp(_scene(0.0)), _ramp(_scene(1e-13))
    for q in ("W_D", "U_el", "RED"):
        a, b = float(getattr(viscous, q)), float(getattr(near, q))
        assert abs(b - a) <= 1e-8 * abs(a), (q, a, b)
    assert bool(near.converged) and float(near.U_film) < 1e-10 * float(near.U_el)


@pytest.mark.parametrize("lam", [0.1, 3.0])
def test_work_on_the_laws_film_is_its_stored_plus_dissipated_energy(laws, lam):
    e = _ramp(_scene(lam))
    assert e.state_balance <= 10 * RTOL
    assert bool(e.converged) and float(e.U_film) > 0
    assert float(e.W_D_error) <= RTOL * float(e.W_D)


def test_a_point_that_misses_its_tolerance_is_run_once_more_tighter(laws, monkeypatch):
    """At rtol 1e-8 the Cross film's ramp at λ_M = 0.1 s has an estimate of 1.29 rtol at
    first; run again at a tenth of rtol it meets rtol, its balance with it.  Tamper:
    without the tighter pass (its share 1) it is reported not converged."""
    from scalebeam_sym.numerics import memory_paths as mp

    e = _ramp(_scene(0.1), rtol=1e-8)
    assert bool(e.converged) and float(e.W_D_error) <= 1e-8 * float(e.W_D)
    assert e.state_balance <= 1e-7
    monkeypatch.setattr(mp, "RETIGHTEN", 1.0)
    assert not bool(_ramp(_scene(0.1), rtol=1e-8).converged)


def test_no_tighter_pass_where_it_could_not_tell_its_error():
    """At rtol 1e-10 a tenth of it puts the run and its companion at LSODA's floor, the
    same relative tolerance (their absolute ones alone apart): their difference would not
    measure the tighter rtol's error, so there is no such pass."""
    from scalebeam_sym.numerics import memory as mem
    from scalebeam_sym.numerics import memory_paths as mp

    assert mp._passes(1e-8) == (1e-8, 1e-8 * mp.RETIGHTEN)
    assert mp._passes(1e-10) == (1e-10,)
    assert mem.companion_resolves(1e-10) and not mem.companion_resolves(1e-11)


def test_a_sine_with_the_laws_memory_is_on_its_cycle(laws):
    """πA² M_loss = W_cycle within the errors on the periodic cycle, and the film stores
    what it does not dissipate (λ_M → 0 on a sine is the built-in films' test: a λ_M of
    1e-12 s is a stiff state, minutes of a Python right-hand side here)."""
    sine = {"kind": "sine", "omega_ratio": 1.0}
    viscous = sb.run(_scene(0.0, sine)).scalars
    r = sb.run(_scene(0.2, sine)).scalars
    A = _scene(0.2, sine).resolve()["amplitude"]
    err = r["errors"]
    assert np.pi * A**2 * r["M_loss"] == pytest.approx(
        r["W_cycle"], abs=np.pi * A**2 * err["M_loss"] + err["W_cycle"])
    assert r["converged"] is True and r["W_cycle"] < viscous["W_cycle"]
    assert r["U_film"] > 0


@pytest.mark.slow
def test_a_ring_down_with_the_laws_memory_closes_its_balance(laws):
    """Two periods of free vibration, the film's stress at every node: kinetic + stored
    (beam, scales, film) + dissipated is the start's energy to 10 × rtol, and the span
    quadrature's estimate met its tolerance (a tenth of rtol: the panels are doubled
    until it does, with state as without)."""
    rtol = 1e-8
    free = {"kind": "free", "periods": 2}
    r = sb.run(_scene(0.1, free, rtol=rtol)).scalars
    assert r["converged"] is True and 0 < r["energy_error"] <= 10 * rtol
    assert r["quadrature_error"] <= 0.1 * rtol
    viscous = sb.run(_scene(0.0, free, rtol=rtol)).scalars
    assert viscous["converged"] is True


@pytest.mark.parametrize("fluid, key, value, why", [
    ({"viscosity": "K_fl*gamma_dot**(n_fl - 1)", "K_fl": 1.0, "n_fl": 0.5,
      "lambda_M": 0.3}, "fluid.lambda_M", 0.3,
     "has no state: structure is the built-in laws' only (mu_inf + (mu(0) - mu_inf)"
     "*lambda_s); memory needs a viscosity finite at rest as written"),
    ({"viscosity": CROSS, **PARAMS, "structure": "moore", "t_b": 0.5}, "fluid.t_b", 0.5,
     "has no such state: structure is the built-in laws' only"),
    ({"viscosity": CROSS, **PARAMS, "structure": "moore", "t_b": 0.0}, "fluid.structure",
     "moore", "has no such state: structure is the built-in laws' only"),
])
def test_a_state_the_law_cannot_have_is_refused_by_its_key(laws, fluid, key, value, why):
    """Memory needs μ finite at rest (a stress relaxing at τ/μ(0)): a power law has
    none; no scene's law has structure (μ∞ + (μ0 − μ∞) λ_s is the built-in laws')."""
    with pytest.raises(UserError) as info:
        sb.load_scene({"fluid": {"model": "custom", "alpha_L": 0.01, "delta_L": 2e-4,
                                 **fluid}})
    assert info.value.key == key and info.value.value == value
    assert why in str(info.value) and "\n" not in str(info.value)
