"""Every function a scene's law may call, printed in NumPy and C, against mpmath.

Each law is parsed as a scene gives it, made into the law function a scene's derive emits
(derive.custom), printed by the NumPy and C backends into one module and one library, and
evaluated at shear rates 0 and 1e-6..1e6 1/s.  The reference is the plain law written
again below with mpmath at 50 digits, not anything derived by the code under test.
"""
from __future__ import annotations

import ast
import ctypes
import importlib.util
from dataclasses import replace
from types import SimpleNamespace

import mpmath as mp
import numpy as np
import pytest

from scalebeam_derive.backends import CBackend, CConfig, NumpyBackend, manifest
from scalebeam_derive.custom import _law_specs, numpy_config
from scalebeam_derive.pipeline import lower_named
from scalebeam_derive.spec import FunctionSpec, _checked
from scalebeam_sym.model.custom_law import ALLOWED_FUNCTIONS, parse_viscosity
from scalebeam_sym.symbols import psi

from conftest import have_compiler

mp.mp.dps = 50

#: rates 0 and 1e-6..1e6 1/s, 12 points a decade (plus the switch points of the laws)
RATES = np.concatenate(([0.0], np.geomspace(1e-6, 1e6, 145), [10.0, 1e3]))
#: Every law is a few (< ~15) operations on exact double inputs, each within ~1 ulp (IEEE
#: arithmetic; glibc's and NumPy's libm calls are within 1-2 ulp), and none amplifies a
#: rounding by more than ~10 at these values (no cancellation: the expm1 and log1p laws are
#: the ones that would cancel written with exp and log).  That bounds the error near
#: 15·2·10·1.1e-16 ≈ 3e-14; 1e-13 keeps a margin of 3, while exp(x) − 1 for expm1(x) is off
#: by 1e-10 at x = 1e-6 and a wrong branch or function by far more.
RTOL = 1e-13

M = mp.mpf


def _f(x):
    return M(float(x))


