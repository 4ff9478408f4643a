"""The `scalebeam` command: one subcommand per module in scalebeam_sym.commands.

User mistakes end in a one-line message on stderr and exit code 2, never a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

#: subcommand name → module in scalebeam_sym.commands (each owns its options)
COMMANDS = {
    "derive": "derive",
    "kinematics": "kinematics",
    "run": "run",
    "sweep": "sweep",
    "compare": "compare",
    "check-paper": "check_paper",
    "bench": "bench",
}


from .errors import UserError

class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors: one line, exit 2
        raise UserError(message)


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="scalebeam", description="Scale-covered beams with trapped complex "
                 "fluids: derive, simulate, verify.")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, module in COMMANDS.items():
        try:
            mod = importlib.import_module(f"scalebeam_sym.commands.{module}")
        except ModuleNotFoundError as exc:
            if exc.name == f"scalebeam_sym.commands.{module}":
                continue  # a command not built yet
            raise
        p = mod.add_parser(sub, name)
        p.set_defaults(_run=mod.run)
    return ap


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return int(args._run(args) or 0)
    except UserError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"scalebeam: error: {msg}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # stdout closed early (`scalebeam run --json | head`): not an error of ours.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
