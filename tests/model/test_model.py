"""Symbolic identities of the model: energy balance, Leibniz rule, groups, dimensions."""
from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
import sympy as sp

from scalebeam_sym.evaluators import registry
from scalebeam_sym.model import kinematics as kin
from scalebeam_sym.model.effects import COMPOSITIONS, EFFECTS
from scalebeam_sym.model.energies import psi_e, theta_of
from scalebeam_sym.model.groups import GROUPS, group_values, to_groups
from scalebeam_sym.model.moment import (DRB, DTH, RB, TH, _plain, energy_term, moment_term,
                                        moment_term_dimensional, normalized_energy,
                                        substitute_kinematics, total_moment)
from scalebeam_sym.symbols import (DIMENSIONS, PARAMS, SYMBOLS, E_B, H, a_c, b, d, eta, h, l,
                                   in_interval, psi, psidot, theta0)
from derive.lint import band_sample
from samples import sample_values

#: the model as imported (laws a scene writes are added to EFFECTS later in a test run)
MODEL = dict(EFFECTS)
STORED = [n for n, e in EFFECTS.items() if e.kind == "stored"]
DISSIPATED = [n for n, e in EFFECTS.items() if e.kind == "dissipated"]
FILMS = [n for n in DISSIPATED if EFFECTS[n].viscosity is not None]
PLACEHOLDERS = {TH, DTH, RB, DRB}



def _generic(values: dict[str, float]) -> dict[str, float]:
    """Each value moved off its sample by its own factor in [1.05, 1.45) (a golden-ratio
    sequence), so no identity holds by accident: no parameter is 1 (μ0, ψ̇), m is not 1
    (where Carreau is Newtonian), no two share a value.  Three digits: short exact
    rationals keep SymPy's 40-digit evaluation of powers like r^((m−1)/2) fast."""
    golden = (math.sqrt(5) - 1) / 2
    return {k: float(f"{v * (1.05 + 0.4 * ((i + 1) * golden % 1.0)):.3g}")
            for i, (k, v) in enumerate(sorted(values.items()))}


#: a point of the dimensional parameter space (SI): every parameter of the table
#: (symbols.PARAMS, with the samples' state), generic so no identity holds by accident
SAMPLE = _generic({k: (v if v != 0.0 else band_sample(PARAMS[k]))
                   for k, v in sample_values().items() if k in PARAMS and k != "psi"})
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


def _group_sample() -> dict:
    """SAMPLE and the groups it gives (generated definitions), as exact rationals."""
    vals = sample_values(**SAMPLE)
    syms = {**SYMBOLS, **{k: g.symbol for k, g in GROUPS.items()}}
    return {syms[k]: sp.Rational(repr(v)) for k, v in vals.items() if k in syms and k != "psi"}


def test_sample_is_generic_and_valid():
    # inside every parameter's band, and no accidental identities between values
    for k, v in SAMPLE.items():
        p = PARAMS[k]
        assert in_interval(v, p.lower, p.upper, p.lower_open, p.upper_open), (k, v)
        assert v not in (0.0, 1.0), k
    assert len(set(SAMPLE.values())) == len(SAMPLE)
    assert set(SAMPLE) >= {s.name for e in MODEL for s in
                           moment_term_dimensional(e).free_symbols - PLACEHOLDERS} - {"psi"}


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
    vals = _group_sample()
    f = sp.lambdify(psi, u_closed.subs(vals), "mpmath")
    with mpmath.workdps(40):
        # inside the locking curvature (ψ_lock > 1/η)
        for p in ("0.05", "-0.35", "0.95"):
            x = mpmath.mpf(p) / vals[eta]
            assert mpmath.almosteq(mpmath.diff(f, x), sp.N(m_closed.subs(vals).subs(psi, x), 40),
                                   rel_eps=mpmath.mpf(10) ** -30)


@pytest.mark.paper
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
    # the powers in the form moment_term_dimensional writes them (exact for a rate law's
    # nonnegative bases): SymPy's simplify does not see (Λ η|x|/δ)^(m−1)·|x| = Λ^(m−1)
    # (η|x|/δ)^m η/δ... with Λ ≥ 0 (a power law's stress)
    expected = sp.powsimp(sp.expand_power_base(expected, force=True), force=True)
    assert sp.simplify(got - expected) == 0


