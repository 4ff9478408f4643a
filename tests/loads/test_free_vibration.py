"""Free-vibration scenes: keys, the result, the asymmetry, the quasi-static comparison, CLI."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from scalebeam_sym.cli.app import main
from scalebeam_sym.scene.scene import load_scene
from scalebeam_sym.analysis.run import run
import scalebeam_sym as sb
from conftest import need_c

WET = {"effects": ["bending", "scales", "fluid"], "rtol": 1e-9,
       "load": {"kind": "free", "amplitude": 0.15, "periods": 3}}


@pytest.fixture(scope="module")
def wet():
    return run(WET)


def test_scene_keys_of_a_free_load():
    sc = load_scene(WET)
    for key in ("load.amplitude", "load.periods", "load.modes", "beam.rho_B", "beam.L_B"):
        assert key in sc.used, key
    sc2 = load_scene({"load": {"kind": "free", "cycles": 3, "omega_ratio": 1.0}})
    assert "load.cycles" in sc2.ignored and "load.omega_ratio" in sc2.ignored
    # the density is used with its default, so the units warning is repeated
    assert any("rho_B" in a for a in run({**WET, "effects": ["bending"],
                                           "load": {**WET["load"], "periods": 1}}
                                          ).assumptions)


@pytest.mark.parametrize("key, value", [("modes", 0), ("modes", 51), ("periods", 0),
                                        ("amplitude", -0.1)])
def test_bad_free_keys_are_one_line_errors(key, value, capsys):
    from scalebeam_sym.errors import UserError

    with pytest.raises(UserError, match=f"load.{key}"):
        load_scene({"load": {"kind": "free", key: value}})


def test_cli_amplitude_beyond_lock_exits_2(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text('[load]\nkind = "free"\namplitude = 0.21\n')
    assert main(["run", str(scene), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "load.amplitude" in err[0] and "psi_lock" in err[0]
    assert not (tmp_path / "out").exists()


def test_result_fields(wet):
    d = wet.to_dict()
    for k in ("t", "psi_mid", "omega_n", "peaks", "amplitude", "log_decrement", "zeta",
              "frequency", "energy_error", "asymmetry", "quasi_static"):
        assert k in d, k
    assert set(d["zeta"]) == {"positive", "negative"}
    pk = np.asarray(d["peaks"]["psi_mid"])
    assert pk[0] == 0.15 and (pk > 0).any() and (pk < 0).any()
    assert d["energy_error"] < 1e-8
    assert d["backend"] in ("c", "numpy")


def test_half_cycles_decay_differently_as_the_stiffness_says(wet):
    # ζ from peak ratios is ΔE/(2π n E), n = d ln U/d ln A of that side: 2 on the linear
    # negative side (scales disengaged), larger on the stiffened positive side
    asym = wet.scalars["asymmetry"]
    assert asym["zeta_ratio"] > 1.02
    for row in wet.scalars["quasi_static"]["cycles"]:
        n_pos = row["stiffness_exponent_positive"]
        assert row["stiffness_exponent_negative"] == pytest.approx(2.0, abs=1e-9)
        assert n_pos > 2.1
        assert row["zeta_positive"] == pytest.approx(row["zeta_energy"] * 2 / n_pos,
                                                     rel=5e-3)


def test_quasi_static_cycle_at_the_engaged_half_frequency_matches(wet):
    # the film dissipates only in the engaged half-cycle, which runs faster than the mean
    # frequency; the sine cycle at the mean frequency misses that, at the half's own
    # frequency it matches the energy-based ζ
    for row in wet.scalars["quasi_static"]["cycles"]:
        assert row["frequency_engaged"] > 1.3 * row["frequency"]
        assert abs(row["zeta_span"] / row["zeta_energy"] - 1) > 0.2
        assert row["zeta_span_engaged"] == pytest.approx(row["zeta_energy"], rel=0.02)


def test_cli_out_writes_history_envelope_backbone(tmp_path, capsys):
    scene = tmp_path / "ring.toml"
    scene.write_text('effects = ["bending", "scales", "fluid"]\nrtol = 1e-7\n'
                     '[load]\nkind = "free"\namplitude = 0.12\nperiods = 2\n')
    assert main(["run", str(scene), "--out", str(tmp_path / "o")]) == 0
    names = sorted(p.name for p in (tmp_path / "o").iterdir())
    assert names == ["ring.csv", "ring.json", "ring_backbone.csv", "ring_backbone.png",
                     "ring_envelope.csv", "ring_history.png"]
    head = (tmp_path / "o" / "ring_backbone.csv").read_text().splitlines()[0]
    assert head == "sign,amplitude,log_decrement,zeta,frequency,frequency_over_omega_n"
    d = json.loads((tmp_path / "o" / "ring.json").read_text())
    assert d["load"]["kind"] == "free"


@pytest.mark.slow
def test_sweep_over_amplitude_gives_zeta_and_frequency():
    from scalebeam_sym.sweeps.driver import sweep

    res = sweep({**WET, "rtol": 1e-7, "load": {**WET["load"], "periods": 2}},
                {"amplitude": [0.08, 0.14]})
    z, f = res.results["zeta_positive"], res.results["frequency_over_omega_n"]
    assert z.shape == (2,) and np.all(z > 0) and z[1] > z[0]
    assert np.all(f > 1) and f[1] > f[0]  # the scales stiffen more at larger amplitude


def test_free_run_does_not_import_sympy():
    code = ("import sys\nfrom scalebeam_sym.analysis.run import run\n"
            "run({'load': {'kind': 'free', 'periods': 1}, 'rtol': 1e-6})\n"
            "print('sympy' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[-1] == "False"


def test_kelvin_voigt_substrate_alone_decays_with_zeta_tau_B_omega_over_two():
    """A viscoelastic beam without scales is a linear damped oscillator in each mode:
    M̄ = ψ + τ_B ψ̇ gives ζ = τ_B Ω_n/2 and the damped frequency Ω_n √(1 − ζ²)."""
    import math

    from scalebeam_sym.analysis.run import run

    tau_B = 0.01
    r = run({"effects": ["bending", "kelvin_voigt"], "beam": {"tau_B": tau_B},
             "load": {"kind": "free", "amplitude": 0.1, "periods": 6}, "rtol": 1e-10})
    s = r.scalars
    om = s["omega_n"]
    zeta = tau_B * om / 2
    for sign in ("positive", "negative"):
        # the ODE is solved to rtol 1e-10; ζ comes from ratios of successive peaks, each
        # located to that tolerance: 1e-6 of ζ is far above that and far below any model
        # error (the undamped frequency in place of the damped one would be 6e-5 off)
        assert max(abs(z / zeta - 1) for z in s["zeta"][sign]) < 1e-6, s["zeta"][sign]
        f = om * math.sqrt(1 - zeta**2)
        assert max(abs(x / f - 1) for x in s["frequency"][sign]) < 1e-8
    assert s["energy_error"] < 1e-8


def test_a_free_vibration_says_whether_its_energy_balance_meets_its_bound(monkeypatch):
    from scalebeam_sym.loads import ringdown
    from scalebeam_sym.loads.free import ENERGY_ERROR_FACTOR

    ok = run({**WET, "load": {**WET["load"], "periods": 2}})
    s = ok.scalars
    assert s["converged"] is True and s["error_estimate"] >= s["energy_error"]
    assert s["energy_error"] <= ENERGY_ERROR_FACTOR * ok.meta["rtol"]
    # bending alone, the least damped case, over 10 periods at the default rtol = 1e-10:
    # the step tolerance is scaled with the run's length, and the balance holds
    bare = {"effects": ["bending"], "load": {"kind": "free", "periods": 10}}
    held = run(bare)
    assert held.scalars["energy_error"] <= ENERGY_ERROR_FACTOR * held.meta["rtol"]
    assert held.scalars["converged"] is True
    # with the step tolerance at rtol itself the balance drifts to about 1.1e-9, past
    # 10 rtol, and the result says so instead of claiming convergence
    monkeypatch.setattr(ringdown, "DRIFT_PERIODS", 1e9)
    drift = run(bare)
    t = drift.scalars
    assert t["energy_error"] > ENERGY_ERROR_FACTOR * drift.meta["rtol"]
    assert t["converged"] is False
    assert any("energy balance misses its bound" in n for n in drift.notes)


# ----------------------------------------------------------------------------- bounds
@pytest.mark.slow
@pytest.mark.parametrize("modes,periods", [(1, 3), (2, 2), (3, 1)])
def test_the_cost_estimate_bounds_the_evaluations_a_ring_down_takes(modes, periods):
    from scalebeam_sym.loads.ringdown import ring_down_cost

    r = run({"effects": ["bending", "scales", "fluid"],
             "load": {"kind": "free", "modes": modes, "periods": periods}}, backend="numpy")
    taken = r.scalars["rhs_evaluations"]
    est = ring_down_cost(periods, modes, 1e-10)
    # the estimate only places a run on one side of a budget of minutes, before the run
    # (the count during the run is the exact bound): within a factor 5 of the work, on
    # the safe side for these few-mode runs
    assert taken <= est <= 5 * taken, (taken, est)


def test_a_ring_down_past_its_budget_stops_with_one_line(monkeypatch):
    from scalebeam_sym.errors import CannotRun
    from scalebeam_sym.loads import ringdown

    monkeypatch.setattr(ringdown, "MAX_RHS_EVALUATIONS", 2000)
    # the estimate before the run would refuse it already: this is the count during it
    monkeypatch.setattr(ringdown, "RHS_PER_PERIOD", 1.0)
    with pytest.raises(CannotRun, match=r"passed 2e\+03 evaluations .* at t = .* T_n of 3 "
                                         r"periods, with 1 mode"):
        run({"load": {"kind": "free", "periods": 3}}, backend="numpy")


@pytest.mark.parametrize("backend,load", [
    ("numpy", {"modes": 50, "periods": 1}), ("numpy", {"periods": 100_000}),
    ("numpy", {"modes": 12, "periods": 50}),
    # the compiled path's budget is 5e8 evaluations per mode: 1e7 with 50 modes
    ("c", {"modes": 50, "periods": 1}), ("c", {"modes": 12, "periods": 50})])
def test_a_ring_down_beyond_the_budget_is_refused_before_work(backend, load, monkeypatch):
    from scalebeam_sym.errors import InputError
    from scalebeam_sym.loads import ringdown
    from scalebeam_sym.sweeps.driver import sweep

    if backend == "c":
        need_c()
    budget = ringdown.MAX_RHS_EVALUATIONS if backend == "numpy" else \
        ringdown.compiled_budget(load.get("modes", 1))
    # the budget is read from the path: the compiled one allows more than the Python one
    assert (budget > ringdown.MAX_RHS_EVALUATIONS) == (backend == "c" and
                                                       load.get("modes", 1) < 50)

    def no_work(*a, **k):
        raise AssertionError("the ring-down started")

    monkeypatch.setattr(ringdown, "_integrate", no_work)
    scene = {"load": {"kind": "free", **load}}
    at_most = f"at most {budget:.0e}".replace("+", "\\+")
    with pytest.raises(InputError, match=r"load: a ring-down of .* needs about .* "
                                         r"evaluations .* " + at_most):
        run(scene, backend=backend)
    with pytest.raises(InputError, match=at_most):
        sweep(scene, {"amplitude": [0.1, 0.15]}, workers=1, backend=backend)


def test_a_long_ring_down_within_the_compiled_budget_is_not_refused():
    from scalebeam_sym.loads import ringdown

    need_c()
    # 100 000 periods of one mode, refused on the Python path, fit the compiled one's
    scene = sb.Scene.from_dict({"load": {"kind": "free", "periods": 100_000}})
    ringdown.check_cost(scene, "c")
    with pytest.raises(Exception, match="at most 1e\\+07"):
        ringdown.check_cost(scene, "numpy")


def test_a_ring_down_with_state_is_held_to_the_python_path_s_budget():
    from scalebeam_sym.loads import forced, ringdown

    need_c()
    # the film's state has no compiled path: its runs take the Python one, and the cost
    # check reads that path's budget even where the backend is C
    raw = {"fluid": {"lambda_M": 0.1}, "load": {"kind": "free", "periods": 100_000}}
    scene = sb.Scene.from_dict(raw)
    ringdown.check_cost(scene, "c")  # the values unknown: the scene's path
    with pytest.raises(Exception, match="at most 1e\\+07"):
        ringdown.check_cost(scene, "c", scene.resolve())
    with pytest.raises(Exception, match="at most 1e\\+07"):
        sb.run(raw, backend="c")
    # a forced curve too: 200 points over a low range pass the compiled budget only
    curve = {"fluid": {"lambda_M": 0.1}, "load": {"kind": "forced", "force": 0.001,
             "curve_points": 200, "omega_ratio_range": [0.05, 0.1]}}
    scene = sb.Scene.from_dict(curve)
    forced.check_cost(scene, "c", {k: v for k, v in scene.resolve().items()
                                   if k != "lambda_M"})
    with pytest.raises(Exception, match="at most 1e\\+07"):
        forced.check_cost(scene, "c", scene.resolve())


def test_a_one_period_ring_down_says_why_its_nulls_are_null():
    r = run({"load": {"kind": "free", "periods": 1}}, backend="numpy")
    d = r.to_dict()
    assert d["asymmetry"]["zeta_ratio"] is None and r.scalars["converged"]
    (note,) = [n for n in r.notes if n.startswith("null (undefined)")]
    assert "asymmetry.zeta_ratio" in note and "two peaks of a sign" in note
    # a run long enough has none, and no such note
    r3 = run({"load": {"kind": "free", "periods": 3}}, backend="numpy")
    assert r3.to_dict()["asymmetry"]["zeta_ratio"] is not None
    assert not [n for n in r3.notes if n.startswith("null")]


def test_a_free_sweep_judges_each_point_as_the_run_does(monkeypatch):
    from scalebeam_sym.loads import ringdown
    from scalebeam_sym.sweeps.driver import sweep

    # with the step tolerance at rtol itself, bending alone over 10 periods misses the
    # energy bound (see above); 2 periods meets it
    monkeypatch.setattr(ringdown, "DRIFT_PERIODS", 1e9)
    for periods, expected in ((2, True), (10, False)):
        scene = {"effects": ["bending"], "load": {"kind": "free", "periods": periods}}
        res = sweep(scene, {"amplitude": [0.1, 0.15]}, workers=1, backend="numpy")
        one = run({**scene, "load": {**scene["load"], "amplitude": 0.15}}, backend="numpy")
        assert one.scalars["converged"] is expected
        assert res.results["converged"].tolist() == [expected, expected], periods


def test_an_amplitude_too_small_for_float64_is_refused_naming_the_smallest():
    from scalebeam_sym.errors import InputError

    with pytest.raises(InputError, match=r"load.amplitude = 1e-300 is too small .* valid "
                                         r"range >= (\S+) rad") as info:
        run({"load": {"kind": "free", "periods": 2, "amplitude": 1e-300}}, backend="numpy")
    smallest = float(info.value.valid.split()[-1])
    # the smallest amplitude named runs (its energy ∝ A² is still a normal float)
    ok = run({"load": {"kind": "free", "periods": 2, "amplitude": 4 * smallest}},
             backend="numpy")
    assert ok.scalars["converged"] and math.isfinite(ok.scalars["zeta"]["positive"][0])
