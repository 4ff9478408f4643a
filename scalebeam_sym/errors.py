"""The exception types that mean "the user's input (or the model's domain) is wrong".

Every one derives from :class:`UserError`; the CLI catches that one class and reports it
as one line on stderr with the class's ``exit_code`` (2 unless it says otherwise), for
every subcommand.  :class:`OutputError` (exit 3) is the one that is not the input's fault:
the output could not be written.  :class:`Interrupted` is not an error at all but a
request to stop (SIGTERM); like ``KeyboardInterrupt`` it derives from ``BaseException``
so that no ``except Exception`` swallows it.  This module imports
nothing from the package, so every layer may raise these.

A user error may carry what it is about as fields besides its one-line message:
``argument`` (the Python argument of the library call the value came in, e.g. ``"vary"``),
``key`` (the name the value belongs to: a scene key, a column, or the argument itself),
``value``, ``valid`` (the valid range or choices, as text) and ``hint`` (what to do
instead).  The library's messages name Python arguments, never a command-line flag: the
CLI maps ``argument`` (and an argument written ``name=VALUE`` in the message) back to the
flag of its command when it prints the line.
"""
from __future__ import annotations

from typing import Any

#: ``value`` of an error that names no value (None is a value a caller may pass)
NO_VALUE: Any = type("NoValue", (), {"__repr__": lambda self: "NO_VALUE"})()


class UserError(Exception):
    """A mistake the user can fix: printed as one line, exit code 2.

    ``UserError(message, argument=None, key=None, value=NO_VALUE, valid=None, hint=None)``:
    ``str(exc)`` is ``message``, followed by ``"; " + hint`` when a hint is given (so that
    a caller that prints another hint, the CLI, can take this one off: :attr:`message`).
    """

    exit_code = 2

    def __init__(self, message: str = "", *, argument: str | None = None,
                 key: str | None = None, value: Any = NO_VALUE, valid: str | None = None,
                 hint: str | None = None):
        super().__init__(f"{message}; {hint}" if hint else message)
        self.message = message
        self.argument, self.key, self.value = argument, key, value
        self.valid, self.hint = valid, hint

    def __reduce__(self):
        # the fields survive pickling (a sweep's worker process raises into the parent)
        return (_rebuild, (type(self), self.message, self.fields()))

    def fields(self) -> dict[str, Any]:
        """The structured fields that are set (``value`` when it is not NO_VALUE)."""
        out = {k: v for k, v in (("argument", self.argument), ("key", self.key),
                                 ("valid", self.valid), ("hint", self.hint)) if v is not None}
        if self.value is not NO_VALUE:
            out["value"] = self.value
        return out


def _rebuild(cls, message, fields):
    return cls(message, **fields)


class InputError(UserError, ValueError):
    """Invalid input: the message names the key, the value and the valid range."""


class ModelDomainError(UserError, ValueError):
    """The mathematics has no answer here (no overlap, no locking, no engagement).

    Its message gives the offending values in the model's units (angles in rad, η = l/d
    dimensionless); a ``ValueError`` too, exit code 2 on the command line.

    >>> import scalebeam_sym as sb
    >>> try:
    ...     sb.psi_engage({"eta": 5.0}, 1.5)   # theta0 = 1.5 rad: locks before engaging
    ... except ModelDomainError as exc:
    ...     print(exc)
    theta0 = 1.5 rad never engages: it must be below theta(psi_lock) = 1.47029 rad for eta = 5
    """


class CannotRun(UserError, RuntimeError):
    """A command cannot run at all in this environment (a missing runtime)."""


class OutputError(UserError, OSError):
    """An output file could not be written (read-only or missing directory, full disk, a
    directory in the way): one line naming the path and the reason, exit code 3.  Nothing
    of the command is left behind.  An ``OSError`` too, so callers that caught the raw
    error still catch it."""

    exit_code = 3


class Interrupted(BaseException):
    """SIGTERM arrived: clean up and exit with 128 + the signal number (143)."""

    def __init__(self, signum: int = 15):
        super().__init__(f"interrupted by signal {signum}")
        self.signum = signum
        self.exit_code = 128 + signum


__all__ = ["UserError", "InputError", "ModelDomainError", "CannotRun", "OutputError",
           "Interrupted", "NO_VALUE"]
