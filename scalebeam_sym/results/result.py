"""The result of a scene run: curves (arrays) and scalars, JSON- and CSV-ready.

``Result.to_dict()`` is the ``scalebeam run --json`` object: ``effects``, ``load``,
``assumptions``, ``parameters``, ``defaults_applied``, ``ignored``, ``notes`` and

* ramp: arrays ``psi``, ``Mbar`` (+ ``Mbar_<effect>`` parts), scalars ``U_el``, ``W_D``,
  ``RED``, ``beta``, ``psi_engage``, ``error_estimate``;
* sine: arrays ``t``, ``t_over_Tn``, ``psi``, ``Mbar`` (+ parts, ``W_D_t`` the dissipated
  energy accumulated since t = 0), scalars ``omega_n``, ``RED_quarter``, ``RED_cycle``,
  ``W_quarter``, ``W_cycle``, ``U_el`` (at the peak), ``error_estimate``, and the
  per-cycle damping measures ``U_max``, ``loss_factor``, ``zeta_eq``, ``SDC``,
  ``M_storage``, ``M_loss``, ``tan_delta``, ``W_parts`` (numerics/damping.py); the
  hysteresis loop is ``tables["loop"]``.

Keys of effects a scene did not call are absent.  ``error_estimate`` is the largest
relative error estimate of the integrated quantities (``errors`` has the absolute ones,
``converged`` says whether all met ``rtol``).  Attribute access mirrors the keys
(``result.RED``, ``result.psi``).  ``repr`` is a few lines (scene, load, the scalars with
their units, converged, backend), ``to_dataframe()`` the curves, one row per sample.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any, Iterator

import numpy as np

from .summary import Summary, capped, number, pandas


def jsonable(v: Any) -> Any:
    """Plain JSON types; non-finite floats become None (JSON has no inf/NaN)."""
    if isinstance(v, dict):
        return {k: jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return jsonable(v.tolist())
    if isinstance(v, (np.bool_, bool)):
        return bool(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        x = float(v)
        return x if math.isfinite(x) else None
    return v


@dataclass(repr=False)
class Result(Summary):
    """Curves and scalars of one run, plus where every input came from."""

    scene: str
    effects: list[str]
    load: dict[str, Any]
    curves: dict[str, np.ndarray]
    scalars: dict[str, Any]
    parameters: dict[str, dict]
    assumptions: list[str] = field(default_factory=list)
    defaults_applied: list[str] = field(default_factory=list)
    ignored: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)
    #: curves on grids of their own (a sine's hysteresis loop: ``tables["loop"]``), not in
    #: the JSON; ``--out`` writes each as ``<scene>_<name>.csv``
    tables: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    #: the unit of each scalar the load declares (its schema's; "1": dimensionless), for
    #: the summary; not in the JSON
    units: dict[str, str] = field(default_factory=dict)

    def __getattr__(self, name: str):
        # Only called when normal lookup fails: expose curves and scalars as attributes.
        d = self.__dict__
        if name in d.get("curves", {}):
            return d["curves"][name]
        if name in d.get("scalars", {}):
            return d["scalars"][name]
        raise AttributeError(f"Result has no field {name!r}")

    def __getitem__(self, name: str):
        return self.to_dict()[name]

    @property
    def kind(self) -> str:
        return self.load["kind"]

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``scalebeam run --json``."""
        out: dict[str, Any] = {"scene": self.scene, "effects": list(self.effects),
                               "load": dict(self.load)}
        out.update({k: v for k, v in self.curves.items()})
        out.update(self.scalars)
        out.update({"assumptions": list(self.assumptions), "parameters": self.parameters,
                    "defaults_applied": list(self.defaults_applied),
                    "ignored": dict(self.ignored), "notes": list(self.notes)})
        out.update(self.meta)
        return jsonable(out)

    def to_dataframe(self):
        """The curves as a ``pandas.DataFrame``, one row per sample (needs pandas)."""
        pd = pandas()
        return pd.DataFrame({k: np.asarray(v) for k, v in self.curves.items()})

    def _summary(self):
        load = ", ".join(f"{k} = {number(v)}" for k, v in self.load.items() if k != "kind")
        title = f"{self.scene}: {self.load.get('kind')} ({load})" if load else \
            f"{self.scene}: {self.load.get('kind')}"
        skip = {"converged", "error_estimate"}
        # the load's quantities in their declared order first, then any other scalar
        order = [k for k in self.units if k in self.scalars]
        order += [k for k in self.scalars if k not in self.units]
        rows = [(k, number(self.scalars[k], self.units.get(k))) for k in order
                if k not in skip and (self.scalars[k] is None or
                                      isinstance(self.scalars[k], (int, float, np.number)))]
        rows = capped(rows, 10)
        n = len(next(iter(self.curves.values()))) if self.curves else 0
        rows += [("converged", number(self.scalars.get("converged"))),
                 ("error_estimate", number(self.scalars.get("error_estimate"))),
                 ("backend", str(self.meta.get("backend"))),
                 ("curves", f"{len(self.curves)} × {n} samples")]
        return title, rows

    def to_json(self, indent: int | None = None) -> str:
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)

    def to_csv(self) -> str:
        """The curves as CSV: one header row of names, one row per sample."""
        names = list(self.curves)
        return csv_text(names, [self.curves[n] for n in names])


def csv_text(names, columns) -> str:
    """CSV of equal-length columns: a header row of names, then one row per sample, every
    number with 17 significant digits (round-trips a float64)."""
    return "".join(csv_chunks(names, columns))


def csv_chunks(names, columns, rows_per_chunk: int = 10_000) -> Iterator[str]:
    """:func:`csv_text` as a sequence of strings of ``rows_per_chunk`` rows each, so a large
    grid is streamed to its file and never held as one string."""
    yield ",".join(names) + "\n"
    cols = [np.asarray(c, float).ravel() for c in columns]
    n = len(cols[0]) if cols else 0
    for i in range(0, n, rows_per_chunk):
        block = np.column_stack([c[i:i + rows_per_chunk] for c in cols])
        yield "".join(",".join(f"{x:.17g}" for x in row) + "\n" for row in block)


__all__ = ["Result", "jsonable", "csv_text", "csv_chunks"]
