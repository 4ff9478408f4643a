"""scalebeam kinematics: the JSON object, and bad input as one line with exit code 2."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from scalebeam_sym.evaluators import reference as ref
from scalebeam_sym.evaluators.backends import get_backend
from scalebeam_sym.cli.app import main
from scalebeam_sym.numerics.roots import psi_lock

KEYS = {"eta", "psi_lock", "backend", "psi", "theta", "dtheta_dpsi", "rbar", "drbar_dpsi",
        "notes"}


def _strict_json(text: str):
    def bad(token):
        raise ValueError(f"non-JSON number {token} in output")

    return json.loads(text, parse_constant=bad)


def _run(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize("backend_name", ["numpy", "c"])
def test_json_object(capsys, backend_name):
    psis = [0.0, 1e-9, -0.05, 0.1, 0.2]
    rc, out, err = _run(capsys, ["kinematics", "--eta", "5", "--psi", *map(str, psis),
                                 "--backend", backend_name, "--json"])
    assert rc == 0, err
    res = _strict_json(out)
    assert set(res) == KEYS
    assert res["eta"] == 5.0 and res["psi"] == psis
    assert res["psi_lock"] == psi_lock(5.0)
    # C may fall back to NumPy without a compiler (with a notice); the key says which ran
    assert res["backend"] in ("numpy", backend_name)
    be = get_backend(res["backend"])
    th, dth, rb, drb = be.kinematics(np.array(psis), 5.0)
    assert res["theta"] == th.tolist() and res["dtheta_dpsi"] == dth.tolist()
    assert res["rbar"] == rb.tolist() and res["drbar_dpsi"] == drb.tolist()
    assert res["notes"] == []
    for key, value in zip(("theta", "rbar"), (res["theta"][3], res["rbar"][3])):
        assert value == pytest.approx(float(ref.reference(key, 0.1, 5.0)), rel=1e-14)
    assert all(isinstance(v, float) for k in ("theta", "dtheta_dpsi", "rbar", "drbar_dpsi")
               for v in res[k])


def test_json_null_only_where_undefined_with_a_note(capsys):
    pl = psi_lock(5.0)
    edge = float(np.nextafter(pl, 0))  # one ulp below locking: 1 − ηψcos(ψ/2) rounds to 0
    rc, out, err = _run(capsys, ["kinematics", "--eta", "5", "--psi", "0.1", repr(edge),
                                 "--json"])
    assert rc == 0, err
    res = _strict_json(out)
    for key in ("theta", "dtheta_dpsi", "rbar", "drbar_dpsi"):
        assert res[key][0] is not None
    nulls = [k for k in ("theta", "dtheta_dpsi", "rbar", "drbar_dpsi") if res[k][1] is None]
    assert len(res["notes"]) == len(nulls)
    for k, note in zip(nulls, res["notes"]):
        assert k in note and "psi_lock" in note
    assert res["theta"][1] == pytest.approx(np.pi / 2 - pl / 2, abs=1e-7)


def test_table_output(capsys):
    rc, out, err = _run(capsys, ["kinematics", "--eta", "1.5", "--psi", "0.1", "-0.2"])
    assert rc == 0 and err == ""
    lines = out.strip().splitlines()
    assert lines[0].startswith("eta = 1.5") and "psi_lock" in lines[0]
    assert len(lines) == 4


BAD = [
    (["--eta", "1", "--psi", "0.1"], "eta"),
    (["--eta", "0.5", "--psi", "0.1"], "eta"),
    (["--eta", "-2", "--psi", "0.1"], "eta"),
    (["--eta", "nan", "--psi", "0.1"], "eta"),
    (["--eta", "inf", "--psi", "0.1"], "eta"),
    (["--eta", "5", "--psi", "0.3"], "psi"),                      # ψ > ψ_lock
    (["--eta", "5", "--psi", repr(psi_lock(5.0))], "psi"),        # ψ = ψ_lock
    (["--eta", "5", "--psi", "0.1", "-0.25"], "psi"),             # |ψ| > ψ_lock
    (["--eta", "5", "--psi", "nan"], "psi"),
    (["--eta", "5", "--psi", "-inf"], "psi"),
    (["--eta", "five", "--psi", "0.1"], "eta"),
    (["--eta", "5"], "psi"),
    (["--eta", "5", "--psi", "0.1", "--backend", "fortran"], "backend"),
]


@pytest.mark.parametrize("args,key", BAD)
def test_bad_input_is_one_line_and_exit_2(capsys, args, key):
    rc, out, err = _run(capsys, ["kinematics", *args, "--json"])
    assert rc == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("scalebeam: error: ") and key in lines[0]
    assert "Traceback" not in err


def test_out_of_range_message_names_value_and_range(capsys):
    rc, _, err = _run(capsys, ["kinematics", "--eta", "5", "--psi", "0.3"])
    assert rc == 2
    assert "0.3" in err and "psi_lock" in err and repr(psi_lock(5.0))[:10] in err


def test_real_subprocess():
    ok = subprocess.run([sys.executable, "-m", "scalebeam_sym", "kinematics", "--eta", "5",
                         "--psi", "0.1", "--json"], capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    res = _strict_json(ok.stdout)
    assert set(res) == KEYS and res["psi"] == [0.1]
    bad = subprocess.run([sys.executable, "-m", "scalebeam_sym", "kinematics", "--eta", "0.9",
                          "--psi", "0.1", "--json"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and bad.stdout == ""
    assert len(bad.stderr.strip().splitlines()) == 1 and "Traceback" not in bad.stderr
