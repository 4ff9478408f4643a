"""What a design asks for, read from text: constraints, bounds and targets.

``"U_el>=0.05"``, ``"eta=2:10"`` and ``"RED=0.3"`` are matched by regular expressions and
converted with float(), never evaluated; a quantity must be one of the load's, a design
variable a numeric key of the scene with bounds inside its valid range.  Each mistake is
one :class:`~scalebeam_sym.errors.InputError` line naming the option and the valid values.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Mapping, Sequence

from ..errors import InputError
from ..scene.scene import Scene

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_CONSTRAINT = re.compile(rf"^\s*([A-Za-z_]\w*)\s*(>=|<=)\s*({_NUMBER})\s*$")
_BOUNDS = re.compile(rf"^\s*([A-Za-z_][\w.]*)\s*=\s*({_NUMBER})\s*:\s*({_NUMBER})\s*$")
_TARGET = re.compile(rf"^\s*([A-Za-z_]\w*)\s*=\s*({_NUMBER})\s*$")



@dataclass(frozen=True)
class Constraint:
    """``quantity op bound`` with op ``>=`` or ``<=``."""

    quantity: str
    op: str
    bound: float

    @property
    def text(self) -> str:
        return f"{self.quantity}{self.op}{self.bound!r}"

    def margin(self, value: float) -> float:
        """>= 0 where the constraint holds."""
        return value - self.bound if self.op == ">=" else self.bound - value


def parse_constraint(spec: str | Sequence, quantities: Sequence[str]) -> Constraint:
    """``"U_el>=0.05"`` or ``("U_el", ">=", 0.05)`` → :class:`Constraint`."""
    if isinstance(spec, str):
        m = _CONSTRAINT.match(spec)
        if not m:
            raise InputError(f"--constraint {spec!r} is not QUANTITY>=VALUE or "
                             f"QUANTITY<=VALUE (quantities: {', '.join(quantities)})")
        q, op, b = m.group(1), m.group(2), float(m.group(3))
    else:
        q, op, b = spec
        if op not in (">=", "<="):
            raise InputError(f"constraint operator {op!r}: valid are >=, <=")
        b = float(b)
    check_quantity(q, quantities, "--constraint")
    if not math.isfinite(b):
        raise InputError(f"--constraint {q}{op}{b}: the bound must be finite")
    return Constraint(q, op, b)


def parse_bounds(spec: str) -> tuple[str, tuple[float, float]]:
    """``"eta=2:10"`` → ("eta", (2.0, 10.0))."""
    m = _BOUNDS.match(spec)
    if not m:
        raise InputError(f"--vary {spec!r} is not KEY=LOWER:UPPER")
    return m.group(1), (float(m.group(2)), float(m.group(3)))


def parse_target(spec: str, quantities: Sequence[str]) -> tuple[str, float]:
    """``"RED=0.3"`` → ("RED", 0.3)."""
    m = _TARGET.match(spec)
    if not m:
        raise InputError(f"--target {spec!r} is not QUANTITY=VALUE")
    check_quantity(m.group(1), quantities, "--target")
    return m.group(1), float(m.group(2))


def check_quantity(q: str, quantities: Sequence[str], what: str) -> None:
    if q not in quantities:
        raise InputError(f"{what}: {q!r} is not a quantity of this load: valid are "
                         f"{', '.join(quantities)}")


def check_vary(scene: Scene, vary: Mapping[str, Sequence[float]]) -> dict[str, tuple]:
    """Validated design variables: bare name → (lower, upper) inside the key's range."""
    from ..sweep.grid import prepare

    if not vary:
        raise InputError("a design needs at least one --vary KEY=LOWER:UPPER")
    out = {}
    _, axes = prepare(scene, {k: [float(v) for v in b] for k, b in vary.items()})
    for axis in axes:
        key = scene.key(axis.key)
        lo, hi = (float(x) for x in axis.values)
        spec = f"--vary {axis.name}={lo:g}:{hi:g}"
        if not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
            raise InputError(f"{spec}: need finite LOWER < UPPER")
        for x in (lo, hi):
            if not bool(key.contains(x)):
                raise InputError(f"{spec}: {axis.name} = {x:g} is out of range: valid "
                                 f"range {key.range_text()}")
        out[axis.name] = (lo, hi)
    return out


__all__ = ["Constraint", "parse_constraint", "parse_bounds", "parse_target", "check_quantity",
           "check_vary"]
