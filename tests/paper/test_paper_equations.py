"""Printed formulas against the derivation: agreement, a caught corruption, misprint search."""
from __future__ import annotations

import dataclasses

import mpmath
import pytest
import sympy as sp

from paper_check import verdicts as V
from paper_check.equations import equation, equations
from scalebeam_sym import symbols as S
from scalebeam_sym.model import kinematics

#: pinned to the paper's model (its printed formulas and values): after a model change,
#: `pytest -m "not paper"` runs the consistency tests alone
pytestmark = pytest.mark.paper


def test_every_equation_is_stored_once_with_location():
    ids = [e.id for e in equations()]
    assert len(ids) == len(set(ids))
    required = {"theta", "eq1", "point_E", "r", "v_rel", "F_D", "F_D_psi", "carreau",
                "rbar_prime", "F_D_normalized", "eq2", "eq3", "eq4", "RED", "RED_beta",
                "K_theta", "I_B", "eq5", "alpha_L", "delta_L", "alphaL_deltaL", "Omega_n"}
    assert required <= set(ids)
    assert all(e.where for e in equations())


def test_sliding_distance_agrees_for_every_angle():
    r = V.check_equation(equation("r"), n=8)
    assert r.verdict == "agrees"
    assert r.comparisons[0].symbolic == "zero"


def test_moment_eq5_agrees_with_the_derived_moment():
    r = V.check_equation(equation("eq5"), n=8)
    assert r.verdict == "agrees", r.detail
    assert r.measured["max_rel_diff"] < 1e-28


def test_printed_eq1_disagrees_and_the_fraction_bar_misprint_is_found():
    r = V.check_equation(equation("eq1"), n=8)
    assert r.verdict == "disagrees"
    # side 2 (ψ̇ ∂θ/∂ψ) is the definition and agrees; side 3 is the printed closed form
    assert [c.verdict for c in r.comparisons] == ["agrees", "disagrees"]
    cex = r.comparisons[1].counterexample
    # the counterexample is real: recompute both values independently with mpmath
    p = cex["point"]
    eta, psi, pd = (mpmath.mpf(p[k]) for k in ("eta", "psi", "psidot"))
    num = eta * (mpmath.cos(psi / 2) - psi / 2 * mpmath.sin(psi / 2))
    root = mpmath.sqrt(1 - eta**2 * psi**2 * mpmath.cos(psi / 2) ** 2)
    assert float(pd * num / (root - mpmath.mpf(1) / 2)) == pytest.approx(cex["printed"],
                                                                         rel=1e-12)
    assert float(pd * (num / root - mpmath.mpf(1) / 2)) == pytest.approx(cex["derived"],
                                                                         rel=1e-12)
    assert r.correction is not None
    assert "denominator" in r.correction["edit"]
    assert r.correction["max_rel_diff"] < 1e-28


def test_a_deliberately_corrupted_formula_is_caught_and_repaired():
    good = equation("r")
    bad = dataclasses.replace(good, latex=good.latex.replace(r"+ \sin(", r"- \sin("))
    assert bad.latex != good.latex
    r = V.check_equation(bad, n=8)
    assert r.verdict == "disagrees"
    assert r.correction is not None and "sign" in r.correction["edit"]


def test_a_corrupted_factor_in_eq5_is_caught():
    good = equation("eq5")
    bad = dataclasses.replace(good, latex=good.latex.replace(r"+ 12 C_B", r"+ 6 C_B"))
    r = V.check_equation(bad, n=6, search_misprints=False)
    assert r.verdict == "disagrees"
    assert r.measured["max_rel_diff"] > 1e-6


def test_U_el_needs_I_to_be_I_B():
    r = V.check_equation(equation("eq3"), n=6)
    assert r.verdict == "agrees"
    assert list(r.readings.values()) == ["disagrees"]


def test_natural_frequency_agrees_with_the_pinned_beam_derivation():
    r = V.check_equation(equation("Omega_n"), n=6)
    assert r.verdict == "agrees"


def test_misprint_candidates_contain_the_true_form():
    x, y, z = sp.symbols("x y z", positive=True)
    printed = x / (y - sp.Rational(1, 2))
    target = x / y - sp.Rational(1, 2)
    cands = [c for _, c in V.misprint_candidates(printed)]
    assert any(sp.simplify(c - target) == 0 for c in cands)
    assert any(sp.simplify(c - (x / y + z)) == 0
               for _, c in V.misprint_candidates(x / (y + z)))


def test_compare_reports_disagreement_beyond_rounding_only():
    dom = V.Domain({S.eta: (1.5, 8.0)})
    th = kinematics.theta
    ok = V.compare(th, th * (1 + sp.Float("1e-45", 50)), dom, n=5)
    assert ok.verdict == "agrees"
    bad = V.compare(th, th * (1 + sp.Float("1e-20", 50)), dom, n=5)
    assert bad.verdict == "disagrees"


def test_dissipated_work_eq4_integral_over_r_matches_the_model():
    # ∫F_D dr is turned into ∫F_D r'(ψ) dψ (substitution along the loading path); both
    # sides are then evaluated as 40-digit quadratures
    r = V.check_equation(equation("eq4"), n=2)
    assert r.verdict == "agrees", r.detail


def test_equation_entries_are_json():
    import json

    from paper_check.report import equation_entry

    e = equation_entry(V.check_equation(equation("eq1"), n=4))
    text = json.dumps(e, allow_nan=False)
    assert '"verdict": "disagrees"' in text and e["measured"]["correction"]
