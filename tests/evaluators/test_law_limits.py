"""Laws with μ → ∞ or 0/0 at rest, derived and generated: their μ and stress τ = μ·γ̇ on
NumPy and C against the plain law at 50 digits (tests/law_cases.py), M̄ finite at ψ = 0 and
ψ̇ = 0, scenes that run, and a pole inside the reached rates refused, never converged.

Tolerance 1e-14 relative, as in tests/model/test_law_forms.py (the plain cancelling form
is off by 1e-4 at γ̇ = 1e-14 and NaN at rest; a truncated series past its switch by more
than 2^-53).
"""
from __future__ import annotations

import numpy as np
import pytest

from law_cases import LAWS, RATES, near_switch, reference, relative_error

pytestmark = pytest.mark.slow

TOL = 1e-14
FILM = {"alpha_L": 0.01, "delta_L": 2e-4}


@pytest.fixture(scope="module")
def derived(law_cache):
    from scalebeam_sym.evaluators import laws

    return {name: laws.ensure("fluid", text, values) for name, (text, values) in LAWS.items()}


def _backends(law):
    out = {"numpy": law.overlay.numpy}
    if law.overlay.c is not None:
        out["c"] = law.overlay.c
    return out


def _call(fns, law, name, values, **given):
    args = law.overlay.functions[name]["args"]
    with np.errstate(all="ignore"):
        return np.asarray(fns[name](*(given[a] if a in given else values[a] for a in args)),
                          float)


@pytest.mark.parametrize("what", ["law", "stress"])
@pytest.mark.parametrize("name", list(LAWS))
def test_generated_mu_and_stress_hold_to_50_digits(derived, name, what):
    law = derived[name]
    values = LAWS[name][1]
    fname = what + law.function[len("law"):]
    rate_arg = law.overlay.functions[fname]["args"][0]
    rates = np.concatenate((RATES, near_switch(name)))
    want = reference(name, rates, "mu" if what == "law" else "tau")
    seen = []
    for be, fns in _backends(law).items():
        got = np.broadcast_to(_call(fns, law, fname, values, **{rate_arg: rates}), rates.shape)
        err = relative_error(got, want)
        assert err.max() <= TOL, (be, rates[err.argmax()], got[err.argmax()], want[err.argmax()])
        seen.append(be)
    assert "numpy" in seen


@pytest.mark.parametrize("name", list(LAWS))
def test_the_film_term_is_finite_at_rest_and_zero_where_the_stress_vanishes(derived, name):
    from scalebeam_sym.scene.scene import load_scene

    law = derived[name]
    text, params = LAWS[name]
    vals = load_scene({"fluid": {"model": "custom", "viscosity": text, **params,
                                 **FILM}}).resolve()
    mbar = f"Mbar_{law.info.name}"
    psi = np.array([0.0, 0.05, 0.1])
    for be, fns in _backends(law).items():
        still = _call(fns, law, mbar, vals, psi=psi, psidot=np.zeros(3))
        np.testing.assert_array_equal(still, 0.0)   # ψ̇ = 0: τ(0) = 0 for these laws
        moving = _call(fns, law, mbar, vals, psi=psi, psidot=np.full(3, 0.5))
        assert np.all(np.isfinite(moving)) and np.all(moving[1:] > 0), (be, moving)
        assert np.isfinite(_call(fns, law, mbar, vals, psi=np.zeros(1),
                                 psidot=np.full(1, 1e-300))).all()


@pytest.mark.parametrize("name", list(LAWS))
def test_scenes_with_these_laws_run_and_converge(derived, name):
    from scalebeam_sym.analysis.run import run

    text, params = LAWS[name]
    fluid = {"model": "custom", "viscosity": text, **params, **FILM}
    ramp = run({"fluid": fluid})
    assert ramp.scalars["converged"] and ramp.scalars["W_D"] > 0
    assert np.all(np.isfinite(ramp.curves["Mbar"]))
    sine = run({"fluid": fluid, "load": {"kind": "sine", "omega_ratio": 1.0}})
    assert sine.scalars["converged"] and sine.scalars["W_cycle"] > 0


POLE = "mu0*(1 + 1/abs(gamma_dot - c_fl))"


def test_a_pole_in_the_reached_rates_is_refused_and_out_of_them_runs(law_cache, monkeypatch):
    from scalebeam_sym.analysis.run import run
    from scalebeam_sym.errors import InputError
    from scalebeam_sym.evaluators import laws
    from scalebeam_sym.scene.scene import load_scene

    fluid = {"model": "custom", "viscosity": POLE, "mu0": 1.0, "c_fl": 10.0, **FILM}
    with pytest.raises(InputError) as info:
        load_scene({"fluid": fluid}).resolve()
    line = str(info.value)
    assert line.startswith("fluid.viscosity: the stress mu*gamma_dot is not finite at "
                           "gamma_dot = 10 1/s") and "valid: mu > 0" in line, line
    assert "\n" not in line
    # beyond the rates the ramp reaches, the same law (the same cache entry) runs
    far = run({"fluid": {**fluid, "c_fl": 1e9}})
    assert far.scalars["converged"]
    # the tamper check: without SymPy's singular rates the grid misses the pole, and the
    # scene would run on a law with a pole inside its range
    monkeypatch.setattr(laws, "_singular_rates", lambda *a, **k: None)
    load_scene({"fluid": fluid}).resolve()


