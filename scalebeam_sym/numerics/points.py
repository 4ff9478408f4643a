"""Distinct parameter points of a batch: evaluate once per distinct row, spread after.

A sweep over fluid parameters repeats one geometry; a sweep over the geometry repeats
the fluid.  These helpers find the distinct rows of broadcast columns cheaply (constant
columns stay scalars; a strictly monotone column means every row is distinct already).
"""
from __future__ import annotations

import math

import numpy as np


def unique_rows(*arrays: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """Distinct rows of the stacked columns (sorted) and the inverse index."""
    cols = [np.ravel(np.asarray(a, float)) for a in arrays]
    n = cols[0].size
    if n == 0:
        return [c.copy() for c in cols], np.zeros(0, np.intp)
    # lexsort + neighbour comparison: far cheaper than np.unique(axis=0) on small batches
    order = np.lexsort(cols[::-1])
    new = np.zeros(n, bool)
    new[0] = True
    for c in cols:
        sc = c[order]
        new[1:] |= sc[1:] != sc[:-1]
    group = np.cumsum(new) - 1
    inverse = np.empty(n, np.intp)
    inverse[order] = group
    first = order[new]
    return [c[first] for c in cols], inverse


def common_shape(arrays) -> tuple:
    """np.broadcast_shapes of the arrays' shapes, without its cost in the common cases
    (all one shape, or one shape and 0-d values)."""
    shapes = {x.shape for x in arrays}
    if len(shapes) == 1:
        return shapes.pop()
    if len(shapes) == 2 and () in shapes:
        return (shapes - {()}).pop()
    return np.broadcast_shapes(*shapes)


def is_constant(x: np.ndarray) -> bool:
    """Whether every entry of x equals the first (a broadcast scalar has zero strides)."""
    if x.size <= 1 or not any(x.strides):
        return True
    f = x.reshape(-1)
    return bool(f[0] == f[-1] and np.all(f == f[0]))


def distinct_points(shape: tuple, *arrays: np.ndarray) -> tuple[list, np.ndarray | None]:
    """Distinct rows of columns broadcast to ``shape``, for evaluation (order not sorted).

    Constant columns come back as 0-d arrays (scalars for the evaluators); the inverse is
    None when the rows are already distinct (a strictly monotone column, as in a sweep),
    which spares both the sort and the gathers back to the inputs.
    """
    n = math.prod(shape)
    if n == 0:
        return [np.zeros(0) for _ in arrays], None
    const = [is_constant(x) for x in arrays]
    if all(const):
        return [np.asarray(x.reshape(-1)[0], float) for x in arrays], np.zeros(n, np.intp)
    flat = {i: (x if x.shape == shape else np.broadcast_to(x, shape)).reshape(-1)
            for i, x in enumerate(arrays) if not const[i]}
    for c in flat.values():
        d = np.diff(c)
        if np.all(d > 0) or np.all(d < 0):
            cols = [np.asarray(x.reshape(-1)[0], float) if const[i] else
                    np.ascontiguousarray(flat[i]) for i, x in enumerate(arrays)]
            return cols, None
    varying, inv = unique_rows(*flat.values())
    it = iter(varying)
    cols = [np.asarray(x.reshape(-1)[0], float) if const[i] else next(it)
            for i, x in enumerate(arrays)]
    return cols, inv


__all__ = ["unique_rows", "common_shape", "is_constant", "distinct_points"]
