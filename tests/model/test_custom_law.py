"""The user-written viscosity law: safe parsing, numeric checks and a stable digest."""
from __future__ import annotations

import ast
import inspect
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

from scalebeam_sym.errors import InputError, UserError
from scalebeam_sym.model import custom_law
from scalebeam_sym.model.custom_law import (
    ALLOWED_FUNCTIONS, MAX_EXPONENT, VARIABLE, CustomLawError, check_viscosity,
    parameter_symbol, parse_viscosity,
)

CARREAU = dict(mu0=1.0, mu_inf=0.01, Lambda=0.05, m=0.6)
CARREAU_TEXT = "mu_inf + (mu0 - mu_inf)*(1 + (Lambda*gamma_dot)**2)**((m - 1)/2)"
CROSS_TEXT = "mu_inf + (mu0 - mu_inf) / (1 + (Lambda*gamma_dot)**m)"


def refused(text: str, params=CARREAU, **kw) -> str:
    """The one-line message of the CustomLawError that parsing ``text`` raises."""
    with pytest.raises(CustomLawError) as info:
        parse_viscosity(text, params, **kw)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_error_is_a_user_input_error():
    assert issubclass(CustomLawError, InputError)
    assert issubclass(CustomLawError, UserError) and CustomLawError.exit_code == 2


def test_carreau_text_equals_the_hand_built_law():
    law = parse_viscosity(CARREAU_TEXT, CARREAU)
    g = law.variable
    mu0, mu_inf, lam, m = (parameter_symbol(n, CARREAU[n])
                           for n in ("mu0", "mu_inf", "Lambda", "m"))
    hand = mu_inf + (mu0 - mu_inf) * (1 + (lam * g) ** 2) ** ((m - 1) / 2)
    assert sp.simplify(law.expr - hand) == 0
    assert law.parameters == ("Lambda", "m", "mu0", "mu_inf")

    rng = np.random.default_rng(7)
    pts = rng.uniform([0, 0.5, 1e-3, 1e-3, 0.1], [1e3, 2.0, 0.4, 1.0, 1.5], size=(200, 5))
    args = [g, mu0, mu_inf, lam, m]
    got = sp.lambdify(args, law.expr, "numpy")(*pts.T)
    want = sp.lambdify(args, hand, "numpy")(*pts.T)
    assert np.all(np.abs(got - want) <= 1e-14 * np.abs(want))


def test_cross_law_of_the_issue_evaluates_as_written():
    law = parse_viscosity(CROSS_TEXT, CARREAU)
    f = sp.lambdify([law.variable, *(law.symbol(n) for n in law.parameters)], law.expr)
    for rate in (0.0, 3.0, 250.0):
        p = CARREAU
        want = p["mu_inf"] + (p["mu0"] - p["mu_inf"]) / (1 + (p["Lambda"] * rate) ** p["m"])
        got = f(rate, *(p[n] for n in law.parameters))
        assert abs(got - want) <= 1e-15 * want


@pytest.mark.parametrize("text, construct", [
    ("mu0.real", "attribute access ('mu0.real')"),
    ("gamma_dot.__class__", "attribute access"),
    ("(1).__class__.__bases__", "attribute access"),
    ("mu0[0]", "subscript"),
    ("(lambda: 1)()", "lambda"),
    ("lambda x: x", "lambda"),
    ("'abc'", "string"),
    ("b'abc'", "bytes"),
    ("[x for x in (1, 2)]", "comprehension"),
    ("exp(x for x in (1, 2))", "comprehension"),
    ("{x for x in (1, 2)}", "comprehension"),
    ("{x: 1 for x in (1, 2)}", "comprehension"),
    ("f'{mu0}'", "f-string"),
    ("log(gamma_dot, base=2)", "keyword argument ('base=2')"),
    ("max(*(mu0, 1))", "starred argument"),
    ("mu0 < gamma_dot", "comparison"),
    ("mu0 and gamma_dot", "boolean operator"),
    ("mu0 if gamma_dot else mu_inf", "conditional expression"),
    ("(x := 1)", "assignment expression"),
    ("__import__('os').system('true')", "attribute access"),
    ("__import__('os')", "dunder name '__import__'"),
    ("__builtins__", "dunder name '__builtins__'"),
    ("mu0 % 2", "operator '%'"),
    ("mu0 // 2", "operator '//'"),
    ("mu0 @ mu0", "operator '@'"),
    ("1 << 2", "operator '<<'"),
    ("1 & 2", "operator '&'"),
    ("1 | 2", "operator '|'"),
    ("1 ^ 2", "operator '^'"),
    ("~1", "operator '~'"),
    ("not mu0", "operator 'not'"),
    ("(mu0, mu_inf)", "tuple"),
    ("[mu0]", "list"),
    ("{mu0}", "set"),
    ("{1: mu0}", "dict"),
    ("True", "constant True"),
    ("None", "constant None"),
    ("...", "constant Ellipsis"),
    ("2j", "complex number"),
])
def test_every_construct_outside_the_whitelist_is_refused_by_name(text, construct):
    message = refused(text)
    assert message.startswith("fluid.viscosity: ")
    assert construct in message
    assert "allowed: numbers, names" in message and "exp" in message


