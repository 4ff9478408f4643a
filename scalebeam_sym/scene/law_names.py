"""A scene's own law may not redefine a name of the model.

The model's names are one namespace (a bare name sets, sweeps and reports one value), so
a law's constant named like a parameter of another table, a key, a derived value or a
module the generated code calls would silently replace it; it is refused before anything
is derived.
"""
from __future__ import annotations

from typing import Mapping

from ..errors import InputError
from ..evaluators import registry
from ..evaluators.laws import law_parameters
from ..symbols import PARAMS
from .keys import BY_NAME, KEYS


class CustomLawNameError(InputError):
    """A law's constant is named like a model quantity of another table (one line, exit 2)."""


#: names the generated NumPy module uses for the modules it calls
_MODULE_NAMES = ("numpy", "scipy", "math", "functools")


def _taken(token: str, name: str, derived) -> str | None:
    """What ``name`` already is in the model, if a law of ``token`` may not redefine it.

    The model's names are one namespace (a bare name sets, sweeps and reports one value,
    see scene_keys.BY_NAME), so a law may use the parameters of its own table (μ0, δ_L of
    [fluid]) but not name a constant like another table's parameter, a key of another
    table or a derived value: its value would silently replace that one.
    """
    if f"{token}.{name}" in KEYS:
        return None
    if name in PARAMS:
        p = PARAMS[name]
        where = f" of [{p.table}]" if p.table else ""
        return f"the model parameter {name}{where} ({p.meaning})"
    if name in BY_NAME:
        return f"the scene key {BY_NAME[name]}"
    if name in derived or name in registry.groups():
        return f"the derived value {name} the model computes"
    if name in _MODULE_NAMES:
        return f"the name of the module {name} the generated code calls"
    return None


def check_names(token: str, text: str, values: Mapping[str, float], derived=()) -> None:
    """Refuse a law's constant that is named like a model quantity (see :func:`_taken`);
    ``derived``: the names of the values a scene derives (K_s, omega_n, ...)."""
    slot = registry.custom_slots()[token]
    for name in sorted(law_parameters(text, values)):
        taken = _taken(token, name, derived)
        if taken is not None:
            raise CustomLawNameError(
                f"{token}.{name}: the law's constant {name!r} is {taken}; a law may not "
                f"redefine it: rename it in {token}.{slot['key']} and in [{token}] "
                f"(e.g. {name}_{token})")


__all__ = ["CustomLawNameError", "check_names"]
