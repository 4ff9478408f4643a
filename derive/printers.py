"""Printers per backend: SymPy's NumPy and C99 printers with the few extensions we need."""
from __future__ import annotations

import sympy as sp
from sympy.codegen.cfunctions import hypot
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.precedence import PRECEDENCE


class RealAbs(sp.Function):
    """|x| of an expression known to be real on the valid domain (r̄', ψ̇).  Unlike Abs it
    never rewrites itself as sqrt(x·conj(x)) when SymPy cannot prove x real, which no
    printer could emit; it prints as fabs / numpy.abs."""

    nargs = 1


class RealSign(sp.Function):
    """sign(x) of a real x (see RealAbs): −1, 0 or 1."""

    nargs = 1


def real_abs_sign(expr: sp.Expr) -> sp.Expr:
    """Abs and sign of real arguments as RealAbs/RealSign, before a substitution that would
    make SymPy lose track of their reality."""
    return expr.replace(sp.Abs, RealAbs).replace(sp.sign, RealSign)


class ScalebeamNumPyPrinter(NumPyPrinter):
    """NumPy printer: Heaviside with an explicit H(0), integer powers as products, 1/x
    as a division, the fast calls of fast_forms as NumPy functions or _NUMPY_HELPERS."""

    def _print_Heaviside(self, expr):
        x, h0 = expr.args[0], expr.args[1] if len(expr.args) > 1 else sp.Rational(1, 2)
        return f"numpy.heaviside({self._print(x)}, {self._print(sp.Float(h0, 17))})"

    def _print_Engaged(self, expr):
        a, x = (self._print(v) for v in expr.args)
        return f"numpy.where(numpy.less({a}, 0), 0.0, {x})"

    def _print_FastCall(self, expr):
        return f"{expr.numpy_name}({', '.join(self._print(a) for a in expr.args)})"

    # SymPy dispatches a Function subclass on its own name only
    _print_SinHalf = _print_CosHalf = _print_Norm2 = _print_Pow1p2 = _print_FastCall

    def _print_RealAbs(self, expr):
        return f"numpy.abs({self._print(expr.args[0])})"

    def _print_RealSign(self, expr):
        return f"numpy.sign({self._print(expr.args[0])})"

    # The functions below occur only in laws written in scenes (the built-in model prints
    # none of them).  SymPy's own forms need imports the module does not make
    # (functools.reduce, math.erf) or work on scalars only.
    def _print_Min(self, expr):
        return self._nested("numpy.minimum", expr.args)

    def _print_Max(self, expr):
        return self._nested("numpy.maximum", expr.args)

    def _nested(self, func, args):
        # f(a, f(b, c)): numpy.minimum/maximum propagate NaN, as sb_min/sb_max in C
        text = self._print(args[-1])
        for a in reversed(args[:-1]):
            text = f"{func}({self._print(a)}, {text})"
        return text

    def _print_And(self, expr):
        # logical_and.reduce of a tuple needs operands of one shape
        return self._nested("numpy.logical_and", expr.args)

    def _print_Or(self, expr):
        return self._nested("numpy.logical_or", expr.args)

    def _print_erf(self, expr):
        return f"{self._module_format('scipy.special.erf')}({self._print(expr.args[0])})"

    def _print_Piecewise(self, expr):
        # nested numpy.where: every piece broadcasts (numpy.select needs array conditions),
        # and no piece left is NaN, as in C
        text = "numpy.nan"
        for e, c in reversed(expr.args):
            if c == sp.true:
                text = self._print(e)
            else:
                text = f"numpy.where({self._print(c)}, {self._print(e)}, {text})"
        return text

    def _print_Pow(self, expr, rational=False):
        if expr.exp == -1:
            # a division, not numpy.power(x, -1.0) (a pow per element)
            return f"(1/{self.parenthesize(expr.base, PRECEDENCE['Pow'])})"
        if expr.exp == 2 and expr.base.is_Symbol:
            b = self._print(expr.base)
            return f"({b}*{b})"  # parenthesised: a/x**2 must not print as a/x*x
        return super()._print_Pow(expr, rational=rational)


