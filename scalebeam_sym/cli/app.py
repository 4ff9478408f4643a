"""The `scalebeam` command: one subcommand per module in scalebeam_sym.cli.commands.

Exit codes: 0 ok; 1 an internal bug (a traceback); 2 a mistake in the input or a point
outside the model's domain; 3 an output file or standard output could not be written
(also when stdout is closed, or its reader went away); 130 interrupted by SIGINT, 143 by
SIGTERM.  Every error but 1 is one line on stderr, and no failure leaves
a file of the command behind (:mod:`scalebeam_sym.results.transaction`).
"""
from __future__ import annotations

import argparse
import errno
import importlib
import os
import re
import signal
import sys

#: subcommand name → module in scalebeam_sym.cli.commands (each owns its options)
COMMANDS = {
    "derive": "derive",
    "kinematics": "kinematics",
    "run": "run",
    "sweep": "sweep",
    "compare": "compare",
    "check-paper": "check_paper",
    "bench": "bench",
    "fit": "fit",
    "design": "design",
}

from ..errors import Interrupted, OutputError, UserError
from ..results.transaction import interrupt_handlers

#: what argparse must read as a (negative) number, not an option: -1e-3, -inf, -nan, -.5
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*([eE][+-]?\d+)?|\.\d+([eE][+-]?\d+)?"
                              r"|inf|infinity|nan)$", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):  # argparse's own errors: one line, exit 2
        raise UserError(message)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of every subcommand; with ``command``, only that one gets its options
    (the others are listed by name and help), so a start pays for one command's imports."""
    ap = _Parser(prog="scalebeam", description="Scale-covered beams with trapped complex "
                 "fluids: derive, simulate, verify.")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, module in COMMANDS.items():
        try:
            mod = importlib.import_module(f"scalebeam_sym.cli.commands.{module}")
        except ModuleNotFoundError as exc:
            if exc.name == f"scalebeam_sym.cli.commands.{module}":
                continue  # a command not built yet
            raise
        p = mod.add_parser(sub, name) if command in (None, name) else \
            sub.add_parser(name, help=mod.HELP)
        p.set_defaults(_run=mod.run)
    return ap


def _command(argv: list[str]) -> str | None:
    """The subcommand named in ``argv`` (the first word that is not an option), if any."""
    word = next((w for w in argv if not w.startswith("-")), None)
    return word if word in COMMANDS else None


#: errors of a write to standard output that are the output's fault (full, broken device)
_STDOUT_ERRNOS = (errno.ENOSPC, errno.EIO, errno.EFBIG, getattr(errno, "EDQUOT", errno.ENOSPC))


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush cannot fail again."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


def main(argv: list[str] | None = None) -> int:
    try:
        with interrupt_handlers():
            argv = sys.argv[1:] if argv is None else list(argv)
            # no command or an unknown one: the names and helps suffice (argparse lists them)
            args = build_parser(_command(argv) or "").parse_args(argv)
            if sys.stdout is None:
                # fd 1 was closed at start-up: every command's result goes there, so
                # refuse before any work rather than compute and print into nothing
                raise OutputError("cannot write standard output: it is closed")
            code = int(args._run(args) or 0)
            sys.stdout.flush()  # a full stdout fails here, not at interpreter exit
            return code
    except UserError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"scalebeam: error: {msg}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("scalebeam: interrupted (SIGINT)", file=sys.stderr)
        return 130
    except Interrupted as exc:
        print(f"scalebeam: interrupted ({signal.Signals(exc.signum).name})", file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:
        # stdout's reader went away (`scalebeam run --json | head -c0`): the result was not
        # delivered, an output fault like a full disk
        print("scalebeam: error: cannot write standard output: its reader closed it "
              "(broken pipe)", file=sys.stderr)
        _silence_stdout()
        return 3
    except OSError as exc:
        # Only a write to stdout fails without a file name (files go through io's output
        # transaction, which names them); anything else is a bug and keeps its traceback.
        if exc.filename is not None or exc.errno not in _STDOUT_ERRNOS:
            raise
        print(f"scalebeam: error: cannot write standard output: {exc.strerror}",
              file=sys.stderr)
        _silence_stdout()
        return 3


if __name__ == "__main__":
    sys.exit(main())
