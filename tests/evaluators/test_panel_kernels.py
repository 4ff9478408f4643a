"""The generated C quadrature kernels against the NumPy quadrature they stand in for.

The C panel kernel (<integrand>.gk15) must return the Kronrod-15 values and |K15 − G7|
errors of quadrature._kronrod's NumPy path; the C graded mesh must be graded_panels'
mesh; the driver (<integrand>.graded, behind integrate_graded) must give what integrate()
gives on graded_panels' mesh, refinement included.  Tolerances: the two paths evaluate
the same generated integrand at nodes that may differ by an ulp (the C compiler may fuse
mid + half·x into one FMA, NumPy's exp/log are not libm's), so values agree to a few
ulps of the integral, never exactly; 1e-13 relative leaves a factor ~100 over that.
"""
import math

import numpy as np
import pytest

from scalebeam_sym.evaluators.backends import get_backend, graded_drivers, manifest, panel_rules
from scalebeam_sym.numerics import quadrature as Q

from conftest import have_compiler, need_c

# the Carreau film's C panel kernels, called with the paper's argument lists
pytestmark = [pytest.mark.paper,
              pytest.mark.skipif(not have_compiler(), reason="no C compiler: no C kernels")]

#: a Carreau sweep like the published one (one geometry, fluid varying per point)
P = 60
RNG = np.random.default_rng(11)
DL = 10 ** RNG.uniform(-5, -2.7, P)
PARS = (5.0, 1.0, 0.22 * 2e-4 / DL, 1250 * 2e-4 / DL, 0.01,
        np.resize([0.75, 1.0, 1.25, 0.05, 3.0], P))


@pytest.fixture(scope="module")
def c():
    return need_c()


def _numpy_kronrod(f, lo, hi, owner, pars):
    class Plain:  # the integrand without its C kernel: _kronrod's NumPy path
        def __call__(self, *a):
            return f(*a)
    return Q._kronrod(Plain(), lo, hi, list(pars), owner)


def test_manifest_lists_a_kernel_and_a_driver_for_every_fluid_integrand():
    # every dissipated effect's M̄ term is an integrand: the films' and the substrate's
    from scalebeam_sym.evaluators.backends import model_section

    # the built-in model's effects (laws derived from scenes in this process have their own
    # libraries and manifests)
    dissipated = [e for e in model_section()["effects"] if e["kind"] == "dissipated"]
    fluid = {e["moment"] for e in dissipated}
    assert {e["name"] for e in manifest() if e["name"].startswith("Mbar_fluid_")} <= fluid
    # one kernel per integrand, one per integrand's gradient with a K15 per output, and
    # one per term in a sine load's phase and one for its fused first harmonic (storage
    # and loss, two outputs): the first harmonic integrates every term
    kernels = {r["integrand"]: r["outputs"] for r in panel_rules()}
    phases = {e["phase"] for e in model_section()["effects"]}
    harmonics = {e["harmonic"] for e in model_section()["effects"]}
    assert None not in phases and None not in harmonics
    assert fluid and set(kernels) == (fluid | {e["moment_gradient"] for e in dissipated}
                                      | phases | harmonics)
    outputs = {e["name"]: e["outputs"] for e in manifest()}
    assert all(kernels[f] == outputs[f] for f in kernels)
    assert all(len(kernels[e["moment_gradient"]]) > 1 for e in dissipated)
    assert all(len(kernels[h]) == 2 for h in harmonics)
    assert {d["integrand"] for d in graded_drivers()} == fluid
    for d in graded_drivers():
        assert d["mesh_options"] == ["q", "r", "first", "split", "share"]
        assert d["options"] == [*d["mesh_options"], "floor"]


def test_gk15_kernel_matches_numpy_kronrod(c):
    lo, hi, owner = Q.graded_panels(0.0, 0.18, 1e-4 * np.arange(1, P + 1), 0.02)
    k_c, e_c = c.Mbar_fluid_carreau.gk15(lo, hi, owner, *PARS)
    k_n, e_n = _numpy_kronrod(c.Mbar_fluid_carreau, lo, hi, owner,
                              [np.asarray(p, float) if np.ndim(p) else float(p)
                               for p in PARS])
    scale = np.bincount(owner, np.abs(k_n))[owner]
    assert np.all(np.abs(k_c - k_n) <= 1e-13 * scale)
    assert np.all(np.abs(e_c - e_n) <= 1e-13 * scale)


