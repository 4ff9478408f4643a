"""Fitting M̄(ψ) curves: recovery of known parameters from 50-digit synthetic data, the
standard errors against the scatter of noisy fits, the exact Jacobian against finite
differences (and a tampered one), the published Fig. 3(a) curves, the CLI's errors."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from scalebeam_sym.evaluators import reference as R
from scalebeam_sym.evaluators import registry
from scalebeam_sym.cli.app import main
from scalebeam_sym.errors import InputError
from scalebeam_sym.analysis.fitting import MomentProblem, fit
from scalebeam_sym.scene.scene import load_scene

SCENE = load_scene("ramp_carreau")
TRUE = {"m": 0.8, "Lambda": 0.03}
START = {"m": 1.3, "Lambda": 0.1}
RATES = (0.5, 2.0)
PUBLISHED = Path(__file__).resolve().parents[2] / "paper_check" / "published_data"
PI_PUBLISHED = 3.1416  # the authors' scripts' π


def synthetic(true, rates=RATES, n=25, scene=SCENE):
    """M̄ at known inputs from the independent 50-digit reference of the scene's fused
    composition (found through the registry, not by name)."""
    name = registry.composition_function(scene.model_effects)
    v = scene.resolve(true)
    psi = np.tile(np.linspace(0.0, 0.95 * v["psi_lock"], n), len(rates))
    rate = np.repeat(np.asarray(rates, float), n)
    args = [psi if a == "psi" else rate if a == "psidot" else v[a]
            for a in R.arguments(name)]
    return {"psi": psi, "Mbar": R.reference_array(name, *args), "psidot": rate}


@pytest.fixture(scope="module")
def exact_data():
    return synthetic(TRUE)


# ----------------------------------------------------------------- recovery
@pytest.mark.slow
@pytest.mark.parametrize("derivatives", ["exact", "difference"])
def test_noise_free_data_give_back_the_parameters(exact_data, derivatives):
    r = fit(SCENE, exact_data, ["m", "Lambda"], start=START, derivatives=derivatives)
    assert r.converged
    for n, x in TRUE.items():
        assert abs(r.estimates[n] - x) <= 1e-8 * abs(x), (n, r.estimates[n])
    assert r.residual_rms < 1e-13  # the reference is exact to 50 digits: rounding only


@pytest.mark.parametrize("true,start", [({"m": 0.8, "mu0": 2.0}, {"m": 1.2, "mu0": 1.0}),
                                        ({"m": 0.8, "l": 0.03}, {"m": 1.2, "l": 0.025})])
def test_other_inputs_through_the_chain(true, start):
    # mu0 enters through two groups (tau_f, mu_ratio), l through eta and every group
    r = fit(SCENE, synthetic(true), list(true), start=start)
    assert r.converged
    for n, x in true.items():
        assert abs(r.estimates[n] - x) <= 1e-8 * abs(x), (n, r.estimates[n])


def _noisy(data, sigma, seed, weighted):
    rng = np.random.default_rng(seed)
    out = dict(data, Mbar=data["Mbar"] + sigma * rng.standard_normal(data["Mbar"].size))
    if weighted:
        out["sigma"] = np.full(data["Mbar"].size, sigma)
    return out


@pytest.mark.slow
def test_standard_errors_match_the_scatter_of_noisy_fits(exact_data):
    # 20 seeds with known sigma (chi^2 convention): z = (estimate - true)/se is ~ N(0, 1)
    # when the standard errors are right, so mean z^2 ~ chi^2_20/20 per parameter; its
    # 1e-4 and 1 - 1e-4 quantiles are 0.22 and 2.6.  Standard errors 3x too large or too
    # small put mean z^2 at 0.11 or 9 and fail.
    sigma = 1e-3 * float(np.max(np.abs(exact_data["Mbar"])))
    z = []
    for seed in range(20):
        r = fit(SCENE, _noisy(exact_data, sigma, seed, True), ["m", "Lambda"], start=START)
        assert r.converged and r.weighted
        z.append([(r.estimates[n] - x) / r.standard_errors[n] for n, x in TRUE.items()])
        assert 0.3 < r.chi2_dof < 2.0  # dof = 48: 1e-4 quantiles 0.43, 1.8
    z2 = np.mean(np.square(z), axis=0)
    assert np.all((0.22 < z2) & (z2 < 2.6)), z2
    assert np.max(np.abs(z)) < 4.5


def test_unweighted_fit_estimates_the_noise(exact_data):
    sigma = 1e-3 * float(np.max(np.abs(exact_data["Mbar"])))
    r = fit(SCENE, _noisy(exact_data, sigma, 99, False), ["m", "Lambda"], start=START)
    assert r.converged and not r.weighted and r.chi2 is None
    for n, x in TRUE.items():
        assert abs(r.estimates[n] - x) <= 3 * r.standard_errors[n]
    # the residual RMS estimates sigma*sqrt(dof/N): 50 points, relative scatter ~10%
    assert 0.6 < r.residual_rms / (sigma * np.sqrt(48 / 50)) < 1.4


def test_unidentifiable_parameter_is_reported():
    # at m = 1 the Carreau law is Newtonian: Lambda leaves M̄ unchanged
    r = fit(SCENE, synthetic({"m": 1.0, "Lambda": 0.05}), ["m", "Lambda"],
            start={"m": 1.2, "Lambda": 0.1})
    assert abs(r.estimates["m"] - 1.0) < 1e-8
    assert any("Lambda" in w and ("poorly determined" in w or "not identifiable" in w)
               for w in r.warnings), r.warnings


def test_well_determined_fit_has_no_warning():
    r = fit(SCENE, synthetic({"m": 0.8, "l": 0.03}), ["m", "l"], start={"m": 1.2, "l": 0.025})
    assert r.warnings == [] and abs(r.correlation["matrix"][0][1]) < 0.99


# ----------------------------------------------------------------- the Jacobian
def richardson_jacobian(prob, x, rel=1e-4):
    """∂r/∂x_j by central differences at h and h/2, Richardson-extrapolated.  The error is
    truncation O((h/δ)⁴), δ the relative distance of the last data point from locking
    (0.05: η moves ψ_lock), so h = 1e-4|x| gives (2e-3)⁴ ~ 2e-11; rounding adds
    ~ eps/1e-4 ~ 2e-12.  (At h = 1e-3|x| the η columns are off by 5e-8: truncation, as
    its 1e4-fold drop at h = 1e-4|x| shows.)"""
    cols = []
    for j in range(len(x)):
        def d(h):
            e = np.zeros_like(x)
            e[j] = h
            return (prob.residuals(x + e) - prob.residuals(x - e)) / (2 * h)
        h = rel * abs(x[j])
        cols.append((4 * d(h / 2) - d(h)) / 3)
    return np.stack(cols, axis=1)


def jacobian_mismatch(scene, data, free, x):
    """Largest |exact − finite difference| per column, relative to the column's size."""
    prob = MomentProblem(scene, data, free, backend="numpy")
    x = np.asarray(x, float)
    J, F = prob.jacobian(x), richardson_jacobian(prob, x)
    return float(np.max(np.max(np.abs(J - F), axis=0) / np.max(np.abs(F), axis=0)))


