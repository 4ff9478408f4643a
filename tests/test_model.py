"""Symbolic identities of the model: energy balance, Leibniz rule, groups, dimensions."""
from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp

from scalebeam_sym.model import kinematics as kin
from scalebeam_sym.model.effects import EFFECTS
from scalebeam_sym.model.energies import psi_e, theta_of
from scalebeam_sym.model.groups import GROUPS, group_values, to_groups
from scalebeam_sym.model.moment import (DRB, DTH, RB, TH, _plain, energy_term, moment_term,
                                        moment_term_dimensional, normalized_energy,
                                        substitute_kinematics, total_moment)
from scalebeam_sym.symbols import (DIMENSIONS, PARAMS, SYMBOLS, E_B, H, a_c, b, d, eta, h, l,
                                   psi, psidot, theta0)

STORED = [n for n, e in EFFECTS.items() if e.kind == "stored"]
DISSIPATED = [n for n, e in EFFECTS.items() if e.kind == "dissipated"]
FILMS = [n for n in DISSIPATED if EFFECTS[n].viscosity is not None]
PLACEHOLDERS = {TH, DTH, RB, DRB}

#: a point of the dimensional parameter space (SI), generic so no identity holds by accident
SAMPLE = dict(d=4.3e-3, L=1.7e-3, D=0.11e-3, H=6.1e-3, b=7.3e-3, E_B=0.29e6, C_B=0.71,
              n=1.63, mu0=1.9, mu_inf=0.037, Lambda=0.043, m=1.31, alpha_L=0.013,
              delta_L=3.1e-4, eta=4.7, psidot=0.83, theta0=0.061, tau_B=0.023)
KIN_SAMPLE = {TH: 0.23, DTH: 3.1, RB: 0.87, DRB: 0.61, psi: 0.12}


def _num(expr: sp.Expr, values: dict, dps: int = 40) -> mpmath.mpf:
    subs = {SYMBOLS[k] if isinstance(k, str) else k: v for k, v in values.items()}
    return sp.N(expr.subs(subs), dps)


def _sample(**extra) -> dict:
    # exact rationals: sp.N then evaluates every operation at the requested precision
    vals = {SYMBOLS[k]: sp.Rational(repr(v)) for k, v in SAMPLE.items()}
    vals.update({k: sp.Rational(repr(v)) for k, v in KIN_SAMPLE.items()})
    vals.update(extra)
    return vals


# --- energy balance ------------------------------------------------------------------------

@pytest.mark.parametrize("name", STORED)
def test_stored_moment_is_psi_derivative_of_normalized_energy(name):
    # with θ as a function of ψ: dŪ/dψ = ∂Ū/∂ψ + ∂Ū/∂θ · θ'
    u = energy_term(name).subs(TH, theta_of)
    derivative = _plain(sp.diff(u, psi))
    assert sp.simplify(derivative - moment_term(name)) == 0
    # and in closed form, against a 40-digit derivative of the substituted energy
    u_closed = substitute_kinematics(energy_term(name))
    m_closed = substitute_kinematics(moment_term(name))
    vals = {eta: 5, theta0: sp.Rational(1, 20), GROUPS["K_s"].symbol: sp.Rational(9, 7)}
    f = sp.lambdify(psi, u_closed.subs(vals), "mpmath")
    with mpmath.workdps(40):
        for p in ("0.01", "-0.07", "0.19"):
            x = mpmath.mpf(p)
            assert mpmath.almosteq(mpmath.diff(f, x), sp.N(m_closed.subs(vals).subs(psi, x), 40),
                                   rel_eps=mpmath.mpf(10) ** -30)


def test_bending_and_scale_terms_are_the_papers():
    K_s = GROUPS["K_s"].symbol
    assert moment_term("bending") == psi
    assert sp.simplify(moment_term("scales") - K_s * (TH - theta0) * DTH) == 0
    assert sp.simplify(energy_term("scales") - K_s * (TH - theta0) ** 2 / 2) == 0


