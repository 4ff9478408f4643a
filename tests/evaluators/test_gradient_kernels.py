"""The gradient kernels derive emits against mpmath's numerical derivative of the value.

test_generated_accuracy compares each kernel with the reference's SymPy derivative of
the unrewritten closed form; here the derivative comes from mpmath.diff of the reference
value itself at 50 digits (no symbolic differentiation at all), at points of both
r̄' branches (η < 2 and η ≥ 2), engaged, at both rate signs.  Agreement to 1e-12
relative (the kernels are within a few ulp of the 50-digit value by the accuracy test,
and mpmath.diff at 50 digits is exact to far below that) shows the chain rule through the
kinematic placeholders is the derivative of what the value functions compute.
"""
from __future__ import annotations

import numpy as np
import pytest

from scalebeam_sym.evaluators import reference as ref
from scalebeam_sym.evaluators.backends import manifest

from samples import sample_values, second_sample

MANIFEST = {e["name"]: e for e in manifest()}
GRADIENTS = sorted(n for n in MANIFEST if n.startswith("grad_"))

#: two engaged points of both r̄' branches, at both rate signs
_CHOSEN = [
    dict(psi=0.11, eta=1.6, theta0=0.02, psidot=0.7, K_s=0.3, tau_f=0.2, tau_c=2.0,
         mu_ratio=0.01, m=0.4, tau_B=0.1),
    dict(psi=0.07, eta=5.0, theta0=0.05, psidot=-2.0, K_s=1.7, tau_f=3.0, tau_c=40.0,
         mu_ratio=0.2, m=1.3, tau_B=1e-3),
]
_CHOSEN_DIMENSIONAL = dict(d=5e-3, L=1e-3, D=1e-4, H=5e-3, C_B=0.66, n=1.75, E_B=0.34e6,
                           mu0=1.0, alpha_L=0.01, delta_L=2e-4, Lambda=0.05, mu_inf=0.01,
                           eta=5.0, L_B=64e-3, rho_B=854e3)
#: any other argument of the model (a new constant or group) from the parameter table:
#: its sample at the first point, another valid value at the second
_TABLE = [sample_values(), sample_values(**second_sample())]
POINTS = [{**t, **c} for t, c in zip(_TABLE, _CHOSEN)]
DIMENSIONAL = {**_TABLE[0], **_CHOSEN[0], **_CHOSEN_DIMENSIONAL}


def _value_function(grad: str) -> str:
    return grad[len("grad_"):]


@pytest.mark.parametrize("name", GRADIENTS)
def test_every_value_function_has_its_gradient_named(name):
    # the values (one, or each output of a fused value function), then d_<arg> of the
    # first and <value>_d_<arg> of the others
    entry = MANIFEST[name]
    base = MANIFEST[_value_function(name)]
    n = len(base["outputs"])
    assert entry["args"] == base["args"]
    assert entry["outputs"][1:n] == base["outputs"][1:]
    prefixes = [""] + [f"{v}_" for v in base["outputs"][1:]]
    assert entry["outputs"][n:] == [f"{p}d_{a}" for p in prefixes for a in entry["args"]]


@pytest.mark.parametrize("name", GRADIENTS)
def test_gradient_is_the_derivative_of_the_value(backend, name):
    args = MANIFEST[name]["args"]
    points = POINTS if "psi" in args else [dict(POINTS[0], **DIMENSIONAL)]
    n = len(MANIFEST[_value_function(name)]["outputs"])
    for point in points:
        x = [float(point[a]) for a in args]
        got = getattr(backend, name)(*x)
        values = ref.reference(_value_function(name), *x)
        values = values if isinstance(values, tuple) else (values,)
        for k in range(n):
            value = float(values[k])
            assert float(got[k]) == pytest.approx(value, rel=1e-13, abs=1e-300)
            for i, a in enumerate(args):
                exact = float(_derivative(_value_function(name), x, i, k))
                assert float(got[n + k * len(args) + i]) == pytest.approx(
                    exact, rel=1e-12, abs=1e-14 * (abs(value) + 1e-300)), \
                    f"{name} d_{a} of output {k} at {point}"


def _derivative(name: str, x: list[float], i: int, k: int):
    """∂(output k of ``name``)/∂x_i by mpmath.diff of the 50-digit reference value."""
    d = ref.reference_derivative(name, *x, wrt=i)
    return d[k] if isinstance(d, tuple) else d


