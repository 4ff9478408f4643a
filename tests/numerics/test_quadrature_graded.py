"""The Carreau-graded starting mesh: coverage, grading, and rtol 1e-10 against mpmath.

References are 30-digit mpmath integrals of the unrewritten symbolic model
(scalebeam_sym.benchmark.reference), independent of the generated code and of the mesh.
"""
import math

import numpy as np
import pytest

from scalebeam_sym.benchmark import reference as R
from scalebeam_sym.numerics import energy as en
from scalebeam_sym.numerics.quadrature import graded_panels, integrate

pytestmark = pytest.mark.slow

RTOL = 1e-10
DPS = 30
PSI_LOCK5 = float(R.psi_lock(5.0))

# (η, θ0, ψ_end, ψ̇, τ_f, τ_c, μ∞/μ0, m): large τ_c ψ̇ (branch points 1e-5..1e-4 from ψ_e),
# strong shear thinning and thickening, θ0 > 0, ψ_end 1e-6 below ψ_lock, η < 2 (the other
# branch of the generated kinematics)
RAMPS = [
    (5.0, 0.0, 0.18, 1.0, 0.22, 1.25e4, 0.01, 0.05),
    (5.0, 0.0, 0.18, 1.0, 0.22, 1.25e4, 0.01, 3.0),
    (5.0, math.radians(40), 0.18, 1.0, 0.22, 1.25e4, 0.01, 0.05),
    (5.0, 0.0, PSI_LOCK5 * (1 - 1e-6), 1.0, 0.22, 1.25e4, 0.01, 0.05),
    (2.5, 0.0, 0.3, 2.0, 0.1, 5e4, 0.1, 0.05),
    (1.8, math.radians(10), 0.5, 0.3, 0.5, 1e3, 0.0, 3.0),
]
# (η, θ0, A, Ω, τ_f, τ_c, μ∞/μ0, m): the quarter where ψ̇ → 0 at the end
SINES = [
    (5.0, 0.0, 0.18, 2.1945, 0.22, 1.25e4, 0.01, 0.05),
    (5.0, math.radians(20), 0.19, 2.1945, 0.22, 1.25e4, 0.01, 3.0),
]


@pytest.fixture(scope="module")
def ramp_refs():
    return np.array([float(R.ramp_WD(e, t, p, pd, R.Fluid(tf, tc, mr, m), dps=DPS)[0])
                     for e, t, p, pd, tf, tc, mr, m in RAMPS])


@pytest.fixture(scope="module")
def sine_refs():
    return np.array([float(R.sine_WD(e, t, A, om, R.Fluid(tf, tc, mr, m), "quarter",
                                     dps=DPS)[0]) for e, t, A, om, tf, tc, mr, m in SINES])


def _columns(rows):
    return [np.array(c, float) for c in zip(*rows)]


def test_hard_carreau_ramps_meet_rtol_against_mpmath(backend, ramp_refs):
    eta, th, pe, pd, tf, tc, mr, m = _columns(RAMPS)
    e = en.ramp_energy(eta, th, pd, pe, 0.178, fluid="carreau", tau_f=tf, tau_c=tc,
                       mu_ratio=mr, m=m, rtol=RTOL, backend=backend.name)
    rel = np.abs(e.W_D - ramp_refs) / np.abs(ramp_refs)
    assert e.converged.all()
    assert np.all(rel <= RTOL), rel
    # the reported estimate covers the actual error (up to summation round-off)
    assert np.all(np.abs(e.W_D - ramp_refs) <= e.W_D_error + 1e-13 * np.abs(ramp_refs))
    assert np.all(e.W_D_error <= RTOL * np.abs(e.W_D))


def test_hard_carreau_sine_quarters_meet_rtol_against_mpmath(backend, sine_refs):
    eta, th, A, om, tf, tc, mr, m = _columns(SINES)
    e = en.sine_energy(eta, th, A, om, 0.178, fluid="carreau", tau_f=tf, tau_c=tc,
                       mu_ratio=mr, m=m, rtol=RTOL, backend=backend.name)
    rel = np.abs(e.W_quarter - sine_refs) / np.abs(sine_refs)
    assert e.converged.all()
    assert np.all(rel <= RTOL), rel
    assert np.all(np.abs(e.W_quarter - sine_refs)
                  <= e.W_quarter_error + 1e-13 * np.abs(sine_refs))


def _per_owner(lo, hi, owner, P):
    out = []
    for p in range(P):
        sel = owner == p
        order = np.argsort(lo[sel])
        out.append((lo[sel][order], hi[sel][order]))
    return out


def test_panels_tile_each_interval_exactly():
    rng = np.random.default_rng(3)
    P = 40
    a = rng.uniform(0, 0.1, P)
    b = a + rng.uniform(1e-3, 0.2, P)
    near = np.where(rng.random(P) < 0.3, np.inf, 10 ** rng.uniform(-7, 0, P))
    far = np.where(rng.random(P) < 0.2, np.inf, 10 ** rng.uniform(-8, 0, P))
    lo, hi, owner = graded_panels(a, b, near, far)
    for p, (l, h) in enumerate(_per_owner(lo, hi, owner, P)):
        assert l[0] == a[p] and h[-1] == b[p]
        np.testing.assert_array_equal(l[1:], h[:-1])  # contiguous, no gap or overlap
        assert np.all(h > l)