# (id, text, parameters, the same law in mpmath: f(rate, parameters))
LAWS = [
    ("min", "min(mu_max, K*gamma_dot**(n_fl - 1))", dict(mu_max=30.0, K=0.5, n_fl=0.4),
     lambda g, p: min(p["mu_max"], p["K"] * mp.power(g, p["n_fl"] - 1))),
    ("min3", "min(mu_max, K*gamma_dot**(n_fl - 1), mu0*(1 + gamma_dot))",
     dict(mu_max=30.0, K=0.5, n_fl=0.4, mu0=0.02),
     lambda g, p: min(p["mu_max"], p["K"] * mp.power(g, p["n_fl"] - 1), p["mu0"] * (1 + g))),
    ("max", "max(mu_inf, K*gamma_dot**(n_fl - 1))", dict(mu_inf=0.01, K=0.5, n_fl=0.4),
     lambda g, p: max(p["mu_inf"], p["K"] * mp.power(g, p["n_fl"] - 1))),
    ("abs", "mu0 + c*abs(gamma_dot - g1)", dict(mu0=0.1, c=0.25, g1=10.0),
     lambda g, p: p["mu0"] + p["c"] * abs(g - p["g1"])),
    ("sign", "mu0*(1.5 + 0.5*sign(gamma_dot - g1))", dict(mu0=0.1, g1=10.0),
     lambda g, p: p["mu0"] * (M(1.5) + M(0.5) * mp.sign(g - p["g1"]))),
    ("where", "where(gamma_dot < g1, mu0, mu0*(gamma_dot/g1)**(n_fl - 1))",
     dict(mu0=2.0, g1=10.0, n_fl=0.4),
     lambda g, p: p["mu0"] if g < p["g1"] else p["mu0"] * mp.power(g / p["g1"], p["n_fl"] - 1)),
    ("where_and", "where(gamma_dot >= g1 and not gamma_dot > g2 or mu0 > 5, 2*mu0, mu0)",
     dict(mu0=0.3, g1=10.0, g2=1e3),
     lambda g, p: 2 * p["mu0"] if (p["g1"] <= g <= p["g2"]) or p["mu0"] > 5 else p["mu0"]),
    ("exp", "mu_inf + (mu0 - mu_inf)*exp(-Lambda*gamma_dot)",
     dict(mu0=1.0, mu_inf=0.01, Lambda=0.05),
     lambda g, p: p["mu_inf"] + (p["mu0"] - p["mu_inf"]) * mp.exp(-p["Lambda"] * g)),
    # Bingham-Papanastasiou, finite for every rate > 0 (its 0/0 at rest is not tested here)
    ("expm1", "mu_p + tau_y*(-expm1(-M_r*gamma_dot))/gamma_dot",
     dict(mu_p=0.1, tau_y=2.0, M_r=1.0),
     lambda g, p: p["mu_p"] + p["tau_y"] * (-mp.expm1(-p["M_r"] * g)) / g),
    ("log", "mu0*log(2 + Lambda*gamma_dot)", dict(mu0=1.0, Lambda=0.05),
     lambda g, p: p["mu0"] * mp.log(2 + p["Lambda"] * g)),
    ("log1p", "mu0/(1 + log1p(Lambda*gamma_dot))", dict(mu0=1.0, Lambda=0.05),
     lambda g, p: p["mu0"] / (1 + mp.log1p(p["Lambda"] * g))),
    ("tanh", "mu_inf + mu0*(1 - tanh(Lambda*gamma_dot))/(1 + Lambda*gamma_dot)",
     dict(mu0=1.0, mu_inf=0.01, Lambda=0.05),
     lambda g, p: p["mu_inf"] + p["mu0"] * (1 - mp.tanh(p["Lambda"] * g))
     / (1 + p["Lambda"] * g)),
    ("erf", "mu0*(1 + erf(Lambda*gamma_dot - 1))", dict(mu0=1.0, Lambda=0.05),
     lambda g, p: p["mu0"] * (1 + mp.erf(p["Lambda"] * g - 1))),
    ("sqrt", "mu0*sqrt(1 + Lambda*gamma_dot)", dict(mu0=1.0, Lambda=0.05),
     lambda g, p: p["mu0"] * mp.sqrt(1 + p["Lambda"] * g)),
    ("pow", "pow(1 + Lambda*gamma_dot, n_fl - 1)*mu0 + (1 + gamma_dot)**-0.37",
     dict(mu0=1.0, Lambda=0.05, n_fl=0.63),
     lambda g, p: mp.power(1 + p["Lambda"] * g, p["n_fl"] - 1) * p["mu0"]
     + mp.power(1 + g, M(-0.37))),
    ("hyperbolic", "mu0*(2 + sinh(log1p(gamma_dot))/cosh(log1p(gamma_dot)))", dict(mu0=1.0),
     lambda g, p: p["mu0"] * (2 + mp.sinh(mp.log1p(g)) / mp.cosh(mp.log1p(g)))),
    ("inverse", "mu0*(1 + atan(Lambda*gamma_dot) + asinh(Lambda*gamma_dot))",
     dict(mu0=1.0, Lambda=0.05),
     lambda g, p: p["mu0"] * (1 + mp.atan(p["Lambda"] * g) + mp.asinh(p["Lambda"] * g))),
    # simplifies to a constant: still a function of the rate, broadcast to its shape
    ("constant", "0*gamma_dot + mu0", dict(mu0=0.7), lambda g, p: p["mu0"]),
    # constants named like identifiers of the generated C: a, b (the drivers' interval),
    # libm's sin, a keyword, another argument's stride, an output (d_b), the code's prefix
    ("c_names", "a + b*floor/(1 + value*gamma_dot) + sin*double/(1 + error*gamma_dot)"
     " + a_stride*d_b*sb_x",
     dict(a=0.1, b=2.0, floor=0.5, value=0.01, sin=0.3, double=0.2, error=0.05,
          a_stride=0.5, d_b=0.25, sb_x=0.125),
     lambda g, p: p["a"] + p["b"] * p["floor"] / (1 + p["value"] * g)
     + p["sin"] * p["double"] / (1 + p["error"] * g) + p["a_stride"] * p["d_b"] * p["sb_x"]),
]


def _calls(text: str) -> set[str]:
    return {n.func.id for n in ast.walk(ast.parse(text, mode="eval"))
            if isinstance(n, ast.Call)}


def test_every_allowed_function_is_tested_here():
    assert set(ALLOWED_FUNCTIONS) <= set().union(*(_calls(t) for _, t, _, _ in LAWS))


