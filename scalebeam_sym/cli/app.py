"""The `scalebeam` command: one subcommand per module in scalebeam_sym.cli.commands.

Exit codes: 0 ok; 1 an internal bug (a traceback); 2 a mistake in the input or a point
outside the model's domain; 3 an output file or standard output could not be written
(also when stdout is closed, or its reader went away); 130 interrupted by SIGINT, 143 by
SIGTERM.  Every error but 1 is one line on stderr, and no failure leaves
a file of the command behind (:mod:`scalebeam_sym.results.transaction`).

The library's errors name Python arguments (``workers = 0 is out of range``); the line
printed here names the command's flag instead (``--workers = 0 is out of range``):
:func:`render_error` with the command's map of argument → flag (its options' ``dest``,
plus the command module's ``FLAGS`` where an argument and a flag differ, and its
``HINTS`` where the library's hint has a command-line form of its own).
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
    "keys": "keys",
    "new": "new",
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


def flag_map(parser: argparse.ArgumentParser, extra: dict[str, str] | None = None
             ) -> dict[str, str]:
    """Python argument → flag of a command: each option's ``dest`` → its first long
    option string, then ``extra`` (the command's ``FLAGS``) on top."""
    out = {}
    for action in parser._actions:
        longs = [o for o in action.option_strings if o.startswith("--") and o != "--help"]
        if longs:
            out.setdefault(action.dest, longs[0])
    out.update(extra or {})
    return out


QUOTES = "'\""


def _keyword_to_flag(match: re.Match, flags: dict[str, str]) -> str:
    flag, value = flags[match.group(1)], match.group(2)
    if value in ("", "True"):
        return flag
    return f"{flag} {value.strip(QUOTES)}"


def render_error(exc: UserError, flags: dict[str, str] | None = None,
                 hints: dict[str, str] | None = None) -> str:
    """The one line printed for ``exc``: its message with its ``argument`` (the first
    word) written as the command's flag, and its hint as the command's own (``hints``)
    or with each ``name=VALUE`` of a mapped argument written ``--flag VALUE``."""
    flags = flags or {}
    message = getattr(exc, "message", str(exc))
    arg = getattr(exc, "argument", None)
    if arg in flags and re.match(rf"{re.escape(arg)}(?!\w)", message):
        message = flags[arg] + message[len(arg):]
    hint = getattr(exc, "hint", None)
    if hint and hint in (hints or {}):
        hint = hints[hint]
    elif hint and flags:
        names = "|".join(re.escape(n) for n in sorted(flags, key=len, reverse=True))
        hint = re.sub(rf"(?<![\w.-])({names})=([^\s,;)]*)",
                      lambda m: _keyword_to_flag(m, flags), hint)
    if hint:
        message = f"{message}; {hint}"
    if not message:
        return type(exc).__name__
    return bounded(message.splitlines()[0], OUTPUT_LINE_MAX if isinstance(exc, OutputError)
                   else LINE_MAX)


#: a word of an error line longer than this (a path, a value echoed) is shortened to
#: its ends, and the line to LINE_MAX characters: one line stays readable whatever the
#: input was (a 300-character file name, a 1 MB value)
WORD_MAX, LINE_MAX = 120, 1000
#: an output fault names a path and a reason: its line is held shorter
OUTPUT_LINE_MAX = 300


def bounded(line: str, limit: int = LINE_MAX) -> str:
    """``line`` with each over-long word cut to its two ends (saying how long it was) and
    the whole cut to ``limit`` characters."""
    def cut(m: re.Match) -> str:
        w = m.group(0)
        return f"{w[:50]}…({len(w)} characters)…{w[-50:]}"

    line = re.sub(rf"\S{{{WORD_MAX + 1},}}", cut, line)
    return line if len(line) <= limit else line[:limit - 1] + "…"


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
        if command in (None, name):
            p = mod.add_parser(sub, name)
            p.set_defaults(_flags=flag_map(p, getattr(mod, "FLAGS", None)),
                           _hints=dict(getattr(mod, "HINTS", {})))
        else:
            p = sub.add_parser(name, help=mod.HELP)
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
    args = None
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
        msg = render_error(exc, getattr(args, "_flags", None), getattr(args, "_hints", None))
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


def console_main() -> int:
    """The process's entry (``scalebeam``, ``python -m scalebeam_sym``): :func:`main`, with
    SIGINT and SIGTERM ignored outside it.  While the command runs its own handlers turn
    them into an interrupt (exit 130/143, nothing left); once it has returned, its output is
    complete, and a signal before the interpreter exits must not turn the finished
    command into a killed one (exit 128+n from the default handler)."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)
    return main()


if __name__ == "__main__":
    sys.exit(console_main())
