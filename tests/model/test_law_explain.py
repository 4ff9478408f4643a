"""What ``explain_law`` finds in a law: its limits at rest against the 50-digit
reference of the law written plainly, its series branches' switch rates against an
independent bisection in mpmath, its singular rates; and the command that prints it."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import scalebeam_sym as sb
from law_cases import LAWS, reference, switch_rates
from scalebeam_sym.cli.app import main
from scalebeam_sym.model.custom_law import CustomLawError
from scalebeam_sym.model.law_explain import explain, explanation_text

#: the 50-digit limits rounded to double, against SymPy's limit evaluated in double
TOL = 1e-14


@pytest.mark.parametrize("name", list(LAWS))
def test_the_limits_at_rest_are_the_plain_laws(name):
    text, values = LAWS[name]
    e = explain(text, values)
    for what, got in (("mu", e["viscosity_at_rest"]["value"]),
                      ("tau", e["stress_at_rest"]["value"])):
        (want,) = reference(name, [0.0], what)
        if math.isinf(want):
            assert got == math.inf, (name, what, got)
        else:
            assert got is not None and abs(got - want) <= TOL * max(abs(want), 1.0), \
                (name, what, got, want)


@pytest.mark.parametrize("name", [n for n in LAWS if "Papanastasiou" in n or "HBP" in n
                                  or "tanh" in n])
def test_the_series_branches_switch_where_the_first_omitted_term_is_2_to_the_minus_53(name):
    text, values = LAWS[name]
    got = sorted(b["below_rate"] for b in explain(text, values)["series_branches"])
    want = sorted(switch_rates(name))
    assert got and len(got) == len(want)
    assert np.allclose(got, want, rtol=1e-6), (got, want)


def test_a_pole_is_found_at_its_rate_and_a_complex_one_is_left_out():
    e = explain("mu0*(1 + 1/abs(gamma_dot - c_fl))", {"mu0": 1.0, "c_fl": 10.0})
    assert [s["value"] for s in e["singular_rates"]] == [10.0]
    # Cross's (-1)**(1/m)/Lambda is not a real rate
    text, values = LAWS["Cross"]
    assert explain(text, values)["singular_rates"] == []


def test_a_law_that_does_not_parse_is_the_usual_error():
    with pytest.raises(CustomLawError, match="fluid.viscosity"):
        explain("mu0*(", {"mu0": 1.0})


def test_the_text_names_how_the_law_enters_and_its_limits():
    text, values = LAWS["Bingham"]
    lines = explanation_text(explain(text, values))
    assert any(ln.startswith("enters through: the stress") for ln in lines)
    assert "tau -> tau_y = 2 Pa" in "\n".join(lines)


def test_the_command_prints_it_runs_nothing_and_refuses_a_scene_without_a_law(
        tmp_path, capsys):
    text, values = LAWS["Bingham"]
    scene = tmp_path / "b.toml"
    scene.write_text('[fluid]\nmodel = "custom"\nviscosity = "' + text + '"\n'
                     + "".join(f"{k} = {v!r}\n" for k, v in values.items()))
    assert main(["run", str(scene), "--explain-law"]) == 0
    out = capsys.readouterr().out
    assert "at rest:" in out and "W_D" not in out  # no run
    assert main(["run", str(scene), "--explain-law", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["stress_at_rest"] == {"expression": "tau_y", "value": 2.0}
    assert d["viscosity_at_rest"]["value"] is None  # inf is JSON's null, "oo" says so
    assert main(["run", "default", "--explain-law"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no law of its own" in err[0]


def test_the_python_api_takes_a_scene_too(tmp_path):
    text, values = LAWS["Cross"]
    scene = {"fluid": {"model": "custom", "viscosity": text, **values}}
    assert sb.explain_law(scene) == sb.explain_law(text, values)