def test_the_key_is_the_one_given():
    assert refused("mu0.real", key="scene.fluid.viscosity").startswith("scene.fluid.viscosity: ")


def test_no_text_reaches_eval_exec_or_sympify():
    tree = ast.parse(inspect.getsource(custom_law))
    called = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            called.add(f.id if isinstance(f, ast.Name) else getattr(f, "attr", ""))
    assert not called & {"eval", "exec", "compile", "sympify", "parse_expr", "S", "__import__"}
    parses = [n for n in ast.walk(tree) if isinstance(n, ast.Call)
              and getattr(n.func, "attr", "") == "parse"]
    assert parses and all(any(k.arg == "mode" and k.value.value == "eval" for k in n.keywords)
                          for n in parses)


@pytest.mark.parametrize("text", [
    "gamma_dot**10**10**10",
    "10**10**10",
    "pow(gamma_dot, 10**10)",
    "gamma_dot**-10**10",
    "((2*gamma_dot)**1000)**1000",
    "((gamma_dot**1000)**1000)**1000",
    f"gamma_dot**{MAX_EXPONENT + 1}",
])
def test_huge_exponents_are_refused_at_once(text):
    message = refused(text)
    assert "exponent" in message and "too large" in message and str(MAX_EXPONENT) in message


@pytest.mark.parametrize("text", [
    "2.0**2000", "9" * 400, "1e400", "exp(exp(exp(10)))", "exp(1e3)", "10.0**300*10.0**300",
])
def test_constants_beyond_floating_point_are_refused(text):
    assert re.search(r"too large|floating-point range", refused(text))


@pytest.mark.parametrize("text", [
    "(7*gamma_dot)**1000", "999999*" * 40 + "gamma_dot", "(999/1000)**999 * gamma_dot",
    "gamma_dot**1000 * 123456" + "*123456" * 30, "12345678901234567890 * gamma_dot",
])
def test_no_exact_number_grows_large(text):
    try:
        expr = parse_viscosity(text, {}).expr
    except CustomLawError as exc:  # refusing is acceptable; growing an integer is not
        assert "range" in str(exc) or "too large" in str(exc)
        return
    for r in expr.atoms(sp.Rational):
        assert abs(r.p) <= 10**15 and r.q <= 10**15, r


def test_small_constants_stay_exact():
    law = parse_viscosity("2**-1 * mu0 + 3**3 + gamma_dot/4", CARREAU)
    g, mu0 = law.variable, law.symbol("mu0")
    assert law.expr == sp.Rational(1, 2) * mu0 + 27 + g / 4
    assert parse_viscosity("10000000", {}).expr == sp.Float(1e7)
    assert isinstance(parse_viscosity("10000000", {}).expr, sp.Float)


@pytest.mark.parametrize("text, words", [
    ("1/0", "infinite or undefined"),
    ("gamma_dot/0", "infinite or undefined"),
    ("0**-1", "infinite"),
    ("(-8)**(1/3)", "not a real number"),
    ("sqrt(-mu0)", "imaginary"),
    ("log(-1)", "outside the function's domain"),
    ("sqrt(-2)", "outside the function's domain"),
])
def test_constants_without_a_real_finite_value_are_refused(text, words):
    assert words in refused(text)


def test_size_limits():
    assert "characters" in refused("mu0 + " * 400 + "mu0")
    assert "too large" in refused("+".join(["mu0"] * 150))
    assert "too large" in refused("-" * 150 + "mu0")
    assert "not a valid expression" in refused("")
    assert "not a valid expression" in refused("mu0 +")
    assert "not a valid expression" in refused("mu0\x00")


