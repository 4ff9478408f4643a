"""What every generated function is: a FunctionSpec (name, arguments, outputs, facts),
the canonical order of its arguments and the check that it uses no other symbol.

Its own module (the model's symbols and groups only), so that a scene's law, which
generates a few functions of its own, does not build the whole model's specs to get it.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from scalebeam_sym.model.groups import K_s, mu_ratio, tau_c, tau_f
from scalebeam_sym.symbols import eta, m, psi, psidot, theta0


class ModelError(Exception):
    """The model cannot be generated as written (the message names the function)."""


@dataclass(frozen=True)
class FunctionSpec:
    name: str
    args: tuple[sp.Symbol, ...]
    outputs: tuple[tuple[str, sp.Expr], ...]
    doc: str
    #: which effect this function belongs to ("kinematics", "groups", "load" or an effect)
    family: str
    #: arguments in which the function is odd, f(−x) = −f(x) (shown symbolically)
    odd_in: tuple[str, ...] = ()
    #: arguments that enter as a plain factor, f = x·f|_{x=1} (shown symbolically)
    linear_in: tuple[str, ...] = ()
    #: whether the function is a dissipation integrand (W = ∫ f dψ): it gets C panel
    #: kernels and graded-mesh drivers
    integrand: bool = False
    #: whether the function is the gradient of a dissipation integrand (∇W = ∫ ∇f dψ): it
    #: gets a C panel kernel with one K15 and |K15 − G7| per output
    gradient_integrand: bool = False
    #: whether the function is a moment term in the phase of a sine load (∫ f dφ): it
    #: gets a C panel kernel
    phase_integrand: bool = False


#: canonical argument order of generated functions: state first, then groups
_ARG_CANON = (psi, eta, theta0, psidot, K_s, tau_f, tau_c, mu_ratio, m)


def _args_of(expr: sp.Expr) -> tuple[sp.Symbol, ...]:
    """The arguments an expression needs, in canonical order (new symbols sort last)."""
    free = expr.free_symbols
    extra = sorted(free - set(_ARG_CANON), key=lambda s: s.name)
    return tuple(a for a in _ARG_CANON if a in free) + tuple(extra)


def _checked(spec: FunctionSpec) -> FunctionSpec:
    """The spec, if its expressions use no symbol beyond its arguments."""
    free = set().union(*(e.free_symbols for _, e in spec.outputs))
    extra = sorted(s.name for s in free - set(spec.args))
    if extra:
        raise ModelError(f"{spec.name}({', '.join(a.name for a in spec.args)}): its expression "
                         f"uses {', '.join(extra)} beyond its arguments; add them to the "
                         "model's argument lists (symbols.py and the registry in "
                         "model/effects.py)")
    return spec


__all__ = ["FunctionSpec", "ModelError", "_ARG_CANON", "_args_of", "_checked"]