def test_gradient_kernel_matches_the_numpy_path_of_integrate_many(c):
    from scalebeam_sym.numerics import quadrature_many as QM

    lo, hi, owner = Q.graded_panels(0.0, 0.18, 1e-4 * np.arange(1, P + 1), 0.02)
    f = c.grad_Mbar_fluid_carreau
    pars = [np.asarray(p, float) if np.ndim(p) else float(p) for p in PARS]
    n_out = len(c.grad_Mbar_fluid_carreau(0.1, *(np.ravel(p)[0] for p in pars)))
    k_c, e_c = f.gk15(lo, hi, owner, *PARS)
    assert k_c.shape == e_c.shape == (n_out, lo.size)

    def plain(*a):  # the same integrand without its kernel
        return f(*a)
    k_n, e_n = QM._kronrod_many(plain, n_out, lo, hi, pars, owner)
    # per output, the scale is the point's ∫|f_k| (a derivative may cancel to ~0)
    scale = np.stack([np.bincount(owner, np.abs(k))[owner] for k in k_n])
    assert np.all(np.abs(k_c - k_n) <= 1e-13 * scale)
    assert np.all(np.abs(e_c - e_n) <= 1e-13 * scale)
    # and integrate_many takes the kernel when the integrand carries one
    plain.gk15 = f.gk15
    k_k, _ = QM._kronrod_many(plain, n_out, lo, hi, pars, owner)
    assert np.array_equal(k_k, k_c)


def test_gk15_kernel_flags_non_finite_values_as_unbounded_error(c):
    # beyond ψ_lock the integrand is NaN: the panel's error must be inf, not NaN
    k, e = c.Mbar_fluid_newtonian.gk15(np.array([0.1, 0.5]), np.array([0.2, 0.6]),
                                       np.array([0, 0]), 5.0, 1.0, 0.2)
    assert np.isfinite(k[0]) and np.isfinite(e[0])
    assert not np.isfinite(k[1]) and e[1] == np.inf


def test_gk15_kernel_rejects_bad_arguments(c):
    lo, hi, owner = np.array([0.0]), np.array([0.1]), np.array([3])
    with pytest.raises(ValueError, match="owners reach 3"):
        c.Mbar_fluid_newtonian.gk15(lo, hi, owner, 5.0, 1.0, np.ones(2))
    with pytest.raises(ValueError, match="non-negative"):
        c.Mbar_fluid_newtonian.gk15(lo, hi, np.array([-1]), 5.0, 1.0, 0.2)
    with pytest.raises(ValueError, match="has 0 entries"):
        c.Mbar_fluid_newtonian.gk15(lo, hi, np.array([0]), 5.0, 1.0, np.zeros(0))
    with pytest.raises(TypeError, match="3 parameters"):
        c.Mbar_fluid_newtonian.gk15(lo, hi, np.array([0]), 5.0, 1.0)


def _mesh_inputs(n, seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, 0.1, n)
    b = a + rng.uniform(1e-3, 0.3, n)
    b[:3] = a[:3] - 0.01   # reversed and empty intervals: one ungraded panel
    b[3] = a[3]
    near = np.where(rng.random(n) < 0.3, np.inf, 10 ** rng.uniform(-9, 0, n))
    near[4] = np.nan
    far = np.where(rng.random(n) < 0.2, np.inf, 10 ** rng.uniform(-14, 0, n))
    far[5] = np.nan
    return a, b, near, far


@pytest.mark.parametrize("rtol", [1e-15, 1e-10, 1e-6, 1e-2])
def test_c_mesh_is_graded_panels_mesh(c, rtol):
    a, b, near, far = _mesh_inputs(300, int(-math.log10(rtol)))
    lo, hi, owner = Q.graded_panels(a, b, near, far, rtol)
    bp, panels = c.graded_mesh(a, b, near, far, Q.grading(rtol))
    np.testing.assert_array_equal(panels, np.bincount(owner, minlength=a.size))
    for p in range(a.size):
        mine = bp[p, :panels[p] + 1]
        ref = np.append(lo[owner == p], hi[owner == p][-1])
        # 4 ulps of the interval's scale: exp/log and a fused multiply-add may differ
        tol = 4 * np.finfo(float).eps * max(abs(a[p]), abs(b[p]))
        np.testing.assert_allclose(mine, ref, rtol=0, atol=tol)


