"""Exact sensitivities against central differences and against the 50-digit reference.

Central differences, Richardson-extrapolated: D(h) = (q(p+h) − q(p−h))/2h, R = (4D(h/2) −
D(h))/3, with h = 1e-3·|p| (1e-3 for p = 0).  Error model of R: its truncation is O(h⁴),
bounded by |D(h/2) − D(h)| (which is ≈ 3× the O(h²) error of D(h/2), itself ≫ R's), and
the noise of the values q (their reported quadrature error plus a few ulp) enters as
≤ 3·δq/h.  Each exact derivative must lie within that bound plus its own reported error
estimate of R; at h = 1e-3 the truncation of D is ~1e-6·q''' p², so the test can fail by
six orders of magnitude for a missing Leibniz term or a wrong chain factor (see the tamper
test).

The reference check takes the 50-digit quadrature of the unrewritten model
(reference.ramp_work_reference, 30 digits) at p ± h, p ± 2h with h = 2⁻¹⁶ (exact binary
offsets): Richardson in mpmath has error O(h⁴) ≈ 1e-19 relative, far below the 1e-9 the
comparison asks for.
"""
from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

from scalebeam_sym.evaluators import reference as ref
from scalebeam_sym.numerics import energy as en
from scalebeam_sym.numerics.gradients import ramp_gradient, sine_gradient
from scalebeam_sym.scene.scene import load_scene
from scalebeam_sym.analysis.sensitivity import sensitivities

pytestmark = pytest.mark.slow

EPS = np.finfo(float).eps

SCENES = {
    "newtonian_ramp": {"scales": {"theta0_deg": 10.0}},
    "carreau_ramp": {"scales": {"theta0_deg": 10.0},
                     "fluid": {"model": "carreau", "m": 1.25, "Lambda": 0.05,
                               "mu_inf": 0.01}},
    "carreau_sine": {"scales": {"theta0_deg": 5.0},
                     "fluid": {"model": "carreau", "m": 0.8, "Lambda": 0.05, "mu_inf": 0.01},
                     "load": {"kind": "sine", "omega_ratio": 1.5}},
    # θ0 within 0.2° of where the scales stop engaging at ψ_end (θ(0.18) = 56.7° at η = 5)
    "near_disengagement": {"scales": {"theta0_deg": 56.5}},
    # a Carreau film at extreme τ_c (Λ = 50 s: τ_c = 1.25e6 s) and a user-set end
    "extreme_tau_c": {"fluid": {"model": "carreau", "m": 0.6, "Lambda": 50.0, "mu_inf": 0.01},
                      "load": {"kind": "ramp", "psi_end": 0.15}},
    "kelvin_voigt_sine": {"effects": ["bending", "scales", "fluid", "kelvin_voigt"],
                          "beam": {"tau_B": 0.02}, "scales": {"theta0_deg": 5.0},
                          "load": {"kind": "sine", "omega_ratio": 0.7}},
}


def _values(scene, over):
    s = sensitivities(scene, backend="c", overrides=over)
    return s.values


def _richardson(scene, name, p0, quantities):
    """{q: (extrapolated derivative, its error bound, h)}: central differences, or forward
    ones at p = 0 (θ0 = θ(0), where the model admits no smaller value): D₊(h) has an O(h)
    error, R = 2D₊(h/2) − D₊(h) an O(h²) one, bounded by |D₊(h/2) − D₊(h)|."""
    h = 1e-3 * abs(p0) if p0 != 0 else 1e-3
    if p0 == 0:
        base = _values(scene, {name: p0})

        def D(step):
            up = _values(scene, {name: p0 + step})
            return {q: (up[q] - base[q]) / step for q in quantities}
        d1, d2 = D(h), D(h / 2)
        return {q: (2 * d2[q] - d1[q], abs(d2[q] - d1[q]), h) for q in quantities}

    def D(step):
        up = _values(scene, {name: p0 + step})
        down = _values(scene, {name: p0 - step})
        return {q: (up[q] - down[q]) / (2 * step) for q in quantities}
    d1, d2 = D(h), D(h / 2)
    return {q: ((4 * d2[q] - d1[q]) / 3, abs(d2[q] - d1[q]), h) for q in quantities}


