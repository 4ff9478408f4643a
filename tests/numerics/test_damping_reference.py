"""Every per-cycle damping measure against a 50-digit evaluation, on the hard cases.

The reference integrates, in mpmath at 50 digits, the unrewritten model's M̄ terms
(``scalebeam_sym.evaluators.reference``, which shares nothing with the generated code) over
φ = Ωt ∈ [0, 2π], split at the engagement phases φ_e and π − φ_e (found by root-finding
θ(ψ) = θ0 on the reference θ), at π/2 (ψ = A, where a near-locking amplitude peaks the
integrand) and at π and 3π/2.  Its own quadrature error is checked to be negligible.
The computed measures must agree with it to within their reported error estimate or the
requested tolerance, whichever is larger: that is the contract of every integral.
"""
from __future__ import annotations

import mpmath
import numpy as np
import pytest

from scalebeam_sym.evaluators import reference as ref
from scalebeam_sym.evaluators import registry
from scalebeam_sym.numerics import damping
from scalebeam_sym.scene.scene import load_scene

pytestmark = pytest.mark.slow

RTOL = 1e-10
DPS = 50


def _value(name, vals, **given):
    return ref.reference_mp(name, *[given[a] if a in given else mpmath.mpf(float(vals[a]))
                                    for a in ref.arguments(name)])


def reference_measures(effects, vals, A, om) -> dict[str, mpmath.mpf]:
    """The measures of ψ = A sin Ωt from the 50-digit reference (see the module doc)."""
    reg = registry.effects()
    infos = [reg[e] for e in effects]
    with mpmath.workdps(DPS):
        A, om = mpmath.mpf(float(A)), mpmath.mpf(float(om))
        pi = mpmath.pi
        engaged = False
        phi_e = pi / 2
        if any(i.engaged_only for i in infos):
            th0 = mpmath.mpf(float(vals["theta0"]))
            theta = lambda p: _value("theta", vals, psi=p)  # noqa: E731
            engaged = theta(A) >= th0
            if engaged:
                pe = mpmath.mpf(0) if theta(0) >= th0 else mpmath.findroot(
                    lambda p: theta(p) - th0, (mpmath.mpf(0), A), solver="anderson")
                phi_e = mpmath.asin(pe / A)
        U = sum((_value(i.energy, vals, psi=A) for i in infos
                 if i.stored and (engaged or not i.engaged_only)), mpmath.mpf(0))
        cuts = sorted({mpmath.mpf(0), phi_e, pi / 2, pi - phi_e, pi, 3 * pi / 2, 2 * pi})
        cache: dict = {}

        def terms(phi):
            # M̄ of every effect at φ, once per node (the three integrals share nodes)
            if phi not in cache:
                psi, rate = A * mpmath.sin(phi), A * om * mpmath.cos(phi)
                cache[phi] = [_value(i.moment, vals, psi=psi, psidot=rate) for i in infos]
            return cache[phi]

        W = S = L = mpmath.mpf(0)
        worst = mpmath.mpf(0)
        for a, b in zip(cuts[:-1], cuts[1:]):
            if b <= a:
                continue
            mid = (a + b) / 2
            inside = phi_e < mid < pi - phi_e and engaged
            on = [not i.engaged_only or inside for i in infos]
            diss = [i.dissipated and o for i, o in zip(infos, on)]
            total = lambda p: sum((t for t, o in zip(terms(p), on) if o), mpmath.mpf(0))  # noqa
            w, ew = mpmath.quad(lambda p: sum((t for t, o in zip(terms(p), diss) if o),
                                              mpmath.mpf(0)) * A * mpmath.cos(p),
                                [a, b], error=True)
            s, es = mpmath.quad(lambda p: total(p) * mpmath.sin(p), [a, b], error=True)
            c, ec = mpmath.quad(lambda p: total(p) * mpmath.cos(p), [a, b], error=True)
            W, S, L = W + w, S + s / (pi * A), L + c / (pi * A)
            worst = max(worst, ew / max(abs(w), 1), es / max(abs(s), 1), ec / max(abs(c), 1))
        assert worst < mpmath.mpf(10) ** -25, f"reference quadrature error {worst}"
        eta = W / (2 * pi * U)
        return {"W_cycle": W, "U_max": U, "loss_factor": eta, "zeta_eq": eta / 2,
                "SDC": 2 * pi * eta, "M_storage": S, "M_loss": L, "tan_delta": L / S}


def _late(effects, **tables):
    """θ0 just below θ(A): engagement at φ_e close to π/2."""
    from scalebeam_sym.evaluators.backends import get_backend

    sc = load_scene({"effects": effects, "load": {"kind": "sine", "omega_ratio": 1.0},
                     **tables})
    v = sc.resolve()
    th_A = float(get_backend("numpy").theta(v["amplitude"], v["eta"]))
    return {"scales.theta0_deg": np.degrees(th_A) * (1 - 1e-3)}


SCALED = ["bending", "scales", "fluid"]
CARREAU = {"fluid": {"model": "carreau", "m": 0.75}}
THICK = {"fluid": {"model": "carreau", "m": 1.25}}
KV = {"beam": {"tau_B": 0.03}}

CASES = {
    "late engagement, Newtonian": (SCALED, {}, "late"),
    "late engagement, Kelvin-Voigt roots": (["bending", "scales", "kelvin_voigt"], KV,
                                            "late"),
    "near lock, Newtonian": (SCALED, {"scales": {"theta0_deg": 2.0}}, "lock"),
    "near lock, Carreau thinning": (SCALED, {"scales": {"theta0_deg": 2.0}, **CARREAU},
                                    "lock"),
    "near lock, Kelvin-Voigt": (["bending", "scales", "kelvin_voigt"], KV, "lock"),
    "slow, Carreau thickening": (SCALED, THICK, {"omega_ratio": 1e-3}),
    "fast, Carreau thickening": (SCALED, THICK, {"omega_ratio": 1e3}),
    "fast, Carreau thinning": (SCALED, CARREAU, {"omega_ratio": 1e3}),
    "slow, Kelvin-Voigt and film": (["bending", "scales", "fluid", "kelvin_voigt"], KV,
                                    {"omega_ratio": 1e-3}),
    "fast, viscoelastic beam": (["bending", "kelvin_voigt"], KV, {"omega_ratio": 1e3}),
}


@pytest.mark.parametrize("case", list(CASES))
def test_measures_match_the_50_digit_reference(case):
    from scalebeam_sym.numerics.roots import psi_lock

    effects, tables, how = CASES[case]
    raw = {"effects": effects, "load": {"kind": "sine", "omega_ratio": 1.0}, **tables}
    if how == "late":
        over = _late(effects, **tables)
    elif how == "lock":
        sc0 = load_scene(raw)
        over = {"amplitude": (1 - 1e-5) * float(psi_lock({"eta": sc0.resolve()["eta"]}))}
    else:
        over = how
    sc = load_scene(raw)
    v = sc.resolve(over)
    m = damping.cycle_measures(sc.model_effects, v, v["amplitude"], v["omega"], rtol=RTOL,
                               backend="numpy")
    assert bool(m.converged)
    want = reference_measures(sc.model_effects, v, v["amplitude"], v["omega"])
    for k in damping.MEASURES:
        got, exact = float(getattr(m, k)), float(want[k])
        bound = max(float(m.errors[k]), RTOL * abs(exact))
        assert abs(got - exact) <= bound, (k, got, exact, float(m.errors[k]))
