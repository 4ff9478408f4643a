"""Printers per backend: SymPy's NumPy and C99 printers with the few extensions we need."""
from __future__ import annotations

import sympy as sp
from sympy.codegen.cfunctions import hypot
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter


class ScalebeamNumPyPrinter(NumPyPrinter):
    """NumPy printer: Heaviside with an explicit H(0), integer powers as products."""

    def _print_Heaviside(self, expr):
        x, h0 = expr.args[0], expr.args[1] if len(expr.args) > 1 else sp.Rational(1, 2)
        return f"numpy.heaviside({self._print(x)}, {self._print(sp.Float(h0, 17))})"

    def _print_Engaged(self, expr):
        a, x = (self._print(v) for v in expr.args)
        return f"numpy.where(numpy.less({a}, 0), 0.0, {x})"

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

    def _print_Engaged(self, expr):
        a, x = (self._print(v) for v in expr.args)
        return f"(({a}) < 0 ? 0.0 : ({x}))"

    def _print_Pow(self, expr):
        base, exp = expr.args
        if (isinstance(base, hypot) and base.args[0] == 1 and not exp.is_Integer):
            # hypot(1, z)^k = (1 + z²)^(k/2): one pow, no hypot; sb_pow_1p2 takes |z|^k
            # where z² would overflow (see C_HELPERS)
            return f"sb_pow_1p2({self._print(base.args[1])}, {self._print(exp)})"
        if exp.is_Integer and 2 <= exp <= 4 and base.is_Symbol:
            b = self._print(base)
            return "(" + "*".join([b] * int(exp)) + ")"
        if exp.is_Integer and -4 <= exp <= -2 and base.is_Symbol:
            b = self._print(base)
            return "(1.0/(" + "*".join([b] * int(-exp)) + "))"
        return super()._print_Pow(expr)


#: static helpers the C printer's output calls, emitted once at the top of the source
C_HELPERS = """/* (1 + z^2)^(k/2) = hypot(1, z)^k without forming an overflowing z^2: below
 * |z| = 1e150 the square is exact to one rounding; above it 1 + z^2 rounds to z^2. */
static inline double sb_pow_1p2(double z, double k) {
    const double az = fabs(z);
    return az < 1e150 ? pow(1 + z*z, 0.5*k) : pow(az, k);
}
"""