@pytest.fixture(scope="module")
def printed(tmp_path_factory):
    """The laws' functions as generated NumPy source and C source and header."""
    lowered, laws = [], {}
    for name, text, params, _ in LAWS:
        law = parse_viscosity(text, params)
        laws[name] = law
        # the law, its stress and (where SymPy finds them) its singular rates
        lowered += [lower_named(_checked(spec)) for spec in _law_specs(name, "fluid", law)]
    # the C-named constants in an integrand too: its panel kernel and graded driver have
    # parameters of their own (lo, hi, a, b, value, error, ...)
    law = laws["c_names"]
    expr = law.expr.xreplace({law.variable: psi**2})
    args = (psi,) + tuple(law.symbol(n) for n in law.parameters)
    lowered.append(lower_named(_checked(FunctionSpec(
        "integrand_c_names", args, (("integrand_c_names", expr),),
        "the c_names law at gamma_dot = psi^2", "test", integrand=True))))
    # an integrand of psi alone (a law that is 0 leaves M̄ = 0): kernel and driver with
    # no parameters
    lowered.append(lower_named(_checked(FunctionSpec(
        "integrand_psi_only", (psi,), (("integrand_psi_only", psi**2),), "psi^2", "test",
        integrand=True))))
    # and a gradient's kernel, whose output d_b is also an argument's name
    b = law.symbol("b")
    lowered.append(lower_named(_checked(FunctionSpec(
        "grad_c_names", args, (("grad_c_names", expr), ("d_b", expr.diff(b))),
        "the c_names integrand and its derivative in b", "test", gradient_integrand=True))))
    files = NumpyBackend(replace(numpy_config("fluid"), module_name="laws.py")).render(lowered)
    files.update(CBackend(CConfig(source_name="laws.c", header_name="laws_c.h")).render(lowered))
    entries = manifest(lowered)["manifest.json"]
    return SimpleNamespace(files=files, laws=laws, manifest=entries)