#: its Papanastasiou rise (M = 100 s, the stress reaching tau_y within 0.01 1/s) is
#: nearly a jump just off rest, which steps straddle: at the default rtol its error
#: estimates miss their bound, and the run says so (below)
NEAR_JUMP = "HBP n=1.5"


@pytest.mark.parametrize("name", [n for n in LAWS if n != NEAR_JUMP])
def test_free_vibrations_with_these_laws_converge_compiled_and_in_python(derived, name):
    from scalebeam_sym.analysis.run import run
    from scalebeam_sym.loads import ringdown
    from scalebeam_sym.scene.scene import load_scene

    text, params = LAWS[name]
    raw = {"fluid": {"model": "custom", "viscosity": text, **params, **FILM},
           "load": {"kind": "free", "periods": 3}}
    scene = load_scene(raw)
    v = scene.resolve()
    be = scene.backend("auto")
    fast = ringdown.ring_down(scene, v, be)
    ref = ringdown.ring_down(scene, v, be, compiled=False)
    assert fast.model.nonlinear_rate  # restarted at the extrema, tighter steps
    tol = ringdown.ENERGY_ERROR_FACTOR * scene.rtol
    assert ringdown.balanced(fast, scene.rtol) and ringdown.balanced(ref, scene.rtol)
    assert fast.peak_t.size == ref.peak_t.size >= 2 * 3 + 1  # a stiffer beam: more
    assert np.max(np.abs(fast.peak_psi - ref.peak_psi)) <= tol * float(v["amplitude"])
    r = run(raw)
    assert r.scalars["converged"] is True, r.notes


def test_without_the_restarts_at_rest_a_yield_stress_ring_down_misses_its_bounds(
        derived, monkeypatch):
    # the tamper check of the test above: the film's kink at zero rate straddled by steps
    from scalebeam_sym.analysis.run import run
    from scalebeam_sym.loads import ringdown
    from scalebeam_sym.numerics import vibration

    monkeypatch.setattr(ringdown, "NONLINEAR_RATE_FACTOR", 1.0)
    init = vibration.ModalModel.__post_init__

    def smooth(self):
        init(self)
        self.nonlinear_rate = False
    monkeypatch.setattr(vibration.ModalModel, "__post_init__", smooth)
    text, params = LAWS["HBP n=0.5"]
    r = run({"fluid": {"model": "custom", "viscosity": text, **params, **FILM},
             "load": {"kind": "free", "periods": 3}})
    assert r.scalars["converged"] is False


def test_a_near_jump_just_off_rest_is_not_claimed_converged(derived):
    from scalebeam_sym.analysis.run import run

    text, params = LAWS[NEAR_JUMP]
    r = run({"fluid": {"model": "custom", "viscosity": text, **params, **FILM},
             "load": {"kind": "free", "periods": 3}})
    if r.scalars["converged"]:
        assert r.scalars["error_estimate"] <= 10 * r.meta["rtol"]
    else:
        assert any("error estimates" in n or "energy balance" in n for n in r.notes)


@pytest.mark.parametrize("name", list(LAWS))
def test_a_sweep_over_a_constant_runs_on_both_backends_alike(derived, name):
    from scalebeam_sym.sweeps.driver import sweep

    text, params = LAWS[name]
    const = sorted(params)[0]
    scene = {"fluid": {"model": "custom", "viscosity": text, **params, **FILM}}
    got = {}
    for be in ("numpy", "c"):
        out = sweep(scene, {const: [params[const], 1.25 * params[const]]}, backend=be,
                    workers=1)
        assert np.all(out.results["converged"]), (name, be)
        got[be] = np.asarray(out.results["W_D"], float)
    # the same quadrature of the same law on two backends: their rounding, amplified by
    # at most the adaptive meshes' tolerance (rtol 1e-10)
    assert np.allclose(got["c"], got["numpy"], rtol=1e-10, atol=0), (name, got)


#: a yield stress that holds the default scene's beam at its release (the friction of
#: the engaged film exceeds the restoring moment at psi_mid = 0.15)
HOLDING = {"model": "custom", "viscosity": "mu_p + tau_y/gamma_dot", "mu_p": 0.125,
           "tau_y": 1.5e5, **FILM}


def test_a_yield_stress_that_holds_the_beam_keeps_it_at_rest_on_both_paths(derived):
    from scalebeam_sym.analysis.run import run
    from scalebeam_sym.loads import ringdown
    from scalebeam_sym.scene.scene import load_scene

    raw = {"fluid": HOLDING, "load": {"kind": "free", "periods": 4}}
    scene = load_scene(raw)
    v = scene.resolve()
    be = scene.backend("auto")
    for compiled in (True, False):
        rd = ringdown.ring_down(scene, v, be, compiled=compiled)
        assert "came to rest at t = 0 s" in rd.status and ringdown.integrated(rd)
        assert np.all(rd.psi_mid == rd.psi_mid[0]) and rd.t.size == 4 * 40 + 1
        assert rd.energy_error == 0.0
    r = run(raw)
    assert r.scalars["converged"] is True and any("came to rest" in n for n in r.notes)
    # a tenth of that yield stress does not hold it: it swings
    low = run({"fluid": {**HOLDING, "tau_y": 1.5e4}, "load": {"kind": "free", "periods": 4}})
    assert low.scalars["converged"] and np.ptp(low.curves["psi_mid"]) > 0.1
