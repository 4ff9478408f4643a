"""The command line builds the options of the command it runs only, and lists them all."""
from __future__ import annotations

import subprocess
import sys

import pytest

from scalebeam_sym.cli import app as cli


def _subparsers(ap):
    (action,) = [a for a in ap._actions if a.dest == "command"]
    return action


def test_every_command_is_listed_with_its_help_without_its_options():
    full, lazy = _subparsers(cli.build_parser()), _subparsers(cli.build_parser(""))
    assert list(lazy.choices) == list(full.choices) == list(cli.COMMANDS)
    helps = {a.dest: a.help for a in full._choices_actions}
    assert {a.dest: a.help for a in lazy._choices_actions} == helps
    assert all(helps.values())
    # a listed command has no options of its own until it is the one run
    assert all(len(p._actions) == 1 for p in lazy.choices.values())  # -h only


@pytest.mark.parametrize("command", ["sweep", "kinematics", "check-paper"])
def test_the_command_run_gets_the_same_options_as_in_the_full_parser(command):
    def options(ap):
        return [(a.dest, tuple(a.option_strings), a.default, a.choices)
                for a in _subparsers(ap).choices[command]._actions]
    assert options(cli.build_parser(command)) == options(cli.build_parser())


def test_the_command_is_the_first_word_that_is_not_an_option():
    assert cli._command(["sweep", "ramp", "--vary", "eta=2:3:4"]) == "sweep"
    assert cli._command(["-h", "run"]) == "run"
    assert cli._command(["--help"]) is None
    assert cli._command(["swep"]) is None


def test_a_start_imports_only_the_modules_of_its_command():
    code = ("import sys; from scalebeam_sym.cli import app; app.build_parser('kinematics'); "
            "print(sorted(m for m in sys.modules if m.startswith('scalebeam_sym.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    # the sweep's options import the sweep driver and the stores: not for kinematics
    assert "scalebeam_sym.sweeps.grid" not in out and "scalebeam_sym.sweeps.stores" not in out
    assert "scalebeam_sym.cli.commands.kinematics" in out


def test_a_run_starts_without_the_heavy_imports():
    # scipy.optimize (0.2 s) and SymPy are imported by what needs them (a plug's roots, a
    # fit, a scene's new law), not by every start: a ramp of the default scene needs none
    code = ("import sys, json; from scalebeam_sym.cli import app; "
            "app.main(['run', '--json', '--out', sys.argv[1]]); "
            "print(json.dumps([m for m in ('scipy.optimize', 'sympy') if m in sys.modules]),"
            " file=sys.stderr)")
    import tempfile

    with tempfile.TemporaryDirectory() as out:
        proc = subprocess.run([sys.executable, "-c", code, out], capture_output=True,
                              text=True, check=True)
    assert proc.stderr.strip().splitlines()[-1] == "[]", proc.stderr
