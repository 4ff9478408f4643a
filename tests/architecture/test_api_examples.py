"""Every public name (``sb.__all__``) has an example that runs, and its docstring says
the units of what it takes and gives.

The example is either in the name's docstring (``WITH_EXAMPLES``: run here as a doctest,
none of it skipped, some of it printing a value) or a test of this file
(``EXAMPLE_TESTS``: the constants, whose docstring is their type's, and the names whose
example needs data, a directory or a figure around it).  A public name with neither
fails :func:`test_every_public_name_has_an_example`.

The units check is light: a docstring that takes or gives physical quantities says
"SI", "unit(s)", "dimensionless" or names a unit (rad, s, m, Pa, ...).  The names that
take and give none (a result to write or draw, the paper's parts) are listed in
``NO_QUANTITIES`` with what they take and give instead, and none of them may take an
argument named after a model parameter.
"""
from __future__ import annotations

import doctest
import inspect
import json
import re
import types

import numpy as np
import pytest
import sympy as sp

import scalebeam_sym as sb

#: names whose docstring must hold an example that runs here
WITH_EXAMPLES = ["run", "sweep", "sensitivities", "design", "compare", "Scene", "explain_law",
                 "load_scene", "keys", "scene_template", "Model", "get_backend", "manifest",
                 "psi_lock", "psi_engage", "ModelDomainError", "kinematics", "rheology",
                 "energies", "effects", "groups", "moment"]

#: names whose example is a test of this file: name → that test
EXAMPLE_TESTS = {
    "fit": "test_example_fit_recovers_a_parameter_from_a_run",
    "save": "test_example_save_writes_the_files_of_a_run",
    "figure": "test_example_figure_of_a_run",
    "check_paper": "test_example_check_paper_gives_verdicts_with_values",
    "LOADS": "test_example_loads_and_the_units_of_their_results",
    "EFFECTS": "test_example_effects_and_their_energies",
    "GROUPS": "test_example_groups_and_their_units",
    "PARAMS": "test_example_params_with_units_and_defaults",
    "SYMBOLS": "test_example_symbols_are_the_params_as_sympy",
}

#: public callables that take and give no physical quantity: name → what they do instead
NO_QUANTITIES = {
    "save": "takes a result and a directory, gives the paths of the files it wrote",
    "figure": "takes a result, gives a matplotlib Figure (its axis labels carry the units)",
    "check_paper": "takes the names of the paper's parts, gives verdicts",
}

#: what counts as saying a unit
UNITS = re.compile(r"\bSI\b|\bunits?\b|\bdimensionless\b"
                   r"|\[(?:rad|rad/s|s|m|Pa|1)\]"
                   r"|\b(?:rad/s|rad|Pa s|Pa|J/m|N m|m/s|m²|deg|degrees)\b"
                   r"|\bin (?:s|m)\b")


def _doctests(name):
    obj = getattr(sb, name)
    finder = doctest.DocTestFinder(recurse=False)
    return finder.find(obj, name, globs={name.split(".")[-1]: obj, obj.__name__: obj})


def _own_doc(name) -> str:
    obj = getattr(sb, name)
    return inspect.getdoc(obj) or "" if callable(obj) or isinstance(obj, types.ModuleType) \
        else ""


# ------------------------------------------------------------------ completeness
def test_every_public_name_has_an_example():
    public = set(sb.__all__)
    both = set(WITH_EXAMPLES) & set(EXAMPLE_TESTS)
    assert not both, f"an example in the docstring and one in a test: {sorted(both)}"
    missing = [n for n in sb.__all__ if n not in WITH_EXAMPLES and n not in EXAMPLE_TESTS]
    assert not missing, (f"public names without an example (a doctest in the docstring, "
                         f"listed in WITH_EXAMPLES, or a test listed in EXAMPLE_TESTS): "
                         f"{missing}")
    stale = (set(WITH_EXAMPLES) | set(EXAMPLE_TESTS) | set(NO_QUANTITIES)) - public
    assert not stale, f"listed here but not public: {sorted(stale)}"
    tests = {n for n, f in globals().items() if n.startswith("test_") and callable(f)}
    absent = {n: t for n, t in EXAMPLE_TESTS.items() if t not in tests}
    assert not absent, f"EXAMPLE_TESTS names tests this file does not have: {absent}"


