"""The named results of a load, declared once: a :class:`Schema` of :class:`Quantity`.

A load fills one :class:`Values` per evaluation (its quantities' values, absolute error
estimates and labelled parts, e.g. per effect, with their errors, plus the status
``error_estimate`` and ``converged``); the schema turns it into both views users see:

* :meth:`Schema.nested`: the run's scalars, ``<name>``, ``<parts key>: {label: value}``
  (``<name>_parts`` unless declared) and ``errors: {<name>: err, <parts key>: {label:
  err}}``;
* :meth:`Schema.flat`: the sweep's columns, ``<name>``, ``<name>_error`` and
  ``<name>_<label>``;

and :meth:`Schema.unit` gives the unit of every column.  Which view shows a value, an
error or the parts is declared per quantity; only what the evaluation filled is shown (an
effect that does not dissipate leaves W_D out of both).  The order of the keys is the
declaration's unless the schema lays a view out itself (the run's JSON and the sweep's
CSV keep the order they always had).  It imports nothing of the package.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterator, Mapping

#: the views a quantity's value, error or parts can be shown in
RUN, SWEEP = "run", "sweep"
BOTH = (RUN, SWEEP)
#: keys of the status of an evaluation, and of the run's mapping of errors
ESTIMATE, CONVERGED, ERRORS = "error_estimate", "converged", "errors"
STATUS = (ESTIMATE, CONVERGED)
#: in a sweep layout, ``<name>_*`` stands for the columns of the parts of ``<name>``
PARTS_WILDCARD = "_*"


class SchemaError(ValueError):
    """A schema, or a Values filled for it, breaks the rules (a mistake of the code)."""


@dataclass(frozen=True)
class Quantity:
    """One named result of a load and the views it is shown in."""

    name: str
    unit: str = "1"
    meaning: str = ""
    #: the views its value is shown in
    shown: tuple[str, ...] = BOTH
    #: the views its absolute error estimate is shown in
    error: tuple[str, ...] = ()
    #: the views its labelled parts are shown in
    parts: tuple[str, ...] = ()
    #: the views its parts' errors are shown in (the run's ``errors`` only: a sweep has
    #: one error column per quantity)
    part_errors: tuple[str, ...] = ()
    #: the run's key of its parts ("" for ``<name>_parts``)
    parts_key: str = ""
    #: whether it has exact sensitivities (a load's ``quantities``)
    exact: bool = False

    @property
    def run_parts_key(self) -> str:
        return self.parts_key or f"{self.name}_parts"


@dataclass(frozen=True)
class Schema:
    """The quantities of one load kind and the layouts of its two views."""

    quantities: tuple[Quantity, ...]
    #: the run's keys in their order (quantities, parts keys, ``errors`` and the status);
    #: () for the declaration's
    run_order: tuple[str, ...] = ()
    #: the keys of the run's ``errors`` in their order; () for the declaration's
    error_order: tuple[str, ...] = ()
    #: the sweep's layouts: the first holding every filled column is used, the columns it
    #: lists and the evaluation did not fill left out; () for the declaration's
    sweep_orders: tuple[tuple[str, ...], ...] = ()

    def __post_init__(self) -> None:
        names = [q.name for q in self.quantities]
        _unique(names, "quantity")
        for q in self.quantities:
            if not q.unit:
                raise SchemaError(f"{q.name}: no unit (a dimensionless one is '1')")
            for flags in (q.shown, q.error, q.parts, q.part_errors):
                if set(flags) - set(BOTH):
                    raise SchemaError(f"{q.name}: views are {BOTH}, not {flags}")
            if set(q.part_errors) - ({RUN} & set(q.parts)):
                raise SchemaError(f"{q.name}: parts' errors are shown in the run only, "
                                  "beside its parts")
        keys = [q.run_parts_key for q in self.quantities if RUN in q.parts]
        _unique(keys, "parts key")
        taken = {q.run_parts_key: q.name for q in self.quantities if RUN in q.parts}
        clash = [k for k, owner in taken.items() if k in names and k != owner]
        if clash:
            raise SchemaError(f"parts key {clash[0]!r} is another quantity's name")
        run, errors, sweep = self._default_orders()
        for what, order, declared in (("run", self.run_order, run),
                                      ("errors", self.error_order, errors),
                                      *(("sweep", o, sweep) for o in self.sweep_orders[-1:])):
            if order:
                _same_keys(what, order, declared)
        # the layouts before the last are for evaluations that fill fewer columns
        for order in self.sweep_orders[:-1]:
            _same_keys("sweep", order, sweep, subset=True)

    # ---------------------------------------------------------------- declaration
    def __getitem__(self, name: str) -> Quantity:
        for q in self.quantities:
            if q.name == name:
                return q
        raise SchemaError(f"{name!r} is not a quantity of the schema "
                          f"({', '.join(q.name for q in self.quantities)})")

    @property
    def exact(self) -> tuple[str, ...]:
        """The quantities with exact sensitivities, in declaration order."""
        return tuple(q.name for q in self.quantities if q.exact)

    def values(self) -> Values:
        """An empty :class:`Values` of this schema, for one evaluation to fill."""
        return Values(self)

    def _default_orders(self) -> tuple[tuple[str, ...], ...]:
        qs = self.quantities
        run = list(dict.fromkeys(
            k for q in qs for k in ((q.name,) if RUN in q.shown else ()) +
            ((q.run_parts_key,) if RUN in q.parts else ())))
        errors = [q.name for q in qs if RUN in q.error]
        errors += [q.run_parts_key for q in qs if RUN in q.part_errors]
        sweep = [k for q in qs for k in ((q.name,) if SWEEP in q.shown else ()) +
                 ((f"{q.name}_error",) if SWEEP in q.error else ()) +
                 ((q.name + PARTS_WILDCARD,) if SWEEP in q.parts else ())]
        return (tuple(run + [ERRORS, *STATUS]), tuple(errors), tuple(sweep + [CONVERGED]))

    # ---------------------------------------------------------------- views
    def nested(self, v: Values) -> dict[str, Any]:
        """The run's scalars: values, parts by their key, ``errors`` and the status."""
        v.check(RUN)
        by_key = {q.run_parts_key: q for q in self.quantities if RUN in q.parts}
        out: dict[str, Any] = {}
        for key in self.run_order or self._default_orders()[0]:
            if key == ERRORS:
                out[ERRORS] = self._errors(v)
            elif key in STATUS:
                if key in v.status:
                    out[key] = v.status[key]
            elif key in v.value and RUN in self[key].shown:
                out[key] = v.value[key]
            elif key in by_key and by_key[key].name in v.parts:
                out[key] = dict(v.parts[by_key[key].name])
        return out

    def _errors(self, v: Values) -> dict[str, Any]:
        by_key = {q.run_parts_key: q for q in self.quantities if RUN in q.part_errors}
        out: dict[str, Any] = {}
        for key in self.error_order or self._default_orders()[1]:
            # a quantity whose parts key is its own name has no error of its own
            if key in v.error and RUN in self[key].error:
                out[key] = v.error[key]
            elif key in by_key and by_key[key].name in v.part_errors:
                out[key] = dict(v.part_errors[by_key[key].name])
        return out

    def flat(self, v: Values) -> dict[str, Any]:
        """The sweep's columns: ``<name>``, ``<name>_error``, ``<name>_<label>``, and
        ``converged`` where the evaluation judged it."""
        v.check(SWEEP)
        columns = dict(self._columns(v))
        for layout in self.sweep_orders or (self._default_orders()[2],):
            keys = list(self._expand(layout, v))
            if set(columns) <= set(keys):
                return {k: columns[k] for k in keys if k in columns}
        raise SchemaError(f"no sweep layout holds the columns {sorted(columns)}")

    def _columns(self, v: Values) -> Iterator[tuple[str, Any]]:
        for q in self.quantities:
            if SWEEP in q.shown and q.name in v.value:
                yield q.name, v.value[q.name]
            if SWEEP in q.error and q.name in v.error:
                yield f"{q.name}_error", v.error[q.name]
            if SWEEP in q.parts:
                for label, x in v.parts.get(q.name, {}).items():
                    yield f"{q.name}_{label}", x
        if CONVERGED in v.status:
            yield CONVERGED, v.status[CONVERGED]

    def _expand(self, layout: tuple[str, ...], v: Values) -> Iterator[str]:
        for key in layout:
            if key.endswith(PARTS_WILDCARD):
                name = key[:-len(PARTS_WILDCARD)]
                yield from (f"{name}_{label}" for label in v.parts.get(name, {}))
            else:
                yield key

    def unit(self, column: str) -> str | None:
        """The unit of a column of the sweep (None: not one of this schema's)."""
        if column == CONVERGED:
            return "1"
        for q in sorted(self.quantities, key=lambda q: len(q.name), reverse=True):
            if SWEEP in q.shown and column == q.name:
                return q.unit
            if SWEEP in q.error and column == f"{q.name}_error":
                return q.unit
            if SWEEP in q.parts and column.startswith(f"{q.name}_"):
                return q.unit
        return None


    def long_name(self, column: str) -> str | None:
        """What a column of the sweep holds, in words (None: not one of this schema's)."""
        if column == CONVERGED:
            return "whether every estimate met rtol"
        for q in sorted(self.quantities, key=lambda q: len(q.name), reverse=True):
            what = q.meaning or q.name
            if SWEEP in q.shown and column == q.name:
                return what
            if SWEEP in q.error and column == f"{q.name}_error":
                return f"absolute error estimate of {q.name} ({what})"
            if SWEEP in q.parts and column.startswith(f"{q.name}_"):
                return f"{what}: part {column[len(q.name) + 1:]}"
        return None


