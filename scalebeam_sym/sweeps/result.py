"""The result of a sweep held in memory: axes, result arrays, statistics, units and the
scene's own values; JSON, CSV and xarray views of it."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterator

import numpy as np

from ..results.result import csv_chunks, jsonable
from ..results.summary import Summary, capped, number, pandas, span


@dataclass(repr=False)
class SweepResult(Summary):
    """Axes (ordered, key → 1-D values) and result arrays of shape (len(ax1), len(ax2), ...)."""

    scene: str
    load: str
    effects: list[str]
    axes: dict[str, np.ndarray]
    results: dict[str, np.ndarray]
    stats: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    #: axis names spaced logarithmically (for plots)
    log_axes: tuple[str, ...] = ()
    #: finite (min, max) of each result over the grid (None where none is finite)
    ranges: dict[str, Any] = field(default_factory=dict)
    #: units of the axes and the results, and the scene's own values (for attributes)
    units: dict[str, str] = field(default_factory=dict)
    scene_values: dict[str, Any] = field(default_factory=dict)
    #: what each result holds, in words (a store's ``long_name``)
    long_names: dict[str, str] = field(default_factory=dict)
    #: the path of the store the sweep was written to (None: in memory only)
    store: str | None = None

    def to_xarray(self):
        """An ``xarray.Dataset``: one dimension per axis, one variable per result, units
        and the scene in attributes (needs the ``xarray`` extra)."""
        from .stores import to_xarray

        return to_xarray(self)

    @property
    def main_quantity(self) -> str:
        # a sweep streamed to a store has no arrays here, but the ranges of its results
        names = self.results or self.ranges
        for k in ("RED", "RED_quarter", "U_el"):
            if k in names:
                return k
        return next(iter(names))

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.axes.values())

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``scalebeam sweep --json``: axes and result arrays, or, for
        a sweep streamed to a store (no arrays here), where it went and its ranges."""
        if self.store is not None and not self.results:
            return jsonable({"scene": self.scene, "load": self.load, "effects": self.effects,
                             "shape": list(self.shape), "store": self.store,
                             "stats": self.stats, "ranges": self.ranges,
                             "notes": self.notes})
        return jsonable({"scene": self.scene, "load": self.load, "effects": self.effects,
                         "axes": {k: v for k, v in self.axes.items()},
                         "shape": list(self.shape), "results": self.results,
                         "stats": self.stats, "notes": self.notes})

    def to_dataframe(self):
        """One row per grid point, the axes' values then every result (C order, as
        :meth:`to_csv`), as a ``pandas.DataFrame`` (needs pandas)."""
        if not self.results and self.store is not None:
            raise ValueError("the sweep holds no arrays (it went to a store): open the store")
        pd = pandas()
        grids = np.meshgrid(*self.axes.values(), indexing="ij")
        cols = {k: g.ravel() for k, g in zip(self.axes, grids)}
        cols.update({k: np.asarray(v).ravel() for k, v in self.results.items()})
        return pd.DataFrame(cols)

    def _summary(self):
        rows = [(k, span(v, self.units.get(k)) + (", log" if k in self.log_axes else ""))
                for k, v in self.axes.items()]
        rows.append(("points", f"{int(np.prod(self.shape))} {self.shape}"))
        ranges = dict(self.ranges)
        for k, v in self.results.items():
            if k not in ranges and v.dtype.kind == "f":
                finite = v[np.isfinite(v)]
                ranges[k] = [finite.min(), finite.max()] if finite.size else None
        quantities = [self.main_quantity] if self.results or self.ranges else []
        quantities += [k for k in ranges if k not in quantities and
                       not k.endswith("_error") and k != "converged"]
        found = []
        for k in quantities:
            r = ranges.get(k)
            unit = self.units.get(k)
            found.append((k, "none finite" if r is None else
                          f"{number(r[0])} … {number(r[1], unit)}"))
        rows += capped(found, 6)
        if "not_converged" in self.stats:
            rows.append(("converged", f"{self.stats.get('points', 0) - self.stats['not_converged']}"
                                      f" of {self.stats.get('points', 0)} points"))
        rows.append(("backend", str(self.stats.get("backend"))))
        if self.store is not None:
            rows.append(("store", self.store))
        return f"{self.scene}: {self.load}", rows

    def to_csv(self) -> str:
        """One row per grid point: the axis values, then every result."""
        return "".join(self.csv_chunks())

    def csv_chunks(self) -> Iterator[str]:
        """:meth:`to_csv` in pieces, for streaming a large grid to a file."""
        grids = np.meshgrid(*self.axes.values(), indexing="ij")
        return csv_chunks(list(self.axes) + list(self.results),
                          [*grids, *self.results.values()])


__all__ = ["SweepResult"]