@pytest.mark.parametrize("name", DISSIPATED)
def test_dissipation_moment_by_leibniz_rule(name):
    # Ū_D = ∫_{ψe}^{ψ} f(s) ds  ⇒  dŪ_D/dψ = f(ψ): nothing from the fixed lower limit
    # (ψ_e for an engaged term, 0 for one acting from rest)
    energy = normalized_energy(name)
    integrals = list(energy.atoms(sp.Integral))
    assert len(integrals) == 1
    (integral,) = integrals
    (s, lo, hi), = integral.limits
    assert lo == (psi_e if EFFECTS[name].engaged_only else 0) and hi == psi
    expected = _plain(energy.xreplace({integral: integral.function.subs(s, psi)}).doit())
    got = moment_term_dimensional(name)
    assert psi_e not in got.free_symbols
    assert sp.simplify(got - expected) == 0


@pytest.mark.parametrize("name", FILMS)
def test_dissipation_moment_from_couette_drag(name):
    # M̄ = d²/(E_B I_B) · (1/d) F_D dr/dψ with F_D = μ a_c ṙ/h, ṙ = l r̄' ψ̇, dr/dψ = l r̄',
    # a_c = α_L b l, h = δ_L d, l = η d (written out here, independently of energies.py)
    from scalebeam_sym.model import rheology

    alpha_L, delta_L = SYMBOLS["alpha_L"], SYMBOLS["delta_L"]
    law = rheology.newtonian_viscosity if name.endswith("newtonian") else \
        rheology.carreau_viscosity
    rdot = l * DRB * psidot
    force = law(rdot) * a_c * rdot / h
    expected = d**2 / (E_B * b * H**3 / 12) / d * force * l * DRB
    expected = expected.subs({a_c: alpha_L * b * l, h: delta_L * d}).subs(l, eta * d)
    got = moment_term_dimensional(name)
    assert float(abs(_num(got - expected, _sample()) / _num(expected, _sample()))) < 1e-25


def test_fluid_terms_in_groups_are_the_stated_forms():
    tau_f, tau_c, mu_ratio = (GROUPS[k].symbol for k in ("tau_f", "tau_c", "mu_ratio"))
    m = SYMBOLS["m"]
    newton = tau_f * psidot * DRB**2
    carreau = newton * (mu_ratio + (1 - mu_ratio) * (1 + (tau_c * psidot * DRB) ** 2)
                        ** ((m - 1) / 2))
    assert sp.simplify(moment_term("fluid_newtonian") - newton) == 0
    vals = {tau_f: 0.37, tau_c: 13.0, mu_ratio: 0.07, m: 1.31, psidot: 0.83, DRB: 0.61}
    assert float(abs(_num(moment_term("fluid_carreau") - carreau, vals))) < 1e-30
    # with m = 1 Carreau is Newtonian
    assert sp.simplify(moment_term("fluid_carreau").subs(m, 1) - newton) == 0


# --- groups and dimensions --------------------------------------------------------------

#: symbols an M̄ term may contain after the group rewrite: state, shape, groups, and a
#: parameter that is a time scale by itself (the substrate's τ_B: τ_B ψ̇ needs no group)
ALLOWED = {psi, psidot, eta, theta0, SYMBOLS["m"], SYMBOLS["tau_B"]} | PLACEHOLDERS | {
    g.symbol for g in GROUPS.values()}


@pytest.mark.parametrize("name", list(EFFECTS))
def test_group_rewrite_leaves_no_dimensional_symbol(name):
    term = moment_term(name)
    assert term.free_symbols <= ALLOWED, term.free_symbols - ALLOWED
    # the groups used are the ones the effect declares
    used = {k for k, g in GROUPS.items() if g.symbol in term.free_symbols}
    assert used == set(EFFECTS[name].groups)


@pytest.mark.parametrize("name", list(EFFECTS))
def test_group_form_equals_dimensional_form(name):
    # substituting the group definitions back gives the dimensional M̄ term
    vals = _sample()
    group_subs = {g.symbol: g.definition.subs(l, eta * d) for g in GROUPS.values()}
    dimensional = moment_term_dimensional(name)
    back = moment_term(name).subs(group_subs)
    ref = _num(dimensional, vals)
    assert float(abs(_num(back, vals) - ref)) <= 1e-28 * max(1.0, float(abs(ref)))


def _scaling(lam_m, lam_l, lam_t):
    """Each dimensional parameter multiplied by λ_M^a λ_L^b λ_T^c per DIMENSIONS."""
    lam_m, lam_l, lam_t = sp.S(lam_m), sp.S(lam_l), sp.S(lam_t)  # int 1 ** -1 is a float
    return {SYMBOLS[k]: SYMBOLS[k] * lam_m ** a * lam_l ** bb * lam_t ** c
            for k, (a, bb, c) in DIMENSIONS.items() if (a, bb, c) != (0, 0, 0)}


