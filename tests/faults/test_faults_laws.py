"""Fault injection on a scene's viscosity law: texts too large, too deep or nested too
deep in calls, laws that are zero, infinite or NaN where the film is at rest, and a
damaged cache entry.

A refusal comes from the parser (or a check at rest) before any derivation: the scene
load raises the typed error and the law cache holds nothing afterwards, so no SymPy
derivation or compile ran.  A damaged entry is derived again, never loaded.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from scalebeam_sym.errors import InputError
from scalebeam_sym.model.custom_law import (MAX_CALL_DEPTH, MAX_CALLS, MAX_NODES,
                                             MAX_RATE_USES, MAX_TEXT_LENGTH)
from scalebeam_sym.scene.scene import load_scene


def nest(fn: str, depth: int, inner: str) -> str:
    return f"{fn}(" * depth + inner + ")" * depth


#: law text -> a fragment of its one-line refusal
REFUSED = {
    "0*mu0": "not positive and finite at gamma_dot = 0 1/s (value 0)",
    "mu0 - mu0 - 1": "not positive and finite at gamma_dot = 0 1/s (value -1)",
    # the stress, not the viscosity, must be finite at rest: mu0/gamma_dot (a constant
    # stress) runs, and a stress that diverges at rest is refused
    "mu0/gamma_dot**2": "the stress mu*gamma_dot is not finite at gamma_dot = 0 1/s "
                        "(mu = inf, tau = inf)",
    "mu0/sqrt(gamma_dot)/gamma_dot": "the stress mu*gamma_dot is not finite at gamma_dot = 0",
    "log(gamma_dot)": "not positive and finite at gamma_dot = 0 1/s",
    "sqrt(gamma_dot - mu0)": "not positive and finite at gamma_dot = 0 1/s",
    nest("exp", MAX_CALL_DEPTH, "mu0 + 1000"): "(mu = inf, tau = nan)",
    nest("tanh", MAX_CALL_DEPTH + 1, "mu0 + gamma_dot"): f"nested more than {MAX_CALL_DEPTH}",
    nest("tanh", 60, "mu0 + gamma_dot"): f"nested more than {MAX_CALL_DEPTH}",
    "".join(["where(gamma_dot < 1, "] * (MAX_CALL_DEPTH + 1)) + "mu0"
    + ", mu0)" * (MAX_CALL_DEPTH + 1): "nested more than",
    "+".join(["mu0"] * (MAX_NODES + 1)): "the expression is too large",
    # within the node limit, yet 60 to 110 s of derivation each before the call and
    # rate-use bounds
    "+".join(f"tanh(mu0*gamma_dot+{k})" for k in range(1, 18)):
        f"more than {MAX_CALLS} function calls",
    "*".join(f"(mu0 + gamma_dot**{k})" for k in range(1, 18)):
        f"gamma_dot used more than {MAX_RATE_USES} times",
    "mu0" + " + gamma_dot" * (MAX_TEXT_LENGTH // 12 + 1): f"at most {MAX_TEXT_LENGTH}",
}


@pytest.fixture
def empty_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SCALEBEAM_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.mark.parametrize("text", list(REFUSED), ids=lambda t: t[:40])
def test_a_law_is_refused_before_any_derivation(text, empty_cache):
    with pytest.raises(InputError) as info:
        load_scene({"fluid": {"model": "custom", "viscosity": text, "mu0": 1.0}})
    line = str(info.value)
    assert line.startswith("fluid.viscosity") and "\n" not in line and len(line) < 300
    assert REFUSED[text] in line, line
    assert not (empty_cache / "laws").exists()


def test_the_call_depth_limit_counts_calls_not_parentheses():
    from scalebeam_sym.model.custom_law import parse_viscosity

    # as deep as allowed, and deep parentheses, parse
    parse_viscosity(nest("tanh", MAX_CALL_DEPTH, "mu0 + gamma_dot"), {"mu0": 1.0})
    parse_viscosity("(" * 60 + "mu0" + ")" * 60, {"mu0": 1.0})
    # calls side by side are not nested: as many as allowed, in three nests of two
    parse_viscosity(" + ".join([nest("exp", 2, "-gamma_dot")] * (MAX_CALLS // 2)),
                    {"mu0": 1.0})
    with pytest.raises(InputError, match=f"more than {MAX_CALLS} function calls"):
        parse_viscosity(" + ".join([nest("exp", 2, "-gamma_dot")] * (MAX_CALLS // 2))
                        + " + exp(-gamma_dot)", {"mu0": 1.0})


def test_a_law_refused_from_the_command_line_is_one_line_exit_2(tmp_path):
    scene = tmp_path / "law.toml"
    scene.write_text('[fluid]\nmodel = "custom"\nviscosity = "%s"\nmu0 = 1.0\n'
                     % nest("tanh", 60, "mu0 + gamma_dot"))
    env = {**os.environ, "SCALEBEAM_CACHE": str(tmp_path / "cache")}
    proc = subprocess.run([sys.executable, "-m", "scalebeam_sym", "run", str(scene)],
                          capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "nested more than" in proc.stderr
    assert not proc.stdout and not (tmp_path / "cache" / "laws").exists()


@pytest.mark.slow
@pytest.mark.parametrize("damage", ["empty", "not json", "a list", "missing", "wrong hash"])
def test_a_damaged_record_of_a_law_entry_is_derived_again(tmp_path, monkeypatch, damage):
    from scalebeam_sym.evaluators import laws

    monkeypatch.setenv("SCALEBEAM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", "/nonexistent-cc")  # the NumPy module is what is checked here
    monkeypatch.setattr(laws, "_LOADED", {})
    text, values = "mu0*(1 + gamma_dot)", {"mu0": 2.0}
    first = laws.ensure("fluid", text, values)
    (entry,) = (tmp_path / "cache" / "laws").iterdir()
    record = entry / "record.json"
    if damage == "empty":
        record.write_text("")
    elif damage == "not json":
        record.write_text("{not json")
    elif damage == "a list":
        record.write_text("[]")
    elif damage == "missing":
        record.unlink()
    else:
        body = json.loads(record.read_text())
        body["numpy_law.py"] = "0" * 64
        record.write_text(json.dumps(body))
    # and code that must never run if the entry were loaded unverified
    code = entry / "numpy_law.py"
    code.write_text(code.read_text() + "\nraise SystemExit('unverified code ran')\n")
    monkeypatch.setattr(laws, "_LOADED", {})
    again = laws.ensure("fluid", text, values)
    assert "unverified" not in code.read_text()
    assert json.loads(record.read_text())["numpy_law.py"] != "0" * 64
    import numpy as np

    rate = np.array([0.0, 3.0])

    def mu(law):
        fn = law.overlay.functions[law.function]
        args = {"mu0": 2.0, fn["args"][0]: rate}
        return np.asarray(law.overlay.numpy[law.function](**args))

    np.testing.assert_array_equal(mu(first), mu(again))
    np.testing.assert_array_equal(mu(again), [2.0, 8.0])
