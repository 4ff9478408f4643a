"""A scene's law's film, composed of the built-in lever and the law's own stress.

The composed M̄, its gradient and its phase and harmonic forms are held, on both
backends, to a 50-digit evaluation of the film derived the long way: the law put into
the film's energy (model.custom_effects), M̄ differentiated from it and the kinematics
substituted, as the built-in films are, with no lever in it.  The law's derivation must
not derive the film (that is what makes a first run take seconds), and a library that
calls the lever cannot be bound without it.
"""
from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

from scalebeam_sym.symbols import PARAMS

pytestmark = pytest.mark.slow

#: Herschel–Bulkley–Papanastasiou: a yield stress (a series branch at rest) and a power
HBP = "tau_y*(1 - exp(-M_fl*gamma_dot))/gamma_dot + K_fl*gamma_dot**(n_fl - 1)"
CONSTS = {"tau_y": 2.0, "M_fl": 100.0, "K_fl": 0.5, "n_fl": 0.5}
#: ψ inside (0, ψ_lock) at η = 0.5, both signs of ψ̇, rates from 1e-3 to ~1e2 1/s
POINTS = [(0.05, 1.0), (0.12, -0.3), (0.2, 2e-4), (0.31, 5.0)]
#: a few dozen roundings in the composed evaluation and in the lever's stable forms
#: (each within an ulp or two, amplified by at most ~10 at these points, as the
#: built-in films' reference tests find): 1e-12 leaves a margin of about 10
RTOL = 1e-12


def _values(point):
    psi, psidot = point
    vals = {n: PARAMS[n].default for n in ("E_B", "H", "alpha_L", "d", "delta_L", "mu0")}
    return {"psi": psi, "psidot": psidot, "eta": 0.5, **vals, **CONSTS}


@pytest.fixture(scope="module")
def law(law_cache):
    from scalebeam_sym.evaluators.laws import ensure

    return ensure("fluid", HBP, CONSTS)


@pytest.fixture(scope="module")
def long_way():
    """The film's M̄ with the law put into its energy, kinematics substituted (SymPy)."""
    from scalebeam_sym.model.custom_effects import custom_effect
    from scalebeam_sym.model.custom_law import parse_viscosity
    from scalebeam_sym.model.effects import EFFECTS
    from scalebeam_sym.model.moment import moment_term, substitute_kinematics

    parsed = parse_viscosity(HBP, CONSTS, key="fluid.viscosity")
    name = "fluid_long_way"
    try:
        custom_effect("fluid", parsed, name)
        return substitute_kinematics(moment_term(name))
    finally:
        EFFECTS.pop(name, None)


def _mp(expr, values):
    syms = sorted(expr.free_symbols, key=lambda s: s.name)
    f = sp.lambdify(syms, expr, modules="mpmath")
    with mp.workdps(50):
        return f(*(mp.mpf(float(values[s.name])) for s in syms))


def _close(got, want, what):
    want = float(want)
    assert abs(float(got) - want) <= RTOL * abs(want), (what, float(got), want)


def _backends(law):
    out = [("numpy", law.overlay.numpy)]
    if law.overlay.c is not None:
        out.append(("c", law.overlay.c))
    return out


def _call(fns, entry, values):
    return fns[entry["name"]](*(values[a] for a in entry["args"]))


@pytest.mark.parametrize("point", POINTS)
def test_the_composed_moment_and_gradient_are_the_film_derived_the_long_way(
        law, long_way, point):
    values = _values(point)
    info = law.info
    mbar = law.overlay.functions[info.moment]
    grad = law.overlay.functions[info.moment_gradient]
    want = _mp(long_way, values)
    for be, fns in _backends(law):
        _close(_call(fns, mbar, values), want, (be, "Mbar"))
        out = _call(fns, grad, values)
        _close(out[0], want, (be, "grad value"))
        for name, got in zip(grad["outputs"][1:], out[1:]):
            arg = name[len("d_"):]
            syms = {s.name: s for s in long_way.free_symbols}
            d = sp.diff(long_way, syms[arg]) if arg in syms else sp.Integer(0)
            # the derivative of sign(ψ̇ r̄') is 0 away from its jump (every point here)
            d = d.replace(lambda e: isinstance(e, sp.Derivative)
                          and isinstance(e.expr, sp.sign), lambda e: sp.Integer(0))
            d = d.replace(sp.DiracDelta, lambda *a: sp.Integer(0))
            ref = _mp(d, values) if d != 0 else 0
            if ref == 0:
                assert float(got) == 0.0, (be, name)
            else:
                _close(got, ref, (be, name))


@pytest.mark.parametrize("phi", [0.3, 1.2, 2.0, 4.0])
def test_the_composed_phase_forms_are_the_film_derived_the_long_way(law, long_way, phi):
    from scalebeam_sym.model.phase import harmonic_forms, phase_form

    values = {**_values((0.0, 0.0)), "phi": phi, "A": 0.2, "Omega": 3.0, "s_psi": 1.0,
              "s_rate": 1.0, "w_sin": 0.7, "w_cos": -0.4}
    phase = law.overlay.functions[law.info.phase]
    harmonic = law.overlay.functions[law.info.harmonic]
    want = _mp(phase_form(long_way), values)
    storage, loss = (_mp(e, values) for e in harmonic_forms(long_way))
    for be, fns in _backends(law):
        _close(_call(fns, phase, values), want, (be, "Mphase"))
        got = _call(fns, harmonic, values)
        _close(got[0], storage, (be, "storage"))
        _close(got[1], loss, (be, "loss"))


def test_a_laws_derivation_derives_the_law_alone(monkeypatch):
    """The film's energy and M̄ are never derived for a law (the lever is built in)."""
    import scalebeam_sym.model.moment as moment
    from scalebeam_derive.custom import render_custom
    from scalebeam_sym.evaluators.laws import _levers
    from scalebeam_sym.model.custom_law import parse_viscosity

    def refuse(*a, **k):
        raise AssertionError("a law's derivation derived the film's M̄")

    monkeypatch.setattr(moment, "normalized_energy", refuse)
    monkeypatch.setattr(moment, "moment_term", refuse)
    parsed = parse_viscosity(HBP, CONSTS, key="fluid.viscosity")
    files = render_custom("fluid_alone", "fluid", parsed, "law_alone", _levers())
    source = files["law.c"]
    # the kinematics (θ = asin(ηψ cos(ψ/2)) − ψ/2) live in the built-in library only
    assert "asin" not in source and "film_lever_array" not in source
    assert "Mbar_fluid_alone_array" in source and "sb_film_lever(" in source


def test_a_library_that_calls_the_lever_is_not_bound_without_it(law):
    from scalebeam_sym.evaluators import backends
    from scalebeam_sym.evaluators.c.bind import bind_library

    be = backends.get_backend("auto")
    if be.name != "c":
        pytest.skip("no C compiler")
    spec = {"functions": [], "panel_rules": [], "graded_drivers": [], "prefix": "sb_",
            "links": ["film_lever"], "link_setter": "link_lever"}
    with pytest.raises(OSError, match="calls another one"):
        bind_library(be.path, {**spec, "link_path": None})
    # a library without the setter (the built-in one itself) is refused, not called
    with pytest.raises(AttributeError):
        bind_library(be.path, {**spec, "link_path": be.path})
    assert law.overlay.c is not None and law.overlay.c_failure is None
