"""The library speaks Python, the command line its own words.

Every text grammar is read in ``scalebeam_sym.cli.grammar`` (and nowhere else); the
library takes numbers, arrays, dicts and tuples and refuses the text forms with a typed
error saying what to pass; its errors carry ``argument``, ``key``, ``value`` and
``valid`` and name no flag, which the CLI's one line puts back.  The scanner reads the
flags from the argparse parsers the CLI builds and is checked on planted code first.
"""
from __future__ import annotations

import ast
import pickle
import re
from pathlib import Path

import numpy as np
import pytest

from scalebeam_sym.analysis.fitting import fit
from scalebeam_sym.cli import grammar as g
from scalebeam_sym.cli.app import COMMANDS, build_parser, flag_map, main, render_error
from scalebeam_sym.errors import CannotRun, InputError
from scalebeam_sym.scene.scene import SceneError
from scalebeam_sym.studies.design import design
from scalebeam_sym.sweeps.driver import sweep
from scalebeam_sym.sweeps.grid import prepare

ROOT = Path(__file__).resolve().parents[2]
LIB = ROOT / "scalebeam_sym"
DATA = {"psi": [0.01, 0.05, 0.1], "Mbar": [0.05, 0.3, 0.8], "psidot": [1.0, 1.0, 1.0]}


# ----------------------------------------------------------------------- grammar
def test_a_sweep_axis_in_text():
    assert g.parse_vary("psidot=0.1:10:3:log")[0] == "psidot"
    np.testing.assert_allclose(g.parse_vary("psidot=0.1:10:3:log")[1], [0.1, 1.0, 10.0],
                               rtol=1e-15)
    name, values, log = g.parse_vary("eta=3:7:3")
    assert (name, values.tolist(), log) == ("eta", [3.0, 5.0, 7.0], False)
    with pytest.raises(InputError, match="linear spacing unless :log"):
        g.parse_vary("eta=3:7:3:lin")  # one spelling per meaning: linear is the default
    assert g.parse_vary(" eta = 3, 4.5 ,6")[1].tolist() == [3.0, 4.5, 6.0]
    vary, log = g.parse_grid(["eta=3:7:3", "delta_L=1e-4:1e-2:3:log"])
    assert list(vary) == ["eta", "delta_L"] and log == ("delta_L",)
    with pytest.raises(InputError, match="given twice"):
        g.parse_grid(["eta=3:7:3", "eta=1:2:2"])


@pytest.mark.parametrize("text, valid", [
    ("eta", g.VARY_FORM), ("eta=3:7", g.VARY_FORM), ("eta=3:7:x", g.VARY_FORM),
    ("eta=3:7:3:loog", g.VARY_FORM), ("eta=3:inf:3", g.VARY_FORM),
    ("eta=3:7:0", "[1, 1e+07]"), ("eta=0:7:3:log", "START > 0 and STOP > 0"),
    ("eta=3,x", "a finite number"), ("=3:7:3", g.VARY_FORM)])
def test_a_bad_sweep_axis_is_a_typed_error(text, valid):
    with pytest.raises(InputError) as e:
        g.parse_vary(text)
    assert e.value.valid == valid and e.value.value is not None
    assert str(e.value).startswith("--vary ") and "\n" not in str(e.value)


def test_the_two_lower_upper_forms_share_one_reader():
    assert g.parse_bounds("eta=2:10") == ("eta", (2.0, 10.0))
    assert g.parse_design_vary(["eta=2:10", "theta0_deg = 0 : 55"]) == {
        "eta": (2.0, 10.0), "theta0_deg": (0.0, 55.0)}
    assert g.parse_fit_bounds(["m=0.2:3,Lambda=:1", "l=0.01:"]) == {
        "m": (0.2, 3.0), "Lambda": (None, 1.0), "l": (0.01, None)}
    for bad in ("eta=:10", "eta=2:", "eta=2:10:3", "eta=2", "eta=a:3", "2:10"):
        with pytest.raises(InputError, match="KEY=LOWER:UPPER|not a number"):
            g.parse_bounds(bad)
    with pytest.raises(InputError) as e:
        g.parse_fit_bounds(["m=nan:3"])
    assert e.value.valid == "a finite number" and e.value.value == "nan"
    with pytest.raises(InputError, match="given twice"):
        g.parse_fit_bounds(["m=0.2:3", "m=0.3:2"])
    with pytest.raises(InputError, match="given twice"):
        g.parse_design_vary(["eta=2:10", "eta=3:4"])


