"""Gauss–Legendre exactness, adaptive Gauss–Kronrod accuracy, error estimates, vectorization."""
import numpy as np
import pytest

from scalebeam_sym.numerics.quadrature import (fixed_gauss, gauss_legendre, graded_mesh,
                                               integrate)


@pytest.mark.parametrize("n", [1, 2, 5, 10])
def test_gauss_legendre_exact_for_degree_2n_minus_1(n):
    x, w = gauss_legendre(n)
    for k in range(2 * n):
        exact = (1 - (-1) ** (k + 1)) / (k + 1)
        assert abs(np.sum(w * x**k) - exact) < 1e-14


def test_fixed_gauss_batch():
    k = np.array([0.5, 1.0, 3.0])
    got = fixed_gauss(lambda x, k: np.cos(k * x), 0.0, 2.0, n=30, args=(k,))
    np.testing.assert_allclose(got, np.sin(2 * k) / k, rtol=1e-14, atol=1e-14)


def test_adaptive_batch_meets_rtol_and_estimate_bounds_error():
    k = np.array([0.1, 1.0, 10.0, 40.0])
    res = integrate(lambda x, k: np.exp(k * x) * np.cos(3 * x), 0.0, 1.0, args=(k,),
                    rtol=1e-12)
    exact = (np.exp(k) * (k * np.cos(3) + 3 * np.sin(3)) - k) / (k**2 + 9)
    actual = np.abs(res.value - exact)
    assert res.all_converged
    assert np.all(actual <= 1e-12 * np.abs(exact) + 1e-300)
    # the reported estimate is an upper bound of the actual error (conservative by design)
    assert np.all(actual <= res.error + 16 * np.finfo(float).eps * np.abs(exact))


@pytest.mark.parametrize("c", [1e-1, 1e-4, 1e-8])
def test_graded_mesh_handles_a_pole_just_beyond_b(c):
    # ∫_0^1 dx/(1 + c − x) = log((1+c)/c): the 1/(1 − ψ/ψ_lock) growth of W_D's integrand
    # ((1 − x) + c keeps the integrand itself exact to rounding near x = 1)
    res = integrate(lambda x, c: 1.0 / ((1.0 - x) + c), 0.0, 1.0, args=(np.array(c),),
                    rtol=1e-10, singular_distance=c)
    exact = np.log1p(1 / c)
    assert abs(res.value - exact) <= 1e-10 * exact
    # the estimate bounds the error, and converged says whether it met rtol: at c = 1e-8
    # the rounding of the nodes alone may cost eps·|b|·f(b) = eps/c ≈ 2e-8 (1.2e-9
    # relative), which no mesh can lower, so that point is honestly not converged
    assert abs(res.value - exact) <= res.error
    assert bool(res.converged) == bool(res.error <= 1e-10 * abs(res.value))
    assert bool(res.converged) == (np.finfo(float).eps / c < 1e-10 * exact)


def test_graded_mesh_is_geometric_toward_b():
    m = graded_mesh(0.0, 1.0, 1e-3, 8)[0]
    dist = 1.0 + 1e-3 - m
    ratios = dist[1:] / dist[:-1]
    np.testing.assert_allclose(ratios, ratios[0], rtol=1e-12)
    assert m[0] == 0.0 and m[-1] == 1.0


def test_one_integrand_call_per_round_whatever_the_batch_size():
    calls = []

    def f(x, k):
        calls.append(x.shape)
        return np.sqrt(x + k)

    k = np.linspace(1e-3, 1.0, 500)
    res = integrate(f, 0.0, 1.0, args=(k,), rtol=1e-10)
    assert res.all_converged
    assert len(calls) == res.n_calls <= 20
    assert all(len(s) == 2 and s[1] == 15 for s in calls)
    exact = 2.0 / 3.0 * ((1 + k) ** 1.5 - k**1.5)
    np.testing.assert_allclose(res.value, exact, rtol=1e-10)


def test_says_when_it_did_not_converge():
    res = integrate(lambda x: 1.0 / np.sqrt(x), 0.0, 1.0, rtol=1e-12, max_rounds=2)
    assert not res.all_converged
    assert res.error > 1e-12


def test_empty_interval_is_exactly_zero():
    res = integrate(lambda x: np.exp(x), np.array([0.3, 0.0]), np.array([0.3, 1.0]))
    assert res.value[0] == 0.0 and res.error[0] == 0.0 and res.converged.all()
