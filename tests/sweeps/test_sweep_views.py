"""A sweep's repr and HTML stay short whatever the grid (axes as first … last, the
results as ranges with units), and its grid as a DataFrame is the CSV's rows exactly."""
from __future__ import annotations

import numpy as np
import pytest

import scalebeam_sym as sb


@pytest.fixture(scope="module")
def grid():
    return sb.sweep("default", vary={"theta0_deg": np.linspace(5, 40, 100),
                                     "d": np.geomspace(1e-3, 1e-2, 100)},
                    log=("d",), backend="numpy")


def test_repr_and_html_of_ten_thousand_points_are_short(grid):
    text, h = repr(grid), grid._repr_html_()
    assert len(text) < 1000 and len(h) < 1024 and len(text.splitlines()) <= 8
    assert "theta0_deg = 5 … 40 deg (100)" in text
    assert "d = 0.001 … 0.01 m (100), log" in text
    assert "points = 10000 (100, 100)" in text
    lo, hi = np.nanmin(grid.results["RED"]), np.nanmax(grid.results["RED"])
    assert f"RED = {lo:.6g} … {hi:.6g}" in text
    assert "converged = 10000 of 10000 points" in text and "backend = numpy" in text
    assert "<th>RED</th>" in h and "…" in h


def test_to_dataframe_is_the_grid_exactly(grid):
    pytest.importorskip("pandas")
    df = grid.to_dataframe()
    assert list(df.columns) == list(grid.axes) + list(grid.results)
    assert len(df) == 10_000
    t, d = np.meshgrid(grid.axes["theta0_deg"], grid.axes["d"], indexing="ij")
    assert np.array_equal(df["theta0_deg"].to_numpy(), t.ravel())
    assert np.array_equal(df["d"].to_numpy(), d.ravel())
    for k, v in grid.results.items():
        col = df[k].to_numpy()
        assert col.dtype == v.dtype
        assert np.array_equal(col, v.ravel(), equal_nan=True)
    # the same rows as the CSV
    first = grid.to_csv().splitlines()[1].split(",")
    assert [float(x) for x in first] == [float(x) for x in df.iloc[0]]


def test_to_dict_keeps_its_keys(grid):
    assert list(grid.to_dict()) == ["scene", "load", "effects", "axes", "shape", "results",
                                    "stats", "notes"]


def test_a_sweep_streamed_to_a_store_shows_its_ranges(tmp_path):
    pytest.importorskip("zarr")
    w = sb.sweep("default", vary={"theta0_deg": [5.0, 10.0, 20.0]}, backend="numpy",
                 store=tmp_path / "grid.zarr")
    assert not w.results
    text = repr(w)
    lo, hi = w.ranges["RED"]
    assert f"RED = {lo:.6g} … {hi:.6g}" in text and f"store = {w.store}" in text
    assert w.main_quantity == "RED"
    with pytest.raises(ValueError, match="store"):
        w.to_dataframe()
