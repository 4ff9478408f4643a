"""Fits beyond a ramp's M̄(ψ): a sine's loops (the rate changes sign), a ring-down's
peaks (forward differences through the ODE), and inputs tied to the free ones by an
expression (a SymPy expression or a callable)."""
from __future__ import annotations

import json

import numpy as np
import pytest
import sympy as sp

import scalebeam_sym as sb
from scalebeam_sym.analysis.fit_problems import MomentProblem
from scalebeam_sym.cli.app import main
from scalebeam_sym.errors import InputError

SINE = sb.Scene.load("sine")
RAMP = sb.Scene.load("default")
#: a short ring-down: 4 periods of one mode, 12 extrema (about half a second to run)
FREE = sb.Scene.load("free").replace(**{"load.periods": 4})


def loop_data(scene=SINE, **true):
    """The loop of a run at ``true`` inputs (its table: ψ, ψ̇ with its sign, M̄)."""
    loop = sb.run(scene.replace(**true)).tables["loop"]
    return {k: np.asarray(loop[k], float) for k in ("psi", "psidot", "Mbar")}


@pytest.fixture(scope="module")
def peaks():
    r = sb.run(FREE)
    pk = r.scalars["peaks"]
    # the release (t = 0, psi = amplitude) is the start, not a measured peak
    return {"t": np.asarray(pk["t"])[1:], "psi_mid": np.asarray(pk["psi_mid"])[1:]}


def central_jacobian(prob, x, rel=1e-5):
    """Central differences of the residuals: truncation (h/x)²·|f'''/f'|/6 ~ 1e-10 for a
    model smooth on the scale of x, rounding eps/h ~ 2e-11 relative."""
    cols = []
    for j in range(len(x)):
        e = np.zeros_like(x)
        e[j] = rel * abs(x[j])
        cols.append((prob.residuals(x + e) - prob.residuals(x - e)) / (2 * e[j]))
    return np.stack(cols, axis=1)


# ----------------------------------------------------------------- sine loops
def test_a_loop_gives_back_the_film_viscosity():
    data = loop_data()
    assert (data["psidot"] < 0).any() and (data["psi"] < 0).any()  # a whole cycle
    r = sb.fit(SINE, data, free=["mu0"], start={"mu0": 1.5})
    assert r.converged and r.model == "moment" and r.jacobian == "exact"
    # the loop's M̄ is the run's own evaluation: the fit returns to rounding
    assert abs(r.estimates["mu0"] - 1.0) <= 1e-12
    assert r.residual_rms <= 1e-14 * np.max(np.abs(data["Mbar"]))


def test_a_noisy_loop_with_sigma_has_chi2_near_one_and_the_truth_within_its_error():
    data = loop_data(mu0=2.0)
    sigma = 0.01 * np.max(np.abs(data["Mbar"]))
    rng = np.random.default_rng(7)
    noisy = {**data, "Mbar": data["Mbar"] + sigma * rng.standard_normal(data["psi"].size),
             "sigma": np.full(data["psi"].size, sigma)}
    r = sb.fit(SINE, noisy, free=["mu0"], start={"mu0": 1.0})
    assert r.converged and r.weighted
    # chi2/dof of 201 dof has a standard deviation sqrt(2/201) = 0.1: 5 of them
    assert abs(r.chi2_dof - 1.0) < 0.5
    assert abs(r.estimates["mu0"] - 2.0) < 5 * r.standard_errors["mu0"]
    # the residuals in units of sigma are the weighted residuals
    np.testing.assert_allclose(r.normalized_residuals, np.asarray(r.residuals) / sigma,
                               rtol=1e-12)


def test_a_loops_exact_jacobian_equals_central_differences():
    free = ["mu0", "alpha_L", "delta_L"]
    data = loop_data()
    prob = MomentProblem(SINE, data, free, backend="numpy")
    v = SINE.resolve()
    x = np.array([1.3 * float(v[n]) for n in free])  # away from the data's point
    J, F = prob.jacobian(x), central_jacobian(prob, x)
    assert np.max(np.abs(J - F) / np.max(np.abs(F), axis=0)) < 1e-7


def test_a_ramp_refuses_a_negative_rate_a_loop_takes_it():
    data = loop_data()
    with pytest.raises(InputError, match=r"psidot = -.* valid range \(0, ") as e:
        sb.fit(RAMP, data, free=["mu0"])
    assert "\n" not in str(e.value)
    with pytest.raises(InputError, match="psi = -"):
        sb.fit(RAMP, {"psi": data["psi"], "Mbar": data["Mbar"]}, free=["mu0"])


