"""The derived odd symmetry of the fluid's M̄ in ψ̇, and the sine work it spares.

derive records, from the model's moment terms, in which arguments each generated
function is odd; sine_energy then takes a sine load's falling quarter to dissipate what
its rising quarter does instead of integrating it.  These tests check the claim three
ways: symbolically (and that a non-odd term is not claimed), on the generated code at
random points, and by integrating the falling quarter anyway.
"""
import numpy as np
import pytest

from scalebeam_sym.evaluators import registry
from scalebeam_sym.evaluators.backends import manifest
from scalebeam_sym.model.effects import EFFECTS
from scalebeam_sym.model.groups import tau_f
from scalebeam_sym.model.moment import is_odd_in, moment_term, odd_in
from scalebeam_sym.numerics import energy as en
from scalebeam_sym.symbols import psi, psidot
from samples import sample_values

#: group and parameter values swept by name (an effect takes those among its arguments)
SWEEP = dict(tau_f=0.22 * np.array([1.0, 10.0, 0.1]), tau_c=np.array([1250.0, 1.25e4, 10.0]),
             mu_ratio=0.01, m=np.array([0.05, 1.25, 3.0]))


@pytest.mark.paper
def test_fluid_terms_are_odd_in_the_rate_and_others_are_not_claimed():
    # every dissipated law of the registry is a viscous force (a film's drag, the
    # substrate's Kelvin–Voigt stress): odd in the rate; no stored term is
    for name in EFFECTS:
        expected = EFFECTS[name].kind == "dissipated"
        assert odd_in(name, psidot) is expected, name
    # a change to the model that breaks the symmetry is not claimed as odd
    broken = moment_term("fluid_carreau") + tau_f * psidot**2
    assert not is_odd_in(broken, psidot)
    assert not is_odd_in(psi**2, psidot)  # no rate at all


#: effects whose M̄ term derive has shown odd in ψ̇
ODD = [e for e in registry.effects().values() if "psidot" in e.odd_in]
#: the model's effects and generated functions as imported (laws a scene writes are
#: registered later in a test run)
MODEL = dict(EFFECTS)
FUNCTIONS = [e["name"] for e in manifest()]


def test_manifest_records_exactly_the_derived_symmetry():
    odd = {info.moment for name, info in registry.effects().items()
           if name in MODEL and odd_in(name, psidot)}
    assert odd == {e.moment for e in ODD} and odd
    for e in manifest():
        if e["name"] not in FUNCTIONS:
            continue
        expected = ["psidot"] if e["name"] in odd else []
        assert e["odd_in"] == expected, e["name"]


@pytest.mark.parametrize("info", ODD, ids=lambda e: e.name)
def test_generated_moment_is_odd_in_the_rate(info, backend):
    rng = np.random.default_rng(5)
    vals = sample_values()
    psi_v = rng.uniform(1e-4, 0.95 / vals["eta"], 2000)
    rate = 10 ** rng.uniform(-3, 3, 2000)
    plus = registry.call(backend, info.moment, vals, psi=psi_v, psidot=rate)
    minus = registry.call(backend, info.moment, vals, psi=psi_v, psidot=-rate)
    # the rate enters through ψ̇ and |ψ̇| only: the two must be exact negatives
    np.testing.assert_array_equal(minus, -plus)


@pytest.mark.parametrize("info", ODD, ids=lambda e: e.name)
def test_integrating_the_falling_quarter_gives_the_rising_one(info, backend, monkeypatch):
    effects = [e.name for e in registry.effects().values() if e.stored and e.default]
    effects.append(info.name)
    args = registry.args_of(info.moment)
    vals = {**sample_values(theta0=0.0), **{k: v for k, v in SWEEP.items() if k in args}}
    A = 0.9 / vals["eta"]
    mirrored = en.sine(effects, vals, A, 2.19, backend=backend.name)
    assert mirrored.stats["falling_quarter"] == "mirrors the rising one"
    monkeypatch.setattr(en, "falling_mirrors_rising", lambda info: False)
    both = en.sine(effects, vals, A, 2.19, backend=backend.name)
    assert both.stats["falling_quarter"] == "integrated"
    assert both.converged.all() and mirrored.converged.all()
    # two integrals of the same function on the same mesh: equal to rounding
    np.testing.assert_allclose(both.W_cycle, mirrored.W_cycle, rtol=1e-13)
    np.testing.assert_allclose(both.W_quarter, mirrored.W_quarter, rtol=1e-15)
    assert both.stats["integrand_evals"] > mirrored.stats["integrand_evals"]