@pytest.mark.parametrize("case", sorted(SCENES))
def test_every_sensitivity_matches_richardson_differences(case):
    scene = load_scene(SCENES[case])
    s = sensitivities(scene, backend="c")
    assert s.converged
    qs = list(s.values)
    for name, row in s.inputs.items():
        fd = _richardson(scene, name, row["value"], qs)
        for q in qs:
            exact = s.sensitivities[name][q]
            r, trunc, h = fd[q]
            noise = 3 * (s.values[q] * 1e-13 + 4 * EPS * abs(s.values[q])) / h
            bound = trunc + noise + s.errors[name][q] + 1e-14 * abs(r)
            assert abs(exact - r) <= bound, (case, name, q, exact, r, bound)


def test_default_end_follows_eta():
    # ψ_end = 0.9/η by default: ∂/∂l includes −0.9/η²·∂η/∂l·M̄(ψ_end); a scene with the
    # same end set explicitly has a different l-derivative, by exactly that term
    free = sensitivities({}, backend="c")
    fixed = sensitivities({"load": {"kind": "ramp", "psi_end": 0.18}}, backend="c")
    assert free.values["W_D"] == pytest.approx(fixed.values["W_D"], rel=1e-14)
    v = load_scene({}).resolve()
    dpsi_end_dl = -0.9 / v["eta"] ** 2 / v["d"]
    diff = free.sensitivities["l"]["W_D"] - fixed.sensitivities["l"]["W_D"]
    dW_dend = fixed.sensitivities["psi_end"]["W_D"]
    assert diff == pytest.approx(dW_dend * dpsi_end_dl, rel=1e-12)
    assert "psi_end" not in free.sensitivities


def test_elasticities_of_newtonian_work_are_the_film_group_exponents():
    # W_D of a Newtonian film is τ_f ψ̇ ∫ r̄'² dψ with τ_f ∝ μ0 α_L/(E_B δ_L): elasticity
    # exactly ±1 in each (and in ψ̇), whatever the quadrature
    s = sensitivities({}, backend="c")
    for name, sign in (("mu0", 1), ("alpha_L", 1), ("psidot", 1), ("E_B", -1),
                       ("delta_L", -1)):
        assert s.elasticities[name]["W_D"] == pytest.approx(sign, abs=1e-12)


# --------------------------------------------------------------- 50-digit reference
def _ref_derivative(work, p0: float, h: float = 2.0 ** -16):
    with mpmath.workdps(30):
        f = {k: work(p0 + k * h) for k in (-2, -1, 1, 2)}
        d1 = (f[1] - f[-1]) / (2 * h)
        d2 = (f[2] - f[-2]) / (4 * h)
        return float((4 * d1 - d2) / 3)


CARREAU = dict(eta=5.0, theta0=0.1, psidot=1.0, K_s=0.178, tau_f=0.22, tau_c=1250.0,
               mu_ratio=0.01, m=1.25)
EFFECTS = ("bending", "scales", "fluid_carreau")


@pytest.mark.parametrize("arg", ["m", "eta", "theta0"])
def test_film_work_derivative_matches_the_reference(arg):
    g = ramp_gradient(EFFECTS, CARREAU, 0.18, backend="c")
    exact = float(g.parts["fluid_carreau"]["W"][arg])

    def work(x):
        return ref.ramp_work_reference("fluid_carreau", dict(CARREAU, **{arg: x}), 0.18,
                                       dps=30)
    want = _ref_derivative(work, CARREAU[arg])
    err = float(g.error["W_D"][arg])
    assert abs(exact - want) <= err + 1e-12 * abs(want), (arg, exact, want, err)