@pytest.mark.parametrize("text, words", [
    ("exp(1, 2)", "exp() takes 1 argument, 2 given"),
    ("exp()", "exp() takes 1 argument, 0 given"),
    ("min(gamma_dot)", "min() takes at least 2 arguments, 1 given"),
    ("pow(gamma_dot)", "pow() takes 2 arguments, 1 given"),
    ("exp * 2", "function 'exp' is used without calling it"),
    ("mu0(gamma_dot)", "'mu0' is a number, not a function"),
])
def test_calls_are_checked(text, words):
    assert words in refused(text)


def test_every_allowed_function_parses_and_evaluates():
    special = {"sign": "2 + sign(2 - gamma_dot)",  # sign(2 + gamma_dot) folds to 1
               "where": "where(gamma_dot < 1, 2 + gamma_dot, 3)"}
    for name in ALLOWED_FUNCTIONS:
        lo = {"min": 2, "max": 2, "pow": 2}.get(name, 1)
        text = special.get(name, f"{name}({', '.join(['2 + gamma_dot'] * lo)})")
        law = parse_viscosity(text, {})
        assert law.expr.free_symbols == {law.variable}, text
        check_viscosity(law, {}, 10.0)


def test_unknown_name_is_named_with_a_suggestion_and_the_valid_names():
    message = refused("mu_0 + gamma_dot")
    assert "unknown name 'mu_0'" in message and "did you mean 'mu0'?" in message
    for valid in (VARIABLE, "Lambda", "m", "mu0", "mu_inf", "exp", "tanh"):
        assert valid in message
    assert "did you mean 'gamma_dot'?" in refused("mu0*gama_dot")
    assert "did you mean 'exp'?" in refused("exq(gamma_dot)")
    message = refused("open(gamma_dot)")
    assert "unknown function 'open'" in message and "did you mean" not in message
    assert "unknown name 'zzz'" in refused("zzz", {})


def test_unused_parameters_are_allowed_and_not_listed():
    law = parse_viscosity("b*gamma_dot + A", {"A": 1.0, "b": 2.0, "alpha_L": 0.01})
    assert law.parameters == ("A", "b")


@pytest.mark.parametrize("name, words", [
    ("lambda", "Python keyword"),
    ("__x__", "dunder"),
    ("__x", "dunder"),
    ("exp", "shadows a function"),
    ("gamma_dot", "shadows the shear rate"),
    ("1a", "not an ASCII identifier"),
    ("mu 0", "not an ASCII identifier"),
    ("μ0", "not an ASCII identifier"),
])
def test_parameter_names_are_checked(name, words):
    message = refused("gamma_dot", {name: 1.0})
    assert message.startswith(f"fluid.{name}: ") and words in message


@pytest.mark.parametrize("value", [float("nan"), float("inf"), True, "1", None])
def test_parameter_values_must_be_finite_numbers(value):
    assert "must be a finite number" in refused("mu0", {"mu0": value})


def test_text_must_be_a_string():
    assert "must be a text expression" in refused(1.5)


def test_assumptions_follow_the_given_signs():
    law = parse_viscosity("sqrt(mu0**2) + sqrt(c**2) + sqrt(gamma_dot**2)",
                          {"mu0": 1.0, "c": -2.0})
    g, mu0, c = law.variable, law.symbol("mu0"), law.symbol("c")
    assert g.is_nonnegative and g.is_real and g.is_positive is None
    assert mu0.is_positive and c.is_real and c.is_positive is None
    assert law.expr == mu0 + sp.Abs(c) + g
    assert parse_viscosity("z", {"z": 0.0}).symbol("z").is_positive is None


def test_positive_law_passes_the_check():
    law = parse_viscosity(CARREAU_TEXT, CARREAU)
    assert check_viscosity(law, CARREAU, 1e6) is None
    assert check_viscosity(parse_viscosity("mu0 - gamma_dot", CARREAU), CARREAU, 0.5) is None


