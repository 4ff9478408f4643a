"""The result of a sweep held in memory: axes, result arrays, statistics, units and the
scene's own values; JSON, CSV and xarray views of it."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterator

import numpy as np

from ..results.result import csv_chunks, jsonable


@dataclass
class SweepResult:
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
    #: the path of the store the sweep was written to (None: in memory only)
    store: str | None = None

    def to_xarray(self):
        """An ``xarray.Dataset``: one dimension per axis, one variable per result, units
        and the scene in attributes (needs the ``xarray`` extra)."""
        from .stores import to_xarray

        return to_xarray(self)

    @property
    def main_quantity(self) -> str:
        for k in ("RED", "RED_quarter", "U_el"):
            if k in self.results:
                return k
        return next(iter(self.results))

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

    def to_csv(self) -> str:
        """One row per grid point: the axis values, then every result."""
        return "".join(self.csv_chunks())

    def csv_chunks(self) -> Iterator[str]:
        """:meth:`to_csv` in pieces, for streaming a large grid to a file."""
        grids = np.meshgrid(*self.axes.values(), indexing="ij")
        return csv_chunks(list(self.axes) + list(self.results),
                          [*grids, *self.results.values()])


__all__ = ["SweepResult"]
