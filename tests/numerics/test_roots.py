"""ψ_lock(η) and ψ_e(η, θ0) against mpmath.findroot at 50 digits.

Tolerances: a root x* of f computed in floating point is off by about |Δf|/|f'(x*)|, Δf
the evaluation error of f near x* (C_ULP·eps·(|terms|) as in test_generated_accuracy), plus
the rounding of x* itself (eps·|x*|).  Both are computed here from the reference.
"""
from __future__ import annotations

import mpmath
import numpy as np
import pytest

from scalebeam_sym.evaluators import reference as ref
from scalebeam_sym.numerics.roots import ModelDomainError, psi_engage, psi_lock

#: pinned to the paper's model (its printed formulas and values): after a model change,
#: `pytest -m "not paper"` runs the consistency tests alone
pytestmark = pytest.mark.paper

EPS = np.finfo(np.float64).eps
C_ULP = 8.0

ETAS = (1.0 + 1e-8, 1.0 + 1e-4, 1.5, 5.0, 50.0, 1e3, 1e6)


def _exact_lock(eta: float) -> mpmath.mpf:
    with mpmath.workdps(50):
        e = mpmath.mpf(eta)
        # the first positive root lies below ψ* ≈ 1.72 where ψcos(ψ/2) peaks; start at 1/η
        return mpmath.findroot(lambda x: e * x * mpmath.cos(x / 2) - 1,
                               (mpmath.mpf(0), mpmath.mpf("1.7206680622262145")),
                               solver="illinois")


def _exact_engage(eta: float, theta0: float) -> mpmath.mpf:
    with mpmath.workdps(50):
        e, t0 = mpmath.mpf(eta), mpmath.mpf(theta0)
        f = lambda x: mpmath.asin(e * x * mpmath.cos(x / 2)) - x / 2 - t0  # noqa: E731
        pl = _exact_lock(eta) * (1 - mpmath.mpf(10) ** -40)  # asin stays real
        lo, hi = (mpmath.mpf(0), pl) if theta0 > 0 else (-pl, mpmath.mpf(0))
        return mpmath.findroot(f, (lo, hi), solver="illinois")


def _lock_tol(eta: float, root: mpmath.mpf) -> float:
    # g = ηψcos(ψ/2) − 1 is evaluated with error ≤ C·eps·(|ηψcos| + 1) = 2C·eps at the root
    g1 = abs(ref.reference("dlock_residual_dpsi", float(root), eta))
    return float(2 * C_ULP * EPS / g1 + 2 * EPS * root)


@pytest.mark.parametrize("eta", ETAS)
def test_psi_lock_matches_findroot(eta):
    exact = _exact_lock(eta)
    got = psi_lock(eta)
    assert isinstance(got, float)
    assert abs(mpmath.mpf(got) - exact) <= _lock_tol(eta, exact)
    # the asymptote of the paper: ψ_lock ≈ 1/η for large η
    if eta >= 50:
        assert got == pytest.approx(1 / eta, rel=1 / eta**2)


def test_psi_lock_vectorized():
    etas = np.array(ETAS).reshape(7, 1)
    got = psi_lock(etas)
    assert got.shape == (7, 1)
    assert np.array_equal(got.ravel(), [psi_lock(e) for e in ETAS])


@pytest.mark.parametrize("bad", [1.0, 0.5, -3.0, np.nan, np.inf])
def test_psi_lock_needs_overlap(bad):
    with pytest.raises(ModelDomainError, match="eta"):
        psi_lock(bad)
    with pytest.raises(ModelDomainError):
        psi_lock(np.array([2.0, bad]))


CASES = [(1.0 + 1e-8, 0.3), (1.5, 0.05), (5.0, 0.05), (5.0, 0.3), (5.0, -0.1), (50.0, 0.7),
         (1e3, 1.2), (5.0, 1e-12)]


@pytest.mark.parametrize("eta,theta0", CASES)
def test_psi_engage_matches_findroot(eta, theta0):
    exact = _exact_engage(eta, theta0)
    got = psi_engage(eta, theta0)
    # θ(ψ) − θ0 evaluated with error ≤ C·eps·(|θ0| + |θ| + Σ|x ∂θ/∂x|) near the root
    x = float(exact)
    err_f = C_ULP * EPS * float(abs(theta0) + abs(ref.reference("theta", x, eta))
                                + ref.sensitivity("theta", x, eta))
    slope = abs(ref.reference("dtheta_dpsi", x, eta))
    tol = err_f / float(slope) + 2 * EPS * abs(x)
    assert abs(mpmath.mpf(got) - exact) <= tol, (got, exact, tol)
    assert np.sign(got) == np.sign(theta0)


def test_psi_engage_zero_angle_is_exactly_zero():
    assert psi_engage(5.0, 0.0) == 0.0
    got = psi_engage(np.array([1.5, 5.0, 50.0]), 0.0)
    assert np.all(got == 0.0)


def test_psi_engage_near_locking_angle():
    # θ0 just below θ(ψ_lock) = π/2 − ψ_lock/2 still engages, just before locking
    eta = 5.0
    pl = psi_lock(eta)
    theta0 = (np.pi / 2 - pl / 2) - 1e-4
    pe = psi_engage(eta, theta0)
    assert 0 < pe < pl
    assert abs(mpmath.mpf(pe) - _exact_engage(eta, theta0)) < 1e-12


@pytest.mark.parametrize("theta0", [1.5, np.pi / 2, 2.0, -1.5, -np.pi / 2])
def test_psi_engage_beyond_locking_is_a_domain_error(theta0):
    # |θ0| ≥ θ(ψ_lock) = π/2 − ψ_lock/2 ≈ 1.4703 (η = 5): the scales lock first
    with pytest.raises(ModelDomainError, match="theta0"):
        psi_engage(5.0, theta0)


def test_psi_engage_exactly_at_locking_angle_is_a_domain_error():
    eta = 5.0
    with pytest.raises(ModelDomainError):
        psi_engage(eta, np.pi / 2 - psi_lock(eta) / 2)


def test_psi_engage_rejects_bad_inputs():
    with pytest.raises(ModelDomainError):
        psi_engage(5.0, np.nan)
    with pytest.raises(ModelDomainError):
        psi_engage(1.0, 0.1)


def test_psi_engage_vectorized_broadcasts():
    etas = np.array([1.5, 5.0, 50.0])[:, None]
    thetas = np.array([0.0, 0.05, 0.3, -0.2])[None, :]
    got = psi_engage(etas, thetas)
    assert got.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            assert got[i, j] == psi_engage(float(etas[i, 0]), float(thetas[0, j]))


def test_roots_with_each_backend(backend):
    for eta in (1.5, 5.0, 50.0):
        exact = _exact_lock(eta)
        assert abs(mpmath.mpf(psi_lock(eta, backend=backend.name)) - exact) <= _lock_tol(
            eta, exact)
        got = psi_engage(eta, 0.05, backend=backend.name)
        assert abs(mpmath.mpf(got) - _exact_engage(eta, 0.05)) <= 1e-14


def test_a_remembered_lock_is_the_solved_one_bit_for_bit():
    # one kinematic row is solved once per process: the value must be what a vectorized
    # solve (which never uses the memory) gives for that row, and a new row a new solve
    import numpy as np

    from scalebeam_sym.numerics.roots import psi_lock

    etas = np.array([3.0, 5.0, 7.5])
    many = psi_lock(etas)
    for e, want in zip(etas, many):
        assert psi_lock(float(e)) == want
        assert psi_lock(float(e)) == want  # from memory the second time
    assert psi_lock(5.001) != psi_lock(5.0)
