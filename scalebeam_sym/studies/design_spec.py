"""What a design asks for, checked: its quantity, target, constraints and bounds.

A constraint is a :class:`Constraint` or a tuple ``(quantity, op, bound)`` such as
``("U_el", ">=", 0.05)``, a target a tuple ``(quantity, value)``, a design variable a
numeric key of the scene with ``(lower, upper)`` inside its valid range.  A quantity must
be one of the load's.  The text forms (``"U_el>=0.05"``, ``"eta=2:10"``, ``"RED=0.3"``)
are the command line's, read by :mod:`scalebeam_sym.cli.grammar`; passed here they are
refused with the tuple to pass instead.  Each mistake is one
:class:`~scalebeam_sym.errors.InputError` line naming the argument, the value and the
valid values.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from ..errors import InputError
from ..scene.scene import Scene

OPS = (">=", "<=")
#: where the command line's text forms are read
TEXT_HINT = "the text form is read by scalebeam_sym.cli.grammar.{}"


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


def check_constraint(spec: Constraint | Sequence, quantities: Sequence[str]) -> Constraint:
    """``("U_el", ">=", 0.05)`` or a :class:`Constraint` → a checked :class:`Constraint`."""
    valid = "(QUANTITY, '>=' or '<=', BOUND) or a Constraint"
    if isinstance(spec, str):
        raise InputError(f"constraints: {spec!r} is text: pass a tuple such as "
                         "('U_el', '>=', 0.05)", argument="constraints", value=spec,
                         valid=valid, hint=TEXT_HINT.format("parse_constraint"))
    if isinstance(spec, Constraint):
        q, op, b = spec.quantity, spec.op, spec.bound
    else:
        try:
            q, op, b = spec
        except (TypeError, ValueError):
            raise InputError(f"constraints: {spec!r} is not {valid}", argument="constraints",
                             value=spec, valid=valid) from None
    if op not in OPS:
        raise InputError(f"constraints: operator {op!r} of {q} is not valid: valid are >=, <=",
                         argument="constraints", key=str(q), value=op, valid=">=, <=")
    check_quantity(q, quantities, "constraints")
    b = _number(b, "constraints", q)
    return Constraint(q, op, b)


def check_target(target: Sequence, quantities: Sequence[str]) -> tuple[str, float]:
    """``("RED", 0.3)`` → the checked (quantity, value)."""
    valid = "(QUANTITY, VALUE)"
    if isinstance(target, str):
        raise InputError(f"target: {target!r} is text: pass a tuple such as ('RED', 0.3)",
                         argument="target", value=target, valid=valid,
                         hint=TEXT_HINT.format("parse_target"))
    try:
        q, v = target
    except (TypeError, ValueError):
        raise InputError(f"target: {target!r} is not {valid}", argument="target",
                         value=target, valid=valid) from None
    check_quantity(q, quantities, "target")
    return q, _number(v, "target", q)


def _number(x: Any, argument: str, name: str) -> float:
    """A finite float; text and non-finite values are refused naming ``argument``."""
    if isinstance(x, str):
        raise InputError(f"{argument}: the value {x!r} of {name} is text: pass a number",
                         argument=argument, key=name, value=x, valid="a finite number")
    try:
        f = float(x)
    except (TypeError, ValueError):
        raise InputError(f"{argument}: the value {x!r} of {name} is not a number",
                         argument=argument, key=name, value=x,
                         valid="a finite number") from None
    if not math.isfinite(f):
        raise InputError(f"{argument}: the value {x!r} of {name} must be finite",
                         argument=argument, key=name, value=x, valid="a finite number")
    return f


def check_quantity(q: str, quantities: Sequence[str], argument: str) -> None:
    """Refuse a quantity the load does not compute, naming ``argument``."""
    if q not in quantities:
        raise InputError(f"{argument}: {q!r} is not a quantity of this load: valid are "
                         f"{', '.join(quantities)}", argument=argument, key=str(q),
                         value=q, valid=", ".join(quantities))


def check_vary(scene: Scene, vary: Mapping[str, Sequence[float]]) -> dict[str, tuple]:
    """Validated design variables: bare name → (lower, upper) inside the key's range."""
    from ..sweeps.grid import prepare

    valid = "a mapping scene key -> (lower, upper), e.g. {'eta': (2, 10)}"
    if not isinstance(vary, Mapping) or not vary:
        raise InputError("vary: a design needs at least one variable: pass " + valid,
                         argument="vary", value=vary, valid=valid)
    pairs = {}
    for k, b in vary.items():
        if isinstance(b, str):
            raise InputError(f"vary: {k} = {b!r} is text: pass (lower, upper)",
                             argument="vary", key=k, value=b, valid=valid,
                             hint=TEXT_HINT.format("parse_design_vary"))
        try:
            lo, hi = b
        except (TypeError, ValueError):
            raise InputError(f"vary: {k} = {b!r} is not (lower, upper)", argument="vary",
                             key=k, value=b, valid=valid) from None
        pairs[k] = [_number(lo, "vary", k), _number(hi, "vary", k)]
    out = {}
    _, axes = prepare(scene, pairs)
    for axis in axes:
        key = scene.key(axis.key)
        lo, hi = (float(x) for x in axis.values)
        spec = f"vary: {axis.name} = ({lo:g}, {hi:g})"
        if not lo < hi:
            raise InputError(f"{spec}: need LOWER < UPPER", argument="vary", key=axis.name,
                             value=(lo, hi), valid="lower < upper")
        for x in (lo, hi):
            if not bool(key.contains(x)):
                raise InputError(f"{spec}: {axis.name} = {x:g} is out of range: valid "
                                 f"range {key.range_text()}", argument="vary",
                                 key=axis.name, value=x, valid=key.range_text())
        out[axis.name] = (lo, hi)
    return out


__all__ = ["Constraint", "OPS", "check_constraint", "check_target", "check_quantity",
           "check_vary"]