def test_panels_are_geometric_from_the_branch_points():
    # branch points 1e-6 from a = 0 on [0, 1]: the first panel is a few of their distances
    # long and the following ones grow by a bounded factor, up to a quarter of the interval
    lo, hi, owner = graded_panels(0.0, 1.0, 1e-6, np.inf, rtol=RTOL)
    (l, h), = _per_owner(lo, hi, owner, 1)
    length = h - l
    assert 1e-6 <= length[0] <= 1e-5
    left = h <= 0.25 + 1e-15
    growth = length[left][1:] / length[left][:-1]
    assert np.all(growth <= 16) and np.all(growth > 1)
    # toward a pole 1e-6 beyond b the panels shrink geometrically to its distance
    lo, hi, owner = graded_panels(0.0, 1.0, np.inf, 1e-6, rtol=RTOL)
    (l, h), = _per_owner(lo, hi, owner, 1)
    right = (h - l)[l >= 0.25]
    assert right[-1] <= 1e-5
    assert np.all(right[1:] < right[:-1])


def test_fewer_digits_need_fewer_panels():
    n = [graded_panels(0.0, 0.18, 2e-5, 0.02, rtol=r)[0].size for r in (1e-6, 1e-10, 1e-13)]
    assert n[0] < n[1] < n[2]


def test_bench_sweep_converges_on_the_starting_mesh():
    # the published ramp sweep (δ_L 2e-5..2e-3, m ∈ {0.75, 1, 1.25}): the graded start alone
    # meets rtol 1e-10 at every point, so one integrand call does the whole sweep
    dl = np.linspace((2e-5) ** (1 / 3), (2e-3) ** (1 / 3), 30) ** 3
    m = np.resize([0.75, 1.0, 1.25], dl.size)
    e = en.ramp_energy(5.0, 0.0, 1.0, 0.18, 0.178, fluid="carreau",
                       tau_f=0.2205882 * 2e-4 / dl, tau_c=1250 * 2e-4 / dl, mu_ratio=0.01,
                       m=m, rtol=RTOL)
    assert e.converged.all()
    assert e.stats["integrand_calls"] == 1


def test_branch_distance_matches_linearisation_and_entire_cases():
    from scalebeam_sym.evaluators.registry import effects

    be = en.get_backend("numpy")
    info = effects()["fluid_carreau"]
    v = {"eta": 5.0, "psidot": 1.0, "tau_c": 1e4, "m": 0.5}
    d = en.branch_distance(info, 0.0, v)
    assert d == pytest.approx(1 / (1e4 * float(be.d2rbar_dpsi2(0.0, 5.0))), rel=1e-12)
    # (m − 1)/2 ∈ {0, 1}: the Carreau factor is a polynomial in r̄', no branch point
    assert np.all(np.isinf(en.branch_distance(info, 0.0, {**v, "m": np.array([1.0, 3.0])})))
    assert np.isinf(en.branch_distance(info, 0.0, {**v, "psidot": 0.0}))
    # a term without a branching rate law has no branch point to grade toward
    assert np.isinf(en.branch_distance(effects()["fluid_newtonian"], 0.0, v))


def test_quadpack_error_model_covers_the_error_and_is_tighter():
    # a pole at −c: the unrefined 4-panel start leaves errors well above round-off
    f = lambda x, c: 1.0 / (x + c)  # noqa: E731
    c = np.array([0.3, 0.1, 0.03])
    exact = np.log1p(1 / c)
    g = integrate(f, 0.0, 1.0, args=(c,), max_rounds=0)
    q = integrate(f, 0.0, 1.0, args=(c,), max_rounds=0, error="quadpack")
    np.testing.assert_array_equal(g.value, q.value)
    assert np.all(g.error > 1e-12)
    assert np.all(np.abs(q.value - exact) <= q.error)
    # in the asymptotic regime (the resolved c = 0.3) the 3/2 power makes it tighter; on
    # unresolved panels it may exceed |K15 − G7| (it is then capped by resasc)
    assert q.error[0] < 0.1 * g.error[0]


def test_integrate_rejects_bad_panels_and_error_model():
    with pytest.raises(ValueError, match="panels"):
        integrate(np.exp, 0.0, 1.0, panels=(np.zeros(2), np.ones(2), np.array([0, 1])))
    with pytest.raises(ValueError, match="error"):
        integrate(np.exp, 0.0, 1.0, error="guess")
    # two points, panels for the first only: the second would silently integrate to 0
    with pytest.raises(ValueError, match="no part of .* for point 1"):
        integrate(lambda x, c: c * np.exp(x), 0.0, 1.0, args=(np.array([1.0, 2.0]),),
                  panels=(np.array([0.0]), np.array([1.0]), np.array([0])))
    # an empty interval needs no panel
    r = integrate(lambda x, c: c * np.exp(x), 0.0, np.array([1.0, 0.0]),
                  args=(np.array([1.0, 2.0]),),
                  panels=(np.array([0.0]), np.array([1.0]), np.array([0])))
    assert r.value[1] == 0.0 and r.value[0] == pytest.approx(np.e - 1, rel=1e-14)


def test_unique_rows_matches_numpy_unique():
    rng = np.random.default_rng(0)
    cols = [rng.integers(0, 3, 50).astype(float) for _ in range(3)]
    got, inv = en.unique_rows(*cols)
    want, winv = np.unique(np.stack(cols, 1), axis=0, return_inverse=True)
    np.testing.assert_array_equal(np.stack(got, 1), want)
    np.testing.assert_array_equal(inv, winv.reshape(-1))
