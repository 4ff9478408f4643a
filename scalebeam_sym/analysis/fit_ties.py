"""Scene inputs tied to the free ones of a fit by an expression.

A tie is ``name → expression`` of the free parameters: a SymPy expression in symbols named
after them (``2*sympy.Symbol("m")``), or a Python callable taking the dict of free values
(``lambda p: 2 * p["m"]``).  The tied input is no parameter of the fit: it follows the free
ones at every trial point, its derivative enters the Jacobian through the chain rule, and
its standard error comes from the fit's covariance (linearized: gᵀ·cov·g with g its
gradient).

A SymPy expression is differentiated exactly (``sympy.diff``) and evaluated by
substitution; nothing is compiled or ``eval``-ed.  A callable's gradient is a central
difference with the step h = ε^(1/3)·max(|x|, 1e-300): its truncation error h²·|f'''|/6
and its rounding ε·|f|/h balance there, so the gradient is good to about ε^(2/3) ≈ 4e-11
relative for an expression of ordinary smoothness.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..errors import InputError

#: the central difference's relative step for a callable tie (see the module docstring)
TIE_STEP = float(np.finfo(float).eps ** (1 / 3))
_VALID = ("a SymPy expression in the free parameters, or a callable of their dict, e.g. "
          "lambda p: 2 * p['m']")


@dataclass(frozen=True)
class Tie:
    """One tied input: its ``value`` and ``gradient`` (∂/∂ each free parameter) at a dict
    of free values."""

    name: str
    text: str
    uses: tuple[str, ...]
    _value: Callable[[Mapping[str, float]], float]
    _gradient: Callable[[Mapping[str, float]], dict[str, float]]

    def value(self, free: Mapping[str, float]) -> float:
        return self._value(free)

    def gradient(self, free: Mapping[str, float]) -> dict[str, float]:
        return self._gradient(free)


def _finite(name: str, x: Any, at: Mapping[str, float]) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise InputError(f"tied: {name} gives {x!r}, not a number", argument="tied",
                         key=name, value=x, valid=_VALID) from None
    if not np.isfinite(v):
        raise InputError(f"tied: {name} = {v!r} is not finite at "
                         f"{', '.join(f'{k} = {x:.6g}' for k, x in at.items())}",
                         argument="tied", key=name, value=v, valid="a finite number")
    return v


def _sympy_tie(name: str, expr, free: Sequence[str]) -> Tie:
    import sympy as sp

    names = sorted(s.name for s in expr.free_symbols)
    unknown = [n for n in names if n not in free]
    if unknown:
        raise InputError(f"tied: {name} = {expr} uses {unknown[0]!r}, which is not a free "
                         f"parameter: free are {', '.join(free)}", argument="tied",
                         key=name, value=str(expr), valid=", ".join(free))
    syms = {s.name: s for s in expr.free_symbols}
    derivs = {n: sp.diff(expr, syms[n]) for n in names}

    def subs(e, p):
        return e.subs({syms[n]: p[n] for n in names}).evalf(17)

    return Tie(name, str(expr), tuple(names),
               lambda p: _finite(name, subs(expr, p), p),
               lambda p: {n: _finite(f"d{name}/d{n}", subs(d, p), p)
                          for n, d in derivs.items()})


def _callable_tie(name: str, fn, free: Sequence[str]) -> Tie:
    def value(p):
        try:
            x = fn(dict(p))
        except (ArithmeticError, ValueError, KeyError, TypeError) as exc:
            raise InputError(f"tied: {name}'s callable failed: {type(exc).__name__}: {exc}",
                             argument="tied", key=name, valid=_VALID) from None
        return _finite(name, x, p)

    def gradient(p):
        out = {}
        for n in free:
            h = TIE_STEP * max(abs(p[n]), 1e-300)
            up, down = dict(p), dict(p)
            up[n], down[n] = p[n] + h, p[n] - h
            out[n] = (value(up) - value(down)) / (2 * h)
        return out

    text = getattr(fn, "__name__", "callable")
    return Tie(name, f"{text}(free values)", tuple(free), value, gradient)


def make_ties(tied: Mapping[str, Any] | None, free: Sequence[str],
              valid: Sequence[str]) -> tuple[Tie, ...]:
    """The ties of ``tied`` (name → SymPy expression or callable), each a scene input the
    model depends on (one of ``valid``) and not free; text is refused (the command line
    reads its own)."""
    import sympy as sp

    out = []
    for name, how in dict(tied or {}).items():
        if name in free:
            raise InputError(f"tied: {name} is free: a parameter is either free or tied",
                             argument="tied", key=name, valid="an input that is not free")
        if name not in valid:
            raise InputError(f"tied: {name!r} is not an input the model depends on here: "
                             f"valid are {', '.join(valid)}", argument="tied", key=name,
                             valid=", ".join(valid))
        if isinstance(how, str):
            raise InputError(f"tied: {name} = {how!r} is text: pass {_VALID}",
                             argument="tied", key=name, value=how, valid=_VALID,
                             hint="the text form is read by scalebeam_sym.cli.grammar."
                                  "parse_ties")
        if isinstance(how, sp.Basic):
            out.append(_sympy_tie(name, sp.sympify(how), free))
        elif isinstance(how, (int, float, np.number)):
            raise InputError(f"tied: {name} = {how!r} is a number: a fixed input is not free "
                             "(set it in the scene or in start=)", argument="tied",
                             key=name, value=how, valid=_VALID)
        elif callable(how):
            out.append(_callable_tie(name, how, free))
        else:
            raise InputError(f"tied: {name} = {how!r} is not {_VALID}", argument="tied",
                             key=name, value=how, valid=_VALID)
    return tuple(out)


__all__ = ["Tie", "make_ties", "TIE_STEP"]
