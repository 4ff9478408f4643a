"""Inverse design: optima checked against dense sweeps (an independent evaluation path),
constraints and KKT conditions at the optimum, targets, and the CLI's input errors."""
from __future__ import annotations

import json

import numpy as np
import pytest

from scalebeam_sym.cli.app import main
from scalebeam_sym.studies.design import FEASIBLE_TOL, design
from scalebeam_sym.cli.grammar import parse_constraint
from scalebeam_sym.studies.design_spec import check_constraint
from scalebeam_sym.errors import InputError
from scalebeam_sym.sweeps.driver import sweep

THETA = (0.0, 55.0)
#: the dense sweep's spacing in theta0_deg (1101 points over [0, 55])
STEP = 0.05
#: both paths integrate at the scene's rtol 1e-10; RED is a ratio of two such integrals,
#: so values at the same point agree to a few 1e-10: 1e-8 leaves room without hiding a
#: wrong optimum (a step of 0.05 deg off the optimum changes RED by ~1e-5)
SAME = 1e-8


def _red_sweep(theta, scene="default", **fixed):
    vary = {"theta0_deg": theta, **{k: [v] for k, v in fixed.items()}}
    r = sweep(scene, vary)
    return {k: np.asarray(v, float).reshape(len(theta)) for k, v in r.results.items()
            if k in ("RED", "U_el", "W_D")}


@pytest.fixture(scope="module")
def dense():
    theta = np.linspace(*THETA, int(round((THETA[1] - THETA[0]) / STEP)) + 1)
    return theta, _red_sweep(theta)


@pytest.fixture(scope="module")
def best():
    return design("default", maximize="RED", vary={"theta0_deg": THETA})


def test_theta0_maximizing_red_agrees_with_dense_sweep(best, dense):
    theta, r = dense
    i = int(np.argmax(r["RED"]))
    assert 0 < i < len(theta) - 1  # an interior maximum (the paper's Fig. 4)
    t = best.optimum["theta0_deg"]
    assert abs(t - theta[i]) <= STEP
    assert best.converged and best.feasible and not best.active_bounds
    # no grid point is better than the optimum, and neither is any point of a finer
    # grid around it: the optimum is a maximum to far below the sweep's resolution
    assert best.values["RED"] >= r["RED"].max() * (1 - SAME)
    fine = np.linspace(t - STEP, t + STEP, 201)
    assert best.values["RED"] >= _red_sweep(fine)["RED"].max() * (1 - SAME)
    # the same RED as the sweep path at the optimum
    at = _red_sweep(np.array([t]))["RED"][0]
    assert best.values["RED"] == pytest.approx(at, rel=SAME)
    # stationary: SLSQP's ftol 1e-12 on RED/RED_typ puts the scaled variable within
    # ~1e-6 of the optimum, where the scaled gradient is ~1e-5 (curvature ~10)
    span = THETA[1] - THETA[0]
    assert abs(best.gradient["theta0_deg"]) * span / best.values["RED"] < 1e-4
    # every start is reported with its end point
    assert len(best.starts) == 5 and all(s.start and s.end for s in best.starts)


def test_constraint_cuts_off_the_optimum_and_is_active(best, dense):
    theta, r = dense
    need = 1.3 * best.values["U_el"]  # the unconstrained optimum violates this
    res = design("default", maximize="RED", vary={"theta0_deg": THETA},
                 constraints=[("U_el", ">=", need), ("RED", "<=", 0.9)])
    assert res.converged and res.feasible
    assert res.values["U_el"] >= need * (1 - FEASIBLE_TOL)
    assert res.active_constraints == [f"U_el>={need!r}"]
    by = {c["constraint"]: c for c in res.constraints}
    assert by["RED<=0.9"]["satisfied"] and not by["RED<=0.9"]["active"]
    assert res.values["RED"] < best.values["RED"]
    # the best feasible point of the dense sweep: within one step, and not better
    ok = r["U_el"] >= need
    j = int(np.argmax(np.where(ok, r["RED"], -np.inf)))
    assert abs(res.optimum["theta0_deg"] - theta[j]) <= STEP
    assert res.values["RED"] >= r["RED"][j] * (1 - SAME)
    # KKT: grad RED = -lambda grad(U_el - need) with lambda >= 0
    g, gu = res.gradient["theta0_deg"], res.gradients["U_el"]["theta0_deg"]
    assert g > 0 and gu < 0


