"""The exception types that mean "the user's input (or the model's domain) is wrong".

Every one derives from :class:`UserError`; the CLI catches that one class and reports it
as one line on stderr with the class's ``exit_code`` (2 unless it says otherwise), for
every subcommand.  :class:`OutputError` (exit 3) is the one that is not the input's fault:
the output could not be written.  :class:`Interrupted` is not an error at all but a
request to stop (SIGTERM); like ``KeyboardInterrupt`` it derives from ``BaseException``
so that no ``except Exception`` swallows it.  This module imports
nothing from the package, so every layer may raise these.
"""
from __future__ import annotations


class UserError(Exception):
    """A mistake the user can fix: printed as one line, exit code 2."""

    exit_code = 2


class InputError(UserError, ValueError):
    """Invalid input: the message names the key, the value and the valid range."""


class ModelDomainError(UserError, ValueError):
    """The mathematics has no answer here (no overlap, no locking, no engagement)."""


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
           "Interrupted"]