def _numpy_module(printed, tmp_path_factory):
    path = tmp_path_factory.mktemp("numpy") / "laws.py"
    path.write_text(printed.files["laws.py"])
    spec = importlib.util.spec_from_file_location("law_functions_under_test", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _reference(name: str, rates: np.ndarray) -> np.ndarray:
    _, _, params, f = next(law for law in LAWS if law[0] == name)
    p = {k: _f(v) for k, v in params.items()}
    out = []
    for g in rates:
        try:
            out.append(float(f(_f(g), p)))
        except ZeroDivisionError:  # the written law has no value at this rate
            out.append(np.nan)
    return np.array(out)


def _args(name: str) -> list[float]:
    _, _, params, _ = next(law for law in LAWS if law[0] == name)
    law = parse_viscosity(next(t for n, t, _, _ in LAWS if n == name), params)
    return [params[k] for k in law.parameters]


def _check(name: str, got, rates=RATES) -> None:
    want = _reference(name, rates)
    got = np.broadcast_to(np.asarray(got, float), rates.shape)
    finite = np.isfinite(want)
    assert finite[1:].all(), name  # every law is finite at the rates > 0
    err = np.abs(got[finite] - want[finite]) / np.abs(want[finite])
    assert np.all(err <= RTOL), (name, float(err.max()), rates[finite][int(np.argmax(err))])


@pytest.fixture(scope="module")
def numpy_module(printed, tmp_path_factory):
    return _numpy_module(printed, tmp_path_factory)


@pytest.mark.parametrize("name", [law[0] for law in LAWS])
def test_numpy_evaluates_the_law_as_written(numpy_module, name):
    fn = getattr(numpy_module, f"law_{name}")
    _check(name, fn(RATES, *_args(name)))
    # a scalar rate gives the same number (no function needs an array)
    assert float(fn(RATES[-1], *_args(name))) == float(fn(RATES, *_args(name))[-1])


@pytest.fixture(scope="module")
def c_library(printed, numpy_module, law_cache):
    """The laws' C functions built, self-tested against NumPy and bound as a law's are,
    and the path of the built library (for the scalar functions)."""
    if not have_compiler():
        pytest.skip("no C compiler on PATH (CC, cc, gcc, clang)")
    import json

    from scalebeam_sym.evaluators.c.bind import CLibrary
    from scalebeam_sym.evaluators.c.load import build_library, load_c

    doc = json.loads(printed.manifest)
    lib = CLibrary("laws_c", printed.files["laws.c"], printed.files["laws_c.h"],
                   tuple(doc["functions"]), tuple(doc["panel_rules"]),
                   tuple(doc["graded_drivers"]))
    ref = SimpleNamespace(**{e["name"]: getattr(numpy_module, e["name"])
                             for e in doc["functions"]}, name="numpy")
    return load_c(lib, ref), build_library(lib, ref)


@pytest.mark.parametrize("name", [law[0] for law in LAWS])
def test_c_evaluates_the_law_as_written(c_library, name):
    ns, path = c_library
    _check(name, getattr(ns, f"law_{name}")(RATES, *_args(name)))  # the array loops
    scalar = getattr(ctypes.CDLL(str(path)), f"sb_law_{name}")
    args = _args(name)
    scalar.restype = ctypes.c_double
    scalar.argtypes = [ctypes.c_double] * (1 + len(args))
    _check(name, [scalar(float(g), *args) for g in RATES])


def test_min_max_and_where_keep_nan_on_both_backends(numpy_module, c_library):
    # a NaN inside min(), max() or where() must reach the caller's finiteness checks, not
    # be dropped (C's fmin(NaN, x) is x)
    ns, _ = c_library
    nan = np.array([np.nan])
    for name in ("min", "min3", "max", "where", "sign"):
        args = _args(name)
        for fn in (getattr(numpy_module, f"law_{name}"), getattr(ns, f"law_{name}")):
            assert np.isnan(fn(nan, *args)).all(), name


def test_an_integrand_with_c_named_constants_integrates_alike(numpy_module, c_library):
    # the kernel and the driver of the integrand built and passed the self-test (the
    # fixture); here the C panel rule integrates it as NumPy's function at the same nodes
    ns, _ = c_library
    args = _args("c_names")
    lo, hi = np.array([0.0, 0.3]), np.array([0.3, 1.0])
    k15, _ = ns.integrand_c_names.gk15(lo, hi, np.zeros(2, np.int64), *args)
    from scalebeam_sym.numerics.rules.gauss_kronrod import KRONROD_NODES, KRONROD_WEIGHTS

    x = 0.5 * (lo + hi)[:, None] + 0.5 * (hi - lo)[:, None] * np.asarray(KRONROD_NODES)
    f = numpy_module.integrand_c_names(x, *args)
    want = 0.5 * (hi - lo) * (f * np.asarray(KRONROD_WEIGHTS)).sum(axis=1)
    np.testing.assert_allclose(k15, want, rtol=1e-14)


@pytest.mark.parametrize("text, words", [
    ("where(gamma_dot == 1, 1, 2)", "comparison '==' in 'gamma_dot == 1' is not allowed"),
    ("where(gamma_dot != 1, 1, 2)", "comparison '!='"),
    ("where(gamma_dot, 1, 2)", "the condition 'gamma_dot' of where() is not a comparison"),
    ("where(gamma_dot < 1, gamma_dot < 2, 2)", "comparison ('gamma_dot < 2') is not allowed"),
    ("where(gamma_dot < 1, 1)", "where() takes 3 arguments, 2 given"),
    ("1 + (gamma_dot < 1)", "comparison"),
])
def test_conditions_only_in_where_and_never_equality(text, words):
    from scalebeam_sym.model.custom_law import CustomLawError

    with pytest.raises(CustomLawError) as info:
        parse_viscosity(text, {})
    assert words in str(info.value) and "\n" not in str(info.value)


def test_where_is_a_piecewise_and_a_constant_condition_folds():
    import sympy as sp

    law = parse_viscosity("where(1 <= gamma_dot < g1, mu0, 2*mu0)", dict(mu0=1.0, g1=3.0))
    g, mu0, g1 = law.variable, law.symbol("mu0"), law.symbol("g1")
    assert law.expr == sp.Piecewise((mu0, (g >= 1) & (g < g1)), (2 * mu0, True))
    assert parse_viscosity("where(2 > 1, mu0, 2*mu0)", dict(mu0=1.0)).expr == mu0