def test_driver_matches_integrate_on_graded_panels(c):
    f = c.Mbar_fluid_carreau
    a, b = 0.0, 0.18
    near = 1.0 / (np.asarray(PARS[3]) * 0.5)  # ≈ the branch distance scale of the sweep
    for rtol in (1e-12, 1e-10, 1e-6):
        ref = Q.integrate(f, a, b, args=PARS, rtol=rtol,
                          panels=Q.graded_panels(a, b, near, 0.021, rtol))
        got = Q.integrate_graded(f, a, b, near, 0.021, args=PARS, rtol=rtol)
        assert np.all(np.abs(got.value - ref.value) <= 1e-13 * np.abs(ref.value))
        np.testing.assert_allclose(got.error, ref.error, rtol=1e-6, atol=1e-14 * np.max(
            np.abs(ref.value)))
        np.testing.assert_array_equal(got.converged, ref.converged)
        assert got.converged.all()


def test_driver_floor_is_the_end_values_formula_at_every_point(c):
    # 600 points: more than one block of the driver's end values (256), with per-point a,
    # b and parameters mixed with shared ones, so a wrong offset or stride shows
    n = 600
    rng = np.random.default_rng(3)
    a = rng.uniform(0.0, 0.05, n)
    b = rng.uniform(0.1, 0.18, n)
    pars = (5.0, rng.uniform(0.5, 2.0, n), 0.22, 10 ** rng.uniform(1, 4, n), 0.01,
            rng.choice([0.75, 1.0, 1.25], n))
    scale = 3.0
    *_, floor, _ = c.Mbar_fluid_carreau.graded(a, b, np.inf, 0.02,
                                               (*Q.grading(1e-10), scale), *pars)
    # the same array evaluator the driver calls: equal to the last bit
    fa, fb = (np.abs(c.Mbar_fluid_carreau(x, *pars)) for x in (a, b))
    np.testing.assert_array_equal(floor, scale * np.maximum(np.abs(a), np.abs(b)) * (fa + fb))
    # and the generated NumPy evaluator, independently, to a few ulps
    nb = get_backend("numpy").Mbar_fluid_carreau
    ref = scale * b * (np.abs(nb(a, *pars)) + np.abs(nb(b, *pars)))
    assert np.all(np.abs(floor - ref) <= 1e-13 * ref)


def test_driver_refines_points_its_mesh_misses_like_integrate(c):
    # a mesh graded for a far-away branch point (near = inf) on an integrand whose branch
    # points sit 1e-6 from a: the starting mesh misses rtol and integrate_graded must
    # refine those points exactly as integrate() refines them
    f = c.Mbar_fluid_carreau
    pars = (5.0, 1.0, 0.22, np.array([1.25e4, 1.25e6, 1.0]), 0.01, np.array([0.05, 3.0, 1.0]))
    ref = Q.integrate(f, 0.0, 0.18, args=pars, rtol=1e-10,
                      panels=Q.graded_panels(0.0, 0.18, np.full(3, np.inf), 0.021, 1e-10))
    got = Q.integrate_graded(f, 0.0, 0.18, np.inf, 0.021, args=pars, rtol=1e-10)
    assert got.n_calls > 1  # the refinement ran
    assert np.all(np.abs(got.value - ref.value) <= 1e-13 * np.abs(ref.value))
    np.testing.assert_array_equal(got.converged, ref.converged)
    np.testing.assert_array_equal(got.n_intervals, ref.n_intervals)


