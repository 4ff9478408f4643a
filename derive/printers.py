"""Printers per backend: SymPy's NumPy and C99 printers with the few extensions we need."""
from __future__ import annotations

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter


class ScalebeamNumPyPrinter(NumPyPrinter):
    """NumPy printer: Heaviside with an explicit H(0), integer powers as products."""

    def _print_Heaviside(self, expr):
        x, h0 = expr.args[0], expr.args[1] if len(expr.args) > 1 else sp.Rational(1, 2)
        return f"numpy.heaviside({self._print(x)}, {self._print(sp.Float(h0, 17))})"

    def _print_Pow(self, expr, rational=False):
        if expr.exp == 2 and expr.base.is_Symbol:
            b = self._print(expr.base)
            return f"({b}*{b})"  # parenthesised: a/x**2 must not print as a/x*x
        return super()._print_Pow(expr, rational=rational)


class ScalebeamC99Printer(C99CodePrinter):
    """C99 printer: Heaviside as a branch-free select, small integer powers multiplied."""

    def _print_Heaviside(self, expr):
        x = self._print(expr.args[0])
        h0 = expr.args[1] if len(expr.args) > 1 else sp.Rational(1, 2)
        if h0 == 1:
            return f"(({x}) < 0 ? 0.0 : 1.0)"
        return f"(({x}) < 0 ? 0.0 : (({x}) > 0 ? 1.0 : {self._print(sp.Float(h0, 17))}))"

    def _print_Pow(self, expr):
        base, exp = expr.args
        if exp.is_Integer and 2 <= exp <= 4 and base.is_Symbol:
            b = self._print(base)
            return "(" + "*".join([b] * int(exp)) + ")"
        if exp.is_Integer and -4 <= exp <= -2 and base.is_Symbol:
            b = self._print(base)
            return "(1.0/(" + "*".join([b] * int(-exp)) + "))"
        return super()._print_Pow(expr)