FREE_ALL = ["m", "Lambda", "mu0", "mu_inf", "l", "d", "delta_L", "alpha_L", "theta0_deg",
            "C_B", "E_B"]
TILTED = load_scene({"effects": ["bending", "scales", "fluid"], "scales": {"theta0_deg": 10.0},
                     "fluid": {"model": "carreau", "m": 1.2},
                     "load": {"kind": "ramp", "psidot": 1.0}})


def _off_engagement(scene, x):
    """Data points whose θ is far from θ0 compared with the θ0 steps of the difference
    (0.001·10° ≈ 1.7e-4 rad): the engagement step does not move between them."""
    data = synthetic({}, scene=scene, n=40)
    v = scene.resolve(dict(zip(FREE_ALL, x)))
    th = np.asarray(registry.call(registry_backend(), "theta", v, psi=data["psi"]))
    keep = np.abs(th - v["theta0"]) > 1e-2
    return {k: a[keep] for k, a in data.items()}


def registry_backend():
    from scalebeam_sym.evaluators.backends import get_backend

    return get_backend("numpy")


def _x_all(scene):
    v = scene.resolve({})
    # away from the data's generating point, so that the residuals are O(1)
    return [1.1 * float(v[n]) if n != "theta0_deg" else 10.0 for n in FREE_ALL]


def test_exact_jacobian_equals_richardson_differences():
    x = _x_all(TILTED)
    data = _off_engagement(TILTED, x)
    assert data["psi"].size > 60  # most points are kept, on both sides of engagement
    assert jacobian_mismatch(TILTED, data, FREE_ALL, x) < 1e-8


