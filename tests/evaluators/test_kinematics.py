"""Generated ψ-derivatives against central finite differences of the generated functions.

Error model of D(h) = (f(x+h) − f(x−h)) / (x+h − (x−h)) as an estimate of f'(x):

- truncation  T = h²/6 · max|f‴| on the stencil (Taylor remainder),
- rounding    R = 2 e_f / (2h), e_f = C_ULP·eps·(|f| + Σ|x_i ∂f/∂x_i|) the evaluation error
  bound established in test_generated_accuracy,
- the generated derivative's own error e_g (same form).

h = (3 e_f / max|f‴|)^(1/3) minimises T + R; it is also capped at δ/8, δ the distance to
±ψ_lock, so the stencil stays where f‴ (∝ δ^(−5/2) near locking) is within ~1.5× of its value
at x, and halved until 9 samples of |f‴| on the stencil give the same maximum as 5 (no
feature narrower than the sampling, e.g. the minimum of r̄ near ψ = 0 at η → 1).  |f‴| comes
from the 50-digit reference, so neither the step nor the tolerance is tuned to the result:
the test asserts |g − D| ≤ T + R + e_g.
"""
from __future__ import annotations

from functools import lru_cache

import mpmath
import numpy as np
import pytest

from scalebeam_sym.evaluators import reference as ref
from scalebeam_sym.evaluators.backends import manifest
from scalebeam_sym.numerics.roots import psi_lock

pytestmark = pytest.mark.slow

EPS = np.finfo(np.float64).eps
C_ULP = 8.0  # see test_generated_accuracy

MANIFEST = {e["name"]: e for e in manifest()}
#: (function, its generated ψ-derivative)
PAIRS = [("theta", "dtheta_dpsi"), ("dtheta_dpsi", "d2theta_dpsi2"), ("rbar", "drbar_dpsi"),
         ("drbar_dpsi", "d2rbar_dpsi2"), ("lock_residual", "dlock_residual_dpsi"),
         ("U_bending", "Mbar_bending"), ("U_scales", "Mbar_scales")]
ETAS = (1.0 + 1e-8, 1.5, 5.0, 50.0)
OTHER = dict(theta0=0.05, K_s=0.1781497)


def _psis(eta: float) -> list[float]:
    pl = psi_lock(eta)
    # ψ → 0, both signs, mid-range, and within 1e-6 of ±ψ_lock
    return [0.0, 1e-8, -1e-6, 0.4 * pl, -0.7 * pl, pl - 1e-6, -(pl - 1e-6), 0.999 * pl]


def _args(name: str, psi: float, eta: float) -> tuple[float, ...]:
    vals = dict(OTHER, psi=psi, eta=eta)
    return tuple(float(vals[a]) for a in MANIFEST[name]["args"])


@lru_cache(maxsize=None)
def _bound(name: str, args: tuple[float, ...]) -> float:
    return C_ULP * EPS * float(abs(ref.reference(name, *args)) + ref.sensitivity(name, *args))


@lru_cache(maxsize=None)
def _d(name: str, args: tuple[float, ...], order: int) -> float:
    return abs(float(ref.reference_derivative(name, *args, order=order)))


def _max_d3(f: str, psi: float, eta: float, h: float, n: int) -> float:
    return max(_d(f, _args(f, psi + t * h, eta), 3) for t in np.linspace(-1, 1, n))


def fd_check(backend, f: str, g: str, psi: float, eta: float, perturb: float = 0.0):
    """(generated derivative, FD estimate, tolerance) at ψ; ``perturb`` injects a relative
    error into the generated derivative (negative control)."""
    dist = psi_lock(eta) - abs(psi)
    a0 = _args(f, psi, eta)
    # for choosing h only: at ψ = 0 an odd f and its sensitivity vanish, but not nearby
    e_f = max(_bound(f, a0), C_ULP * EPS * _d(f, a0, 1) * psi_lock(eta))
    h = min(dist / 8, 1e-2)
    for _ in range(80):
        m5 = _max_d3(f, psi, eta, h, 5)
        h_opt = (3 * e_f / m5) ** (1 / 3) if m5 > 0 else h
        if h > 1.01 * h_opt:
            h = h_opt
            continue
        m9 = _max_d3(f, psi, eta, h, 9)
        if m9 <= 1.1 * m5:
            break
        h /= 2
    else:
        raise AssertionError(f"no step resolves the third derivative of {f} at psi={psi}")
    xp, xm = psi + h, psi - h
    fn = getattr(backend, f)
    fp, fm = float(fn(*_args(f, xp, eta))), float(fn(*_args(f, xm, eta)))
    step = xp - xm
    fd = (fp - fm) / step
    trunc = 1.5 * m9 * (step / 2) ** 2 / 6
    # x ± h are rounded: an off-centre stencil adds |(xp − ψ) − (ψ − xm)|/2 · |f''|
    skew = abs((xp - psi) - (psi - xm)) / 2 * _d(f, a0, 2)
    rounding = (_bound(f, _args(f, xp, eta)) + _bound(f, _args(f, xm, eta))) / step
    ga = _args(g, psi, eta)
    got = float(getattr(backend, g)(*ga)) * (1 + perturb)
    tol = trunc + skew + rounding + _bound(g, ga)
    return got, fd, tol


