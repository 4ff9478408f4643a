"""Labelled sweep output: to_xarray, every --format, Zarr written chunk by chunk and
resumed after a kill (the finished store equals an uninterrupted run's)."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

xr = pytest.importorskip("xarray")
zarr = pytest.importorskip("zarr")

from scalebeam_sym.sweeps import stores as store  # noqa: E402
from scalebeam_sym.cli.app import main  # noqa: E402
from scalebeam_sym.sweeps.grid import prepare  # noqa: E402
from scalebeam_sym.sweeps.driver import sweep
from scalebeam_sym.sweeps.driver import run_sweep  # noqa: E402
from scalebeam_sym.cli.grammar import parse_grid  # noqa: E402

#: the grid as the command line says it, and as the library takes it (the same values)
VARY_TEXT = ["eta=3:7:6", "delta_L=1e-4:1e-2:5:log"]
VARY, LOG = parse_grid(VARY_TEXT)


def test_to_xarray_has_dimensions_coordinates_units_and_the_scene():
    res = sweep({"fluid": {"model": "carreau", "m": 1.25}, "scales": {"theta0_deg": 10.0}},
                {"theta0_deg": np.linspace(0, 40, 4), "psidot": np.geomspace(0.1, 10, 3)},
                log=("psidot",))
    ds = res.to_xarray()
    assert ds.sizes == {"theta0_deg": 4, "psidot": 3}
    np.testing.assert_array_equal(ds["theta0_deg"].values, res.axes["theta0_deg"])
    assert ds["theta0_deg"].attrs["units"] == "deg"
    assert ds["psidot"].attrs["units"] == "rad/s" and ds["psidot"].attrs["spacing"] == "log"
    assert set(ds.data_vars) == set(res.results)
    assert ds["RED"].dims == ("theta0_deg", "psidot") and ds["RED"].attrs["units"] == "1"
    assert ds["psi_engage"].attrs["units"] == "rad"
    np.testing.assert_array_equal(ds["RED"].values, res.results["RED"])
    scene = json.loads(ds.attrs["scene"])
    assert scene["fluid.model"] == "carreau" and scene["fluid.m"] == 1.25
    assert ds.attrs["load"] == "ramp" and ds.attrs["effects"] == "bending,scales,fluid"


@pytest.mark.parametrize("fmt", ["netcdf", "npz", "csv", "json"])
def test_every_format_round_trips_the_values(fmt, tmp_path):
    assert main(["sweep", *sum((["--vary", v] for v in VARY_TEXT), []), "--out", str(tmp_path),
                 "--format", fmt, "--quiet"]) == 0
    ref = sweep(None, VARY, log=LOG)
    files = list(tmp_path.iterdir())
    assert [f.name for f in files] == [f"default_sweep{store.SUFFIX[fmt]}"]
    path = files[0]
    if fmt == "netcdf":
        ds = store.open_dataset(path).load()
        xr.testing.assert_identical(ds, ref.to_xarray())
    elif fmt == "npz":
        z = np.load(path)
        np.testing.assert_array_equal(z["axis_eta"], ref.axes["eta"])
        for k, v in ref.results.items():
            assert z[k].tobytes() == v.tobytes()
        meta = json.loads(str(z["meta_json"]))
        assert meta["units"]["psi_engage"] == "rad" and meta["axes"] == ["eta", "delta_L"]
    elif fmt == "csv":
        assert path.read_text() == ref.to_csv()
    else:
        assert json.loads(path.read_text())["results"] == ref.to_dict()["results"]


def _zarr_cli(out, *extra, vary=VARY_TEXT):
    return main(["sweep", *sum((["--vary", v] for v in vary), []), "--out", str(out),
                 "--format", "zarr", "--quiet", *extra])


def test_zarr_store_equals_the_in_memory_result(tmp_path):
    assert _zarr_cli(tmp_path, "--chunk", "5", "--workers", "2") == 0
    path = tmp_path / "default_sweep.zarr"
    ds = store.open_dataset(path).load()
    xr.testing.assert_identical(ds, sweep(None, VARY, log=LOG).to_xarray())
    # one Zarr chunk per computed chunk: chunk (1, 5) over a 6 x 5 grid; one marker each
    g = zarr.open_group(str(path), mode="r")
    assert g["RED"].chunks == (1, 5)
    assert sorted(int(p.stem) for p in (tmp_path / "default_sweep.zarr.done").iterdir()) \
        == list(range(6))


def test_existing_store_is_refused_without_resume_and_resume_checks_the_sweep(tmp_path,
                                                                             capsys):
    assert _zarr_cli(tmp_path) == 0
    capsys.readouterr()
    assert _zarr_cli(tmp_path) == 2
    assert "--resume" in capsys.readouterr().err
    assert _zarr_cli(tmp_path, "--resume", vary=["eta=3:7:6", "delta_L=1e-4:1e-2:6:log"]) == 2
    assert "another sweep" in capsys.readouterr().err
    assert _zarr_cli(tmp_path, "--resume", "--backend", "numpy") == 2
    assert "backend" in capsys.readouterr().err
    # a finished store resumed: nothing to compute, still the same data
    assert _zarr_cli(tmp_path, "--resume") == 0
    ds = store.open_dataset(tmp_path / "default_sweep.zarr").load()
    xr.testing.assert_identical(ds, sweep(None, VARY, log=LOG).to_xarray())


def test_resume_recomputes_chunks_without_a_marker_even_if_their_data_is_there(tmp_path):
    s, axes = prepare(None, VARY, LOG)
    path = tmp_path / "default_sweep.zarr"
    run_sweep(s, axes, sink=store.ZarrSink(path, s, axes, "c"), chunk_points=5, workers=1)
    done = tmp_path / "default_sweep.zarr.done"
    # a chunk cut off mid-write: garbage in some of its variables, and no marker
    g = zarr.open_group(str(path), mode="r+")
    g["RED"][2:3, :] = -1.0
    g["U_el"][2:3, :] = np.nan
    (done / "2.json").unlink()
    (done / "4.json").unlink()
    res = run_sweep(s, axes, sink=store.ZarrSink(path, s, axes, "c", resume=True),
                    chunk_points=999, workers=2)  # the store's own chunking wins
    assert res.stats["computed_chunks"] == 2 and res.stats["chunks"] == 6
    ds = store.open_dataset(path).load()
    xr.testing.assert_identical(ds, sweep(None, VARY, log=LOG).to_xarray())


KILL_SCENE = """
[load]
kind = "sine"
omega_ratio = 1.0
[fluid]
model = "carreau"
m = 0.75
"""
KILL_VARY_TEXT = ["omega_ratio=0.3:3:40", "theta0_deg=0:40:6"]


@pytest.mark.slow
def test_a_killed_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    scene = tmp_path / "kill.toml"
    scene.write_text(KILL_SCENE)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "scalebeam_sym", "sweep", str(scene),
           *sum((["--vary", v] for v in KILL_VARY_TEXT), []), "--out", str(out), "--format",
           "zarr", "--chunk", "6", "--workers", "1", "--backend", "numpy", "--quiet"]
    done = out / "kill_sweep.zarr.done"
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 120 and proc.poll() is None:
            if done.is_dir() and len(list(done.glob("*.json"))) >= 3:
                break
            time.sleep(0.005)
        assert proc.poll() is None, "the sweep ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
    markers = len(list(done.glob("*.json")))
    assert 3 <= markers < 40
    assert main(["sweep", str(scene), *sum((["--vary", v] for v in KILL_VARY_TEXT), []),
                 "--out", str(out), "--format", "zarr", "--backend", "numpy", "--quiet",
                 "--resume"]) == 0
    assert len(list(done.glob("*.json"))) == 40
    ds = store.open_dataset(out / "kill_sweep.zarr").load()
    ref = sweep(KILL_SCENE, parse_grid(KILL_VARY_TEXT)[0], backend="numpy").to_xarray()
    ref.attrs["scene_name"], ref.attrs["title"] = "kill", "scalebeam sweep of scene kill"
    xr.testing.assert_identical(ds, ref)


def test_missing_extra_is_one_line(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "zarr", None)  # import zarr now raises ImportError
    assert _zarr_cli(tmp_path) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "scalebeam-sym[zarr]" in err
    assert not list(Path(tmp_path).iterdir())


def test_a_zarr_sweep_is_not_limited_by_memory_an_in_memory_one_is(tmp_path, monkeypatch,
                                                                     capsys):
    # with almost no memory left, the in-memory result is refused at once, while the Zarr
    # store (one chunk in memory at a time) is written
    import scalebeam_sym.sweeps.sizes as sizes

    monkeypatch.setattr(sizes, "available_memory", lambda: 1e3)
    argv = ["sweep", "--vary", "eta=3:6:4", "--vary", "delta_L=1e-4:1e-3:3", "--quiet"]
    assert main([*argv, "--json"]) == 2
    assert "memory" in capsys.readouterr().err
    assert main([*argv, "--out", str(tmp_path), "--format", "zarr"]) == 0
    ds = store.open_dataset(tmp_path / "default_sweep.zarr")
    assert dict(ds.sizes) == {"eta": 4, "delta_L": 3}


def test_python_sweeps_to_every_store_and_resumes_a_zarr_store(tmp_path):
    ref = sweep(None, VARY, log=LOG)
    path = tmp_path / "from_python.zarr"
    res = sweep(None, VARY, log=LOG, store=path, chunk_points=5, workers=1)
    assert res.results == {} and res.stats["chunks"] == 6  # the arrays are in the store
    xr.testing.assert_identical(store.open_dataset(path).load(), ref.to_xarray())
    for k in (1, 3):  # two chunks lost: a resume computes those two only
        (tmp_path / "from_python.zarr.done" / f"{k}.json").unlink()
    again = sweep(None, VARY, log=LOG, store=path, resume=True, workers=1)
    assert again.stats["computed_chunks"] == 2
    xr.testing.assert_identical(store.open_dataset(path).load(), ref.to_xarray())
    for suffix in (".nc", ".npz", ".csv", ".json"):
        out = sweep(None, VARY, log=LOG, store=tmp_path / f"s{suffix}")
        assert (tmp_path / f"s{suffix}").stat().st_size > 0
        np.testing.assert_array_equal(out.results["RED"], ref.results["RED"])
    xr.testing.assert_identical(store.open_dataset(tmp_path / "s.nc").load(),
                                ref.to_xarray())


@pytest.mark.parametrize("kwargs, argument", [
    (dict(resume=True), "resume"),
    (dict(format="zarr"), "format"),
    (dict(store="x.unknown"), "store"),
    (dict(store="x.zarr", format="hdf9"), "format"),
    (dict(store="x.nc", resume=True), "resume"),
])
def test_python_store_arguments_are_checked_before_work(tmp_path, kwargs, argument):
    from scalebeam_sym.errors import InputError

    if "store" in kwargs:
        kwargs = {**kwargs, "store": tmp_path / kwargs["store"]}
    with pytest.raises(InputError) as info:
        sweep(None, VARY, log=LOG, **kwargs)
    assert info.value.argument == argument
    assert not any(tmp_path.iterdir())  # nothing half-written