def test_a_loop_without_its_rates_is_refused_in_one_line():
    data = loop_data()
    with pytest.raises(InputError, match="need a psidot column"):
        sb.fit(SINE, {"psi": data["psi"], "Mbar": data["Mbar"]}, free=["mu0"])


# ----------------------------------------------------------------- ring-down peaks
@pytest.mark.slow
def test_ring_down_peaks_give_back_the_film_viscosity(peaks):
    r = sb.fit(FREE, peaks, free=["mu0"], start={"mu0": 1.3})
    assert r.converged and r.model == "peaks" and r.measured == "psi_mid"
    assert r.jacobian.startswith("forward differences")
    # the data are a run at rtol 1e-10 and so is each trial: the estimate is good to a
    # few rtol over the peaks' sensitivity to mu0 (of order 1: zeta grows with mu0)
    assert abs(r.estimates["mu0"] - 1.0) < 1e-7
    np.testing.assert_allclose(r.fitted, peaks["psi_mid"], rtol=1e-8)


@pytest.mark.slow
def test_ring_down_fit_with_a_tie_and_sigma(peaks):
    # delta_L tied to mu0: one free parameter moves both, through the data's point
    # (the film damps by mu0/delta_L alone, so delta_L = c*mu0 would leave the peaks
    # unchanged: a square root keeps mu0 identifiable)
    v = FREE.resolve()
    c = float(v["delta_L"]) / float(v["mu0"]) ** 0.5
    sigma = np.full(peaks["t"].size, 1e-4)
    r = sb.fit(FREE, {**peaks, "sigma": sigma}, free=["mu0"], start={"mu0": 1.2},
               tied={"delta_L": c * sp.sqrt(sp.Symbol("mu0"))})
    assert r.converged and abs(r.estimates["mu0"] - 1.0) < 1e-7 and not r.warnings
    t = r.tied["delta_L"]
    assert abs(t["value"] - float(v["delta_L"])) < 1e-7 * float(v["delta_L"])
    # linearized: the tie's standard error is its slope c/(2 sqrt(mu0)) times mu0's
    slope = c / (2 * r.estimates["mu0"] ** 0.5)
    assert t["standard_error"] == pytest.approx(slope * r.standard_errors["mu0"], rel=1e-9)


@pytest.mark.slow
def test_a_tie_that_leaves_the_model_unchanged_is_reported(peaks):
    # the film damps by mu0/delta_L alone: delta_L proportional to mu0 cancels it
    v = FREE.resolve()
    ratio = float(v["delta_L"]) / float(v["mu0"])
    r = sb.fit(FREE, peaks, free=["mu0"], start={"mu0": 1.2},
               tied={"delta_L": ratio * sp.Symbol("mu0")})
    assert any("mu0 is not identifiable" in w for w in r.warnings)
    assert r.standard_errors["mu0"] == float("inf")


def test_peaks_beyond_the_run_name_the_key_to_raise(peaks):
    late = {"t": peaks["t"] * 3, "psi_mid": peaks["psi_mid"]}
    with pytest.raises(InputError, match="beyond the ring-down's end.*load.periods") as e:
        sb.fit(FREE, late, free=["mu0"])
    assert e.value.key == "load.periods"


def test_peaks_that_are_not_this_scenes_are_refused(peaks):
    # 0.6 of a half-period off: beyond the quarter period a peak may move
    shifted = {"t": peaks["t"] + 0.6 * (peaks["t"][1] - peaks["t"][0]),
               "psi_mid": peaks["psi_mid"]}
    with pytest.raises(InputError, match="no extremum of the run within"):
        sb.fit(FREE, shifted, free=["mu0"])
    twice = {"t": peaks["t"][[0, 2, 2]] + [0, 0, 1e-6], "psi_mid": peaks["psi_mid"][[0, 2, 2]]}
    with pytest.raises(InputError, match="same extremum"):
        sb.fit(FREE, twice, free=["mu0"])


def test_peaks_have_no_exact_derivatives(peaks):
    with pytest.raises(InputError, match="derivatives = 'exact'.*'difference' only") as e:
        sb.fit(FREE, peaks, free=["mu0"], derivatives="exact")
    assert e.value.argument == "derivatives"


@pytest.mark.parametrize("data,match", [
    ({"t": [0.1, 0.1], "psi_mid": [0.1, -0.1]}, "is not after the row before"),
    ({"t": [-1.0, 0.1], "psi_mid": [0.1, -0.1]}, r"t >= 0 s"),
    ({"t": [0.1, 0.2], "psi_mid": [0.1, -0.1], "Mbar": [1, 2]}, "unknown column 'Mbar'"),
    ({"t": [0.1, 0.2]}, "missing column 'psi_mid'"),
    ({"psi": [0.1, 0.2], "Mbar": [1, 2]}, "unknown column 'psi'.* are t, psi_mid, sigma"),
])
def test_bad_peak_data_is_one_line(data, match):
    with pytest.raises(InputError, match=match) as e:
        sb.fit(FREE, data, free=["mu0"])
    assert "\n" not in str(e.value)


