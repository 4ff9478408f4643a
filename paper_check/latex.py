"""Printed LaTeX → SymPy: a small, tested normalization, then SymPy's LaTeX parser.

SymPy's parser (``sympy.parsing.latex.parse_latex``, ANTLR runtime pinned as the
``latex`` extra) misreads some of the paper's notation.  ``normalize`` rewrites exactly
those constructs, each by one named rule, so that the parse keeps the printed meaning:

* ``\\dot{x}`` / ``\\dot x``      → the placeholder symbol ``x_{dot}`` (the parser reads
  ``\\dot`` as a factor "dot");
* ``\\bar{x}`` / ``\\Bar{x}`` / ``\\bar x`` → ``x_{bar}``;
* ``\\mathcal{H}(…)``              → the Heaviside step (placeholder function ``Heav``);
* a symbol followed by ``(`` / ``\\left(`` / ``[`` means multiplication, not a function
  call (the parser would build an undefined function ``eta(…)``): a ``\\cdot`` is inserted;
* ``\\text{…}`` / ``\\mathrm{…}`` inside subscripts and ``\\dfrac`` are flattened,
  LaTeX spacing (``\\,``), line breaks (``\\\\``) and ``split`` environments are removed.

Nothing else is changed: the check is of the formula as printed.  After parsing,
``symbols_of`` lists the parsed symbols by their printed names so a mapping to the model
can be applied by ``to_model``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import sympy as sp

#: functions the parser knows: a parenthesis after these is an argument list
_FUNCTION_COMMANDS = ("sin", "cos", "tan", "sqrt", "exp", "log", "ln", "arcsin", "arccos",
                      "arctan", "sinh", "cosh", "tanh", "sec", "csc", "cot", "frac", "dfrac",
                      "left", "right", "cdot", "int", "partial", "text", "mathrm", "mathcal",
                      "operatorname", "begin", "end", "times", "Heav")

_GREEK = ("alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota",
          "kappa", "lambda", "Lambda", "mu", "nu", "xi", "pi", "rho", "sigma", "tau",
          "upsilon", "phi", "chi", "psi", "omega", "Omega", "Psi", "Theta", "Delta", "Gamma",
          "Phi", "Sigma", "infty")


def encode_word(word: str) -> str:
    """A multi-letter subscript word as digits: the parser splits letters into products."""
    return "9" + "".join(f"{ord(c):03d}" for c in word)


def decode_name(name: str) -> str:
    """Undo ``encode_word`` inside a parsed symbol name (``psi_{9100111116}``→``psi_{dot}``)."""
    def dec(mt: re.Match) -> str:
        digits = mt.group(1)
        return "_{" + "".join(chr(int(digits[i:i + 3])) for i in range(0, len(digits), 3)) + "}"
    return re.sub(r"_\{9((?:\d{3})+)\}", dec, name)


#: placeholder of the Heaviside step after normalization (parsed as a function H_{step})
HEAVISIDE_NAME = "H_{" + encode_word("step") + "}"


@dataclass(frozen=True)
class Rule:
    name: str
    pattern: str
    repl: str


# Order matters: the accent rules must run before the implicit-multiplication rule.
RULES: tuple[Rule, ...] = (
    Rule("split environment", r"\\begin\{split\}|\\end\{split\}", " "),
    Rule("line break", r"\\\\", " "),
    Rule("alignment", r"&", " "),
    Rule("thin space", r"\\[,;!]", " "),
    Rule("inline math delimiters", r"\$", " "),
    Rule("sentence full stop", r"[.,]\s*$", ""),
    Rule("dfrac", r"\\dfrac", r"\\frac"),
    Rule("Bar accent", r"\\Bar\b", r"\\bar"),
    Rule("dot accent (braced)", r"\\dot\{\s*(\\?[A-Za-z]+)\s*\}", r" \1_{<dot>}"),
    Rule("dot accent (bare)", r"\\dot\s*(\\[A-Za-z]+|[A-Za-z])", r" \1_{<dot>}"),
    Rule("bar accent (braced)", r"\\bar\{\s*(\\?[A-Za-z]+)\s*\}", r" \1_{<bar>}"),
    Rule("bar accent (bare)", r"\\bar\s*(\\[A-Za-z]+|[A-Za-z])", r" \1_{<bar>}"),
    Rule("prime", r"_\{<([a-z_]+)>\}'", r"_{<\1_prime>}"),
    Rule("prime on a letter", r"(?<![\\A-Za-z])([A-Za-z])'", r"\1_{<prime>}"),
    Rule("text in subscript", r"_\{\s*\\(?:text|mathrm)\{([A-Za-z]+)\}\s*\}", r"_{<\1>}"),
    Rule("word in subscript", r"_\{([A-Za-z]{2,})\}", r"_{<\1>}"),
    Rule("text symbol", r"\\(?:text|mathrm)\{([A-Za-z]+)\}", r"X_{<\1>}"),
    Rule("Heaviside", r"\\mathcal\{H\}", HEAVISIDE_NAME),
)

# A symbol (letter or Greek command, optional subscript) directly followed by an opening
# bracket.  Function commands are excluded by the negative look-behind on the command name.
_SYMBOL = (r"(?<![\\A-Za-z])(?:\\(?:" + "|".join(_GREEK) + r")(?![A-Za-z])|[A-Za-z])"
           r"(?:_\{[^{}]*\}|_\\?[A-Za-z0-9]+(?![A-Za-z]))?")
_IMPLICIT_MUL = re.compile(r"(" + _SYMBOL + r")\s*(\\left\s*[(\[]|\(|\[)")


def _implicit_multiplication(text: str) -> str:
    def repl(mt: re.Match) -> str:
        return f"{mt.group(1)} \\cdot {mt.group(2)}"
    # Heaviside is a function: protect it from the multiplication rule.
    protected = text.replace(HEAVISIDE_NAME + "(", "\0HEAV(")
    protected = re.sub(re.escape(HEAVISIDE_NAME) + r"\s*\\left\s*\(", "\0HEAV(", protected)
    out = _IMPLICIT_MUL.sub(repl, protected)
    return out.replace("\0HEAV(", HEAVISIDE_NAME + "(")


def normalize(text: str) -> str:
    """Rewrite printed notation the parser would misread; see the module docstring."""
    out = text
    for rule in RULES:
        out = re.sub(rule.pattern, rule.repl, out)
    # Words in subscripts: one letter stays, longer words are encoded as digits.
    def word(mt: re.Match) -> str:
        w = mt.group(1)
        return "_{" + (w if len(w) == 1 else encode_word(w)) + "}"
    out = re.sub(r"_\{<([A-Za-z_]+)>\}", word, out)
    out = _implicit_multiplication(out)
    return re.sub(r"\s+", " ", out).strip()


def split_relation(text: str) -> list[str]:
    """Split at top-level ``=`` signs (outside braces and brackets)."""
    parts, depth, cur = [], 0, []
    i = 0
    while i < len(text):
        ch = text[i]
        if ch in "{([":
            depth += 1
        elif ch in "})]":
            depth -= 1
        if ch == "=" and depth == 0:
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
        i += 1
    parts.append("".join(cur))
    return [p.strip() for p in parts]


def _heaviside_fix(expr: sp.Expr) -> sp.Expr:
    # The parser returns Heav(x) as an undefined function; make it the step with H(0) = 1.
    return expr.replace(lambda e: isinstance(e, sp.core.function.AppliedUndef)
                        and e.func.__name__ == HEAVISIDE_NAME,
                        lambda e: sp.Heaviside(e.args[0], 1))


def parse(text: str, *, normalized: bool = False) -> sp.Expr:
    """Parse one printed expression (no ``=``) into SymPy, after ``normalize``."""
    from sympy.parsing.latex import parse_latex

    src = text if normalized else normalize(text)
    expr = parse_latex(src)
    expr = _heaviside_fix(expr)
    leftovers = [f for f in expr.atoms(sp.core.function.AppliedUndef)]
    if leftovers:
        raise ValueError(f"parse of {src!r} left undefined function calls {leftovers}: "
                         "a symbol followed by a parenthesis was read as a call")
    return expr


def symbols_of(expr: sp.Expr) -> dict[str, sp.Symbol]:
    """Parsed symbols by printed name, placeholders decoded (``psi_{dot}`` is ψ̇)."""
    # atoms, not free_symbols: the ψ of ∂θ/∂ψ is bound in Derivative(θ, ψ) but must be
    # mapped too, or the derivative of the model's θ(ψ) would be taken in another ψ.
    return {decode_name(s.name): s for s in expr.atoms(sp.Symbol) if _is_parsed(s)}


def _is_parsed(sym: sp.Symbol) -> bool:
    # The parser's symbols carry no assumptions; the model's are real or positive.
    return sym.assumptions0 == {"commutative": True}


def to_model(expr: sp.Expr, mapping: dict[str, sp.Expr], *, strict: bool = True) -> sp.Expr:
    """Replace parsed symbols by model expressions, by printed name.

    Only the parser's own symbols are replaced (a transform may already have put model
    symbols of the same name in).  With ``strict``, a parsed symbol without a mapping is an
    error: every printed symbol must be accounted for, so a misread letter cannot go
    unnoticed.
    """
    parsed = [s for s in expr.atoms(sp.Symbol) if _is_parsed(s)]
    names = {s: decode_name(s.name) for s in parsed}
    missing = sorted({n for n in names.values() if n not in mapping})
    if strict and missing:
        raise KeyError(f"printed symbols without a model meaning: {missing}")
    # Derivatives of printed symbols: substitute inside, then differentiate.
    subs = {s: mapping[n] for s, n in names.items() if n in mapping}
    out = expr.xreplace(subs)
    return out.doit() if out.has(sp.Derivative) else out