@pytest.mark.parametrize("name", [n for n in DISSIPATED if EFFECTS[n].viscosity])
def test_dissipation_moment_from_couette_drag(name):
    # M̄ = d²/(E_B I_B) · (1/d) F_D dr/dψ with F_D = μ a_c ṙ/h, ṙ = l r̄' ψ̇, dr/dψ = l r̄',
    # a_c = α_L b l, h = δ_L d, l = η d (written out here, independently of energies.py),
    # μ the film's own law (rheology.py, through the registry entry)
    alpha_L, delta_L = SYMBOLS["alpha_L"], SYMBOLS["delta_L"]
    law = EFFECTS[name].viscosity
    rdot = l * DRB * psidot
    force = law(rdot) * a_c * rdot / h
    expected = d**2 / (E_B * b * H**3 / 12) / d * force * l * DRB
    expected = expected.subs({a_c: alpha_L * b * l, h: delta_L * d}).subs(l, eta * d)
    got = moment_term_dimensional(name)
    assert float(abs(_num(got - expected, _sample()) / _num(expected, _sample()))) < 1e-25


@pytest.mark.paper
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

def allowed(name: str) -> set:
    """Symbols the effect's M̄ term may contain after the group rewrite: the state (ψ, ψ̇),
    the kinematics' parameters and placeholders, the groups, and the effect's own
    dimensionless parameters that none of its groups absorbs (θ0 of the scales, m), and a
    time scale by itself (the substrate's τ_B: τ_B ψ̇ needs no group)."""
    e = EFFECTS[name]
    absorbed = {p for g in e.groups for p in registry.groups()[g].params}
    own = {p for p in e.params if p not in absorbed and DIMENSIONS[p] in ((0, 0, 0), (0, 0, 1))}
    names = {"psi", "psidot", *registry.kinematic_params(), *own}
    return {SYMBOLS[n] for n in names} | PLACEHOLDERS | {g.symbol for g in GROUPS.values()}


@pytest.mark.parametrize("name", list(EFFECTS))
def test_group_rewrite_leaves_no_dimensional_symbol(name):
    term = moment_term(name)
    ALLOWED = allowed(name)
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


def _groups_kept(base: dict[str, float], other: dict[str, float]) -> dict[str, float]:
    """``other`` with each group's ``solves_for`` parameter moved so that every group has
    its value at ``base`` (times ψ̇ for a time); each group is a monomial in it, and a
    group made of another's parameter (τ_y m_p/μ0 of m_p) is set again after it."""
    out = dict(other)

    def values(p: dict[str, float]) -> dict[str, float]:
        return group_values(**{k: v for k, v in p.items() if k != "l"})  # l = η d

    for _ in range(len(GROUPS) + 1):
        g0, g1 = values(base), values(out)
        off = {k: g1[k] / g0[k] * (out["psidot"] / base["psidot"]
                                   if GROUPS[k].unit == "s" else 1.0) for k in g0}
        moved = {k: r for k, r in off.items() if abs(r - 1) > 1e-14}
        if not moved:
            return out
        for k, r in moved.items():
            g = GROUPS[k]
            power = sp.simplify(g.solves_for * sp.diff(sp.log(g.definition), g.solves_for))
            out[g.solves_for.name] /= r ** (1.0 / float(power))
    raise AssertionError(f"the groups' own parameters do not keep {sorted(moved)}")