class ScalebeamC99Printer(C99CodePrinter):
    """C99 printer: Heaviside as a branch-free select, small integer powers multiplied,
    the fast calls of fast_forms as the one-element selectors of C_HELPERS."""

    def _print_Heaviside(self, expr):
        x = self._print(expr.args[0])
        h0 = expr.args[1] if len(expr.args) > 1 else sp.Rational(1, 2)
        if h0 == 1:
            return f"(({x}) < 0 ? 0.0 : 1.0)"
        return f"(({x}) < 0 ? 0.0 : (({x}) > 0 ? 1.0 : {self._print(sp.Float(h0, 17))}))"

    def _print_Engaged(self, expr):
        a, x = (self._print(v) for v in expr.args)
        return f"(({a}) < 0 ? 0.0 : ({x}))"

    def _print_FastCall(self, expr):
        return f"{expr.c_scalar}({', '.join(self._print(a) for a in expr.args)})"

    _print_SinHalf = _print_CosHalf = _print_Norm2 = _print_Pow1p2 = _print_FastCall

    def _print_RealAbs(self, expr):
        return f"fabs({self._print(expr.args[0])})"

    def _print_RealSign(self, expr):
        x = self._print(expr.args[0])
        return f"(double)((({x}) > 0) - (({x}) < 0))"

    # the law-only functions (see the NumPy printer); their helpers are LAW_C_HELPERS
    def _print_Min(self, expr):
        return self._nested("sb_min", expr.args)

    def _print_Max(self, expr):
        return self._nested("sb_max", expr.args)

    def _nested(self, func, args):
        text = self._print(args[-1])
        for a in reversed(args[:-1]):
            text = f"{func}({self._print(a)}, {text})"
        return text

    def _print_sign(self, expr):
        return f"sb_sign({self._print(expr.args[0])})"

    def _print_Piecewise(self, expr):
        # one line, and NaN where no piece holds (as the NumPy printer)
        text = "NAN"
        for e, c in reversed(expr.args):
            if c == sp.true:
                text = self._print(e)
            else:
                text = f"(({self._print(c)}) ? ({self._print(e)}) : ({text}))"
        return text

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


#: |x| up to which sb_sin_poly/sb_cos_poly hold (ψ/2 < 0.62 on the valid domain)
TRIG_POLY_RANGE = 0.65
#: Taylor terms: x^17/17! and x^18/18! are below 1e-2 ulp of sin, cos at |x| = 0.65
SIN_DEGREE, COS_DEGREE = 15, 16


def _horner(coeffs: list[float], var: str) -> str:
    # c0 + v*(c1 + v*(c2 + ...)), coefficients as round-trip decimal literals
    text = repr(coeffs[-1])
    for c in reversed(coeffs[:-1]):
        text = f"{c!r} + {var}*({text})"
    return text


