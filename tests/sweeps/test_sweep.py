"""Sweeps: grid parsing, agreement with single runs, vectorization and separability."""
import numpy as np
import pytest

from scalebeam_sym.evaluators.backends import get_backend
from scalebeam_sym.cli.grammar import parse_grid, parse_vary
from scalebeam_sym.errors import InputError
from scalebeam_sym.sweeps.grid import prepare, varyable_keys
from scalebeam_sym.sweeps.driver import sweep
from scalebeam_sym.scene.scene import SceneError, load_scene
from scalebeam_sym.analysis.run import run


def test_parse_vary():
    """The text is the grammar's to read, the keys prepare()'s to check."""
    s = load_scene(None)
    vary, log = parse_grid(["delta_L=1e-4:1e-2:5:log", "scales.eta=3:7:3"])
    np.testing.assert_allclose(vary["delta_L"], [1e-4, 10**-3.5, 1e-3, 10**-2.5, 1e-2],
                               rtol=1e-14)
    np.testing.assert_array_equal(vary["scales.eta"], [3, 5, 7])
    _, (a, b) = prepare(s, vary, log)
    assert a.key == "fluid.delta_L" and a.log and b.key == "scales.eta" and not b.log
    name, c, c_log = parse_vary("alpha_L=0.01,0.02")
    assert name == "alpha_L" and not c_log
    np.testing.assert_array_equal(c, [0.01, 0.02])
    for bad in ("delta_L", "delta_L=1:2", "delta_L=1:2:x", "delta_L=0:1:3:log",
                "delta_L=1e-4:1e-3:0"):
        with pytest.raises(InputError):
            parse_vary(bad)
    for bad in ("dleta_L", "mu_inf", "rho_B"):
        with pytest.raises(SceneError):
            prepare(s, {bad: [1.0, 2.0]})
    with pytest.raises(SceneError, match="did you mean 'delta_L'"):
        prepare(s, {"dleta_L": [1.0, 2.0]})
    assert "mu_inf" not in varyable_keys(s) and "delta_L" in varyable_keys(s)


def test_sweep_matches_single_runs():
    res = sweep(None, {"eta": np.linspace(3, 7, 3), "delta_L": np.geomspace(1e-4, 1e-3, 2)})
    assert res.shape == (3, 2) and res.results["RED"].shape == (3, 2)
    for i, eta in enumerate(res.axes["eta"]):
        for j, dl in enumerate(res.axes["delta_L"]):
            r = run({"scales": {"eta": float(eta)}, "fluid": {"delta_L": float(dl)}})
            assert res.results["RED"][i, j] == pytest.approx(r.RED, rel=1e-13)
            assert res.results["U_el"][i, j] == pytest.approx(r.U_el, rel=1e-14)


def test_sine_and_carreau_sweeps_match_single_runs():
    res = sweep({"load": {"kind": "sine", "omega_ratio": 1.0},
                 "fluid": {"model": "carreau", "m": 1.25}},
                {"omega_ratio": [0.5, 2.0], "theta0_deg": [0.0, 30.0]})
    for i, om in enumerate(res.axes["omega_ratio"]):
        for j, th in enumerate(res.axes["theta0_deg"]):
            r = run({"load": {"kind": "sine", "omega_ratio": float(om)},
                     "fluid": {"model": "carreau", "m": 1.25},
                     "scales": {"theta0_deg": float(th)}, "output": {"points": 5}})
            assert res.results["RED_quarter"][i, j] == pytest.approx(r.RED_quarter, rel=1e-12)
            assert res.results["RED_cycle"][i, j] == pytest.approx(r.RED_cycle, rel=1e-12)


def test_newtonian_map_integrates_one_geometry_in_few_calls(monkeypatch):
    """A 200 × 200 (α_L, δ_L) map costs one geometry integral: separability is used."""
    be = get_backend("numpy")
    calls = []
    orig = be.Mbar_fluid_newtonian

    def spy(psi, *args):
        calls.append(np.shape(psi))
        return orig(psi, *args)

    monkeypatch.setattr(be, "Mbar_fluid_newtonian", spy)
    res = sweep(None, {"alpha_L": np.geomspace(1e-3, 1e-1, 200),
                       "delta_L": np.geomspace(2e-5, 2e-2, 200)}, backend="numpy")
    assert res.results["RED"].shape == (200, 200)
    # one geometry integral per chunk (each chunk is evaluated on its own)
    assert res.stats["distinct_points"] == res.stats["chunks"]
    assert len(calls) == res.stats["integrand_calls"] <= 5 * res.stats["chunks"]
    assert all(np.prod(s) <= 15 * 64 for s in calls)
    assert res.results["converged"].all()
    # RED depends on (α_L, δ_L) only through α_L/δ_L (τ_f ∝ α_L/δ_L)
    ratio = res.axes["alpha_L"][:, None] / res.axes["delta_L"][None, :]
    r = ratio.ravel()
    order = np.argsort(r)
    assert np.all(np.diff(res.results["RED"].ravel()[order]) >= -1e-15)