def test_targets_values_constraints_and_names():
    assert g.parse_target("RED=0.3") == ("RED", 0.3)
    assert g.parse_values(["m=0.5,Lambda=0.2"], "--start") == {"m": 0.5, "Lambda": 0.2}
    assert g.parse_constraint(" U_el >= 5e-2 ") == ("U_el", ">=", 0.05)
    assert g.parse_names(" m, ,Lambda ") == ["m", "Lambda"]
    for bad in ("RED", "RED=", "RED=nan", "RED=0.3=4", "=0.3"):
        with pytest.raises(InputError):
            g.parse_target(bad)
    with pytest.raises(InputError, match="not a number"):
        g.parse_values(["m=abc"], "--start")
    # numbers are read, never evaluated
    for text in ("__import__('os')", "1+1", "2**10"):
        with pytest.raises(InputError, match="not a number"):
            g.parse_number(text, "x")


# ----------------------------------------------- the library refuses the text forms
def _refused(call, argument, fragment):
    with pytest.raises(InputError) as e:
        call()
    exc = e.value
    assert exc.argument == argument and fragment in str(exc), str(exc)
    assert "\n" not in str(exc) and "--" not in str(exc)
    return exc


def test_the_library_refuses_text_with_what_to_pass():
    exc = _refused(lambda: sweep(None, ["eta=3:7:5"]), "vary", "not a mapping")
    assert "scalebeam_sym.cli.grammar.parse_grid" in exc.hint
    exc = _refused(lambda: sweep(None, {"eta": "3:7:5"}), "vary", "is text")
    assert exc.key == "eta" and exc.value == "3:7:5" and "1-D values" in exc.valid
    _refused(lambda: sweep(None, {"eta": [[3.0, 4.0]]}), "vary", "1-D")
    _refused(lambda: sweep(None, {"eta": [3.0]}, gradients="eta,l"), "gradients", "is text")
    kw = dict(maximize="RED", vary={"theta0_deg": (0.0, 55.0)})
    exc = _refused(lambda: design("default", **{**kw, "constraints": ["U_el>=0.05"]}),
                   "constraints", "('U_el', '>=', 0.05)")
    assert "parse_constraint" in exc.hint
    _refused(lambda: design("default", vary=kw["vary"], target="RED=0.3"), "target",
             "('RED', 0.3)")
    exc = _refused(lambda: design("default", maximize="RED", vary={"eta": "2:10"}), "vary",
                   "is text")
    assert exc.key == "eta" and "parse_design_vary" in exc.hint
    exc = _refused(lambda: fit("ramp_carreau", DATA, "m,Lambda"), "free", "is text")
    assert exc.value == "m,Lambda"
    exc = _refused(lambda: fit("ramp_carreau", DATA, ["m"], bounds={"m": "0.2:3"}), "bounds",
                   "is text")
    assert exc.key == "m" and "parse_fit_bounds" in exc.hint
    _refused(lambda: fit("ramp_carreau", DATA, ["m"], start={"m": "0.5"}), "start", "is text")


def test_one_derivatives_keyword_for_fit_and_design():
    for call in (lambda: fit("ramp_carreau", DATA, ["m"], derivatives="2-point"),
                 lambda: design("default", maximize="RED", vary={"theta0_deg": (0, 55)},
                                derivatives="2-point")):
        exc = _refused(call, "derivatives", "'exact', 'difference'")
        assert exc.key == "derivatives" and exc.value == "2-point"
        assert exc.valid == "exact, difference"


