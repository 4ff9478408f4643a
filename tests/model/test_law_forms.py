"""The forms of a scene's law (model/law_forms.py): judged by the stress, finite limits at
rest, full precision near them, and poles found where sampling would miss them.

Tolerance: 1e-14 relative (about 45 ulps).  Each form is a handful of correctly rounded
operations on a law whose condition number in the rate is about 1, and a series branch is
used only where its first omitted term is below 2^-53 of its leading one; the plain
1 − exp(−Mγ̇) in double precision is off by 1e-16/(Mγ̇), 1e-4 relative at γ̇ = 1e-14, so
the tolerance fails a form that cancels.
"""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from law_cases import LAWS, RATES, near_switch, parsed, reference, relative_error
from scalebeam_sym.model.custom_law import CustomLawError, check_viscosity, parse_viscosity
from scalebeam_sym.model.law_forms import finite_form, rest_limit, singular_points, stress

TOL = 1e-14


def _numpy(name, what):
    law, values = parsed(name)
    g = law.variable
    expr = law.expr if what == "mu" else stress(law.expr, g)
    form = finite_form(expr, g).expr
    f = sp.lambdify([g, *(law.symbol(k) for k in law.parameters)], form, "numpy")
    args = [values[k] for k in law.parameters]
    return lambda r: np.broadcast_to(f(np.asarray(r, float), *args), np.shape(r))


@pytest.mark.parametrize("what", ["mu", "tau"])
@pytest.mark.parametrize("name", list(LAWS))
def test_the_forms_hold_to_the_plain_law_at_50_digits(name, what):
    rates = np.concatenate((RATES, near_switch(name)))
    with np.errstate(all="ignore"):
        got = np.asarray(_numpy(name, what)(rates), float)
    want = reference(name, rates, what)
    err = relative_error(got, want)
    assert err.max() <= TOL, (rates[err.argmax()], got[err.argmax()], want[err.argmax()])


def test_the_plain_form_would_fail_the_tolerance():
    # the tamper check: the law as written, evaluated plainly in double precision,
    # cancels near rest and is NaN at it
    law, values = parsed("Bingham-Papanastasiou")
    g = law.variable
    f = sp.lambdify([g, *(law.symbol(k) for k in law.parameters)], law.expr, "math")
    args = [values[k] for k in law.parameters]
    rates = np.array([1e-14, 1e-12])
    got = np.array([f(r, *args) for r in rates])
    assert relative_error(got, reference("Bingham-Papanastasiou", rates)).max() > 1e-6


@pytest.mark.parametrize("name", list(LAWS))
def test_the_stress_is_finite_at_rest_and_the_law_passes_the_check(name):
    law, values = parsed(name)
    tau0 = rest_limit(stress(law.expr, law.variable), law.variable)
    # 0, or the yield stress where the law has one unregularized (the 50-digit limit)
    (want,) = reference(name, [0.0], "tau")
    assert tau0 is not None and float(tau0.xreplace(
        {law.symbol(k): v for k, v in values.items()})) == want
    assert check_viscosity(law, values, 1e6) is None


def test_bingham_papanastasiou_has_its_finite_limit_at_rest():
    law, values = parsed("Bingham-Papanastasiou")
    mu = _numpy("Bingham-Papanastasiou", "mu")
    with np.errstate(invalid="ignore", divide="ignore"):  # the full form's 0/0, not taken
        at_rest = mu(np.array([0.0]))[0]
    assert at_rest == values["mu_p"] + values["tau_y"] * values["M_fl"]


def test_a_pole_inside_the_reached_rates_is_refused_where_a_grid_misses_it():
    law = parse_viscosity("mu0*(1 + 1/abs(gamma_dot - 10))", {"mu0": 1.0})
    assert singular_points(law.expr, law.variable) == (10,)
    reach = 3e4
    with pytest.raises(CustomLawError) as info:
        check_viscosity(law, {"mu0": 1.0}, reach)
    line = str(info.value)
    assert "not finite at gamma_dot = 10 1/s" in line and "valid: mu > 0 and tau" in line
    assert "\n" not in line
    # the check's grid alone misses it: 10 is no grid point, and μ on it is below 100·μ0
    grid = np.geomspace(1e-9 * reach, reach, 400)
    assert not np.any(grid == 10.0)
    assert np.max(1 + 1 / np.abs(grid - 10)) < 100
    # out of the reached range, the same law runs
    assert check_viscosity(law, {"mu0": 1.0}, 5.0) is None


def test_a_pole_that_moves_with_a_parameter_is_found_for_each_value():
    law = parse_viscosity("mu0*(1 + 1/(gamma_dot - c_fl)**2)", {"mu0": 1.0, "c_fl": 3.0})
    assert singular_points(law.expr, law.variable) == (law.symbol("c_fl"),)
    with pytest.raises(CustomLawError, match="not finite at gamma_dot = 3 1/s"):
        check_viscosity(law, {"mu0": 1.0, "c_fl": 3.0}, 100.0)
    with pytest.raises(CustomLawError, match="not finite at gamma_dot = 77.7 1/s"):
        check_viscosity(law, {"mu0": 1.0, "c_fl": 77.7}, 100.0)


@pytest.mark.parametrize("text, fragment", [
    ("mu0/gamma_dot**2", "the stress mu*gamma_dot is not finite at gamma_dot = 0 1/s"),
    ("log(gamma_dot)", "not positive and finite at gamma_dot = 0 1/s (value -inf)"),
    ("mu0*(1 - gamma_dot)", "not positive and finite at gamma_dot = 1"),
])
def test_refusals_name_the_rate_what_fails_and_the_valid_range(text, fragment):
    with pytest.raises(CustomLawError) as info:
        check_viscosity(parse_viscosity(text, {"mu0": 1.0}), {"mu0": 1.0}, 100.0)
    line = str(info.value)
    assert line.startswith("fluid.viscosity: ") and fragment in line, line
    assert line.endswith("valid: mu > 0 and tau = mu*gamma_dot finite for 0 <= gamma_dot "
                         "<= 100 1/s")


def test_a_constant_stress_runs_and_an_expm1_form_does_not_overflow():
    law = parse_viscosity("mu0/gamma_dot", {"mu0": 1.0})
    assert check_viscosity(law, {"mu0": 1.0}, 1e6) is None
    # exp(-x)*expm1(x) would be inf*0 at M γ̇ > 709: the form is -expm1(-x)
    g = sp.Symbol("gamma_dot", nonnegative=True)
    a, b = sp.symbols("tau_y M", positive=True)
    tau = stress(a * (1 - sp.exp(-b * g)) / g, g)
    assert not tau.has(sp.exp) and float(tau.subs({a: 1, b: 1e3, g: 1e6})) == 1.0