def test_vectorized_carreau_sweep_calls_integrand_per_round_not_per_point(monkeypatch):
    be = get_backend("numpy")
    calls = []
    orig = be.Mbar_fluid_carreau

    def spy(*args):
        calls.append(np.shape(args[0]))
        return orig(*args)

    monkeypatch.setattr(be, "Mbar_fluid_carreau", spy)
    res = sweep({"fluid": {"model": "carreau", "m": 1.0}},
                {"delta_L": np.geomspace(2e-5, 2e-2, 30), "m": np.linspace(0.75, 1.25, 3)},
                backend="numpy")
    assert res.stats["distinct_points"] == 90
    assert len(calls) == res.stats["integrand_calls"] < 30  # rounds, not points
    assert res.results["converged"].all()


def test_geometry_factors_are_evaluated_once_per_geometry_row(monkeypatch):
    """On a (θ0, ψ̇) Carreau grid the stored energies and the kinematics' derivatives in
    the branch distance depend on θ0 alone: they are evaluated once per θ0, and the grid
    equals, bit for bit, the same sweep with every factor evaluated at every point."""
    import scalebeam_sym.numerics.energy as energy
    from scalebeam_sym.evaluators.registry import effects

    vary = {"theta0_deg": np.linspace(5, 45, 12), "psidot": np.geomspace(0.1, 10, 9)}
    scene = {"fluid": {"model": "carreau", "m": 1.25}}
    be = get_backend("c")
    names = ["drbar_dpsi", "d2rbar_dpsi2",
             *{i.energy for i in effects().values() if i.stored}]
    sizes: dict[str, list] = {n: [] for n in names}
    for n in names:
        def spy(*args, _orig=getattr(be, n), _n=n):
            sizes[_n].append(max(np.size(a) for a in args))
            return _orig(*args)
        monkeypatch.setattr(be, n, spy)
    fast = sweep(scene, vary, backend="c")
    used = {n: s for n, s in sizes.items() if s}
    assert {"drbar_dpsi", "d2rbar_dpsi2"} <= set(used) and len(used) >= 3
    # 12 θ0 values, of which one may be never engaged (a row of no branch distance)
    assert all(max(s) <= 12 for s in used.values()), used
    monkeypatch.setattr(energy, "on_varying_axes", lambda fn, shape, *a: fn(*(
        np.broadcast_to(np.asarray(x, float), shape) for x in a)))
    slow = sweep(scene, vary, backend="c")
    assert max(max(s) for n, s in sizes.items() if n in used) == 12 * 9
    for k, v in fast.results.items():
        assert np.array_equal(v, slow.results[k], equal_nan=True), k


def test_invalid_grids():
    with pytest.raises(SceneError, match="out of range"):
        sweep(None, {"delta_L": np.linspace(-1, 1, 3)})
    with pytest.raises(SceneError, match="psi_lock"):
        sweep({"load": {"kind": "ramp", "psi_end": 0.15}}, {"eta": np.linspace(3, 8, 6)})
    with pytest.raises(SceneError, match="both vary"):
        sweep(None, {"eta": np.linspace(3, 4, 2), "l": np.linspace(0.02, 0.03, 2)})
    with pytest.raises(SceneError, match="at least one"):
        sweep(None, {})


def test_never_engaged_points_in_a_sweep_are_exact_zeros():
    res = sweep(None, {"theta0_deg": np.linspace(0, 80, 5)})
    red = res.results["RED"]
    never = np.isnan(res.results["psi_engage"])  # 60° and 80° are beyond θ(ψ_end) = 58.53°
    np.testing.assert_array_equal(never, [False, False, False, True, True])
    assert np.all(red[never] == 0.0) and np.all(red[~never] > 0)
    assert np.all(res.results["W_D"][never] == 0.0)
    d = res.to_dict()
    assert d["results"]["psi_engage"][-1] is None


def test_varying_l_derives_eta():
    res = sweep(None, {"l": np.linspace(15e-3, 35e-3, 3)})
    ref = sweep(None, {"eta": np.linspace(3, 7, 3)})
    np.testing.assert_allclose(res.results["RED"], ref.results["RED"], rtol=1e-13)


def test_backends_agree_on_a_sweep(backend):
    vary = {"delta_L": np.geomspace(1e-5, 1e-2, 4)}
    a = sweep({"fluid": {"model": "carreau", "m": 0.75}}, vary, backend=backend.name)
    b = sweep({"fluid": {"model": "carreau", "m": 0.75}}, vary)
    np.testing.assert_allclose(a.results["RED"], b.results["RED"], rtol=1e-11)


def test_sweep_never_evaluates_uncalled_effects(monkeypatch):
    be = get_backend("numpy")

    def boom(*_a):
        raise AssertionError("Carreau evaluated in a Newtonian sweep")

    for name in ("Mbar_fluid_carreau", "viscosity_ratio_carreau", "Mbar_total_carreau"):
        monkeypatch.setattr(be, name, boom)
    sweep(None, {"delta_L": np.geomspace(1e-4, 1e-2, 3)}, backend="numpy")
    sweep({"load": {"kind": "sine", "omega_ratio": 1.0}}, {"eta": np.linspace(3, 5, 2)},
          backend="numpy")