SCALINGS = [(sp.Rational(7, 3), 1, 1), (1, sp.Rational(5, 11), 1), (1, 1, sp.Rational(13, 4)),
            (sp.Rational(3, 2), sp.Rational(2, 9), sp.Rational(17, 5))]


@pytest.mark.parametrize("name", list(EFFECTS))
@pytest.mark.parametrize("lam", SCALINGS)
def test_dimensional_moment_invariant_under_unit_scalings(name, lam):
    # M̄ is dimensionless: rescaling mass, length and time units leaves it unchanged
    term = moment_term_dimensional(name)
    scaled = term.xreplace(_scaling(*lam))
    vals = _sample()
    a, c = _num(term, vals), _num(scaled, vals)
    assert float(abs(a - c)) <= 1e-28 * max(1.0, float(abs(a)))
    # and the scaling is not vacuous: the term does depend on dimensional inputs
    dims = {SYMBOLS[k] for k, v in DIMENSIONS.items() if v != (0, 0, 0)}
    assert name == "bending" or term.free_symbols & dims


@pytest.mark.parametrize("gname", list(GROUPS))
def test_groups_carry_their_stated_units(gname):
    g = GROUPS[gname]
    definition = g.definition.subs(l, eta * d)
    lam_t = sp.Rational(13, 4)
    scaled = definition.xreplace(_scaling(sp.Rational(7, 3), sp.Rational(5, 11), lam_t))
    ratio = sp.simplify(scaled / definition)
    assert ratio == (lam_t if g.unit == "s" else 1), (gname, g.unit, ratio)


def test_moment_depends_on_dimensional_inputs_only_through_groups():
    """Two dimensional parameter sets that differ in every input but share K_s, mu_ratio,
    tau_f ψ̇ and tau_c ψ̇ give the same M̄ to rounding (generated groups and M̄)."""
    from scalebeam_sym.backends import get_backend

    be = get_backend("numpy")
    base = dict(SAMPLE)
    # units change (mass ×3, length ×0.2, time ×7) and ψ̇ in the new time unit
    lm, ll, lt = 3.0, 0.2, 7.0
    other = {k: v * lm ** DIMENSIONS[k][0] * ll ** DIMENSIONS[k][1] * lt ** DIMENSIONS[k][2]
             for k, v in base.items()}
    # and the dimensionless tribology traded against each other at fixed α_L/δ_L and Λ/δ_L
    other["alpha_L"] *= 2.5
    other["delta_L"] *= 2.5
    other["Lambda"] *= 2.5

    def state(p):
        K_s = be.group_K_s(p["d"], p["L"], p["D"], p["H"], p["C_B"], p["n"])
        tau_f = be.group_tau_f(p["eta"], p["d"], p["H"], p["E_B"], p["mu0"], p["alpha_L"],
                               p["delta_L"])
        tau_c = be.group_tau_c(p["eta"], p["Lambda"], p["delta_L"])
        mu_ratio = be.group_mu_ratio(p["mu0"], p["mu_inf"])
        psis = np.linspace(-0.15, 0.2, 8)
        return (K_s, tau_f * p["psidot"], tau_c * p["psidot"], mu_ratio,
                be.Mbar_total_carreau(psis, p["eta"], p["theta0"], p["psidot"], K_s, tau_f,
                                      tau_c, mu_ratio, p["m"]))

    s1, s2 = state(base), state(other)
    for a, c in zip(s1[:4], s2[:4]):
        assert float(a) == pytest.approx(float(c), rel=1e-14)
    np.testing.assert_allclose(s1[4], s2[4], rtol=1e-13)
    # while changing one group does change M̄ (the comparison is not vacuous)
    moved = dict(other, mu0=other["mu0"] * 2)
    assert not np.allclose(state(moved)[4], s1[4], rtol=1e-6)