def test_upper_constraint_on_the_objective_is_active():
    res = design("default", maximize="RED", vary={"theta0_deg": THETA},
                 constraints=[("RED", "<=", 0.3)])
    assert res.active_constraints == ["RED<=0.3"]
    assert res.values["RED"] == pytest.approx(0.3, rel=1e-6)
    assert res.values["RED"] <= 0.3 * (1 + FEASIBLE_TOL)


def test_infeasible_design_says_so():
    res = design("default", maximize="RED", vary={"theta0_deg": THETA},
                 constraints=[("U_el", ">=", 10.0)])
    assert not res.feasible and not res.converged and res.warnings
    assert not res.constraints[0]["satisfied"]


def test_target_is_hit():
    res = design("default", target=("RED", 0.3), vary={"theta0_deg": THETA})
    assert res.converged
    assert res.values["RED"] == pytest.approx(0.3, rel=1e-6)
    # checked on the sweep path, not the optimizer's own evaluation
    at = _red_sweep(np.array([res.optimum["theta0_deg"]]))["RED"][0]
    assert at == pytest.approx(0.3, rel=1e-6)
    assert res.objective == pytest.approx((res.values["RED"] - 0.3) ** 2, abs=1e-18)


def test_two_variables_satisfy_kkt():
    bounds = {"eta": (2.0, 10.0), "theta0_deg": THETA}
    res = design("default", maximize="RED", vary=bounds)
    assert res.converged
    red = res.values["RED"]
    for n, (lo, hi) in bounds.items():
        g = res.gradient[n] * (hi - lo) / red
        side = res.active_bounds.get(n)
        if side == "upper":
            assert g >= 0 and res.optimum[n] == hi
        elif side == "lower":
            assert g <= 0 and res.optimum[n] == lo
        else:
            assert lo < res.optimum[n] < hi and abs(g) < 1e-4
    # at these bounds RED grows with eta to the end: the optimum is on eta's upper bound
    assert res.active_bounds == {"eta": "upper"}
    # the reported gradient against a central difference on the sweep path; step 1e-3:
    # truncation ~h^2 RED''' ~ 1e-7, rounding ~1e-10/h ~ 1e-7, relative to dRED ~ 1e-2
    t, h = res.optimum["theta0_deg"], 1e-3
    e = res.optimum["eta"]
    r = sweep("default", {"eta": [e - h, e + h], "theta0_deg": [t]}).results["RED"]
    fd = (float(r[1, 0]) - float(r[0, 0])) / (2 * h)
    assert res.gradient["eta"] == pytest.approx(fd, rel=1e-4)
    # no point of a sweep of theta0 at eta = 10 beats the optimum
    theta = np.linspace(*THETA, 221)
    assert red >= _red_sweep(theta, eta=10.0)["RED"].max() * (1 - SAME)


def test_result_is_plain_and_json_ready(best):
    d = best.to_dict()
    json.dumps(d, allow_nan=False)
    for k in ("optimum", "objective", "values", "gradient", "active_constraints",
              "constraints", "converged", "message", "n_evaluations", "starts",
              "warnings"):
        assert k in d
    assert d["n_evaluations"] >= len(d["starts"])


def test_constraints_are_parsed_not_evaluated():
    q = ("RED", "W_D", "U_el")
    assert parse_constraint(" U_el >= 5e-2 ") == ("U_el", ">=", 0.05)
    assert check_constraint(parse_constraint("RED<=.4"), q).op == "<="
    for bad in ("U_el>=0.05; import os", "U_el>=__import__('os')", "U_el=0.05",
                "U_el>0.05", "RED<=0.3 and 1"):
        with pytest.raises(InputError):
            parse_constraint(bad)
    with pytest.raises(InputError, match="valid are RED, W_D, U_el"):
        check_constraint(parse_constraint("loss_factor>=0.1"), q)


