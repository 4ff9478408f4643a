"""Sweeps with --gradients: the exact derivatives of a scene's energies over a grid.

The derivatives a sweep returns are those of scalebeam_sym.analysis.sensitivity at each point
(checked there against Richardson differences and the 50-digit reference), vectorized:
equal to the one-point computation, identical whatever the chunking and the workers, with
units 1/(unit of the key), and refused at once for a name that is not an input.
"""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from scalebeam_sym.sweeps.driver import sweep
from scalebeam_sym.analysis.sensitivity import sensitivities

VARY = {"theta0_deg": np.linspace(0, 50, 4), "psidot": np.linspace(0.5, 2, 3)}


@pytest.fixture(scope="module")
def carreau():
    return sweep("ramp_carreau", VARY, backend="c", gradients=True, workers=1)


def test_each_point_is_the_one_point_sensitivity(carreau):
    th, rate = carreau.axes["theta0_deg"], carreau.axes["psidot"]
    for i in (0, 2):
        for j in (0, 2):
            s = sensitivities("ramp_carreau", backend="c",
                              overrides={"theta0_deg": th[i], "psidot": rate[j]})
            for q in ("RED", "W_D", "U_el"):
                for p in ("theta0_deg", "psidot"):
                    got = carreau.results[f"d{q}_d{p}"][i, j]
                    assert got == pytest.approx(s.sensitivities[p][q], rel=1e-13,
                                                abs=1e-300), (q, p, i, j)
    assert carreau.results["converged"].all()


def test_chunks_and_workers_do_not_change_a_bit(carreau):
    other = sweep("ramp_carreau", VARY, backend="c", gradients=True, workers=2,
                  chunk_points=5)
    for k, v in carreau.results.items():
        assert np.array_equal(v, other.results[k], equal_nan=True), k


def test_named_inputs_and_units():
    r = sweep("sine", {"omega_ratio": np.linspace(0.5, 2, 3)}, backend="c",
              gradients=["omega_ratio", "l"])
    assert r.units["dloss_factor_domega_ratio"] == "1"
    assert r.units["dRED_cycle_dl"] == "1/m"
    # the loss factor of a Newtonian film grows like Ω at low Ω (W ∝ Ω, U fixed)
    assert np.all(r.results["dloss_factor_domega_ratio"] > 0)
    ramp = sweep("ramp_carreau", {"psidot": np.linspace(0.5, 2, 2)}, backend="c", gradients=True)
    assert ramp.units["dRED_dpsidot"] == "1/(rad/s)"


def test_an_unknown_name_is_one_line_and_exit_2(tmp_path):
    out = subprocess.run([sys.executable, "-m", "scalebeam_sym", "sweep", "ramp_carreau",
                          "--vary", "theta0_deg=0:50:3", "--gradients", "E_sc",
                          "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and "--gradients: 'E_sc'" in out.stderr
    assert not (tmp_path / "o").exists()


def test_cli_json_carries_the_gradients():
    out = subprocess.run([sys.executable, "-m", "scalebeam_sym", "sweep", "ramp_carreau",
                          "--vary", "theta0_deg=0:50:3", "--gradients", "--json",
                          "--backend", "c"], capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    assert {"dRED_dtheta0_deg", "dW_D_dtheta0_deg", "dU_el_dtheta0_deg"} <= set(d["results"])