@dataclass
class Values:
    """What one evaluation computed of a schema's quantities (scalars or arrays)."""

    schema: Schema
    value: dict[str, Any] = field(default_factory=dict)
    error: dict[str, Any] = field(default_factory=dict)
    #: name → label → part; and the parts' absolute errors
    parts: dict[str, dict[str, Any]] = field(default_factory=dict)
    part_errors: dict[str, dict[str, Any]] = field(default_factory=dict)
    #: ``error_estimate`` and ``converged`` of the evaluation, where judged
    status: dict[str, Any] = field(default_factory=dict)

    _UNSET = object()

    def set(self, name: str, value: Any = _UNSET, *, error: Any = _UNSET,
            parts: Mapping[str, Any] | None = None,
            part_errors: Mapping[str, Any] | None = None) -> Values:
        """Fill one quantity (refused for a name the schema does not declare, or an error
        or parts it does not show); returns self."""
        q = self.schema[name]
        if value is not self._UNSET:
            self.value[name] = value
        if error is not self._UNSET:
            if not q.error:
                raise SchemaError(f"{name}: the schema shows no error of it")
            self.error[name] = error
        if parts is not None:
            if not q.parts:
                raise SchemaError(f"{name}: the schema shows no parts of it")
            self.parts[name] = dict(parts)
        if part_errors is not None:
            if not q.part_errors:
                raise SchemaError(f"{name}: the schema shows no errors of its parts")
            self.part_errors[name] = dict(part_errors)
        return self

    def judge(self, *, converged: Any = _UNSET, error_estimate: Any = _UNSET) -> Values:
        """Set the status of the evaluation; returns self."""
        if converged is not self._UNSET:
            self.status[CONVERGED] = converged
        if error_estimate is not self._UNSET:
            self.status[ESTIMATE] = error_estimate
        return self

    def check(self, view: str) -> None:
        """Refuse a view of values that miss what the schema promises in it: an error of
        a shown value, the errors of shown parts (run), or parts' errors without parts."""
        for q in self.schema.quantities:
            if view in q.error and view in q.shown and q.name in self.value and (
                    q.name not in self.error):
                raise SchemaError(f"{q.name}: a value without its error estimate")
            if q.name in self.part_errors and q.name not in self.parts:
                raise SchemaError(f"{q.name}: errors of parts it was not given")
            if view in q.part_errors and self.parts.get(q.name) and (
                    q.name not in self.part_errors):
                raise SchemaError(f"{q.name}: parts without their error estimates")


def _unique(names, what: str) -> None:
    seen = set()
    for n in names:
        if n in seen:
            raise SchemaError(f"{what} {n!r} is declared twice")
        seen.add(n)


def _same_keys(what: str, order: tuple[str, ...], declared: tuple[str, ...],
               subset: bool = False) -> None:
    """A layout lists exactly the keys the declaration gives its view (``subset``: some
    of them), once each; the status and ``errors`` where the view has them (a load may
    judge none)."""
    _unique(order, f"{what} layout key")
    optional = {ERRORS, *STATUS}
    missing = set() if subset else set(declared) - set(order) - optional
    extra = set(order) - set(declared) - optional
    if missing or extra:
        raise SchemaError(f"the {what} layout misses {sorted(missing)} and lists "
                          f"{sorted(extra)} the quantities do not give")


__all__ = ["Quantity", "Schema", "Values", "SchemaError", "RUN", "SWEEP", "BOTH",
           "ESTIMATE", "CONVERGED", "ERRORS"]