def test_sine_work_derivative_in_amplitude_matches_the_reference():
    vals = dict(CARREAU, theta0=0.05, tau_c=12.5, m=0.8)
    A, om = 0.17, 2.2
    g = sine_gradient(EFFECTS, vals, A, om, backend="c")
    exact = float(g.parts["fluid_carreau"]["W_cycle"]["amplitude"])

    def work(x):
        return ref.sine_work_reference("fluid_carreau", vals, x, om, dps=20)[1]
    want = _ref_derivative(work, A)
    assert abs(exact - want) <= float(g.error["W_cycle"]["amplitude"]) + 1e-11 * abs(want)


def test_a_missing_leibniz_term_is_caught():
    # tamper: without the engagement term −M̄(ψ_e)·∂ψ_e/∂θ0 the θ0-derivative of the film's
    # work would be its interior integral alone, 0 (the film's M̄ has no θ0 argument),
    # which the comparison above rejects by orders of magnitude
    from scalebeam_sym.evaluators.registry import effects

    assert "theta0" not in effects()["fluid_carreau"].moment_args
    g = ramp_gradient(EFFECTS, CARREAU, 0.18, backend="c")
    tampered = 0.0
    want = _ref_derivative(lambda x: ref.ramp_work_reference(
        "fluid_carreau", dict(CARREAU, theta0=x), 0.18, dps=30), CARREAU["theta0"])
    tol = float(g.error["W_D"]["theta0"]) + 1e-12 * abs(want)
    assert abs(tampered - want) > 1e6 * tol


def test_never_engaged_scales_have_zero_engaged_derivatives():
    s = sensitivities({"scales": {"theta0_deg": 80.0}}, backend="c")
    assert s.values["W_D"] == 0.0 and s.converged
    assert all(row["W_D"] == 0.0 for row in s.sensitivities.values())
    assert any("never engage" in n for n in s.notes)


def test_sensitivities_of_a_free_vibration_are_refused():
    from scalebeam_sym.errors import InputError

    with pytest.raises(InputError, match="ramp or sine"):
        sensitivities("free")


def test_sensitivities_are_finite_and_the_api_matches_the_cli(tmp_path):
    import json
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "scalebeam_sym", "run", "ramp_carreau",
                          "--sensitivities", "--json", "--backend", "c"],
                         capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    s = sensitivities("ramp_carreau", backend="c")
    assert d["sensitivities"] == s.sensitivities
    assert d["sensitivities_converged"] is True
    assert all(math.isfinite(x) for row in d["sensitivities"].values() for x in row.values())


def test_a_scene_law_gets_exact_sensitivities_in_its_own_parameters(law_cache):
    # a law written in the scene, with a parameter of its own (τ_y): derive emits its
    # gradient kernel like a built-in one's, and τ_y is an input like any other
    scene = load_scene({"fluid": {"model": "custom", "mu0": 1.0, "mu_inf": 0.01,
                                  "Lambda": 0.05, "tau_y": 2.0,
                                  "viscosity": "mu_inf + tau_y*Lambda/(1 + Lambda*gamma_dot)"},
                        "scales": {"theta0_deg": 10.0}})
    s = sensitivities(scene, backend="numpy")
    assert s.converged and "tau_y" in s.inputs
    qs = list(s.values)
    for name in ("tau_y", "Lambda", "theta0_deg", "l"):
        fd = _richardson_numpy(scene, name, s.inputs[name]["value"], qs)
        for q in qs:
            r, trunc, h = fd[q]
            bound = trunc + 3 * (1e-13 + 4 * EPS) * abs(s.values[q]) / h + s.errors[name][q]
            assert abs(s.sensitivities[name][q] - r) <= bound + 1e-14 * abs(r), (name, q)


def _richardson_numpy(scene, name, p0, qs):
    h = 1e-3 * abs(p0)

    def D(step):
        up = sensitivities(scene, backend="numpy", overrides={name: p0 + step}).values
        down = sensitivities(scene, backend="numpy", overrides={name: p0 - step}).values
        return {q: (up[q] - down[q]) / (2 * step) for q in qs}
    d1, d2 = D(h), D(h / 2)
    return {q: ((4 * d2[q] - d1[q]) / 3, abs(d2[q] - d1[q]), h) for q in qs}


NEWTONIAN = dict(eta=5.0, theta0=0.98, psidot=1.0, K_s=0.178, tau_f=0.22)


