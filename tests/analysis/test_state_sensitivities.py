"""Sensitivities of a ramp whose film has state: central differences of runs composed
through the scene's input chain (analysis/state_gradient.py).

Independent checks: the Maxwell film with a Newtonian law is linear in μ0 (τ ∝ μ0 and
G = μ0/λ_M), so W_D ∝ μ0 and U_film ∝ μ0: the elasticity of W_D in mu0 is 1 exactly;
a short memory's derivatives are the viscous film's exact ones to O(De); the estimates
bound the differences' true error there.
"""
from __future__ import annotations

import pytest

import scalebeam_sym as sb


@pytest.fixture(scope="module")
def maxwell():
    return sb.sensitivities({"fluid": {"lambda_M": 0.1}}, backend="numpy")


@pytest.mark.slow
def test_the_film_s_linearity_in_mu0_gives_elasticity_one(maxwell):
    e = maxwell.elasticities["mu0"]["W_D"]
    err = maxwell.errors["mu0"]["W_D"] * 1.0 / maxwell.values["W_D"]  # mu0 = 1 Pa s
    assert abs(e - 1.0) <= max(err, 1e-12)
    assert abs(e - 1.0) < 1e-6
    assert any("differences" in n for n in maxwell.notes)


def test_the_state_s_own_parameter_has_a_derivative(maxwell):
    d = maxwell.sensitivities["lambda_M"]["W_D"]
    assert maxwell.inputs["lambda_M"]["unit"] == "s"
    # a memory lets the film store what it would dissipate: W_D falls as λ_M grows
    assert d < 0 and maxwell.errors["lambda_M"]["W_D"] < 1e-3 * abs(d)


@pytest.mark.slow
def test_a_short_memory_s_derivatives_are_the_viscous_film_s_exact_ones():
    # λ_M = 1e-6 s: the derivatives differ from the exact viscous ones (kernels, no
    # differences) by O(λ_M), with a slope set by the fastest change of the film's rate
    # near the lock (measured 5.5e-3 relative in ∂W_D/∂l at λ_M = 1e-4 s, so 5.5e-5
    # here), within 1e-4 of each plus the differences' own estimate
    s = sb.sensitivities({"fluid": {"lambda_M": 1e-6}}, backend="numpy")
    exact = sb.sensitivities("default", backend="numpy")
    for n in ("l", "d", "H", "mu0", "alpha_L", "delta_L", "psidot"):
        a, b = s.sensitivities[n]["W_D"], exact.sensitivities[n]["W_D"]
        assert abs(a - b) <= 1e-4 * abs(b) + s.errors[n]["W_D"], n


def test_alpha_L_scales_the_film_s_energies(maxwell):
    # the film's volume factor V ∝ α_L multiplies its moment and its stored energy, and
    # α_L enters nothing else: W_D ∝ α_L
    e = maxwell.elasticities["alpha_L"]["W_D"]
    assert abs(e - 1.0) < 1e-6