# --------------------------------------------- typed errors: key, value, valid, hint
def test_library_errors_carry_key_value_and_valid():
    exc = _refused(lambda: sweep(None, {"eta": [3.0]}, workers=0), "workers", "workers = 0")
    assert (exc.key, exc.value, exc.valid) == ("workers", 0, ">= 1")
    exc = _refused(lambda: sweep(None, {"eta": [3.0]}, chunk_points=0), "chunk_points",
                   "chunk_points = 0")
    assert (exc.key, exc.value, exc.valid) == ("chunk_points", 0, ">= 1")
    exc = _refused(lambda: prepare(None, {"dleta_L": [1.0]}), "vary", "did you mean")
    assert isinstance(exc, SceneError) and exc.key == "dleta_L" and "delta_L" in exc.valid
    exc = _refused(lambda: design("default", maximize="RED", vary={"theta0_deg": (0, 95)}),
                   "vary", "out of range")
    assert (exc.key, exc.value, exc.valid) == ("theta0_deg", 95.0, "[0, 90]")
    exc = _refused(lambda: design("default", maximize="REDD", vary={"theta0_deg": (0, 55)}),
                   "maximize", "not a quantity")
    assert exc.key == "REDD" and exc.valid == "RED, W_D, U_el"
    exc = _refused(lambda: fit("ramp_carreau", DATA, ["m", "foo"]), "free", "'foo'")
    assert exc.key == "foo" and "Lambda" in exc.valid
    exc = _refused(lambda: fit("ramp_carreau", DATA, ["m"], bounds={"m": (0.2, 30)}),
                   "bounds", "out of range")
    assert (exc.key, exc.value) == ("m", 30.0) and "(0, 10]" in exc.valid


def test_the_message_is_one_line_with_the_hint_and_the_fields_survive_pickling():
    exc = InputError("workers = 0 is out of range", argument="workers", key="workers",
                     value=0, valid=">= 1", hint="workers=1 runs here")
    assert str(exc) == "workers = 0 is out of range; workers=1 runs here"
    assert exc.message == "workers = 0 is out of range"
    back = pickle.loads(pickle.dumps(exc))
    assert type(back) is InputError and str(back) == str(exc)
    assert back.fields() == exc.fields() == {"argument": "workers", "key": "workers",
                                             "valid": ">= 1", "hint": "workers=1 runs here",
                                             "value": 0}
    assert InputError("plain").fields() == {} and str(InputError("plain")) == "plain"
    assert InputError("v", value=None).fields() == {"value": None}


# ----------------------------------------------------- the CLI line names the flag
def _sweep_flags():
    parser = build_parser("sweep")
    sub = next(a for a in parser._actions if a.dest == "command").choices["sweep"]
    return sub._defaults["_flags"], sub._defaults["_hints"]


def test_the_cli_maps_an_argument_back_to_its_flag():
    flags, hints = _sweep_flags()
    assert flags["vary"] == "--vary" and flags["chunk_points"] == "--chunk"
    for kw, line in ((dict(workers=0), "--workers = 0 is out of range: valid range >= 1"),
                     (dict(chunk_points=0), "--chunk = 0 is out of range: valid range >= 1")):
        with pytest.raises(InputError) as e:
            sweep(None, {"eta": [3.0]}, **kw)
        assert render_error(e.value, flags, hints) == line
    # a hint's keyword form becomes the flag; a hint the command words itself is replaced
    died = CannotRun("a worker died", hint="workers=1 runs in this process")
    assert render_error(died, flags) == "a worker died; --workers 1 runs in this process"
    exists = InputError("'x' exists", hint="resume=True finishes that sweep, or remove it")
    assert render_error(exists, flags) == "'x' exists; --resume finishes that sweep, or remove it"
    from scalebeam_sym.sweeps.sizes import ZARR_HINT, check_grid_size

    with pytest.raises(InputError) as e:
        check_grid_size([1000, 1000], available=1.0)
    line = render_error(e.value, flags, hints)
    assert line.startswith("--vary: grid 1000 x 1000") and "--out DIR --format zarr" in line
    assert ZARR_HINT in str(e.value) and "--" not in str(e.value)
    # without a command's flags (Python) the message is the library's own
    assert render_error(e.value) == str(e.value)