def test_tampered_jacobian_fails_the_check(monkeypatch):
    x = _x_all(TILTED)
    data = _off_engagement(TILTED, x)
    real = registry.call_outputs

    def flipped(be, name, values, **given):
        out = real(be, name, values, **given)
        if "d_m" in out:
            out["d_m"] = -np.asarray(out["d_m"])  # a wrong sign in one kernel output
        return out
    monkeypatch.setattr(registry, "call_outputs", flipped)
    assert jacobian_mismatch(TILTED, data, FREE_ALL, x) > 0.5


# ----------------------------------------------------------------- published data
def _fig3a(cols):
    f = np.genfromtxt(PUBLISHED / "fig3a.csv", delimiter=",")
    return {"psi": np.tile(f[:, 0] * PI_PUBLISHED, 2),
            "Mbar": np.concatenate([f[:, cols[0]], f[:, cols[1]]]),
            "psidot": np.repeat([0.5, 1.0], f.shape[0])}


@pytest.mark.paper
@pytest.mark.parametrize("m,cols", [(0.75, (2, 3)), (1.25, (8, 9))])
def test_fig3a_gives_back_the_scripts_m_and_Lambda(m, cols):
    # the scripts used Lambda = 0.05 s; their curves are exact to ~1e-14 pointwise
    r = fit(SCENE, _fig3a(cols), ["m", "Lambda"], start={"m": 0.5, "Lambda": 0.2})
    assert r.converged
    assert abs(r.estimates["m"] - m) <= 1e-9 * m
    assert abs(r.estimates["Lambda"] - 0.05) <= 1e-9 * 0.05
    assert r.residual_rms < 1e-13


@pytest.mark.paper
def test_shipped_fit_csv_is_fig3a_converted():
    from scalebeam_sym.analysis.fit_data import read_data

    got, want = read_data(PUBLISHED / "fig3a_m125.csv"), _fig3a((8, 9))
    for k in want:
        np.testing.assert_array_equal(got[k], want[k])


