"""A viscosity law written by the user as text, parsed safely into a SymPy expression.

The text is parsed with ``ast.parse(text, mode="eval")`` only; the SymPy expression is
built here node by node from a whitelist (numbers, names, ``+ - * / **``, unary ``+ -``,
calls of :data:`ALLOWED_FUNCTIONS` by plain name).  Nothing of the text is handed to
``eval``, ``exec``, ``sympify`` or ``parse_expr``.  Anything else is a
:class:`CustomLawError` naming the construct.

The one conditional is ``where(condition, a, b)`` (a where the condition holds, else b, as
``numpy.where``), a SymPy Piecewise.  Comparisons (``< <= > >=``, chained) and ``and``,
``or``, ``not`` are allowed in its condition only, where they cannot become a value;
``==`` and ``!=`` are refused (floating-point equality of a computed rate is chance).

Numbers never grow without bound: integer literals stay exact only while small, every
exact constant that grows past :data:`_EXACT_LIMIT` becomes a Float, constant powers fold
in floating point unless the exact result is small, and a numeric exponent is limited to
:data:`MAX_EXPONENT` in magnitude, so ``gamma_dot**10**10**10`` is refused at once.

Assumptions on the symbols: ``gamma_dot`` (the film's shear rate |v_rel|/h in 1/s) is
nonnegative real; a parameter is positive when the value given at parse time is > 0, and
real otherwise.  The law is therefore tied to the signs of those values:
:func:`check_viscosity` refuses values that contradict a positive assumption (parse again
with the new values instead).
"""
from __future__ import annotations

import ast
import difflib
import hashlib
import json
import keyword
import math
import operator
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import sympy as sp
from sympy.codegen.cfunctions import expm1, log1p

from ..errors import InputError
from .law_forms import finite_form, singular_points, stress

VARIABLE = "gamma_dot"
MAX_TEXT_LENGTH = 2000
MAX_NODES = 400
MAX_DEPTH = 100
#: calls inside calls: SymPy's assumptions on a nest of hyperbolic functions cost about
#: 3x per level (tanh nested 4 deep derives in about 20 s, 8 deep in hours), while the
#: laws of the literature nest two or three (a where of an exp of a log)
MAX_CALL_DEPTH = 4
#: calls in all, and uses of the rate: the derivation's cost grows with each (SymPy's
#: assumptions on every function of the rate, the gradients' products); 17 tanh of the
#: rate side by side, or a product of 17 factors in it, took 60 to 110 s to derive
MAX_CALLS = 6
MAX_RATE_USES = 8
MAX_EXPONENT = 1000
_EXACT_LIMIT = 10**15          # exact rationals beyond this become Floats
_EXACT_LITERAL_LIMIT = 10**6   # integer literals at or beyond this are read as Floats
_EXACT_POWER_BITS = 64         # a constant power stays exact only if it fits in this


def _where(condition: sp.Basic, a: sp.Expr, b: sp.Expr) -> sp.Expr:
    return sp.Piecewise((a, condition), (b, True))


ALLOWED_FUNCTIONS: dict[str, Callable[..., sp.Expr]] = {
    "exp": sp.exp, "expm1": expm1, "log": sp.log, "log1p": log1p, "sqrt": sp.sqrt,
    "tanh": sp.tanh, "sinh": sp.sinh, "cosh": sp.cosh, "atan": sp.atan, "asinh": sp.asinh,
    "erf": sp.erf, "abs": sp.Abs, "sign": sp.sign, "min": sp.Min, "max": sp.Max,
    "pow": sp.Pow, "where": _where,
}
# functions of one number, folded in floating point (abs, sign, min, max stay exact)
_FLOAT_FUNCTIONS: dict[str, Callable[[float], float]] = {
    "exp": math.exp, "expm1": math.expm1, "log": math.log, "log1p": math.log1p,
    "sqrt": math.sqrt, "tanh": math.tanh, "sinh": math.sinh, "cosh": math.cosh,
    "atan": math.atan, "asinh": math.asinh, "erf": math.erf,
}
# (fewest, most) positional arguments; None: no upper bound
_ARITY: dict[str, tuple[int, int | None]] = {
    **{name: (1, 1) for name in ALLOWED_FUNCTIONS}, "min": (2, None), "max": (2, None),
    "pow": (2, 2), "where": (3, 3),
}
_ALLOWED_TEXT = ("allowed: numbers, names, + - * / **, unary - and +, calls of "
                 + ", ".join(sorted(ALLOWED_FUNCTIONS))
                 + "; comparisons < <= > >= with and, or, not only in where's condition")