def test_theta0_near_disengagement_matches_the_reference():
    # θ(0.18) = 0.9893 at η = 5: θ0 = 0.98 engages only over the last 2% of the ramp, where
    # ∂W/∂θ0 is the Leibniz term −M̄(ψ_e)/θ'(ψ_e) plus nothing else
    effects = ("bending", "scales", "fluid_newtonian")
    g = ramp_gradient(effects, NEWTONIAN, 0.18, backend="c")
    exact = float(g.parts["fluid_newtonian"]["W"]["theta0"])
    want = _ref_derivative(lambda x: ref.ramp_work_reference(
        "fluid_newtonian", dict(NEWTONIAN, theta0=x), 0.18, dps=30), 0.98, h=2.0 ** -24)
    assert abs(exact - want) <= float(g.error["W_D"]["theta0"]) + 1e-11 * abs(want)


def test_default_end_moves_with_eta_as_the_reference_says():
    # W(η, ψ_end = 0.9/η): the total η-derivative is ∂W/∂η + ∂W/∂ψ_end·(−0.9/η²).  The
    # reference rounds ψ_end = 0.9/x to float64, an error ≤ eps·ψ_end·|∂W/∂ψ_end| in W,
    # ≤ that over h in the difference quotient: added to the bound
    effects = ("bending", "scales", "fluid_newtonian")
    vals = dict(NEWTONIAN, theta0=0.1)
    g = ramp_gradient(effects, vals, 0.18, backend="c")
    part = g.parts["fluid_newtonian"]["W"]
    exact = float(part["eta"] + part["psi_end"] * (-0.9 / 25.0))
    h = 2.0 ** -16
    want = _ref_derivative(lambda x: ref.ramp_work_reference(
        "fluid_newtonian", dict(vals, eta=x), 0.9 / float(x), dps=30), 5.0, h=h)
    rounding = EPS * 0.18 * abs(float(part["psi_end"])) / h
    assert abs(exact - want) <= float(g.error["W_D"]["eta"]) + rounding + 1e-12 * abs(want)


def test_extreme_tau_c_derivative_in_m_matches_the_reference():
    vals = dict(CARREAU, tau_c=1.25e6, m=0.6)
    g = ramp_gradient(EFFECTS, vals, 0.18, backend="c")
    exact = float(g.parts["fluid_carreau"]["W"]["m"])
    want = _ref_derivative(lambda x: ref.ramp_work_reference(
        "fluid_carreau", dict(vals, m=x), 0.18, dps=30), 0.6)
    assert abs(exact - want) <= float(g.error["W_D"]["m"]) + 1e-12 * abs(want), (exact, want)


@pytest.mark.parametrize("scene", [
    {"load": {"kind": "ramp", "psi_end": 0.2010144395 * (1 - 1e-9)}},
    {"scales": {"theta0_deg": 56.7}},
    {"fluid": {"model": "carreau", "m": 0.05, "Lambda": 50.0, "mu_inf": 0.0}},
    {"fluid": {"model": "carreau", "m": 1.5, "Lambda": 1.0, "mu_inf": 0.01},
     "load": {"kind": "ramp", "psidot": 1e6}},
    {"load": {"kind": "ramp", "psidot": 1e-300}},
    {"scales": {"eta": 1.0001}},
    {"load": {"kind": "sine", "omega_ratio": 1.0, "amplitude": 1e-300}},
    {"fluid": {"delta_L": 1e-12}},
], ids=["near_lock", "theta0_at_end", "carreau_m_0.05", "carreau_fast", "psidot_1e-300",
        "eta_1.0001", "amplitude_1e-300", "delta_L_1e-12"])
def test_hard_cases_are_finite_or_flagged(scene):
    # every derivative finite, and where an integral misses rtol it says so with a note:
    # never a NaN reported as converged
    s = sensitivities(scene, backend="c")
    finite = all(math.isfinite(x) for row in s.sensitivities.values() for x in row.values())
    assert finite or not s.converged
    if not s.converged:
        assert any("did not meet rtol" in n or "not finite" in n for n in s.notes)