def test_the_completeness_check_fails_on_a_new_name(monkeypatch):
    monkeypatch.setattr(sb, "__all__", [*sb.__all__, "brand_new"])
    with pytest.raises(AssertionError, match="brand_new"):
        test_every_public_name_has_an_example()


# ----------------------------------------------------------------- docstring examples
@pytest.mark.parametrize("name", WITH_EXAMPLES)
def test_the_docstring_example_runs(name):
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = _doctests(name)
    examples = [ex for t in tests for ex in t.examples]
    assert examples, f"{name} has no example"
    assert not [ex.source for ex in examples if ex.options.get(doctest.SKIP)], \
        f"{name}: an example of WITH_EXAMPLES runs, none is skipped"
    assert any(ex.want.strip() for ex in examples), \
        f"{name}: the example shows no value, so it cannot fail on a wrong one"
    for t in tests:
        runner.run(t)
    result = runner.summarize(verbose=False)
    assert result.attempted > 0 and result.failed == 0, name


@pytest.mark.parametrize("name", [n for n in sb.__all__ if callable(getattr(sb, n))])
def test_every_public_callable_says_what_it_does(name):
    doc = (getattr(sb, name).__doc__ or "").strip()
    assert len(doc) > 40, f"{name} has no docstring worth the name"


# ----------------------------------------------------------------------------- units
@pytest.mark.parametrize("name", [n for n in sb.__all__
                                  if _own_doc(n) and n not in NO_QUANTITIES])
def test_the_docstring_says_its_units(name):
    assert UNITS.search(_own_doc(name)), (
        f"{name}: its docstring says no unit (SI, unit, dimensionless, rad, s, m, Pa, "
        f"...); if it takes and gives no physical quantity, say so in NO_QUANTITIES")


@pytest.mark.parametrize("name", sorted(NO_QUANTITIES))
def test_a_name_without_quantities_takes_no_model_parameter(name):
    params = set(inspect.signature(getattr(sb, name)).parameters)
    assert not params & set(sb.PARAMS), (name, params & set(sb.PARAMS))


def test_the_units_check_tells_a_unit_from_prose():
    assert UNITS.search("theta0 in rad") and UNITS.search("RED is dimensionless")
    assert UNITS.search("values are SI") and UNITS.search("tau_f in s")
    assert not UNITS.search("The scene's load and its result, as the command writes it.")


# ----------------------------------------------------------- examples that are tests
def test_example_fit_recovers_a_parameter_from_a_run():
    # M̄(ψ) of a Carreau film with power index m = 0.8 (dimensionless), psi in rad; the
    # fit starts from m = 1.2 and gives 0.8 back
    truth = sb.load_scene("ramp_carreau").replace(m=0.8)
    r = sb.run(truth, backend="numpy")
    data = {"psi": r.curves["psi"], "Mbar": r.curves["Mbar"]}
    f = sb.fit("ramp_carreau", data, free=["m"], start={"m": 1.2}, backend="numpy")
    assert f.converged
    assert round(f.estimates["m"], 8) == 0.8
    assert f.residual_rms < 1e-12


def test_example_save_writes_the_files_of_a_run(tmp_path):
    r = sb.run("default", backend="numpy")
    paths = sb.save(r, tmp_path / "out")
    assert sorted(p.name for p in paths) == ["default.csv", "default.json", "default.png"]
    written = json.loads((tmp_path / "out" / "default.json").read_text())
    assert round(written["RED"], 6) == 0.144371   # dimensionless, as sb.run gives it
    header = (tmp_path / "out" / "default.csv").read_text().splitlines()[0]
    assert header.startswith("psi,Mbar")
    assert (tmp_path / "out" / "default.png").read_bytes()[:4] == b"\x89PNG"