@pytest.mark.parametrize("argv, line", [
    (["sweep", "--vary", "nokey=1:2:3"], "--vary: 'nokey' cannot be varied"),
    (["sweep", "--vary", "eta=3:4:2", "--gradients", "eta,E_sc"], "--gradients: 'E_sc' is not"),
    (["design", "--maximize", "RED", "--vary", "theta0_deg=0:95"],
     "--vary: theta0_deg = (0, 95): theta0_deg = 95 is out of range: valid range [0, 90]"),
    (["design", "--maximize", "RED", "--vary", "theta0_deg=0:55", "--constraint", "beta>=1"],
     "--constraint: 'beta' is not a quantity of this load"),
    (["design", "--target", "RED=0.3", "--vary", "theta0_deg=0:55", "--starts", "0"],
     "--starts = 0 is out of range: valid range [1, 1000]"),
    (["fit", "ramp_carreau", "DATA", "--free", "m,foo"], "--free: 'foo' is not an input"),
    (["fit", "ramp_carreau", "DATA", "--free", "m", "--bounds", "m=0.2:0.3"],
     "--start: m = 1.25 is outside its bounds [0.2, 0.3]; set the start (--start) or widen "
     "the bounds (--bounds)"),
])
def test_the_cli_line_names_the_flag(argv, line, tmp_path, capsys):
    data = tmp_path / "d.csv"
    data.write_text("psi,Mbar,psidot\n" + "".join(
        f"{p},{m},1\n" for p, m in zip(DATA["psi"], DATA["Mbar"])))
    argv = [str(data) if a == "DATA" else a for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("scalebeam: error: " + line), err


# ------------------------------------- no flag of the commands in the library's text
def cli_flags() -> set[str]:
    """Every long option of every subcommand, read from the parsers the CLI builds."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    out = set()
    for p in sub.choices.values():
        out |= {f for f in flag_map(p).values()}
    return out


#: a command line of the CLI quoted in a text: its flags are the CLI's own words
_COMMAND_LINE = re.compile(r"scalebeam\s+(?:%s)\b[^`\])\n;,]*" % "|".join(
    re.escape(c) for c in sorted(COMMANDS, key=len, reverse=True)))


def _texts(tree: ast.AST):
    """(line, text) of every string literal; an f-string's parts joined, ``{}`` between."""
    parts = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.JoinedStr):
            parts.update(id(v) for v in node.values)
            yield node.lineno, "".join(v.value if isinstance(v, ast.Constant) else "{}"
                                       for v in node.values)
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and \
                id(node) not in parts:
            yield node.lineno, node.value


def flag_literals(source: str, flags: set[str]) -> list[tuple[int, str]]:
    """(line, flag) where a string literal names a flag, except a literal that is the flag
    alone (a word of a command line being built) and a quoted ``scalebeam CMD ...``."""
    pattern = re.compile(r"(?<![\w-])(%s)(?![\w-])" % "|".join(
        re.escape(f) for f in sorted(flags, key=len, reverse=True)))
    found = []
    for line, text in _texts(ast.parse(source)):
        if text.strip() in flags:
            continue
        found += [(line, m.group(1)) for m in pattern.finditer(_COMMAND_LINE.sub("", text))]
    return sorted(found)


def test_the_flags_come_from_the_parsers():
    flags = cli_flags()
    assert {"--vary", "--workers", "--chunk", "--free", "--bounds", "--start", "--target",
            "--maximize", "--constraint", "--starts", "--resume", "--dask", "--gradients",
            "--jacobian", "--format", "--out", "--json"} <= flags
    assert "--help" not in flags


def test_the_scanner_finds_planted_flags():
    flags = cli_flags()
    planted = (
        '"""A docstring naming --workers is text too."""\n'
        'def f(workers, fmt):\n'
        '    if workers < 1:\n'
        '        raise InputError(f"--workers = {workers} is out of range")\n'
        '    raise InputError("write it with --out DIR --format zarr")\n'
        'ARGV = ["sweep", "--vary", "eta=3:4:2", "--json"]\n'
        'LABEL = f"scalebeam sweep --out --format {fmt}"\n'
        'NOTE = f"timed through the CLI (scalebeam sweep --vary {fmt}), then --resume"\n'
        'OK = ("vary: eta = 0 is out of range", "workers=1", "--", "--varying", "---")\n')
    assert flag_literals(planted, flags) == [
        (1, "--workers"), (4, "--workers"), (5, "--format"), (5, "--out"), (8, "--resume")]


def test_no_library_text_names_a_flag_of_the_commands():
    flags = cli_flags()
    found = {}
    for path in sorted(LIB.rglob("*.py")):
        rel = path.relative_to(LIB)
        if rel.parts[0] == "cli":
            continue
        hits = flag_literals(path.read_text(encoding="utf-8"), flags)
        if hits:
            found[str(rel)] = hits
    assert found == {}, found