def test_moment_depends_on_dimensional_inputs_only_through_groups():
    """Two dimensional parameter sets that differ in every input but share the groups
    (a time group times ψ̇) give the same M̄ of every effect and composition to rounding
    (generated groups and M̄, called by name)."""
    from scalebeam_sym.evaluators.backends import get_backend

    be = get_backend("numpy")
    base = dict(SAMPLE)
    # units change (mass ×3, length ×0.2, time ×7) and ψ̇ in the new time unit
    lm, ll, lt = 3.0, 0.2, 7.0
    other = {k: v * lm ** DIMENSIONS[k][0] * ll ** DIMENSIONS[k][1] * lt ** DIMENSIONS[k][2]
             for k, v in base.items()}
    # and the dimensionless tribology traded against each other at fixed α_L/δ_L, each
    # group kept at its value by its own parameter (Λ for τ_c = Λ l/(δ_L d)), read off the
    # groups, so that a new group is kept too (a time m_p l/(δ_L d) by m_p)
    other["alpha_L"] *= 2.5
    other["delta_L"] *= 2.5
    other = _groups_kept(base, other)
    groups = registry.groups()
    psis = np.linspace(-0.75, 0.95, 8) / base["eta"]

    def state(p, doubled=None):
        g = {k: float(registry.call(be, gi.function, p)) for k, gi in groups.items()}
        if doubled:
            g[doubled] *= 2
        invariant = {k: g[k] * (p["psidot"] if groups[k].unit == "s" else 1.0) for k in g}
        vals = {**p, **g, "psi": psis}
        mbar = {e: np.asarray(registry.call(be, registry.effects()[e].moment, vals), float)
                * np.ones_like(psis) for e in MODEL}
        mbar.update({c: registry.call(be, f"Mbar_{c}", vals) for c in COMPOSITIONS})
        return invariant, mbar

    (g1, m1), (g2, m2) = state(base), state(other)
    assert set(g1) == set(GROUPS)
    for k in g1:
        assert g1[k] == pytest.approx(g2[k], rel=1e-14), k
    for k in m1:
        assert np.all(np.isfinite(m1[k])), k
        np.testing.assert_allclose(m1[k], m2[k], rtol=1e-13, err_msg=k)
    # while a group follows its parameters, and changing a group does change the M̄ of
    # every effect using it (not vacuous); the group is changed alone, since a parameter
    # may move two groups whose effects cancel where a law saturates (m_p moves τ_p and
    # τ_y m_p/μ0 alike, and a Papanastasiou term at m_p γ̇ ≫ 1 is τ_y whatever m_p is)
    for gname, gi in groups.items():
        p = next(p for p in gi.params if p != "eta")
        assert state(dict(other, **{p: other[p] * 2}))[0][gname] != pytest.approx(
            g1[gname], rel=1e-6), (gname, p)
        moved = state(other, doubled=gname)
        for e, info in MODEL.items():
            if gname in info.groups:
                assert not np.allclose(moved[1][e], m1[e], rtol=1e-6), (gname, e)


@pytest.mark.paper
def test_group_values_reproduce_the_published_parameters():
    # fig3a of the authors' scripts: K_s = 0.1781497, tau_f = 0.2205882 s, tau_c = 1250 s
    g = group_values(d=5e-3, L=1e-3, D=0.1e-3, H=5e-3, C_B=0.66, n=1.75, E_B=0.34e6, mu0=1.0,
                     alpha_L=0.01, delta_L=2e-4, eta=5.0, Lambda=0.05, mu_inf=0.01)
    assert g["K_s"] == pytest.approx(0.1781497, rel=5e-7)
    assert g["tau_f"] == pytest.approx(0.2205882, rel=5e-7)
    assert g["tau_c"] == pytest.approx(1250.0, rel=1e-14)
    assert g["mu_ratio"] == pytest.approx(0.01, rel=1e-14)


def test_a_group_made_of_another_groups_parameter_is_rewritten_whole(monkeypatch):
    # τ_y m_p/μ0 brings μ0 and m_p back in when τ_y is replaced: a rewrite in the order
    # SymPy gives a dict (by name: m_p, mu0, then tau_y) left both behind
    from scalebeam_sym.model.groups import Group

    tau_y, m_p, B = (sp.Symbol(n, positive=True) for n in ("tau_y", "m_p", "B_test"))
    tau_p = sp.Symbol("tau_p_test", positive=True)
    monkeypatch.setitem(GROUPS, "tau_p_test", Group(tau_p, m_p * l / (SYMBOLS["delta_L"] * d),
                                                    "a time", "s", m_p))
    monkeypatch.setitem(GROUPS, "B_test", Group(B, tau_y * m_p / SYMBOLS["mu0"], "a number",
                                                "1", tau_y))
    tau_f, mu0 = GROUPS["tau_f"].symbol, SYMBOLS["mu0"]
    # the film's prefactor times μ0 + τ_y(1 − e^(−m_p γ̇))/γ̇, with γ̇ = ψ̇ l/(δ_L d)
    rate = psidot * eta / SYMBOLS["delta_L"]
    prefactor = GROUPS["tau_f"].definition.subs(l, eta * d) / mu0
    out = to_groups(prefactor * (mu0 + tau_y * (1 - sp.exp(-m_p * rate)) / rate))
    assert out.free_symbols == {tau_f, B, tau_p, psidot}, out
    assert sp.simplify(out - tau_f * (1 + B * (1 - sp.exp(-tau_p * psidot))
                                      / (tau_p * psidot))) == 0
    # and a law with τ_y but a time of its own (a scene's τ_y(1 − e^(−M γ̇))/γ̇) keeps
    # τ_y: B_test would bring in m_p, which it does not have, and τ_p with it
    M = sp.Symbol("M_fl", positive=True)
    law = prefactor * (mu0 + tau_y * (1 - sp.exp(-M * rate)) / rate)
    out = to_groups(law)
    assert {tau_f, tau_y, M} <= out.free_symbols, out
    assert not out.free_symbols & {B, tau_p, m_p}, out
    assert sp.simplify(out.subs(tau_f, GROUPS["tau_f"].definition.subs(l, eta * d)) - law) == 0


