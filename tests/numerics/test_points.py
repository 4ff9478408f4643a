"""distinct_points: every point gets its own row back, and no row is evaluated twice.

The cases are the layouts a sweep chunk produces (columns that vary along one grid axis,
materialised or broadcast, columns of two axes, unused axes) and the ones that must fall
back to the sort (repeated values along an axis, rows equal across axes, NaN).
"""
import numpy as np
import pytest

from scalebeam_sym.numerics.points import distinct_points, on_varying_axes


def _rebuilt(shape, cols, inv):
    """Each input column as the caller reconstructs it from the distinct rows."""
    out = []
    for c in cols:
        c = np.asarray(c)
        if c.ndim == 0:
            out.append(np.broadcast_to(c, shape))
        elif inv is None:
            out.append(c.reshape(shape))
        else:
            out.append(c[inv].reshape(shape))
    return out


def _true_rows(shape, arrays):
    stacked = np.stack([np.broadcast_to(a, shape).reshape(-1) for a in arrays], axis=1)
    return len(np.unique(stacked, axis=0))


def _check(shape, arrays):
    cols, inv = distinct_points(shape, *arrays)
    for got, want in zip(_rebuilt(shape, cols, inv), arrays):
        assert np.array_equal(got, np.broadcast_to(want, shape), equal_nan=True)
    rows = max(np.size(c) for c in cols)
    return cols, inv, rows


G0 = np.linspace(0.0, 1.0, 5)[:, None]           # varies along axis 0
G1 = np.geomspace(0.1, 10.0, 7)[None, :]         # along axis 1
SHAPE = (5, 7)


def test_a_full_grid_is_distinct_without_a_sort_or_an_inverse():
    # materialised, as a scene's resolve hands them over, and a column of both axes
    arrays = [np.broadcast_to(G0, SHAPE).copy(), np.broadcast_to(G1, SHAPE).copy(),
              G0 * G1, np.asarray(3.0)]
    cols, inv, rows = _check(SHAPE, arrays)
    assert inv is None and rows == 35
    assert np.ndim(cols[3]) == 0


def test_an_axis_no_column_varies_along_is_dropped():
    # a geometry of θ0 alone on a (θ0, ψ̇) block: one row per θ0
    arrays = [np.broadcast_to(G0, SHAPE).copy(), np.asarray(5.0)]
    cols, inv, rows = _check(SHAPE, arrays)
    assert rows == 5 and inv is not None and inv.shape == (35,)
    shape3 = (4, 3, 6)
    a = np.broadcast_to(np.arange(6.0)[None, None, :], shape3).copy()
    b = np.broadcast_to(np.arange(4.0)[:, None, None] ** 2, shape3)  # zero strides
    cols, inv, rows = _check(shape3, [a, b])
    assert rows == 24


@pytest.mark.parametrize("arrays", [
    # repeated values along an axis: not a witness of distinct rows
    [np.broadcast_to(np.array([1.0, 2.0, 1.0, 3.0, 2.0])[:, None], SHAPE).copy(),
     np.broadcast_to(G1, SHAPE).copy()],
    # monotone along axis 0 but varying along axis 1 too, with rows equal across axes
    [np.add.outer(np.arange(5.0), np.arange(7.0)), np.asarray(1.0)],
    [np.add.outer(np.arange(5.0), np.arange(7.0)), np.broadcast_to(G0, SHAPE).copy()],
    # NaN never equals itself: the sort keeps such rows apart, and they still come back
    [np.where(np.arange(35).reshape(SHAPE) % 4 == 0, np.nan, 1.0),
     np.broadcast_to(G0, SHAPE).copy()],
])
def test_batches_without_grid_structure_are_sorted_and_rebuilt(arrays):
    cols, inv, rows = _check(SHAPE, arrays)
    if not any(np.isnan(np.asarray(a)).any() for a in arrays):
        assert rows == _true_rows(SHAPE, arrays)


def test_one_dimensional_and_trivial_batches():
    x = np.linspace(0.0, 1.0, 9)
    cols, inv, rows = _check((9,), [x, np.asarray(2.0)])
    assert inv is None and rows == 9
    cols, inv, rows = _check((9,), [np.asarray(1.0), np.asarray(2.0)])
    assert rows == 1 and inv.shape == (9,)
    cols, inv, rows = _check((4,), [np.array([2.0, 1.0, 2.0, 1.0])])
    assert rows == 2
    cols, inv = distinct_points((0, 3), np.zeros((0, 3)))
    assert inv is None and cols[0].size == 0


# ---------------------------------------------------------------- on_varying_axes
def _recording(fn):
    """fn, recording the number of entries of its largest argument at each call."""
    sizes = []

    def wrapped(*args):
        sizes.append(max(np.size(a) for a in args))
        return fn(*args)
    return wrapped, sizes


def _law(x, y, z):
    return np.exp(-x) * np.sin(3.0 * y) + z


@pytest.mark.parametrize("arrays, evaluated", [
    # a geometry factor of θ0 alone on a (θ0, ψ̇) block, materialised: one per θ0
    ([np.broadcast_to(G0, SHAPE).copy(), np.asarray(0.5), np.asarray(2.0)], 5),
    # broadcast (zero strides) and a column of the other axis: the full grid, as given
    ([np.broadcast_to(G0, SHAPE), np.broadcast_to(G1, SHAPE).copy(), 1.0], 35),
    # every argument constant
    ([np.full(SHAPE, 0.25), 2.0, np.asarray(1.0)], 1),
    # a column of axis 1 only
    ([0.1, np.broadcast_to(G1, SHAPE).copy(), G1], 7),
])
def test_on_varying_axes_is_the_direct_evaluation_on_fewer_points(arrays, evaluated):
    fn, sizes = _recording(_law)
    got = on_varying_axes(fn, SHAPE, *arrays)
    want = _law(*(np.broadcast_to(np.asarray(a, float), SHAPE) for a in arrays))
    assert got.shape == SHAPE
    assert np.array_equal(got, want)  # an elementwise law: the same bits, point by point
    assert sizes == [evaluated]


def test_on_varying_axes_of_three_axes_drops_only_the_unused_one():
    shape = (4, 3, 6)
    a = np.broadcast_to(np.arange(4.0)[:, None, None], shape).copy()
    b = np.broadcast_to(np.linspace(0, 1, 6)[None, None, :], shape).copy()
    fn, sizes = _recording(_law)
    got = on_varying_axes(fn, shape, a, b, 0.0)
    assert np.array_equal(got, _law(a, b, 0.0)) and sizes == [24]


def test_on_varying_axes_leaves_one_dimensional_and_empty_batches_alone():
    fn, sizes = _recording(_law)
    x = np.array([0.0, 0.0, 1.0])
    assert np.array_equal(on_varying_axes(fn, (3,), x, x, x), _law(x, x, x))
    empty = np.zeros((0, 4))
    assert on_varying_axes(fn, (0, 4), empty, empty, empty).shape == (0, 4)
    assert sizes == [3, 0]
