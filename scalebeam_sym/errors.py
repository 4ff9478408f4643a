"""The exception types that mean "the user's input (or the model's domain) is wrong".

Every one derives from :class:`UserError`; the CLI catches that one class and reports it
as one line on stderr with exit code 2, for every subcommand.  This module imports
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


__all__ = ["UserError", "InputError", "ModelDomainError", "CannotRun"]
