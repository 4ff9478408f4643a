"""The LaTeX normalization must keep the printed meaning, rule by rule."""
from __future__ import annotations

import random

import pytest
import sympy as sp

from paper_check import latex as L
from paper_check.equations import equations
from paper_check.figures import _pkg_file

#: pinned to the paper's model (its printed formulas and values): after a model change,
#: `pytest -m "not paper"` runs the consistency tests alone
pytestmark = pytest.mark.paper


def _val(expr: sp.Expr, **vals: float) -> float:
    """Evaluate a parsed expression with its symbols set by decoded printed name."""
    names = L.symbols_of(expr)
    return float(expr.xreplace({names[k]: v for k, v in vals.items()}).doit())


def test_paper_source_is_shipped_and_holds_every_stored_equation_verbatim():
    paper = _pkg_file("paper.tex").read_text(encoding="utf-8")
    for eq in equations():
        assert eq.latex in paper, f"{eq.id} is not verbatim in paper.tex"


def test_every_printed_equation_parses_without_undefined_calls():
    from paper_check.verdicts import _printed_sides

    for eq in equations():
        sides = _printed_sides(eq)  # '=' chains, or the components of a tuple
        assert len(sides) >= 2, eq.id
        for side in sides:
            expr = L.parse(side, normalized=True)
            assert not expr.atoms(sp.core.function.AppliedUndef), eq.id


def test_symbol_before_parenthesis_means_multiplication():
    from sympy.parsing.latex import parse_latex

    raw = parse_latex(r"\eta \left( x + 1 \right)")
    # the bare parser builds an undefined function eta(x + 1): the rule exists for this
    assert raw.atoms(sp.core.function.AppliedUndef)
    e = L.parse(r"\eta \left( x + 1 \right)")
    assert _val(e, eta=3.0, x=2.0) == pytest.approx(9.0)
    e = L.parse(r"K_{\theta} (\theta - \theta_0)^2")
    assert _val(e, **{"K_{theta}": 2.0, "theta": 0.5, "theta_{0}": 0.2}) == \
        pytest.approx(2.0 * 0.3**2)
    e = L.parse(r"\left( \frac{L}{D} \right)^n \left( \frac{D}{H} \right)^2")
    assert _val(e, L=2.0, D=0.5, n=1.5, H=4.0) == pytest.approx(4.0**1.5 * (0.5 / 4.0)**2)


def test_function_calls_stay_function_calls():
    e = L.parse(r"l \cos(\theta - \psi) + \sin^{-1} \left( \eta \psi \right)")
    v = _val(e, l=2.0, theta=0.7, psi=0.1, eta=3.0)
    assert v == pytest.approx(2.0 * sp.cos(0.6) + sp.asin(0.3))


def test_heaviside_is_the_step_with_h0_equal_one():
    e = L.parse(r"x \cdot \mathcal{H}(\theta - \theta_0)")
    hs = list(e.atoms(sp.Heaviside))
    assert len(hs) == 1 and hs[0].args[1] == 1
    assert _val(e, x=2.0, theta=0.3, **{"theta_{0}": 0.3}) == 2.0
    assert _val(e, x=2.0, theta=0.2, **{"theta_{0}": 0.3}) == 0.0


def test_accents_become_distinct_symbols():
    e = L.parse(r"\dot{\psi} + \dot\psi + \psi")
    names = set(L.symbols_of(e))
    assert names == {"psi_{dot}", "psi"}
    assert _val(e, psi=1.0, **{"psi_{dot}": 2.0}) == 5.0
    e = L.parse(r"\bar r' + \bar{r}")
    assert set(L.symbols_of(e)) == {"r_{bar_prime}", "r_{bar}"}
    e = L.parse(r"\frac{\partial\bar{r}}{\partial\psi}")
    assert isinstance(e, sp.Derivative)
    assert L.decode_name(e.expr.name) == "r_{bar}"


def test_text_subscripts_and_inline_math_are_flattened():
    e = L.parse(r"\frac{W_{\text{D}}}{W_{\text{sys}}}")
    assert set(L.symbols_of(e)) == {"W_{D}", "W_{sys}"}
    e = L.parse(r"1/(1+$\beta$)")
    assert _val(e, beta=3.0) == pytest.approx(0.25)
    assert set(L.symbols_of(L.parse(r"v_{rel}"))) == {"v_{rel}"}


def test_unreadable_E_BI_reads_as_product_of_E_B_and_I():
    e = L.parse(r"\frac{1}{2} E_BI \psi^2")
    assert set(L.symbols_of(e)) == {"E_{B}", "I", "psi"}
    assert _val(e, **{"E_{B}": 2.0, "I": 3.0, "psi": 0.5}) == pytest.approx(0.75)


def test_word_encoding_round_trips():
    rng = random.Random(3)
    for _ in range(20):
        w = "".join(rng.choice("abcdefghijklmnopqrstuvwxyz_") for _ in range(rng.randint(2, 9)))
        assert L.decode_name("x_{" + L.encode_word(w) + "}") == "x_{" + w + "}"


def test_split_relation_only_at_top_level():
    parts = L.split_relation(r"a = \frac{b}{c} = d_{x=1}")
    assert parts == ["a", r"\frac{b}{c}", "d_{x=1}"]


def test_strict_mapping_refuses_unknown_printed_symbols():
    e = L.parse(r"a + b")
    with pytest.raises(KeyError, match="without a model meaning"):
        L.to_model(e, {"a": sp.Integer(1)})
    assert L.to_model(e, {"a": sp.Integer(1), "b": sp.Integer(2)}) == 3


def test_normalization_changes_nothing_it_has_no_rule_for():
    text = r"\frac{a}{b} + \sqrt{c} - \pi^2"
    assert L.normalize(text) == text