_COMPARISONS = {ast.Lt: sp.Lt, ast.LtE: sp.Le, ast.Gt: sp.Gt, ast.GtE: sp.Ge}

_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Pow: None}
_CONSTRUCTS = {
    ast.Attribute: "attribute access", ast.Subscript: "subscript", ast.Slice: "slice",
    ast.Lambda: "lambda", ast.ListComp: "comprehension", ast.SetComp: "comprehension",
    ast.DictComp: "comprehension", ast.GeneratorExp: "comprehension",
    ast.JoinedStr: "f-string", ast.FormattedValue: "f-string", ast.Starred: "starred argument",
    ast.Compare: "comparison", ast.BoolOp: "boolean operator", ast.IfExp:
    "conditional expression", ast.NamedExpr: "assignment expression (:=)",
    ast.List: "list", ast.Tuple: "tuple", ast.Set: "set", ast.Dict: "dict",
    ast.Await: "await", ast.Yield: "yield", ast.YieldFrom: "yield",
}
_OPERATOR_NAMES = {
    ast.Mod: "%", ast.FloorDiv: "//", ast.MatMult: "@", ast.LShift: "<<", ast.RShift: ">>",
    ast.BitAnd: "&", ast.BitOr: "|", ast.BitXor: "^", ast.Not: "not", ast.Invert: "~",
}


class CustomLawError(InputError):
    """The viscosity text is not a valid, safe law, or its values make it non-physical."""


@dataclass(frozen=True)
class CustomLaw:
    """A parsed viscosity law μ(gamma_dot; parameters) in Pa s."""

    text: str
    expr: sp.Expr
    variable: sp.Symbol
    parameters: tuple[str, ...]

    def symbol(self, name: str) -> sp.Symbol:
        """The SymPy symbol of a used parameter (or of ``gamma_dot``) in :attr:`expr`."""
        for s in self.expr.free_symbols | {self.variable}:
            if s.name == name:
                return s
        raise KeyError(name)

    def digest(self) -> str:
        """SHA-256 of a canonical form, independent of whitespace, run and hash seed."""
        canon = json.dumps({"format": "custom_law/1", "expr": sp.srepr(self.expr),
                            "parameters": list(self.parameters)}, sort_keys=True)
        return hashlib.sha256(canon.encode()).hexdigest()


def variable_symbol() -> sp.Symbol:
    """The shear-rate symbol: nonnegative real."""
    return sp.Symbol(VARIABLE, nonnegative=True, real=True)


def parameter_symbol(name: str, value: float) -> sp.Symbol:
    """A parameter's symbol: positive if its value is > 0, real otherwise."""
    return sp.Symbol(name, positive=True) if value > 0 else sp.Symbol(name, real=True)


def parse_viscosity(text: str, parameters: Mapping[str, float], *,
                    key: str = "fluid.viscosity") -> CustomLaw:
    """Parse ``text`` into a :class:`CustomLaw`; every name must be ``gamma_dot``, an
    allowed function or a key of ``parameters`` (given but unused parameters are fine)."""
    if not isinstance(text, str):
        raise CustomLawError(f"{key} = {text!r} must be a text expression in {VARIABLE}")
    if len(text) > MAX_TEXT_LENGTH:
        raise CustomLawError(f"{key}: the expression has {len(text)} characters; at most "
                             f"{MAX_TEXT_LENGTH} are allowed")
    symbols = {name: parameter_symbol(name, v)
               for name, v in _checked_parameters(parameters, key).items()}
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        where = f" at column {exc.offset}" if exc.offset else ""
        raise CustomLawError(f"{key}: not a valid expression{where}: {exc.msg}") from None
    except (ValueError, RecursionError, MemoryError) as exc:
        raise CustomLawError(f"{key}: not a valid expression: {exc}") from None
    _check_size(tree, key)
    var = variable_symbol()
    builder = _Builder(text.strip(), key, {VARIABLE: var, **symbols})
    expr = builder.build(tree.body)
    # a parameter SymPy cancelled (mu0 - mu0) is not used
    used = tuple(sorted(s.name for s in expr.free_symbols if s.name != VARIABLE))
    return CustomLaw(text=text, expr=expr, variable=var, parameters=used)