def _taylor(first: int, last: int) -> list[float]:
    # the Taylor coefficients (-1)^(n//2) / n! of sin (n odd) or cos (n even), n = first,
    # first + 2, ..., last, each rounded once from the exact rational
    return [float(sp.Rational((-1) ** (n // 2), sp.factorial(n)))
            for n in range(first, last + 1, 2)]


def _trig_helpers() -> str:
    sin_tail = _horner(_taylor(3, SIN_DEGREE), "x2")  # (sin x − x)/x³
    cos_tail = _horner(_taylor(4, COS_DEGREE), "x2")  # (cos x − 1 + x²/2)/x⁴
    return f"""/* sin, cos on |x| <= {TRIG_POLY_RANGE} as Taylor polynomials (Horner, <= 1 ulp against
 * mpmath; branch-free so the loops holding them vectorize).  sb_trig_out is true where
 * they do not hold (also NaN, inf): there the libm call is used instead. */
static inline int sb_trig_out(double x) {{
    return !(fabs(x) <= {TRIG_POLY_RANGE});
}}
static inline double sb_sin_poly(double x) {{
    const double x2 = x*x;
    const double s = x + x*(x2*({sin_tail}));
    return copysign(s, x);  /* sin(-0) = -0; sin x has the sign of x here */
}}
static inline double sb_cos_poly(double x) {{
    const double x2 = x*x;
    return 1 + (x2*(-0.5) + (x2*x2)*({cos_tail}));
}}
static inline double sb_sin(double x) {{
    return sb_trig_out(x) ? sin(x) : sb_sin_poly(x);
}}
static inline double sb_cos(double x) {{
    return sb_trig_out(x) ? cos(x) : sb_cos_poly(x);
}}
/* hypot(a, b) as sqrt(a^2 + b^2) (sqrt is an instruction) while the sum of squares is far
 * from over- and underflow; sb_norm2_out is true elsewhere (also NaN, inf, 0). */
static inline int sb_norm2_out(double a, double b) {{
    const double s = a*a + b*b;
    return !((s >= 1e-290) & (s <= 1e290));  /* & not &&: no branch in the loop */
}}
static inline double sb_norm2_fast(double a, double b) {{
    return sqrt(a*a + b*b);
}}
static inline double sb_norm2(double a, double b) {{
    return sb_norm2_out(a, b) ? hypot(a, b) : sb_norm2_fast(a, b);
}}
"""


#: terms of the series: 2 atanh(s) to s^(2·LOG_TERMS−1) on |s| ≤ 0.1716 (m ∈ [√½, √2)),
#: exp(r) to r^EXP_DEGREE on |r| ≤ ln2/2: the first omitted terms are below 1e-2 ulp
LOG_TERMS, EXP_DEGREE = 11, 13


def _pow_helpers() -> str:
    atanh_tail = _horner([float(sp.Rational(2, 2 * j + 3)) for j in range(LOG_TERMS - 1)],
                         "s2")  # (log m − 2s)/s³
    exp_poly = _horner([float(1 / sp.factorial(n)) for n in range(EXP_DEGREE + 1)], "r")
    ln2 = sp.log(2)
    ln2_hi = float(sp.Rational(int(sp.floor(ln2 * 2**32)), 2**32))  # n·ln2_hi exact, |n| < 2^20
    ln2_lo = float(ln2 - sp.Rational(ln2_hi))
    return f"""/* (1 + z^2)^(k/2) = exp(k/2 log(1 + z^2)) with both on polynomials, branch-free for
 * the vectorized loops.  log(1 + z^2) is within 1.5 ulp, so the result is within about
 * 1.5 (1 + |k/2 log(1 + z^2)|) ulp, what the rounding of the inputs costs anyway (the
 * sensitivity to m is m/2 log(1 + z^2), to z about k): kept to m = 1 + k in [0.25, 3] and
 * |z| <= 1e150, where that holds and nothing over- or underflows; sb_pow_1p2_out is true
 * elsewhere (also NaN, inf), where the libm pow of sb_pow_1p2 is used.
 * log: 1 + z^2 = 2^e m, m in [sqrt(1/2), sqrt(2)), log m = 2 atanh((m - 1)/(m + 1));
 * exp: t = n ln2 + r, |r| <= ln2/2, 2^n from the bits of the rounded t/ln2. */
static inline int sb_pow_1p2_out(double z, double k) {{
    return !((fabs(z) <= 1e150) & (k >= -0.75) & (k <= 2));
}}
static inline double sb_pow_1p2_fast(double z, double k) {{
    const double u = 1 + z*z;
    uint64_t ub;
    memcpy(&ub, &u, sizeof ub);
    const uint64_t mb = (ub & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL;
    double mant;
    memcpy(&mant, &mb, sizeof mant);
    const int big = mant > 1.4142135623730951;
    const double m = big ? 0.5*mant : mant;
    const double e = (double)(int64_t)((ub >> 52) & 0x7ff) - 1023 + (big ? 1 : 0);
    const double s = (m - 1)/(m + 1);
    const double s2 = s*s;
    const double logm = 2*s + s*(s2*({atanh_tail}));
    const double t = 0.5*k*(e*{ln2_hi!r} + (e*{ln2_lo!r} + logm));
    const double kd = t*1.4426950408889634 + 0x1.8p52;
    const double n = kd - 0x1.8p52;
    const double r = (t - n*{ln2_hi!r}) - n*{ln2_lo!r};
    uint64_t kb;
    memcpy(&kb, &kd, sizeof kb);
    const uint64_t sb = (kb << 52) + 0x3ff0000000000000ULL;  /* 2^n, |n| <= 1010 */
    double scale;
    memcpy(&scale, &sb, sizeof scale);
    return scale*({exp_poly});
}}
static inline double sb_pow_1p2_sel(double z, double k) {{
    return sb_pow_1p2_out(z, k) ? sb_pow_1p2(z, k) : sb_pow_1p2_fast(z, k);
}}
"""


#: static helpers the C printer's output calls, emitted once at the top of the source
C_HELPERS = """/* (1 + z^2)^(k/2) = hypot(1, z)^k without forming an overflowing z^2: below
 * |z| = 1e150 the square is exact to one rounding; above it 1 + z^2 rounds to z^2. */
static inline double sb_pow_1p2(double z, double k) {
    const double az = fabs(z);
    return az < 1e150 ? pow(1 + z*z, 0.5*k) : pow(az, k);
}
""" + _trig_helpers() + _pow_helpers()


#: helpers of the law-only functions, emitted into a source only where it calls them (so
#: the built-in source is unchanged).  They propagate NaN as NumPy does (fmin, fmax and
#: a comparison would drop it).
LAW_C_HELPERS = {
    "sb_min": """static inline double sb_min(double a, double b) {
    return (a < b || isnan(a)) ? a : b;
}""",
    "sb_max": """static inline double sb_max(double a, double b) {
    return (a > b || isnan(a)) ? a : b;
}""",
    "sb_sign": """static inline double sb_sign(double x) {
    return isnan(x) ? x : (double)((x > 0) - (x < 0));
}""",
}