def test_tampered_chain_rule_is_caught():
    # the check above can fail: drop the kinematic chain (∂M̄/∂η at fixed θ, r̄') and
    # the η-derivative of an engaged scale term no longer matches mpmath's
    import sympy as sp

    from scalebeam_sym.model.moment import moment_term, substitute_kinematics
    from scalebeam_sym.symbols import eta

    explicit = substitute_kinematics(sp.diff(moment_term("scales"), eta))
    args = MANIFEST["Mbar_scales"]["args"]
    p = POINTS[1]
    subs = {s: p[s.name] for s in explicit.free_symbols}
    exact = float(ref.reference_derivative("Mbar_scales", *[p[a] for a in args],
                                           wrt=args.index("eta")))
    assert abs(float(explicit.subs(subs)) - exact) > 1e-3 * abs(exact)


def test_derivative_rules_keep_the_small_values():
    # d tanh(u)/du at u = 20 is 4/(e^20 + e^-20)² ≈ 1.7e-17: the plain 1 − tanh² is 0 in
    # float64; 1 − (1 + z)^k at z = 1e-20 is −k·1e-20, the plain form 0
    import math
    import sys

    import sympy as sp

    from derive.gradients import stable_derivative

    u, z, k = sp.symbols("u z k", real=True)
    d = stable_derivative(sp.diff(sp.tanh(u), u))
    assert float(d.subs(u, 20)) == pytest.approx(1 / math.cosh(20) ** 2, rel=1e-15)
    assert float(sp.diff(sp.tanh(u), u).evalf(subs={u: 20}, n=15)) != 0.0  # the maths
    f = sp.lambdify(u, sp.diff(sp.tanh(u), u), "math")
    assert f(20.0) == 0.0  # what the plain form gives in float64
    g = stable_derivative(1 - (1 + z) ** k)
    fg = sp.lambdify((z, k), g, "numpy")
    assert float(fg(1e-20, 0.5)) == pytest.approx(-0.5e-20, rel=1e-15)
    # 1 − 1/(1 + z) (∂/∂(μ∞/μ0) of a law with 1/(1 + z)) at z = 3e-15 is 3e-15 to 1 ulp; the plain
    # form keeps one digit of it, and at 1e-20 none
    h = stable_derivative(1 - 1 / (1 + z))
    fh = sp.lambdify(z, h, "math")
    plain = sp.lambdify(z, 1 - 1 / (1 + z), "math")
    for x in (3e-15, 1e-20, 0.5, 1e300):
        exact = x / (1 + x)
        assert fh(x) == pytest.approx(exact, rel=2 * sys.float_info.epsilon, abs=0), x
    assert plain(1e-20) == 0.0 and abs(plain(3e-15) / 3e-15 - 1) > 1e-2
    # d/dτ of expm1(−τx)/τ (a Papanastasiou term's derivative in its time) is
    # (τx e^(−τx) + expm1(−τx))/τ², about −x²/2 for small τx: the plain form keeps 2/(τx)
    # ulps of it, none at τx = 1e-17; the rule's series below τx = 1, the plain form above
    from sympy.codegen.cfunctions import expm1

    import mpmath

    tau, x = sp.symbols("tau x", positive=True)
    f = -expm1(-tau * x) / tau
    fd = sp.lambdify((tau, x), stable_derivative(sp.diff(f, tau)), "numpy")
    plain = sp.lambdify((tau, x), sp.diff(f, tau), "numpy")
    with mpmath.workdps(60):
        for t, xv in ((2.0, 5e-18), (2.0, 1.25e-5), (1e21, 1e-22), (2.0, 0.4995),
                      (2.0, 0.5005), (2.0, 15.0)):
            T, X = mpmath.mpf(t), mpmath.mpf(xv)
            # 60 digits: the cancellation at τx = 1e-17 leaves 43
            exact = float((T * X * mpmath.exp(-T * X) + mpmath.expm1(-T * X)) / T**2)
            assert float(fd(t, xv)) == pytest.approx(exact, rel=8 * sys.float_info.epsilon,
                                                     abs=0), (t, xv)
    assert abs(plain(2.0, 5e-18) / fd(2.0, 5e-18) - 1) > 1e-2


def test_the_reference_gradient_drops_the_jump_of_a_sign_it_cannot_show_real():
    # sign(u) of a u SymPy cannot show real (x·sqrt(1 − x²), as ψ̇ r̄' with the kinematics
    # put in) differentiates to an unevaluated Derivative, which mpmath cannot print; away
    # from u = 0 it is 0, as the Dirac mass of sign(x) is
    import sympy as sp

    x = sp.Symbol("x", real=True)
    u = x * sp.sqrt(1 - x**2)
    d = sp.diff(sp.sign(u) * x, x)
    assert d.has(sp.Derivative)
    assert ref._away_from_jumps(d) == sp.sign(u)
    assert ref._away_from_jumps(sp.diff(sp.sign(x) * x**2, x)) == 2 * x * sp.sign(x)
