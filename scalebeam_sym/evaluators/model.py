"""The model as a value: the built-in manifest plus overlays, passed down, never mutated.

:data:`BUILTIN` is the model derive emitted into ``generated/``.  A scene's own law is an
:class:`Overlay`: the functions and effects derived for it, with their NumPy callables and,
when its C build verified, its C ones.  ``model.with_overlay(ov)`` is a new model;
``model.backend("auto" | "c" | "numpy")`` gives the :class:`Evaluators` of one backend,
the built-in functions and the overlays' together, which every numeric routine takes
where it took a backend.  Nothing here is registered in the process: two models in one
process, or two threads with different laws, do not see each other's functions.
"""
from __future__ import annotations

import threading
from dataclasses import dataclass, field
from functools import cached_property
from types import MappingProxyType
from typing import Any, Callable, Mapping

from . import backends
from .registry import EffectInfo, builtin_effects, builtin_function


_LOCK = threading.Lock()


@dataclass(frozen=True)
class Overlay:
    """Functions and effects added to the built-in model (a scene's own law)."""

    #: what identifies it (a law's cache key)
    key: str
    #: manifest entries of its generated functions, by name
    functions: Mapping[str, dict]
    effects: Mapping[str, EffectInfo]
    numpy: Mapping[str, Callable]
    #: its C callables, or None where its C build failed (then its terms run in NumPy)
    c: Mapping[str, Callable] | None = None
    #: why there is no C for it
    c_failure: str | None = None


@dataclass(frozen=True)
class Model:
    """The built-in model and its overlays, in order (an overlay's names are its own).

    Its evaluators take and return the model's quantities in SI units (ψ in rad, ψ̇ in
    rad/s, the groups' units in ``GROUPS``; M̄ and Ū dimensionless); each function's
    manifest entry (:meth:`function`) names its arguments and says its output's unit.

    >>> model = Model()                       # the built-in model, no overlay
    >>> model.function("theta")["doc"]
    'scale angle θ(ψ) [rad]'
    >>> theta = model.backend("numpy").theta
    >>> round(float(theta(0.1, 5.0)), 4)     # theta in rad at psi = 0.1 rad, eta = 5
    0.4729
    >>> model.effects["scales"].groups        # dimensionless K_s
    ('K_s',)
    """

    overlays: tuple[Overlay, ...] = ()

    def with_overlay(self, overlay: Overlay) -> "Model":
        """This model and ``overlay`` (the same model if it is already there)."""
        if any(o.key == overlay.key for o in self.overlays):
            return self
        return Model(self.overlays + (overlay,))

    @cached_property
    def effects(self) -> Mapping[str, EffectInfo]:
        """Every effect by name: the built-in ones, then the overlays'."""
        out = dict(builtin_effects())
        for o in self.overlays:
            out.update(o.effects)
        return MappingProxyType(out)

    def function(self, name: str) -> dict:
        """The manifest entry of a function of this model."""
        for o in reversed(self.overlays):
            if name in o.functions:
                return o.functions[name]
        return builtin_function(name)

    @cached_property
    def _evaluators(self) -> dict:
        return {}

    def backend(self, name: str = "auto", fallback: bool = True):
        """The evaluators of backend ``name`` for this model (see backends.get_backend);
        the same object for the same base backend, so caches keyed by it keep working."""
        base = backends.get_backend(name, fallback)
        if not self.overlays:
            return base  # the built-in model: its evaluators are the backend's own
        with _LOCK:
            known = self._evaluators.get(id(base))
            if known is not None and known.base is base:
                return known
            made = self._make(base)
            self._evaluators[id(base)] = made
            return made

    def _make(self, base) -> "Evaluators":
        extra: dict[str, Callable] = {}
        notes = []
        for o in self.overlays:
            if base.name == "c" and o.c is not None:
                extra.update(o.c)
            else:
                extra.update(o.numpy)
                if base.name == "c":
                    notes += [(e, o.c_failure or "no C build") for e in o.effects]
        return Evaluators(base, MappingProxyType(extra), self, tuple(notes))


@dataclass(frozen=True, eq=False)  # identity: a cache key, like the backends it wraps
class Evaluators:
    """One backend of a model: attribute access gives a generated function by name, the
    overlays' before the built-in ones; ``name`` says what ran ("c", "numpy", or "c" with
    the note that a scene's law runs in NumPy)."""

    base: Any
    extra: Mapping[str, Callable]
    model: Model
    #: (effect, why) of the overlays that run in NumPy under a C base
    numpy_parts: tuple[tuple[str, str], ...] = field(default=())

    def __getattr__(self, name: str):
        # only called for names that are not fields: the generated functions
        extra = object.__getattribute__(self, "extra")
        if name in extra:
            return extra[name]
        return getattr(object.__getattribute__(self, "base"), name)

    @property
    def name(self) -> str:
        """The backend that ran: "c (law in numpy)" when a scene's law had no C build."""
        if self.base.name == "c" and self.numpy_parts:
            return "c (law in numpy)"
        return self.base.name

    def entry(self, name: str) -> dict:
        """The manifest entry of a generated function of this model."""
        return self.model.function(name)


#: the model derive emitted (no overlays)
BUILTIN = Model()


def law_notes(be) -> list[str]:
    """A result's notes on the scene's laws that ran in NumPy on the C backend."""
    return [f"the scene's law {e} ran in NumPy, not C: its C build failed ({why})"
            for e, why in getattr(be, "numpy_parts", ())]


__all__ = ["Model", "Overlay", "Evaluators", "BUILTIN", "law_notes"]