@pytest.mark.slow
@pytest.mark.paper
def test_cli_fit_of_fig3a(tmp_path, capsys):
    csv = str(PUBLISHED / "fig3a_m125.csv")
    out = tmp_path / "o"
    assert main(["fit", "ramp_carreau", csv, "--free", "m,Lambda", "--start",
                 "m=0.5,Lambda=0.2", "--json", "--out", str(out)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert abs(doc["estimates"]["m"] - 1.25) < 1e-9 and doc["converged"] is True
    assert sorted(p.name for p in out.iterdir()) == ["ramp_carreau_fit.json",
                                                     "ramp_carreau_fit.png"]
    assert (out / "ramp_carreau_fit.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((out / "ramp_carreau_fit.json").read_text())["free"] == ["m", "Lambda"]


# ----------------------------------------------------------------- bad input
def test_unknown_free_name_lists_the_valid_ones(exact_data):
    with pytest.raises(InputError) as e:
        fit(SCENE, exact_data, ["mm"])
    msg = str(e.value)
    assert "mm" in msg and "Lambda" in msg and "\n" not in msg


GOOD = "psi,Mbar,psidot\n0.01,0.05,1\n0.05,0.3,1\n0.1,0.8,1\n"


@pytest.mark.parametrize("text,args,needle", [
    (GOOD, ["--free", "m,foo"], "foo"),
    (GOOD, ["--free", "m", "--bounds", "m=0.2:30"], "(0, 10]"),
    (GOOD, ["--free", "m", "--bounds", "m=nan:3"], "finite"),
    (GOOD, ["--free", "m", "--bounds", "m=3:0.2"], "below"),
    (GOOD, ["--free", "m", "--bounds", "Lambda=0:1"], "not a free parameter"),
    (GOOD, ["--free", "psidot"], "psidot"),
    (GOOD, ["--free", "m", "--start", "m=abc"], "not a number"),
    ("psi,Mbar\n", ["--free", "m"], "no data rows"),
    ("", ["--free", "m"], "empty"),
    ("psi,M\n0.1,1\n", ["--free", "m"], "'M'"),
    ("psi\n0.1\n", ["--free", "m"], "missing column 'Mbar'"),
    ("psi,Mbar\n0.1,nan\n0.2,1\n", ["--free", "m"], "finite"),
    ("psi,Mbar\n0.1,x\n0.2,1\n", ["--free", "m"], "not a number"),
    ("psi,Mbar,sigma\n0.1,1,0\n0.2,1,1\n", ["--free", "m"], "sigma"),
    ("psi,Mbar\n0.1,1\n0.3,1\n0.4,1\n", ["--free", "m"], "psi_lock"),
    ("psi,Mbar\n0.1,1\n", ["--free", "m,Lambda"], "more points"),
])
def test_cli_bad_input_is_one_line_exit_2_nothing_written(tmp_path, capsys, text, args,
                                                         needle):
    data = tmp_path / "d.csv"
    data.write_text(text)
    out = tmp_path / "out"
    assert main(["fit", "ramp_carreau", str(data), *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
    assert not out.exists() or not any(out.iterdir())


# ----------------------------------------------------------------------------- profile
def _noisy_curve(scene="default", seed=3, rel=1e-3):
    from scalebeam_sym.analysis.run import run

    r = run(scene, backend="numpy")
    psi = np.asarray(r.curves["psi"])[1::8]
    M = np.asarray(r.curves["Mbar"])[1::8]
    sig = rel * float(np.max(np.abs(M)))
    noise = np.random.default_rng(seed).standard_normal(psi.size)
    return {"psi": psi, "Mbar": M + sig * noise, "sigma": np.full(psi.size, sig)}


def test_a_linear_parameters_profile_interval_is_its_standard_error():
    # M̄ is linear in mu0 (the Newtonian film's moment is mu0 times a rate term), so the
    # cost is exactly quadratic in it: the profile interval is x ± se, to brentq's 1e-12
    data = _noisy_curve()
    f = fit("default", data, free=("mu0",), profile=True, backend="numpy")
    x, se = f.estimates["mu0"], f.standard_errors["mu0"]
    lo, hi = f.intervals["mu0"]
    assert abs(lo - (x - se)) <= 1e-7 * se and abs(hi - (x + se)) <= 1e-7 * se
    assert f.to_dict()["intervals"] == {"mu0": [lo, hi]}


def test_a_nonlinear_parameters_profile_interval_raises_chi2_by_one():
    data = _noisy_curve()
    f = fit("default", data, free=("delta_L",), profile=True, backend="numpy")
    x = f.estimates["delta_L"]
    lo, hi = f.intervals["delta_L"]
    assert lo < x < hi
    # each end lies where chi² is the minimum plus 1; checked with the fit's own cost
    # (brentq stops within 1e-12 of the parameter, where chi² moves by far less than 1e-6)
    from scalebeam_sym.analysis.fitting import MomentProblem

    prob = MomentProblem(load_scene("default"), data, ("delta_L",), None, "numpy")
    c = lambda v: float(np.sum(prob.residuals(np.array([v])) ** 2))  # noqa: E731
    for end in (lo, hi):
        assert c(end) - c(x) == pytest.approx(1.0, abs=1e-6)
    # nonlinear: the interval is not symmetric about the estimate
    assert abs((hi - x) - (x - lo)) > 1e-3 * (hi - lo)


@pytest.mark.slow
def test_profile_of_a_pair_refits_the_other_and_flags_an_open_side():
    data = _noisy_curve()
    # mu0 and delta_L enter the film's moment only as mu0/delta_L: each alone is free to
    # run to its bound, so one side of each interval stays open
    f = fit("default", data, free=("mu0", "delta_L"), profile=True, backend="numpy")
    assert f.intervals["mu0"][0] is None and f.intervals["delta_L"][1] is None
    # a well-determined pair has both sides
    g = fit("default", data, free=("mu0", "n"), profile=True, backend="numpy")
    for n in ("mu0", "n"):
        lo, hi = g.intervals[n]
        assert lo is not None and hi is not None and lo < g.estimates[n] < hi


def test_the_command_prints_the_profile(tmp_path, capsys):
    data = _noisy_curve()
    path = tmp_path / "d.csv"
    rows = zip(data["psi"], data["Mbar"], data["sigma"])
    path.write_text("psi,Mbar,sigma\n" + "".join(f"{float(a)!r},{float(b)!r},{float(c)!r}\n"
                                                  for a, b, c in rows))
    assert main(["fit", "default", str(path), "--free", "mu0", "--profile",
                 "--backend", "numpy"]) == 0
    out = capsys.readouterr().out
    assert "profile 68% [" in out