def check_viscosity(law: CustomLaw, values: Mapping[str, float], gamma_dot_max: float, *,
                    key: str = "fluid.viscosity", points: int = 400) -> None:
    """Refuse a law whose stress τ = μ·γ̇ is not finite, or whose viscosity is not positive,
    at a shear rate in [0, gamma_dot_max].

    μ may be +inf at γ̇ = 0 (a power law with n < 1) as long as τ has a finite limit
    there; removable singularities at rest count by their limits (law_forms).  The law is
    sampled at 0, on a log-spaced grid from 1e-9·gamma_dot_max to gamma_dot_max, and at
    every rate in range where SymPy finds a denominator or a logarithm's argument
    vanishing; the message names the smallest failing rate and what fails there.
    """
    if not (math.isfinite(gamma_dot_max) and gamma_dot_max >= 0):
        raise ValueError(f"gamma_dot_max = {gamma_dot_max!r} must be finite and >= 0")
    args = []
    for name in law.parameters:
        if name not in values:
            raise CustomLawError(f"{key}: the law uses {name!r} but no value is given for it")
        v = values[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise CustomLawError(f"{_sibling(key, name)} = {v!r} must be a finite number")
        if law.symbol(name).is_positive and v <= 0:
            raise CustomLawError(f"{_sibling(key, name)} = {v!r}: the law was parsed with "
                                 f"{name} > 0; parse it again with this value")
        args.append(float(v))
    g = law.variable
    # the forms derive emits, in the law's symbols (numbers put into SymPy could overflow
    # its arbitrary-precision floats where floating point gives inf)
    forms = {"mu": finite_form(law.expr, g).expr,
             "tau": finite_form(stress(law.expr, g), g).expr}
    symbols = [g, *(law.symbol(n) for n in law.parameters)]
    fns = {k: sp.lambdify(symbols, f, modules=["scipy", "numpy"]) for k, f in forms.items()}
    rates = np.concatenate(([0.0], np.geomspace(1e-9 * gamma_dot_max, gamma_dot_max, points)
                            if gamma_dot_max > 0 else []))
    eps = float(np.finfo(float).eps)
    points_at = sp.lambdify(symbols[1:], list(dict.fromkeys(
        singular_points(forms["mu"], g) + singular_points(forms["tau"], g))), modules="numpy")
    with np.errstate(all="ignore"):
        for r in np.asarray(points_at(*args), dtype=complex).ravel():
            if r.imag == 0 and 0 < r.real <= gamma_dot_max * (1 + 1e-6):
                rates = np.concatenate((rates, r.real * (1 + np.array([0, -4 * eps, 4 * eps]))))
    rates = np.sort(rates)
    with np.errstate(all="ignore"):
        # parameters as arrays of the rates' shape: a condition on parameters alone
        # (where(mu0 > 2, ...)) must give a mask like one on the rate
        value = {k: np.broadcast_to(np.asarray(f(rates, *(np.full_like(rates, a) for a in args)),
                                               dtype=complex), rates.shape)
                 for k, f in fns.items()}
    mu_v, tau_v = value["mu"], value["tau"]
    real = (mu_v.imag == 0) & (tau_v.imag == 0)
    good_mu = real & (mu_v.real > 0) & (np.isfinite(mu_v) | ((rates == 0) & (mu_v.real ==
                                                                               np.inf)))
    good_tau = real & np.isfinite(tau_v)
    if not (good_mu & good_tau).all():
        i = int(np.argmin(good_mu & good_tau))
        valid = (f"valid: mu > 0 and tau = mu*{VARIABLE} finite for 0 <= {VARIABLE} <= "
                 f"{gamma_dot_max:.6g} 1/s")
        y = mu_v[i].real if mu_v[i].imag == 0 else mu_v[i]
        t = tau_v[i].real if tau_v[i].imag == 0 else tau_v[i]
        at = f"{VARIABLE} = {rates[i]:.6g} 1/s"
        if not (real[i] and mu_v[i].real > 0):
            what = f"not positive and finite at {at} (value {y:.6g})"
        elif not good_tau[i]:
            what = f"the stress mu*{VARIABLE} is not finite at {at} (mu = {y:.6g}, tau = {t:.6g})"
        else:
            what = f"the viscosity diverges at {at} (value {y:.6g})"
        raise CustomLawError(f"{key}: {what}; {valid}")


def _sibling(key: str, name: str) -> str:
    """The scene key of a parameter next to the law's key: fluid.viscosity -> fluid.mu0."""
    return f"{key.rpartition('.')[0]}.{name}" if "." in key else name


def _checked_parameters(parameters: Mapping[str, float], key: str) -> dict[str, float]:
    out = {}
    for name, value in parameters.items():
        where = _sibling(key, name)
        if not isinstance(name, str) or not name.isidentifier() or not name.isascii():
            raise CustomLawError(f"{where}: parameter name {name!r} is not an ASCII identifier")
        if keyword.iskeyword(name):
            raise CustomLawError(f"{where}: parameter name {name!r} is a Python keyword")
        if name.startswith("__") or name.endswith("__"):
            raise CustomLawError(f"{where}: parameter name {name!r} is a dunder name")
        if name in ALLOWED_FUNCTIONS or name == VARIABLE:
            raise CustomLawError(f"{where}: parameter name {name!r} shadows "
                                 f"{'the shear rate' if name == VARIABLE else 'a function'}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise CustomLawError(f"{where} = {value!r} must be a finite number")
        out[name] = value
    return out


def _check_size(tree: ast.AST, key: str) -> None:
    """Bound the node count, the depth and the nesting of calls before the recursive
    build (no deep recursion, and no derivation that cannot finish)."""
    count, stack, n_calls, n_rate = 0, [(tree, 0, 0)], 0, 0
    while stack:
        node, depth, calls = stack.pop()
        count += 1
        calls += isinstance(node, ast.Call)
        n_calls += isinstance(node, ast.Call)
        n_rate += isinstance(node, ast.Name) and node.id == VARIABLE
        limit = (f"more than {MAX_NODES} nodes" if count > MAX_NODES
                 else f"nesting deeper than {MAX_DEPTH}" if depth > MAX_DEPTH
                 else f"calls nested more than {MAX_CALL_DEPTH} deep"
                 if calls > MAX_CALL_DEPTH
                 else f"more than {MAX_CALLS} function calls" if n_calls > MAX_CALLS
                 else f"{VARIABLE} used more than {MAX_RATE_USES} times"
                 if n_rate > MAX_RATE_USES else None)
        if limit:
            raise CustomLawError(f"{key}: the expression is too large ({limit}; a law's "
                                 "derivation cost grows with each)")
        stack.extend((child, depth + 1, calls) for child in ast.iter_child_nodes(node))


def _short(snippet: str | None, width: int = 40) -> str:
    snippet = (snippet or "").replace("\n", " ")
    return snippet if len(snippet) <= width else snippet[:width - 3] + "..."


def _tame(expr: sp.Expr) -> sp.Expr:
    """Replace exact rationals that grew large by Floats, so no exact number keeps growing."""
    big = {r: sp.Float(r) for r in expr.atoms(sp.Rational)
           if abs(r.p) > _EXACT_LIMIT or r.q > _EXACT_LIMIT}
    return expr.xreplace(big) if big else expr


class _Builder:
    """Builds the SymPy expression from a whitelisted AST, one node at a time."""

    def __init__(self, text: str, key: str, names: Mapping[str, sp.Symbol]):
        self.text, self.key, self.names = text, key, names

    def src(self, node: ast.AST) -> str:
        """The node's source text, shortened for a one-line message."""
        return _short(ast.get_source_segment(self.text, node))

    def fail(self, node: ast.AST, what: str) -> CustomLawError:
        snippet = self.src(node)
        where = f" ({snippet!r})" if snippet else ""
        return CustomLawError(f"{self.key}: {what}{where} is not allowed; "
                              f"{_ALLOWED_TEXT}")

    def build(self, node: ast.AST) -> sp.Expr:
        out = _tame(self._node(node))
        bad = [b for b in (sp.zoo, sp.nan, sp.oo, -sp.oo, sp.I) if out.has(b)]
        if bad:
            snippet = self.src(node) or self.text
            what = "imaginary" if bad[0] is sp.I else "infinite or undefined"
            raise CustomLawError(f"{self.key}: {snippet!r} is {what} ({out})")
        # SymPy combines (x**a)**b and (c*x)**b: bound what it made, as for a literal
        for p in out.atoms(sp.Pow):
            if p.exp.is_Number and abs(p.exp) > MAX_EXPONENT:
                raise self._too_large_exponent(node, p.exp)
        for f in out.atoms(sp.Float):
            if not math.isfinite(float(f)):
                raise CustomLawError(f"{self.key}: "
                                     f"{self.src(node)!r} has a "
                                     f"constant beyond the floating-point range")
        return out

    def _too_large_exponent(self, node: ast.AST, exponent: sp.Number) -> CustomLawError:
        return CustomLawError(f"{self.key}: exponent {exponent} is too large in "
                              f"{self.src(node)!r} "
                              f"(|exponent| <= {MAX_EXPONENT} allowed)")

    def _node(self, node: ast.AST) -> sp.Expr:
        if isinstance(node, ast.Constant):
            return self._constant(node)
        if isinstance(node, ast.Name):
            return self._name(node)
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            left, right = self.build(node.left), self.build(node.right)
            if isinstance(node.op, ast.Pow):
                return self._power(node, left, right)
            return _BINOPS[type(node.op)](left, right)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            operand = self.build(node.operand)
            return -operand if isinstance(node.op, ast.USub) else operand
        if isinstance(node, ast.Call):
            return self._call(node)
        op = getattr(node, "op", None)
        if type(op) in _OPERATOR_NAMES:
            raise self.fail(node, f"operator '{_OPERATOR_NAMES[type(op)]}'")
        raise self.fail(node, _CONSTRUCTS.get(type(node), f"construct {type(node).__name__}"))

    def _constant(self, node: ast.Constant) -> sp.Expr:
        v = node.value
        if isinstance(v, bool) or v is None or v is Ellipsis:
            raise self.fail(node, f"constant {v!r}")
        if isinstance(v, str):
            raise self.fail(node, "string")
        if isinstance(v, bytes):
            raise self.fail(node, "bytes")
        if isinstance(v, complex):
            raise self.fail(node, "complex number")
        if isinstance(v, int):
            if abs(v) < _EXACT_LITERAL_LIMIT:
                return sp.Integer(v)
            try:
                v = float(v)
            except OverflowError:
                v = math.inf
        if isinstance(v, float):
            if not math.isfinite(v):
                raise CustomLawError(f"{self.key}: the number "
                                     f"{self.src(node)!r} "
                                     f"is beyond the floating-point range")
            return sp.Float(v)
        raise self.fail(node, f"constant of type {type(v).__name__}")

    def _name(self, node: ast.Name) -> sp.Expr:
        name = node.id
        if name.startswith("__") or name.endswith("__"):
            raise CustomLawError(f"{self.key}: dunder name {name!r} is not allowed; "
                                 f"{_ALLOWED_TEXT}")
        if name in self.names:
            return self.names[name]
        if name in ALLOWED_FUNCTIONS:
            raise CustomLawError(f"{self.key}: function {name!r} is used without calling it "
                                 f"(write {name}(...))")
        raise self._unknown(name, "name")

    def _unknown(self, name: str, kind: str) -> CustomLawError:
        valid = sorted(self.names, key=str.lower)
        pool = valid + sorted(ALLOWED_FUNCTIONS) if kind == "name" else sorted(ALLOWED_FUNCTIONS)
        near = difflib.get_close_matches(name, pool, n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        params = [n for n in valid if n != VARIABLE]
        return CustomLawError(
            f"{self.key}: unknown {kind} {name!r}{hint}; valid names are {VARIABLE}, the "
            f"parameters ({', '.join(params) or 'none given'}) and the functions "
            f"{', '.join(sorted(ALLOWED_FUNCTIONS))}")

    def _call(self, node: ast.Call) -> sp.Expr:
        if not isinstance(node.func, ast.Name):
            inner = node.func
            if type(inner) in _CONSTRUCTS:
                raise self.fail(inner, _CONSTRUCTS[type(inner)])
            raise self.fail(node, "call of something other than a function name")
        name = node.func.id
        if name.startswith("__") or name.endswith("__"):
            raise CustomLawError(f"{self.key}: dunder name {name!r} is not allowed; "
                                 f"{_ALLOWED_TEXT}")
        if name not in ALLOWED_FUNCTIONS:
            if name in self.names:
                raise CustomLawError(f"{self.key}: {name!r} is a number, not a function")
            raise self._unknown(name, "function")
        if node.keywords:
            raise self.fail(node.keywords[0], "keyword argument")
        for arg in node.args:
            if isinstance(arg, ast.Starred):
                raise self.fail(arg, "starred argument")
        lo, hi = _ARITY[name]
        given = len(node.args)
        if given < lo or (hi is not None and given > hi):
            want = f"{lo}" if lo == hi else f"at least {lo}"
            raise CustomLawError(f"{self.key}: {name}() takes {want} argument"
                                 f"{'s' if want != '1' else ''}, {given} given")
        args = [self._condition(a) if name == "where" and k == 0 else self.build(a)
                for k, a in enumerate(node.args)]
        if name == "pow":
            return self._power(node, *args)
        if name in _FLOAT_FUNCTIONS and all(a.is_Number for a in args):
            return self._constant_call(node, name, float(args[0]))
        return ALLOWED_FUNCTIONS[name](*args)

    def _condition(self, node: ast.AST) -> sp.Basic:
        """The condition of where(): comparisons of values, combined by and, or, not."""
        if isinstance(node, ast.BoolOp):
            parts = [self._condition(v) for v in node.values]
            return (sp.And if isinstance(node.op, ast.And) else sp.Or)(*parts)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            return sp.Not(self._condition(node.operand))
        if isinstance(node, ast.Compare):
            for op in node.ops:
                if type(op) not in _COMPARISONS:
                    symbol = {ast.Eq: "==", ast.NotEq: "!=", ast.Is: "is", ast.IsNot: "is not",
                              ast.In: "in", ast.NotIn: "not in"}.get(type(op), "?")
                    raise CustomLawError(
                        f"{self.key}: comparison '{symbol}' in {self.src(node)!r} is not "
                        "allowed; a condition compares with <, <=, > or >= (equality of "
                        "computed numbers holds by chance)")
            values = [self.build(v) for v in (node.left, *node.comparators)]
            try:
                return sp.And(*(_COMPARISONS[type(op)](a, b)
                                for op, a, b in zip(node.ops, values, values[1:])))
            except TypeError:  # SymPy refuses to order a number it knows is not real
                raise CustomLawError(f"{self.key}: {self.src(node)!r} compares a number "
                                     "that is not real") from None
        raise CustomLawError(f"{self.key}: the condition {self.src(node)!r} of where() is not a "
                             "comparison; write where(a < b, value_if_true, value_if_false)")

    def _constant_call(self, node: ast.AST, name: str, x: float) -> sp.Expr:
        """A function of a number folds to a Float, so a constant is always a Number
        (and a constant exponent can be bounded like a literal one)."""
        try:
            value = _FLOAT_FUNCTIONS[name](x)
        except OverflowError:
            value = math.inf
        except ValueError:
            raise CustomLawError(f"{self.key}: {self.src(node)!r} "
                                 f"is outside the function's domain") from None
        if not math.isfinite(value):
            raise CustomLawError(f"{self.key}: {self.src(node)!r} "
                                 f"is infinite or too large")
        return sp.Float(value)

    def _power(self, node: ast.AST, base: sp.Expr, exponent: sp.Expr) -> sp.Expr:
        if exponent.is_Number:
            if abs(exponent) > MAX_EXPONENT:
                raise self._too_large_exponent(node, exponent)
            if base.is_Number:
                return self._constant_power(node, base, exponent)
        return sp.Pow(base, exponent)

    def _constant_power(self, node: ast.AST, base: sp.Number, exponent: sp.Number) -> sp.Expr:
        """Fold number ** number: exact only when the result is small, else in floats."""
        if base.is_Rational and exponent.is_Integer:
            bits = max(int(base.p).bit_length(), int(base.q).bit_length()) * abs(int(exponent))
            if bits <= _EXACT_POWER_BITS and not (base == 0 and exponent < 0):
                return sp.Pow(base, exponent)
        try:
            value = float(base) ** float(exponent)
        except (OverflowError, ZeroDivisionError):
            value = math.inf
        snippet = self.src(node)
        if isinstance(value, complex):
            raise CustomLawError(f"{self.key}: {snippet!r} is not a real number")
        if not math.isfinite(value):
            raise CustomLawError(f"{self.key}: {snippet!r} is infinite or too large")
        return sp.Float(value)