# ----------------------------------------------------------------- ties
def test_a_tie_by_sympy_and_by_callable_fit_alike_and_propagate_the_error():
    data = loop_data(mu0=2.0, alpha_L=0.02)
    m = sp.Symbol("mu0")
    a = sb.fit(SINE, data, free=["mu0"], start={"mu0": 1.0}, tied={"alpha_L": m / 100})
    b = sb.fit(SINE, data, free=["mu0"], start={"mu0": 1.0},
               tied={"alpha_L": lambda p: p["mu0"] / 100})
    for r in (a, b):
        assert r.converged and abs(r.estimates["mu0"] - 2.0) < 1e-11
        assert abs(r.tied["alpha_L"]["value"] - 0.02) < 1e-13
    # the callable's gradient is a central difference: good to ~eps^(2/3)
    assert b.tied["alpha_L"]["standard_error"] == pytest.approx(
        a.tied["alpha_L"]["standard_error"], rel=1e-8)
    assert a.tied["alpha_L"]["expression"] == "mu0/100"


def test_a_tied_inputs_derivative_enters_the_exact_jacobian():
    data = loop_data()
    m = sp.Symbol("mu0")
    tied = {"alpha_L": m**2 / 50, "delta_L": 2e-4 * sp.sqrt(m)}
    prob = MomentProblem(SINE, data, ["mu0"], backend="numpy", tied=tied)
    x = np.array([1.3])
    J, F = prob.jacobian(x), central_jacobian(prob, x)
    assert np.max(np.abs(J - F)) / np.max(np.abs(F)) < 1e-7
    # without the tie's terms the Jacobian is the free column alone: a different one
    alone = MomentProblem(SINE, data, ["mu0"], backend="numpy",
                          start={"alpha_L": 1.3**2 / 50, "delta_L": 2e-4 * 1.3**0.5})
    assert np.max(np.abs(alone.jacobian(x) - F)) / np.max(np.abs(F)) > 1e-2


@pytest.mark.parametrize("tied,match", [
    ({"mu0": sp.Symbol("mu0")}, "mu0 is free"),
    ({"alpha_L": sp.Symbol("m") / 100}, "uses 'm', which is not a free parameter"),
    ({"alpha_L": "mu0/100"}, "is text"),
    ({"alpha_L": 0.02}, "is a number"),
    ({"nonsense": sp.Symbol("mu0")}, "'nonsense' is not an input the model depends on"),
    ({"alpha_L": lambda p: float("nan")}, "is not finite"),
])
def test_bad_ties_are_one_line(tied, match):
    with pytest.raises(InputError, match=match) as e:
        sb.fit(SINE, loop_data(), free=["mu0"], tied=tied)
    assert "\n" not in str(e.value) and e.value.argument == "tied"


# ----------------------------------------------------------------- the command
def test_cli_fit_of_a_loop_with_a_tie_is_the_python_fit(tmp_path, capsys):
    data = loop_data(mu0=2.0, alpha_L=0.02)
    csv = tmp_path / "loop.csv"
    rows = ["psi,psidot,Mbar"] + [f"{float(a)!r},{float(b)!r},{float(c)!r}" for a, b, c in
                                  zip(data["psi"], data["psidot"], data["Mbar"])]
    csv.write_text("\n".join(rows) + "\n")
    assert main(["fit", "sine", str(csv), "--free", "mu0", "--start", "mu0=1",
                 "--tie", "alpha_L=mu0/100", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    py = sb.fit(SINE, str(csv), free=["mu0"], start={"mu0": 1.0},
                tied={"alpha_L": sp.Symbol("mu0") / 100})
    assert doc == json.loads(json.dumps(py.to_dict()))  # twins, bit for bit


@pytest.mark.parametrize("tie,match", [
    ("alpha_L=__import__('os')", "--tie alpha_L"),
    ("alpha_L=m/100", "m"),
    ("alpha_L=gamma_dot", "not a free parameter"),
    ("alpha_L", "NAME=EXPRESSION"),
])
def test_cli_bad_tie_is_one_line_exit_2(tmp_path, capsys, tie, match):
    csv = tmp_path / "d.csv"
    csv.write_text("psi,psidot,Mbar\n0.1,1,0.1\n0.2,1,0.2\n")
    assert main(["fit", "sine", str(csv), "--free", "mu0", "--tie", tie]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and match in err