def test_cli_json_and_out_match_the_api(best, tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["design", "--maximize", "RED", "--vary", "theta0_deg=0:55", "--json",
                 "--out", str(out)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["optimum"] == pytest.approx(best.optimum)
    assert doc["values"]["RED"] == pytest.approx(best.values["RED"])
    assert json.loads((out / "default_design.json").read_text("utf-8")) == doc
    assert (out / "default_design.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, words", [
    (["--maximize", "REDD", "--vary", "theta0_deg=0:55"], ["REDD", "RED, W_D, U_el"]),
    (["--target", "nope=1", "--vary", "theta0_deg=0:55"], ["nope", "RED, W_D, U_el"]),
    (["--target", "RED", "--vary", "theta0_deg=0:55"], ["QUANTITY=VALUE"]),
    (["--maximize", "RED", "--vary", "theta0_deg=0:95"], ["theta0_deg", "[0, 90]"]),
    (["--maximize", "RED", "--vary", "eta=0.5:10"], ["eta", "(1, 1000]"]),
    (["--maximize", "RED", "--vary", "theta0_deg=30:10"], ["LOWER < UPPER"]),
    (["--maximize", "RED", "--vary", "theta0_deg=0:55:10"], ["KEY=LOWER:UPPER"]),
    (["--maximize", "RED", "--vary", "nonsense=0:1"], ["nonsense", "varyable keys"]),
    (["--maximize", "RED", "--vary", "theta0_deg=0:55", "--constraint", "U_el=>0.1"],
     ["U_el=>0.1", "QUANTITY>=VALUE"]),
    (["--maximize", "RED", "--vary", "theta0_deg=0:55", "--constraint", "beta>=0.1"],
     ["beta", "RED, W_D, U_el"]),
    (["--maximize", "RED", "--vary", "theta0_deg=0:55", "--starts", "0"], ["--starts"]),
])
def test_cli_errors_are_one_line_exit_2_and_write_nothing(argv, words, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["design", *argv, "--out", str(out)]) == 2
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and cap.out == ""
    for w in words:
        assert w in lines[0]
    assert not out.exists()


def test_kkt_residual_needs_non_negative_multipliers():
    from scalebeam_sym.studies.design import kkt_residual

    # min f with grad f = (1, 0): the bound x0 >= lower (grad g = +e0) can hold it ...
    r, lam = kkt_residual(np.array([1.0, 0.0]), [np.array([1.0, 0.0])])
    assert r == 0.0 and lam == [1.0]
    # ... an upper bound (grad g = -e0) cannot (its multiplier would be negative)
    r, lam = kkt_residual(np.array([1.0, 0.0]), [np.array([-1.0, 0.0])])
    assert r == 1.0 and lam == [0.0]
    assert kkt_residual(np.array([0.0, -2.0]), [])[0] == 2.0


def test_two_variables_with_an_active_constraint():
    bounds = {"eta": (2.0, 10.0), "theta0_deg": THETA}
    res = design("default", maximize="RED", vary=bounds, constraints=[("U_el", ">=", 0.03)])
    assert res.converged and res.kkt_residual <= 1e-5
    assert res.active_constraints == ["U_el>=0.03"] and res.active_bounds == {"eta": "upper"}
    # along the constraint boundary at eta = 10: no feasible point of a theta0 sweep
    # is better (U_el falls with theta0, so feasible means theta0 at most the optimum's)
    theta = np.linspace(*THETA, 1101)
    r = _red_sweep(theta, eta=10.0)
    ok = r["U_el"] >= 0.03
    assert res.values["RED"] >= r["RED"][ok].max() * (1 - SAME)
    assert abs(res.optimum["theta0_deg"] - theta[ok][-1]) <= STEP
