"""Laws as rheologists write them, with μ → ∞ or 0/0 at rest, and their 50-digit
references: the law written plainly, evaluated in mpmath (shared by the model's and the
evaluators' tests)."""
from __future__ import annotations

import math

import mpmath
import numpy as np
import sympy as sp

from scalebeam_sym.model.custom_law import parse_viscosity
from scalebeam_sym.model.law_forms import finite_form, stress

#: name -> (text, parameters); every value is an exact binary float
LAWS = {
    "power law": ("K_fl*gamma_dot**(n_fl - 1)", {"K_fl": 0.5, "n_fl": 0.5}),
    "Sisko": ("mu_inf + K_fl*gamma_dot**(n_fl - 1)", {"mu_inf": 0.015625, "K_fl": 0.5,
                                                       "n_fl": 0.375}),
    "HBP n=0.5": ("tau_y*(1 - exp(-M_fl*gamma_dot))/gamma_dot + K_fl*gamma_dot**(n_fl - 1)",
                  {"tau_y": 2.0, "M_fl": 100.0, "K_fl": 0.5, "n_fl": 0.5}),
    "HBP n=1.5": ("tau_y*(1 - exp(-M_fl*gamma_dot))/gamma_dot + K_fl*gamma_dot**(n_fl - 1)",
                  {"tau_y": 2.0, "M_fl": 100.0, "K_fl": 0.5, "n_fl": 1.5}),
    "Bingham-Papanastasiou": ("mu_p + tau_y*(1 - exp(-M_fl*gamma_dot))/gamma_dot",
                              {"mu_p": 0.125, "tau_y": 2.0, "M_fl": 100.0}),
    "tanh Bingham": ("mu_p + tau_y*tanh(M_fl*gamma_dot)/gamma_dot",
                     {"mu_p": 0.125, "tau_y": 2.0, "M_fl": 100.0}),
    # the rest of the README's shelf: finite at rest as written, or a yield stress
    "Cross": ("mu_inf + (mu0 - mu_inf)/(1 + (Lambda*gamma_dot)**m)",
              {"mu0": 1.0, "mu_inf": 0.015625, "Lambda": 0.0625, "m": 0.625}),
    "Carreau-Yasuda": ("mu_inf + (mu0 - mu_inf)*(1 + (Lambda*gamma_dot)**a_fl)"
                       "**((n_fl - 1)/a_fl)",
                       {"mu0": 1.0, "mu_inf": 0.015625, "Lambda": 0.0625, "a_fl": 2.0,
                        "n_fl": 0.375}),
    "Ellis": ("mu0/(1 + (mu0*gamma_dot/tau_half)**(a_fl - 1))",
              {"mu0": 1.0, "tau_half": 5.0, "a_fl": 2.5}),
    "power law with floor": ("K_fl*max(gamma_dot, g_min)**(n_fl - 1)",
                             {"K_fl": 0.5, "n_fl": 0.5, "g_min": 0.0078125}),
    "Bingham": ("mu_p + tau_y/gamma_dot", {"mu_p": 0.125, "tau_y": 2.0}),
    "Herschel-Bulkley": ("tau_y/gamma_dot + K_fl*gamma_dot**(n_fl - 1)",
                         {"tau_y": 2.0, "K_fl": 0.5, "n_fl": 0.5}),
}

#: rates in 1/s: rest, the smallest, a log grid over [1e-12, 1e6]
RATES = np.concatenate(([0.0, 1e-300, 1e-200, 1e-100, 1e-30, 1e-20],
                        np.geomspace(1e-12, 1e6, 73)))


def parsed(name):
    text, values = LAWS[name]
    return parse_viscosity(text, values), values


def switch_rates(name) -> list[float]:
    """The rates where each series branch of μ and τ hands over to the full form."""
    law, values = parsed(name)
    g = law.variable
    subs = {law.symbol(k): v for k, v in values.items()}
    out = []
    for expr in (law.expr, stress(law.expr, g)):
        for cond in finite_form(expr, g).switches:
            lhs = sp.lambdify(g, (cond.lhs - cond.rhs).xreplace(subs), "mpmath")
            # the condition holds below the switch: bisect on log rate
            lo, hi = -300.0, 6.0
            for _ in range(200):
                mid = (lo + hi) / 2
                inside = bool(sp.Le(lhs(mpmath.mpf(10) ** mid), 0)) if cond.rel_op == "<=" \
                    else bool(sp.Ge(lhs(mpmath.mpf(10) ** mid), 0))
                lo, hi = (mid, hi) if inside else (lo, mid)
            out.append(10.0 ** lo)
    return out


def near_switch(name) -> np.ndarray:
    s = switch_rates(name)
    return np.array([r * f for r in s for f in (0.5, 1 - 1e-3, 1 - 1e-9, 1.0, 1 + 1e-9,
                                                1 + 1e-3, 2.0)])


def reference(name, rates, what="mu"):
    """μ (Pa s) or τ = μ·γ̇ (Pa) of the law written plainly, to 50 digits: at rest its
    limit (SymPy's, evaluated to 50 digits); elsewhere evaluated with enough guard digits
    that 1 − exp(−Mγ̇) loses none of the 50 (about −log10 γ̇ digits cancel)."""
    law, values = parsed(name)
    g = law.variable
    plain = law.expr.xreplace({law.symbol(k): sp.Rational(v) for k, v in values.items()})
    if what == "tau":
        plain = plain * g
    f = sp.lambdify(g, plain, "mpmath")
    try:
        rest = sp.limit(plain, g, 0, "+")
    except (ValueError, NotImplementedError):
        # SymPy's limit does not take Max(g_min, gamma_dot); the law is continuous at rest
        # there, so its value at 0 is the limit
        rest = plain.subs(g, 0)
    out = []
    for r in np.asarray(rates, float):
        if r == 0:
            out.append(float(rest) if rest.is_finite else math.inf)
            continue
        guard = 60 + max(0, int(-math.log10(r)))
        with mpmath.workdps(guard):
            out.append(float(f(mpmath.mpf(float(r)))))
    return np.array(out)


def relative_error(got, want):
    """|got − want|/|want|, 0 where both are equal (0 or inf)."""
    got, want = np.asarray(got, float), np.asarray(want, float)
    with np.errstate(all="ignore"):
        err = np.abs(got - want) / np.abs(want)
    return np.where(got == want, 0.0, err)
