"""Exception types that mean "the user's input is wrong" (CLI: one line, exit 2)."""
from __future__ import annotations

from .numerics.roots import ModelDomainError


class InputError(ValueError):
    """Invalid input: the message names the key, the value and the valid range."""


#: every exception class the CLI reports as a user mistake
USER_ERRORS: tuple[type[BaseException], ...] = (InputError, ModelDomainError)


def register_user_error(cls: type[BaseException]) -> type[BaseException]:
    """Add an exception class (e.g. a scene error) to the set the CLI reports in one line."""
    global USER_ERRORS
    if cls not in USER_ERRORS:
        USER_ERRORS = USER_ERRORS + (cls,)
    return cls
