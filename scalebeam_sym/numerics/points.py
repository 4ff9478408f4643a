"""Distinct parameter points of a batch: evaluate once per distinct row, spread after.

A sweep over fluid parameters repeats one geometry; a sweep over the geometry repeats
the fluid.  These helpers find the distinct rows of broadcast columns cheaply (constant
columns stay scalars; a strictly monotone column means every row is distinct already).
"""
from __future__ import annotations

import math
from typing import Any, Callable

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


def _constant_along(x: np.ndarray, axis: int) -> bool:
    """Whether x (of the batch shape) repeats its first slice along ``axis``."""
    if x.shape[axis] <= 1 or x.strides[axis] == 0:
        return True
    first = x[(slice(None),) * axis + (slice(0, 1),)]
    return bool(np.all(x == first))


def _strictly_monotone(c: np.ndarray) -> bool:
    d = np.diff(c)
    return bool(np.all(d > 0) or np.all(d < 0))


def distinct_points(shape: tuple, *arrays: np.ndarray) -> tuple[list, np.ndarray | None]:
    """Distinct rows of columns broadcast to ``shape``, for evaluation (order not sorted).

    Constant columns come back as 0-d arrays (scalars for the evaluators); the inverse is
    None when the rows are already distinct, which spares the gathers back to the inputs.

    A sweep's chunk is a block of a grid, so before any sort the grid's structure is
    used: axes along which no column varies are dropped (a geometry that depends on θ0
    alone is solved once per θ0 of the block), and the rows of what is left are known to
    be distinct when every remaining axis has a column that varies along it alone and
    strictly monotonically (θ0 along one axis, ψ̇ along the other).  Only a batch
    without that structure is sorted.
    """
    n = math.prod(shape)
    if n == 0:
        return [np.zeros(0) for _ in arrays], None
    const = [is_constant(x) for x in arrays]
    if all(const):
        return [np.asarray(x.reshape(-1)[0], float) for x in arrays], np.zeros(n, np.intp)
    grid = {i: (x if x.shape == shape else np.broadcast_to(x, shape))
            for i, x in enumerate(arrays) if not const[i]}
    along = {i: {k for k in range(len(shape)) if not _constant_along(x, k)}
             for i, x in grid.items()}
    used = sorted(set().union(*along.values()))
    # the sub-grid over the used axes: index 0 along the others
    pick = tuple(slice(None) if k in used else 0 for k in range(len(shape)))
    sub = {i: np.ascontiguousarray(x[pick]).reshape(-1) for i, x in grid.items()}
    sub_shape = tuple(shape[k] for k in used)
    distinct = all(any(along[i] == {k} and _strictly_monotone(
        grid[i][tuple(slice(None) if j == k else 0 for j in range(len(shape)))])
        for i in grid) for k in used)
    if distinct:
        varying, inv = list(sub.values()), None
    else:
        varying, inv = unique_rows(*sub.values())
    if len(used) < len(shape):
        # each point's row in the sub-grid, spread over the dropped axes
        index = np.arange(math.prod(sub_shape)).reshape(
            tuple(shape[k] if k in used else 1 for k in range(len(shape))))
        index = np.broadcast_to(index, shape).reshape(-1)
        inv = index if inv is None else inv[index]
    it = iter(varying)
    cols = [np.asarray(x.reshape(-1)[0], float) if const[i] else next(it)
            for i, x in enumerate(arrays)]
    return cols, inv


def on_varying_axes(fn: Callable[..., Any], shape: tuple, *arrays) -> np.ndarray:
    """``fn(*arrays)`` of an elementwise ``fn``, the arrays broadcast to ``shape``: evaluated
    once per point of the sub-grid of the axes along which some argument varies, and
    broadcast back over the others (a read-only view).

    A chunk of a (θ0, ψ̇) grid evaluates a geometry factor once per θ0, not once per
    point; where every axis varies, ``fn`` gets the arrays as they are.  No sort: this
    only reads the grid's structure, so it never costs more than a pass per argument.
    """
    arrays = [np.asarray(x, float) for x in arrays]
    if len(shape) < 2 or math.prod(shape) == 0:
        return fn(*arrays)
    const = [is_constant(x) for x in arrays]
    grid = {i: (x if x.shape == shape else np.broadcast_to(x, shape))
            for i, x in enumerate(arrays) if not const[i]}
    used = {k for x in grid.values() for k in range(len(shape)) if not _constant_along(x, k)}
    if len(used) == len(shape):
        return fn(*arrays)
    pick = tuple(slice(None) if k in used else slice(0, 1) for k in range(len(shape)))
    args = [grid[i][pick] if i in grid else x.reshape(-1)[0] for i, x in enumerate(arrays)]
    return np.broadcast_to(fn(*args), shape)


__all__ = ["unique_rows", "common_shape", "is_constant", "distinct_points", "on_varying_axes"]