def test_group_values_reproduce_the_published_parameters():
    # fig3a of the authors' scripts: K_s = 0.1781497, tau_f = 0.2205882 s, tau_c = 1250 s
    g = group_values(d=5e-3, L=1e-3, D=0.1e-3, H=5e-3, C_B=0.66, n=1.75, E_B=0.34e6, mu0=1.0,
                     alpha_L=0.01, delta_L=2e-4, eta=5.0, Lambda=0.05, mu_inf=0.01)
    assert g["K_s"] == pytest.approx(0.1781497, rel=5e-7)
    assert g["tau_f"] == pytest.approx(0.2205882, rel=5e-7)
    assert g["tau_c"] == pytest.approx(1250.0, rel=1e-14)
    assert g["mu_ratio"] == pytest.approx(0.01, rel=1e-14)


def test_to_groups_is_idempotent_on_group_forms():
    for name in EFFECTS:
        assert sp.simplify(to_groups(moment_term(name)) - moment_term(name)) == 0


# --- kinematics ----------------------------------------------------------------------------

def test_rbar_from_point_E_is_sliding_distance_over_l():
    r = kin.sliding_distance().subs(l, eta * d)
    expected = r / (eta * d)
    assert sp.simplify(sp.expand(kin.rbar**2 - expected**2)) == 0
    with mpmath.workdps(40):
        for p, e in (("0.013", "1.7"), ("-0.11", "5"), ("0.019", "50")):
            vals = {psi: sp.Float(p, 40), eta: sp.Float(e, 40), d: sp.Float("0.005", 40)}
            assert mpmath.almosteq(sp.N(kin.rbar.subs(vals), 40), sp.N(expected.subs(vals), 40),
                                   rel_eps=mpmath.mpf(10) ** -35)


def test_dtheta_dpsi_is_the_papers_printed_rate():
    # paper: θ' = η(cos ψ/2 − (ψ/2) sin ψ/2)/sqrt(1 − η²ψ²cos²ψ/2) − 1/2
    c, s = sp.cos(psi / 2), sp.sin(psi / 2)
    printed = eta * (c - psi / 2 * s) / sp.sqrt(1 - eta**2 * psi**2 * c**2) - sp.Rational(1, 2)
    assert sp.simplify(kin.dtheta_dpsi - printed) == 0


def test_kinematic_derivatives_are_derivatives():
    assert sp.simplify(kin.dtheta_dpsi - sp.diff(kin.theta, psi)) == 0
    assert kin.d2rbar_dpsi2 == sp.diff(kin.rbar, psi, 2)
    assert kin.dlock_residual_dpsi == sp.diff(kin.lock_residual, psi)


# --- no engagement ---------------------------------------------------------------------------

@pytest.mark.parametrize("fluid", ["fluid_newtonian", "fluid_carreau"])
def test_moment_is_psi_when_nothing_is_engaged(fluid):
    assert total_moment(("bending", "scales", fluid), engaged=False) == psi
    assert total_moment(("bending", "scales"), engaged=False) == psi


def test_generated_totals_are_psi_before_engagement(backend):
    # θ < θ0: for ψ < 0 with θ0 ≥ 0, and for 0 < ψ < ψ_e with θ0 > 0 — exactly ψ
    from scalebeam_sym.numerics.roots import psi_engage

    eta, theta0 = 5.0, 0.3
    pe = psi_engage(eta, theta0)
    psis = np.array([-0.2, -0.05, -1e-12, 0.0, 1e-12, 0.5 * pe, pe * (1 - 1e-9)])
    assert np.all(backend.theta(psis, eta) < theta0)
    args = dict(psidot=2.0, K_s=0.5, tau_f=0.3, tau_c=50.0, mu_ratio=0.1, m=1.4)
    assert np.array_equal(backend.Mbar_total_dry(psis, eta, theta0, args["K_s"]), psis)
    assert np.array_equal(backend.Mbar_total_newtonian(psis, eta, theta0, args["psidot"],
                                                       args["K_s"], args["tau_f"]), psis)
    assert np.array_equal(backend.Mbar_total_carreau(psis, eta, theta0, *args.values()), psis)
    # and just after engagement the scale and fluid terms are switched on
    after = pe * (1 + 1e-6)
    assert backend.Mbar_total_newtonian(after, eta, theta0, 2.0, 0.5, 0.3) > after


def test_parameter_table_covers_every_model_symbol():
    used = set()
    for name in EFFECTS:
        used |= moment_term_dimensional(name).free_symbols
    used -= PLACEHOLDERS
    assert {s.name for s in used} <= set(PARAMS)
    assert set(DIMENSIONS) == set(PARAMS)
