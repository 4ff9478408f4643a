"""Hysteresis loops of sine runs and the damping plots of sweeps (files and contents)."""
from __future__ import annotations

import csv
import io

import numpy as np
import pytest

from scalebeam_sym.cli.app import main
from scalebeam_sym.loads.loop import loop_area
from scalebeam_sym.analysis.run import run

FILM = {"effects": ["bending", "scales", "fluid"], "scales": {"theta0_deg": 4.0},
        "load": {"kind": "sine", "omega_ratio": 1.0}}


def test_loop_marks_the_engagement_jump_and_sums_its_parts():
    r = run(FILM, backend="numpy")
    cols = r.tables["loop"]
    parts = [k for k in cols if k.startswith("Mbar_")]
    assert {"Mbar_bending", "Mbar_scales", "Mbar_fluid"} == set(parts)
    assert np.array_equal(cols["Mbar"], sum(cols[k] for k in parts))
    on = cols["engaged"] > 0
    flips = np.flatnonzero(np.diff(on.astype(int)))
    assert len(flips) == 2  # engagement on the rise, release on the fall
    for k in flips:  # both sides of each jump sit at the same ψ = ψ_e
        assert cols["psi"][k] == cols["psi"][k + 1]
        assert cols["psi"][k] == r.scalars["psi_engage"]
    # the film's force jumps there (ψ̇ ≠ 0 at engagement)
    assert all(abs(cols["Mbar_fluid"][k + 1] - cols["Mbar_fluid"][k]) > 0 for k in flips)


def test_loop_area_converges_to_the_cycle_work():
    # the trapezoid area of the sampled loop approaches W_cycle at second order
    errs = []
    for n in (200, 400, 800):
        r = run({**FILM, "output": {"points": n}}, backend="numpy")
        errs.append(abs(loop_area(r.tables["loop"]) - r.scalars["W_cycle"]))
    assert errs[1] < errs[0] / 3 and errs[2] < errs[1] / 3


def test_run_out_writes_the_loop(tmp_path):
    scene = tmp_path / "kv.toml"
    scene.write_text('effects = ["bending", "kelvin_voigt"]\n[beam]\ntau_B = 0.05\n'
                     '[load]\nkind = "sine"\nomega_ratio = 2.0\n')
    assert main(["run", str(scene), "--out", str(tmp_path / "o"), "--backend", "numpy"]) == 0
    text = (tmp_path / "o" / "kv_loop.csv").read_text()
    rows = list(csv.DictReader(io.StringIO(text)))
    assert set(rows[0]) == {"phi", "psi", "psidot", "engaged", "Mbar", "Mbar_bending",
                            "Mbar_kelvin_voigt_bending"}
    assert (tmp_path / "o" / "kv_loop.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("vary", ["omega_ratio=0.01:100:9:log", "amplitude=0.02:0.18:5"])
def test_sweep_out_writes_the_damping_plot(tmp_path, vary):
    assert main(["sweep", "sine", "--vary", vary, "--out", str(tmp_path),
                 "--backend", "numpy"]) == 0
    assert (tmp_path / "sine_damping.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    header = (tmp_path / "sine_sweep.csv").read_text().splitlines()[0].split(",")
    for k in ("loss_factor", "tan_delta", "M_storage", "M_loss", "zeta_eq", "SDC", "U_max",
              "loss_factor_error", "tan_delta_error"):
        assert k in header


def test_damping_path_keeps_sympy_out():
    # run, measures, loops and a sweep of the viscous substrate read only the manifest
    import subprocess
    import sys

    code = ("import sys, json; from scalebeam_sym.analysis.run import run; "
            "from scalebeam_sym.sweeps.driver import sweep; "
            "raw = {'effects': ['bending', 'scales', 'kelvin_voigt'], "
            "'beam': {'tau_B': 0.01}, 'load': {'kind': 'sine', 'omega_ratio': 1.0}}; "
            "r = run(raw, backend='numpy'); sweep(raw, {'amplitude': [0.05, 0.1, 0.15]}, "
            "backend='numpy'); print(json.dumps(['sympy' in sys.modules, "
            "r.scalars['loss_factor'] > 0]))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[false, true]"