def test_driver_hands_meshes_too_long_for_c_to_the_numpy_path(c):
    # a lock 1e-200 beyond b needs more breakpoints than the C mesh holds (SB_MESH_MAX):
    # the driver marks the point and integrate_graded integrates it on graded_panels' mesh
    f = c.Mbar_fluid_newtonian
    far = np.array([0.02, 1e-200])
    _, panels = c.graded_mesh(0.0, 0.18, np.inf, far, Q.grading(1e-12))
    assert panels[0] > 0 and panels[1] == -1
    got = Q.integrate_graded(f, 0.0, 0.18, np.inf, far, args=(5.0, 1.0, 1.0), rtol=1e-12)
    ref = Q.integrate(f, 0.0, 0.18, args=(5.0, 1.0, np.ones(2)), rtol=1e-12,
                      panels=Q.graded_panels(0.0, 0.18, np.inf, far, 1e-12))
    assert np.all(np.abs(got.value - ref.value) <= 1e-13 * np.abs(ref.value))
    assert got.n_intervals[1] == ref.n_intervals[1] > 512


def test_numpy_backend_takes_the_same_path_without_a_driver(c):
    nb = get_backend("numpy")
    assert not hasattr(nb.Mbar_fluid_carreau, "graded")
    near = 1e-4 * np.arange(1, P + 1)
    got_c = Q.integrate_graded(c.Mbar_fluid_carreau, 0.0, 0.18, near, 0.021, args=PARS)
    got_n = Q.integrate_graded(nb.Mbar_fluid_carreau, 0.0, 0.18, near, 0.021, args=PARS)
    # generated NumPy and C evaluators agree to a few ulps (test_generated_accuracy)
    assert np.all(np.abs(got_c.value - got_n.value) <= 1e-13 * np.abs(got_n.value))


def test_empty_sweeps_give_empty_results(c):
    empty = np.zeros(0)
    r = Q.integrate_graded(c.Mbar_fluid_carreau, 0.0, 0.18, empty, 0.02,
                           args=(5.0, 1.0, empty, 1.0, 0.01, 1.2))
    assert r.value.shape == r.error.shape == r.converged.shape == (0,) and r.n_evals == 0
    value, error, abs_value, floor, panels = c.Mbar_fluid_carreau.graded(
        0.0, 0.18, empty, 0.02, Q.driver_options(1e-10), 5.0, 1.0, empty, 1.0, 0.01, 1.2)
    assert value.size == floor.size == panels.size == 0
    # an empty array among per-point arrays of another size is an error, not a bad read
    with pytest.raises(ValueError, match="expected 1 or 0"):
        c.Mbar_fluid_carreau.graded(0.0, 0.18, empty, 0.02, Q.driver_options(1e-10), 5.0,
                                    1.0, np.ones(3), 1.0, 0.01, 1.2)
    with pytest.raises(ValueError, match="options must be"):
        c.Mbar_fluid_carreau.graded(0.0, 0.18, empty, 0.02, Q.grading(1e-10), 5.0, 1.0,
                                    empty, 1.0, 0.01, 1.2)


@pytest.mark.parametrize("name", ["numpy", "c"])
def test_empty_energy_sweeps_on_both_backends(name):
    from scalebeam_sym.numerics import energy as en

    empty = np.zeros(0)
    kw = dict(fluid="carreau", tau_f=empty, tau_c=empty, mu_ratio=0.01, m=empty, backend=name)
    assert en.ramp_energy(5.0, 0.0, 1.0, 0.18, 0.178, **kw).RED.shape == (0,)
    assert en.sine_energy(5.0, 0.0, 0.18, 2.19, 0.178, **kw).RED_cycle.shape == (0,)


def test_two_dimensional_batches_refine_alike_on_both_paths(c):
    # a (2, 3) batch from broadcasting, starting on a mesh that misses rtol at most points:
    # the C driver's refinement and the NumPy path give the same shape, values and flags
    tc, m = np.array([[1.25e4], [1.25e6]]), np.array([[0.05, 3.0, 1.0]])
    args = (5.0, 1.0, 0.22, tc, 0.01, m)
    got = Q.integrate_graded(c.Mbar_fluid_carreau, 0.0, 0.18, np.inf, 0.021, args=args)
    ref = Q.integrate_graded(get_backend("numpy").Mbar_fluid_carreau, 0.0, 0.18, np.inf,
                             0.021, args=args)
    assert got.value.shape == ref.value.shape == (2, 3) and got.n_calls > 1
    assert got.converged.all() and ref.converged.all()
    assert np.all(np.abs(got.value - ref.value) <= 1e-13 * np.abs(ref.value))