def test_non_positive_viscosity_is_found_where_it_starts():
    law = parse_viscosity("mu0 - gamma_dot", CARREAU)
    with pytest.raises(CustomLawError) as info:
        check_viscosity(law, CARREAU, 10.0)
    message = str(info.value)
    found = re.fullmatch(r"fluid\.viscosity: not positive and finite at gamma_dot = (\S+) 1/s "
                         r"\(value (\S+)\); valid: mu > 0 and tau = mu\*gamma_dot finite for "
                         r"0 <= gamma_dot <= 10 1/s", message)
    assert found, message
    rate, value = float(found[1]), float(found[2])
    # the first grid point at or past mu0 = 1 (399 steps over ten decades); both numbers
    # are printed to six digits
    assert 1.0 <= rate <= 1.0 * 10 ** (10 / 399) and value == pytest.approx(1.0 - rate, abs=1e-5)


@pytest.mark.parametrize("text, at, value", [
    ("log(gamma_dot)", "0", "-inf"),
    ("0*gamma_dot", "0", "0"),
    ("mu_inf - mu0", "0", "-0.99"),
])
def test_non_finite_or_zero_viscosity_at_rest_is_found(text, at, value):
    law = parse_viscosity(text, CARREAU)
    with pytest.raises(CustomLawError, match=rf"at gamma_dot = {at} 1/s \(value {value}\)"):
        check_viscosity(law, CARREAU, 100.0)


def test_nan_viscosity_is_found():
    law = parse_viscosity("sqrt(mu0 - gamma_dot)", CARREAU)
    with pytest.raises(CustomLawError, match=r"value nan"):
        check_viscosity(law, CARREAU, 100.0)


def test_check_needs_consistent_values():
    law = parse_viscosity(CARREAU_TEXT, CARREAU)
    with pytest.raises(CustomLawError, match="no value is given for it"):
        check_viscosity(law, {"mu0": 1.0}, 1.0)
    with pytest.raises(CustomLawError, match=r"fluid\.m = -1.0: the law was parsed with m > 0"):
        check_viscosity(law, {**CARREAU, "m": -1.0}, 1.0)
    with pytest.raises(CustomLawError, match="must be a finite number"):
        check_viscosity(law, {**CARREAU, "m": float("nan")}, 1.0)


def test_zero_max_rate_checks_rest_only():
    law = parse_viscosity("mu0 - gamma_dot", CARREAU)
    assert check_viscosity(law, CARREAU, 0.0) is None
    with pytest.raises(CustomLawError, match="gamma_dot = 0 1/s"):
        check_viscosity(parse_viscosity("gamma_dot", {}), {}, 0.0)


LAWS_FOR_DIGEST = [CARREAU_TEXT, CROSS_TEXT, "mu0*exp(-gamma_dot/2) + max(mu_inf, 0.001)"]


def test_digest_depends_on_the_law_not_its_spelling():
    digests = [parse_viscosity(t, CARREAU).digest() for t in LAWS_FOR_DIGEST]
    assert all(re.fullmatch(r"[0-9a-f]{64}", d) for d in digests)
    assert len(set(digests)) == len(digests)
    assert digests[0] == parse_viscosity(CARREAU_TEXT, CARREAU).digest()
    spaced = "  mu_inf+(mu0-mu_inf) * (1+(Lambda * gamma_dot)**2)**((m-1) / 2)\t"
    assert parse_viscosity(spaced, CARREAU).digest() == digests[0]
    assert parse_viscosity(CARREAU_TEXT, {**CARREAU, "unused": 3.0}).digest() == digests[0]
    # a sign change alters the assumptions, hence what SymPy may simplify
    assert parse_viscosity(CARREAU_TEXT, {**CARREAU, "m": -0.5}).digest() != digests[0]


@pytest.mark.slow
def test_digest_is_stable_across_hash_seeds():
    script = ("import json, sys\n"
              "from scalebeam_sym.model.custom_law import parse_viscosity\n"
              "laws, params = json.loads(sys.argv[1])\n"
              "print(json.dumps([parse_viscosity(t, params).digest() for t in laws]))\n")
    # each in a fresh process: a process that has run other SymPy work (a test worker)
    # may hold cached forms of the same expressions
    got = []
    for seed in ("0", "4242", "7"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        out = subprocess.run([sys.executable, "-c", script,
                              json.dumps([LAWS_FOR_DIGEST, CARREAU])],
                             env=env, capture_output=True, text=True, check=True)
        got.append(json.loads(out.stdout))
    assert got[0] == got[1] == got[2] and len(set(got[0])) == len(LAWS_FOR_DIGEST)