@pytest.mark.parametrize("f,g", PAIRS)
@pytest.mark.parametrize("eta", ETAS)
def test_derivative_matches_finite_difference(backend, f, g, eta):
    assert MANIFEST[f]["args"] == MANIFEST[g]["args"]
    bad = []
    for psi in _psis(eta):
        got, fd, tol = fd_check(backend, f, g, psi, eta)
        if not abs(got - fd) <= tol:
            bad.append(f"psi={psi!r}: {g}={got!r}, FD={fd!r}, |diff|={abs(got - fd):.3g} > "
                       f"tol={tol:.3g}")
        # the test has teeth: 1e-4 relative error would exceed the tolerance everywhere
        # (1e-8 and less away from locking; near it the conditioning of f costs digits)
        scale = max(abs(got), _d(g, _args(g, psi, eta), 1) * psi_lock(eta))
        assert tol <= 1e-4 * scale, (psi, got, tol)
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("eta", (1.5, 50.0))
@pytest.mark.parametrize("where,perturb", [("near_lock", 1e-4), ("mid", 1e-8)])
def test_finite_difference_detects_a_wrong_derivative(eta, where, perturb):
    from scalebeam_sym.evaluators.backends import get_backend

    be = get_backend("numpy")
    psi = psi_lock(eta) - 1e-6 if where == "near_lock" else 0.4 * psi_lock(eta)
    for f, g in (("rbar", "drbar_dpsi"), ("theta", "dtheta_dpsi")):
        got, fd, tol = fd_check(be, f, g, psi, eta)
        assert abs(got - fd) <= tol
        got, fd, tol = fd_check(be, f, g, psi, eta, perturb=perturb)
        assert abs(got - fd) > tol


def test_lock_residual_vanishes_at_psi_lock(backend):
    # g(ψ_lock) = 0 to its evaluation error; θ just below is close to π/2 − ψ_lock/2
    for eta in ETAS:
        pl = psi_lock(eta)
        assert abs(float(backend.lock_residual(pl, eta))) <= _bound("lock_residual", (pl, eta))
        below = pl * (1 - 1e-12)
        assert float(backend.theta(below, eta)) == pytest.approx(np.pi / 2 - pl / 2, abs=1e-5)


def test_fused_kinematics_equals_separate_functions(backend):
    psi = np.array([0.0, 1e-9, -0.1, 0.2])
    fused = backend.kinematics(psi, 5.0)
    for name, value in zip(("theta", "dtheta_dpsi", "rbar", "drbar_dpsi"), fused):
        sep = getattr(backend, name)(psi, 5.0)
        np.testing.assert_allclose(value, sep, rtol=4 * C_ULP * EPS, atol=0)


def test_symmetry_in_psi(backend):
    # θ and r̄' are odd in ψ, r̄ and θ' even: the unit cell mirrors
    x = np.array([1e-7, 0.05, 0.15, 0.2])
    for name, parity in (("theta", -1), ("rbar", 1), ("drbar_dpsi", -1), ("dtheta_dpsi", 1)):
        fx = getattr(backend, name)(x, 5.0)
        fmx = getattr(backend, name)(-x, 5.0)
        np.testing.assert_allclose(fmx, parity * fx, rtol=1e-13)
    assert mpmath.almosteq(ref.reference("theta", -0.1, 5.0), -ref.reference("theta", 0.1, 5.0))
