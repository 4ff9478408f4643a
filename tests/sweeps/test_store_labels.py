"""Every variable of a stored sweep says what it holds (``long_name`` beside ``units``),
the same in memory and in every store, and a finished Zarr store has its metadata
consolidated (opened in one read)."""
import json

import numpy as np
import pytest

xr = pytest.importorskip("xarray")
zarr = pytest.importorskip("zarr")

import scalebeam_sym as sb  # noqa: E402
from scalebeam_sym.sweeps import stores  # noqa: E402

VARY = {"eta": np.linspace(3, 7, 3), "theta0_deg": np.linspace(0, 20, 2)}


def test_every_variable_has_a_long_name_from_the_schema():
    res = sb.sweep(None, VARY, backend="numpy", gradients=True)
    ds = res.to_xarray()
    for k in res.results:
        assert ds[k].attrs["long_name"] and ds[k].attrs["units"], k
    assert ds["RED_error"].attrs["long_name"].startswith("absolute error estimate of RED")
    assert ds["W_D_fluid"].attrs["long_name"].endswith("part fluid")
    assert ds["dRED_deta"].attrs["long_name"] == "derivative dRED/deta"
    assert ds["eta"].attrs["long_name"]  # the axis: its scene key's meaning


def test_a_zarr_store_is_consolidated_and_labelled_like_the_memory(tmp_path):
    path = tmp_path / "s.zarr"
    ref = sb.sweep(None, VARY, backend="numpy")
    sb.sweep(None, VARY, backend="numpy", store=path, chunk_points=2, workers=1)
    meta = json.loads((path / "zarr.json").read_text("utf-8"))
    assert "consolidated_metadata" in meta and meta["consolidated_metadata"]
    ds = xr.open_zarr(path, consolidated=True)  # one read of the consolidated metadata
    for k in ref.results:
        assert ds[k].attrs["long_name"] == ref.to_xarray()[k].attrs["long_name"], k
    xr.testing.assert_identical(stores.open_dataset(path).load(), ref.to_xarray())


@pytest.mark.parametrize("bad", ["", "   "])
def test_an_empty_dask_address_is_refused(bad):
    from scalebeam_sym.errors import InputError

    with pytest.raises(InputError) as info:
        sb.sweep(None, VARY, backend="numpy", dask=bad)
    assert info.value.argument == "dask"


@pytest.mark.parametrize("argv", [["--dask", ""], ["--gradients", ""], ["--gradients", ","]])
def test_empty_option_values_are_refused_on_the_command_line(argv, capsys):
    from scalebeam_sym.cli.app import main

    assert main(["sweep", "--vary", "eta=3:4:2", "--quiet", "--backend", "numpy", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and argv[0] in err
