"""The films with memory (model/memory.py): their energy balance closes symbolically,
derive refuses one that does not, and the Maxwell form is the one the docs state."""
from __future__ import annotations

from dataclasses import replace

import pytest
import sympy as sp

from derive.function_spec import ModelError
from derive.state_spec import checked_law, state_laws
from scalebeam_sym.model.effects import EFFECTS
from scalebeam_sym.model.groups import GROUPS
from scalebeam_sym.model.memory import TAU, balance_residual, maxwell, signed_lever
from scalebeam_sym.model.moment import DRB, moment_term, viscosity_ratio
from scalebeam_sym.symbols import d, delta_L, eta, l, lambda_M, mu0, psidot

FILMS = [n for n, e in EFFECTS.items() if e.viscosity is not None]


def test_every_film_has_a_memory_and_derive_checks_them_all():
    assert FILMS and {law.effect for form, law in state_laws() if form == "memory"} \
        == set(FILMS)


@pytest.mark.parametrize("film", FILMS)
@pytest.mark.parametrize("engaged", [True, False])
def test_the_energy_balance_closes(film, engaged):
    assert balance_residual(maxwell(film), engaged) == 0


@pytest.mark.parametrize("change", ["stored", "dissipation", "rates"])
def test_a_law_whose_balance_does_not_close_is_refused(change):
    law = maxwell(FILMS[0])
    if change == "rates":
        bad = replace(law, rates=(law.rates[0] * (1 + lambda_M),))
    else:
        bad = replace(law, **{change: getattr(law, change) * sp.Rational(11, 10)})
    with pytest.raises(ModelError, match="energy balance"):
        checked_law(bad)


def test_with_a_constant_viscosity_it_is_the_upper_convected_maxwell_shear_stress():
    law = maxwell("fluid_newtonian")
    _, rate_s, _ = signed_lever()
    # τ + λ_M τ̇ = μ0 γ̇_s
    assert sp.simplify(TAU + lambda_M * law.rates[0] - mu0 * rate_s) == 0


@pytest.mark.parametrize("film", FILMS)
def test_at_its_viscous_stress_the_moment_is_the_viscous_films(film):
    """K_s τ with τ = μ(γ̇) γ̇_s is the viscous film's own M̄ term (written in its groups,
    which are put back in their parameters here)."""
    law = maxwell(film)
    _, rate_s, _ = signed_lever()
    mu = mu0 * viscosity_ratio(film)
    dimensional = {g.symbol: g.definition.subs(l, eta * d) for g in GROUPS.values()}
    viscous = law.moment.subs(TAU, (mu * rate_s).subs(dimensional))
    term = moment_term(film).subs(dimensional)
    # ψ̇ r̄' > 0, where |γ̇| = γ̇_s
    pos = {psidot: sp.Symbol("w", positive=True), DRB: sp.Symbol("r", positive=True)}
    assert sp.simplify((viscous - term).subs(pos)) == 0


def test_the_volume_factor_is_the_films_volume_in_the_moments_units():
    """Per unit beam length the film holds a_c h/d (one gap per spacing d); an energy u
    per length is u d²/(E_B I_B) in M̄'s units (∫ M̄ dψ = d²/(E_B I_B) · (1/d)∫ M dψ)."""
    from scalebeam_sym.model.energies import I_B
    from scalebeam_sym.symbols import E_B, a_c, alpha_L, b, h

    _, _, V = signed_lever()
    volume = (a_c * h / d) * d**2 / (E_B * I_B)
    tribology = {a_c: alpha_L * b * l, h: delta_L * d}
    assert sp.simplify(V - volume.subs(tribology).subs(l, eta * d)) == 0


# --- the forms of a film's state: memory, structure, both (model.memory.FORMS) ---

def test_every_film_has_every_form_and_derive_checks_them_all():
    from scalebeam_sym.model.memory import FORMS

    have = {(form, law.effect) for form, law in state_laws()}
    assert have == {(form, film) for form, _ in FORMS for film in FILMS}


@pytest.mark.parametrize("film", FILMS)
@pytest.mark.parametrize("engaged", [True, False])
@pytest.mark.parametrize("form", ["moore", "maxwell_moore"])
def test_the_energy_balance_of_a_structured_film_closes(film, engaged, form):
    from scalebeam_sym.model import memory

    assert balance_residual(getattr(memory, form)(film), engaged) == 0


@pytest.mark.parametrize("change", ["dissipation", "moment"])
def test_a_structured_law_whose_balance_does_not_close_is_refused(change):
    from scalebeam_sym.model.memory import moore

    law = moore(FILMS[0])
    bad = replace(law, **{change: getattr(law, change) * sp.Rational(11, 10)})
    with pytest.raises(ModelError, match="energy balance"):
        checked_law(bad)


@pytest.mark.parametrize("film", FILMS)
def test_built_up_the_structured_film_is_its_law(film):
    """At λ_s = 1 the Moore film's stress is the law's own, μ(γ̇) γ̇_s (the M̄ of
    the Maxwell form at its viscous stress), and its structure rate is the breakdown's
    alone; broken down (λ_s = 0) its viscosity is μ∞."""
    from scalebeam_sym.model.memory import STRUCTURE, moore
    from scalebeam_sym.symbols import k_b, mu_inf

    law = moore(film)
    K_s, rate_s, V = signed_lever()
    mu = mu0 * viscosity_ratio(film)
    dimensional = {g.symbol: g.definition.subs(l, eta * d) for g in GROUPS.values()}
    built = law.moment.subs(STRUCTURE, 1).subs(dimensional)
    viscous = maxwell(film).moment.subs(TAU, mu * rate_s).subs(dimensional)
    assert sp.simplify(built - viscous) == 0
    assert sp.simplify(law.rates[0].subs(STRUCTURE, 1) + k_b * sp.Abs(rate_s)) == 0
    broken = law.moment.subs(STRUCTURE, 0)
    assert sp.simplify(broken - K_s * mu_inf * rate_s) == 0