def test_example_figure_of_a_run():
    from matplotlib.figure import Figure

    fig = sb.figure(sb.run("default", backend="numpy"))
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    assert "dimensionless" in ax.get_ylabel()     # M̄
    x, y = ax.lines[0].get_data()                 # psi/pi against M̄
    assert round(float(x[-1]) * np.pi, 6) == 0.18  # psi_end = 0.18 rad
    assert round(float(y[-1]), 4) == 2.8483


def test_example_check_paper_gives_verdicts_with_values():
    r = sb.check_paper(["claims"], quick=True)
    entries = {e["id"]: e for e in r.to_dict()["entries"]}
    assert sum(r.counts.values()) == len(entries) > 0
    lock = entries["psi_lock_1_over_eta"]        # psi_lock (rad) against 1/eta
    assert lock["verdict"] == "agrees"
    i = lock["measured"]["eta"].index(2.0)
    assert round(lock["measured"]["psi_lock"][i], 6) == 0.517197
    width = entries["no_width_needed"]["measured"]   # RED is dimensionless
    assert width["RED_b7"] == width["RED_b14"] and round(width["RED_b7"], 6) == 0.144371


def test_example_loads_and_the_units_of_their_results():
    assert list(sb.LOADS) == ["ramp", "sine", "free", "forced"]
    assert sb.LOADS["ramp"].quantities == ("RED", "W_D", "U_el")
    sine = {q.name: q.unit for q in sb.LOADS["sine"].schema.quantities}
    assert (sine["omega_n"], sine["T_n"], sine["loss_factor"]) == ("rad/s", "s", "1")
    free = {q.name: q.unit for q in sb.LOADS["free"].schema.quantities}
    assert free["amplitude"] == "rad"


def test_example_effects_and_their_energies():
    S = sb.SYMBOLS
    bending = sb.EFFECTS["bending"]
    assert (bending.kind, bending.engaged_only) == ("stored", False)
    # J/m: ½ E_B I_B ψ²/d² with I_B = b H³/12
    expected = S["E_B"] * S["b"] * S["H"]**3 / 12 * S["psi"]**2 / (2 * S["d"]**2)
    assert sp.simplify(bending.energy() - expected) == 0
    assert sb.EFFECTS["fluid_newtonian"].groups == ("tau_f",)   # tau_f in s


def test_example_groups_and_their_units():
    # the built-in groups (a model change may add others: they are the registry's)
    assert {n: sb.GROUPS[n].unit for n in ("K_s", "tau_f", "tau_c", "mu_ratio")} == \
        {"K_s": "1", "tau_f": "s", "tau_c": "s", "mu_ratio": "1"}
    assert all(g.unit for g in sb.GROUPS.values())
    # K_s at the defaults (SI) is the value the default scene resolves
    at = {sb.SYMBOLS[p]: sb.PARAMS[p].default for p in ("C_B", "L", "D", "n", "H", "d")}
    K_s = float(sb.GROUPS["K_s"].definition.subs(at))
    assert round(K_s, 6) == 0.17815
    assert K_s == pytest.approx(sb.load_scene("default").resolve()["K_s"], rel=1e-14)


def test_example_params_with_units_and_defaults():
    mu0 = sb.PARAMS["mu0"]
    assert (mu0.unit, mu0.default, mu0.meaning) == ("Pa s", 1.0, "zero-shear viscosity")
    assert (sb.PARAMS["psi"].unit, sb.PARAMS["E_B"].unit, sb.PARAMS["eta"].unit) == \
        ("rad", "Pa", "1")
    assert all(p.unit for p in sb.PARAMS.values())   # every parameter states its unit


def test_example_symbols_are_the_params_as_sympy():
    assert set(sb.SYMBOLS) == set(sb.PARAMS)
    psi = sb.SYMBOLS["psi"]
    assert isinstance(psi, sp.Symbol) and str(psi) == "psi"
    # theta(psi) of the kinematics at psi = 0.1 rad, eta = 5: 0.4729 rad
    theta = sb.kinematics.theta.subs({psi: 0.1, sb.SYMBOLS["eta"]: 5.0})
    assert round(float(theta), 4) == 0.4729
