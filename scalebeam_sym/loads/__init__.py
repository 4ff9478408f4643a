"""Load kinds, one module each: what a load's scene keys are, its path in time, how it is
evaluated at one point and on a batch, how its energies become named results, and which
figures show it.  Everything outside this package asks the load and never compares its
name.  It may import ``errors``, ``symbols``, ``evaluators``, ``numerics`` and ``results``.

A new load kind is one module with a :class:`~.base.Load` subclass and one entry in
:data:`KINDS` below; scenes, runs, sweeps, sensitivities and the figures take it from here.
"""
from __future__ import annotations

from .base import Load
from .forced import ForcedLoad
from .free import FreeLoad
from .ramp import RampLoad
from .sine import SineLoad

#: the registered load kinds, in the order scenes list them
KINDS: tuple[type[Load], ...] = (RampLoad, SineLoad, FreeLoad, ForcedLoad)

#: kind → its load (a value: loads hold no state)
LOADS: dict[str, Load] = {cls.kind: cls() for cls in KINDS}

#: the load of a scene without a ``[load]`` table
DEFAULT_KIND = KINDS[0].kind


def get(kind: str) -> Load:
    """The load of ``kind`` (a ``KeyError`` names the valid kinds)."""
    try:
        return LOADS[kind]
    except KeyError:
        raise KeyError(f"unknown load kind {kind!r}: valid {', '.join(LOADS)}") from None


def all_quantities() -> tuple[str, ...]:
    """Every quantity some load differentiates, once each, in first-seen order."""
    return tuple(dict.fromkeys(q for load in LOADS.values() for q in load.quantities))


__all__ = ["Load", "KINDS", "LOADS", "DEFAULT_KIND", "get", "all_quantities"]
