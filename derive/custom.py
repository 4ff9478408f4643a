"""derive for one effect on demand: the generated files of a user's law.

The same pipeline as the built-in model (specs from the effect, stability rewrites, CSE,
the NumPy and C printers with their panel kernels and graded drivers, the manifest rows
with every derived fact), restricted to one effect and written under its own names, so
the files can live in the user's cache beside the built-in ones.
"""
from __future__ import annotations

import sympy as sp

from scalebeam_sym.model.custom_effects import (CUSTOM_SLOTS, finite_law_expression,
                                                stress_expression)
from scalebeam_sym.model.custom_law import CustomLaw
from scalebeam_sym.model.law_forms import singular_points

from .backends import CBackend, CConfig, NumpyBackend, NumpyConfig, manifest
from .pipeline import lower_named
from .registry import effect_entries
from .spec import FunctionSpec, _args_of, _checked, _effect_specs

NUMPY_MODULE = "numpy_law.py"
C_SOURCE, C_HEADER = "law.c", "law.h"


def _rate_spec(fname: str, token: str, law: CustomLaw, expr: sp.Expr, doc: str,
               name: str) -> FunctionSpec:
    """A function of the law's rate (first argument) and its parameters."""
    rate = sp.Symbol(CUSTOM_SLOTS[token].variable, real=True)
    expr = expr.xreplace({law.variable: rate})
    args = (rate,) + tuple(a for a in _args_of(expr) if a != rate)
    return FunctionSpec(fname, args, ((fname, expr),), doc, name)


def _law_specs(name: str, token: str, law: CustomLaw) -> list[FunctionSpec]:
    """The law itself, μ(rate; parameters), its stress τ = μ·rate (both finite at rest
    where their limits are), and the rates where a denominator or a logarithm's argument
    of either vanishes, for the check of the rates a scene reaches."""
    slot = CUSTOM_SLOTS[token]
    mu, tau = finite_law_expression(law), stress_expression(law)
    specs = [_rate_spec(f"law_{name}", token, law, mu,
                        f"the user's law {law.text.strip()} [{slot.unit}]", name),
             _rate_spec(f"stress_{name}", token, law, tau,
                        f"the stress of the user's law, ({law.text.strip()})*"
                        f"{slot.variable} [Pa]", name)]
    points = list(dict.fromkeys(singular_points(mu, law.variable)
                                + singular_points(tau, law.variable)))
    if points:
        params = tuple(sorted(set().union(*(p.free_symbols for p in points)),
                              key=lambda s: s.name))
        args = _args_of(sp.Add(*points)) or params
        rate = sp.Symbol(slot.variable, real=True)
        # the rate is an argument (unused) so the function is called like the law
        specs.append(FunctionSpec(
            f"singular_{name}", (rate,) + args,
            tuple((f"singular_{name}_{k}", p + 0 * rate) for k, p in enumerate(points)),
            "rates [1/s] where a denominator or a logarithm's argument of the user's law "
            "vanishes (SymPy's solutions; a check samples them exactly)", name))
    return specs


def numpy_config(token: str) -> NumpyConfig:
    """The NumPy module of a law: the law's rate is sampled like ψ (one value per rate)."""
    return NumpyConfig(module_name=NUMPY_MODULE, sampled=("psi", CUSTOM_SLOTS[token].variable))


def render_custom(name: str, token: str, law: CustomLaw, stem: str) -> dict[str, str]:
    """Files (name → text) of the registered effect ``name`` built from ``law``; the C
    source includes ``<stem>.h``, the name its build gives the header."""
    laws = _law_specs(name, token, law)
    specs = _effect_specs(name) + laws
    specs = [_checked(s) for s in specs]
    lowered = [lower_named(s) for s in specs]
    files = NumpyBackend(numpy_config(token)).render(lowered)
    c = CBackend(CConfig(source_name=C_SOURCE, header_name=f"{stem}.h")).render(lowered)
    files.update({C_SOURCE: c[C_SOURCE], C_HEADER: c[f"{stem}.h"]})
    model = {"effects": effect_entries(specs, names=[name]),
             "laws": {name: {"function": f"law_{name}", "stress": f"stress_{name}",
                             "singular": (f"singular_{name}" if len(laws) > 2 else None),
                             "token": token, "variable": CUSTOM_SLOTS[token].variable}}}
    files.update(manifest(lowered, model))
    return files


__all__ = ["render_custom", "numpy_config", "NUMPY_MODULE", "C_SOURCE", "C_HEADER"]
