"""derive for one effect on demand: the generated files of a user's law.

The same pipeline as the built-in model (specs from the effect, stability rewrites, CSE,
the NumPy and C printers with their panel kernels and graded drivers, the manifest rows
with every derived fact), restricted to one effect and written under its own names, so
the files can live in the user's cache beside the built-in ones.
"""
from __future__ import annotations

import sympy as sp

from scalebeam_sym.model.custom_effects import CUSTOM_SLOTS, law_expression
from scalebeam_sym.model.custom_law import CustomLaw

from .backends import CBackend, CConfig, NumpyBackend, NumpyConfig, manifest
from .pipeline import lower_named
from .registry import effect_entries
from .spec import FunctionSpec, _args_of, _checked, _effect_specs

NUMPY_MODULE = "numpy_law.py"
C_SOURCE, C_HEADER = "law.c", "law.h"


def _law_spec(name: str, token: str, law: CustomLaw) -> FunctionSpec:
    """The law itself, μ(rate; parameters), for the check of the rates a scene reaches."""
    slot = CUSTOM_SLOTS[token]
    expr = law_expression(law)
    rate = sp.Symbol(slot.variable, real=True)
    expr = expr.xreplace({law.variable: rate})
    args = (rate,) + tuple(a for a in _args_of(expr) if a != rate)
    return FunctionSpec(f"law_{name}", args, ((f"law_{name}", expr),),
                        f"the user's law {law.text.strip()} [{slot.unit}]", name)


def numpy_config(token: str) -> NumpyConfig:
    """The NumPy module of a law: the law's rate is sampled like ψ (one value per rate)."""
    return NumpyConfig(module_name=NUMPY_MODULE, sampled=("psi", CUSTOM_SLOTS[token].variable))


def render_custom(name: str, token: str, law: CustomLaw, stem: str) -> dict[str, str]:
    """Files (name → text) of the registered effect ``name`` built from ``law``; the C
    source includes ``<stem>.h``, the name its build gives the header."""
    specs = _effect_specs(name) + [_law_spec(name, token, law)]
    specs = [_checked(s) for s in specs]
    lowered = [lower_named(s) for s in specs]
    files = NumpyBackend(numpy_config(token)).render(lowered)
    c = CBackend(CConfig(source_name=C_SOURCE, header_name=f"{stem}.h")).render(lowered)
    files.update({C_SOURCE: c[C_SOURCE], C_HEADER: c[f"{stem}.h"]})
    model = {"effects": effect_entries(specs, names=[name]),
             "laws": {name: {"function": f"law_{name}", "token": token,
                             "variable": CUSTOM_SLOTS[token].variable}}}
    files.update(manifest(lowered, model))
    return files


__all__ = ["render_custom", "numpy_config", "NUMPY_MODULE", "C_SOURCE", "C_HEADER"]
