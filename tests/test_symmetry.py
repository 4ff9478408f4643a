"""The derived odd symmetry of the fluid's M̄ in ψ̇, and the sine work it spares.

derive records, from the model's moment terms, in which arguments each generated
function is odd; sine_energy then takes a sine load's falling quarter to dissipate what
its rising quarter does instead of integrating it.  These tests check the claim three
ways: symbolically (and that a non-odd term is not claimed), on the generated code at
random points, and by integrating the falling quarter anyway.
"""
import numpy as np
import pytest

from scalebeam_sym.backends import manifest
from scalebeam_sym.model.effects import EFFECTS
from scalebeam_sym.model.groups import tau_f
from scalebeam_sym.model.moment import is_odd_in, moment_term, odd_in
from scalebeam_sym.numerics import energy as en
from scalebeam_sym.symbols import psi, psidot

SWEEP = dict(tau_f=0.22 * np.array([1.0, 10.0, 0.1]), tau_c=np.array([1250.0, 1.25e4, 10.0]),
             mu_ratio=0.01, m=np.array([0.05, 1.25, 3.0]))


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


def test_manifest_records_exactly_the_derived_symmetry():
    for e in manifest():
        dissipated = e["name"].startswith("Mbar_") and e["name"][5:] in EFFECTS and \
            EFFECTS[e["name"][5:]].kind == "dissipated"
        expected = ["psidot"] if dissipated or e["name"].startswith("Mbar_fluid_") else []
        assert e["odd_in"] == expected, e["name"]


def test_generated_fluid_moment_is_odd_in_the_rate(backend):
    rng = np.random.default_rng(5)
    psi_v = rng.uniform(1e-4, 0.19, 2000)
    rate = 10 ** rng.uniform(-3, 3, 2000)
    args = (psi_v, 5.0)
    for name, pars in (("Mbar_fluid_newtonian", (0.22,)),
                       ("Mbar_fluid_carreau", (0.22, 1250.0, 0.01, 1.25))):
        f = getattr(backend, name)
        plus, minus = f(*args, rate, *pars), f(*args, -rate, *pars)
        # the rate enters through ψ̇ and |ψ̇| only: the two must be exact negatives
        np.testing.assert_array_equal(minus, -plus)


@pytest.mark.parametrize("fluid", ["newtonian", "carreau"])
def test_integrating_the_falling_quarter_gives_the_rising_one(fluid, backend, monkeypatch):
    kw = dict(SWEEP) if fluid == "carreau" else {"tau_f": SWEEP["tau_f"]}
    mirrored = en.sine_energy(5.0, 0.0, 0.18, 2.19, 0.178, fluid=fluid, backend=backend.name,
                              **kw)
    assert mirrored.stats["falling_quarter"] == "mirrors the rising one"
    monkeypatch.setattr(en, "falling_mirrors_rising", lambda info: False)
    both = en.sine_energy(5.0, 0.0, 0.18, 2.19, 0.178, fluid=fluid, backend=backend.name,
                          **kw)
    assert both.stats["falling_quarter"] == "integrated"
    assert both.converged.all() and mirrored.converged.all()
    # two integrals of the same function on the same mesh: equal to rounding
    np.testing.assert_allclose(both.W_cycle, mirrored.W_cycle, rtol=1e-13)
    np.testing.assert_allclose(both.W_quarter, mirrored.W_quarter, rtol=1e-15)
    assert both.stats["integrand_evals"] > mirrored.stats["integrand_evals"]