def test_a_law_not_finite_at_rest_enters_the_drag_through_its_stress(monkeypatch):
    # a Bingham–Papanastasiou film, μ = μ0 + τ_y(1 − e^(−M γ̇))/γ̇, 0/0 at rest as written:
    # its registry entry (effects._film) drags with a_c sign(v) τ(|v|/h), 0 at rest, and
    # μ at rest is its limit μ0 + τ_y M; away from rest both are the law's
    from scalebeam_sym.model import effects, energies, rheology

    mu0, tau_y, M = SYMBOLS["mu0"], sp.Symbol("tau_y", positive=True), sp.Symbol("M_t",
                                                                                 positive=True)

    def law(rdot):
        rate = sp.Abs(rdot) / h
        return mu0 + tau_y * (1 - sp.exp(-M * rate)) / rate

    monkeypatch.setitem(rheology.VISCOSITY_LAWS, "rest_test", law)
    eff = effects._film("rest_test", (), (), "a film with a yield stress")
    values = {**_sample(), mu0: 2, tau_y: 3, M: 5, h: sp.Rational(1, 1000), a_c: 1}
    del values[psidot]

    def integrand(energy: sp.Expr) -> sp.Expr:
        # the work's integrand, the drag times dr/dψ, at r̄' = 0.61
        f = energy.atoms(sp.Integral).pop().function.subs(values)
        return f.replace(lambda e: isinstance(e, sp.Derivative), lambda e: sp.Rational(61, 100))

    stress_form = integrand(eff.energy())
    plain = integrand(energies.fluid_dissipation(law))
    assert stress_form.subs(psidot, 0) == 0
    assert plain.subs(psidot, 0) is sp.nan  # the law as written, at rest
    assert law(sp.Integer(0)).subs(values) is sp.nan
    for rate in (sp.Rational(3, 10), -sp.Rational(7, 3)):
        for a, b in ((stress_form.subs(psidot, rate), plain.subs(psidot, rate)),
                     (eff.viscosity(rate).subs(values), law(rate).subs(values))):
            assert abs(sp.N(a - b, 40)) < 1e-35 * abs(sp.N(b, 40)), (rate, a, b)
    assert eff.viscosity(sp.Integer(0)).subs(values) == 2 + 3 * 5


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

@pytest.mark.parametrize("composition", list(COMPOSITIONS))
def test_moment_is_psi_when_nothing_is_engaged(composition):
    # only the effects acting without engagement are left (in the paper's model: bending)
    free = tuple(e for e in COMPOSITIONS[composition] if not EFFECTS[e].engaged_only)
    assert total_moment(COMPOSITIONS[composition], engaged=False) == total_moment(free)
    # in the paper's compositions that is bending alone: M̄ = ψ
    assert total_moment(free) == psi


def test_generated_totals_are_psi_before_engagement(backend):
    # θ < θ0: for ψ < 0 with θ0 ≥ 0, and for 0 < ψ < ψ_e with θ0 > 0 — exactly ψ
    from scalebeam_sym.numerics.roots import psi_engage

    vals = sample_values(theta0=0.3, psidot=2.0)
    pe = psi_engage(vals["eta"], vals["theta0"])
    psis = np.array([-0.2, -0.05, -1e-12, 0.0, 1e-12, 0.5 * pe, pe * (1 - 1e-9)])
    assert np.all(registry.call(backend, "theta", vals, psi=psis) < vals["theta0"])
    after = pe * (1 + 1e-6)
    for c, members in COMPOSITIONS.items():
        assert np.array_equal(registry.call(backend, f"Mbar_{c}", vals, psi=psis), psis), c
        # and just after engagement the engaged terms are switched on
        if any(EFFECTS[e].engaged_only for e in members):
            assert registry.call(backend, f"Mbar_{c}", vals, psi=after) > after, c


def test_parameter_table_covers_every_model_symbol():
    used = set()
    for name in MODEL:
        used |= moment_term_dimensional(name).free_symbols
    used -= PLACEHOLDERS
    assert {s.name for s in used} <= set(PARAMS)
    assert set(DIMENSIONS) == set(PARAMS)
