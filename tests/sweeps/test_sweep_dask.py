"""Sweeps on a real Dask LocalCluster with two worker processes: the same chunks give
the same results bit for bit as the thread pool."""
import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

from scalebeam_sym.sweeps.driver import sweep  # noqa: E402

pytestmark = pytest.mark.slow

SCENE = {"fluid": {"model": "carreau", "m": 1.25}}
VARY = {"theta0_deg": np.linspace(0, 60, 9), "psidot": np.geomspace(0.1, 10, 8)}
THETA0 = {"theta0_deg": VARY["theta0_deg"]}


def test_local_cluster_matches_threads_bit_for_bit():
    import os

    threads = sweep(SCENE, VARY, workers=2, chunk_points=8)
    before = dict(os.environ)
    on_dask = sweep(SCENE, VARY, workers=2, chunk_points=8, dask="local")
    # the cluster's workers got their environment (dask sets OMP_NUM_THREADS=1 and
    # MALLOC_TRIM_THRESHOLD_ for them); the calling process keeps its own
    assert dict(os.environ) == before
    assert on_dask.stats["chunks"] == threads.stats["chunks"] == 9
    assert on_dask.results.keys() == threads.results.keys()
    for k, v in threads.results.items():
        assert on_dask.results[k].tobytes() == v.tobytes(), k
    assert on_dask.notes == threads.notes


def test_dask_runs_in_other_processes(monkeypatch):
    """The chunks really run in the workers: a patch in this process does not reach them."""
    import scalebeam_sym.sweeps.grid as sw

    def boom(*a, **kw):
        raise AssertionError("evaluated in the calling process")

    ref = sweep(SCENE, THETA0, workers=1)
    monkeypatch.setattr(sw, "evaluate_points", boom)
    res = sweep(SCENE, THETA0, workers=2, chunk_points=3, dask="local")
    assert res.results["RED"].tobytes() == ref.results["RED"].tobytes()


def test_unreachable_scheduler_is_one_line(capsys, monkeypatch):
    import scalebeam_sym.sweeps.executors.dask_cluster as dp

    monkeypatch.setattr(dp, "CONNECT_TIMEOUT", 2)
    from scalebeam_sym.cli.app import main

    assert main(["sweep", "--vary", "eta=3:4:2", "--dask", "tcp://127.0.0.1:9", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--dask" in err


def test_cli_dask_local_writes_the_same_zarr_store(tmp_path):
    pytest.importorskip("zarr")
    xr = pytest.importorskip("xarray")
    from scalebeam_sym.sweeps import stores as store
    from scalebeam_sym.cli.app import main

    argv = ["sweep", "ramp_carreau", "--vary", "theta0_deg=0:60:5", "--vary",
            "psidot=0.1:10:4:log", "--format", "zarr", "--chunk", "4", "--quiet"]
    assert main([*argv, "--out", str(tmp_path / "a"), "--dask", "local"]) == 0
    assert main([*argv, "--out", str(tmp_path / "b"), "--workers", "2"]) == 0
    a = store.open_dataset(tmp_path / "a" / "ramp_carreau_sweep.zarr").load()
    b = store.open_dataset(tmp_path / "b" / "ramp_carreau_sweep.zarr").load()
    xr.testing.assert_identical(a, b)
    for k in a.data_vars:
        assert a[k].values.tobytes() == b[k].values.tobytes()


def test_a_client_of_the_callers_own_is_used_and_left_open():
    threads = sweep(SCENE, THETA0, workers=1)
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    client = distributed.Client(cluster)
    try:
        res = sweep(SCENE, THETA0, chunk_points=3, dask=client)
        assert res.results["RED"].tobytes() == threads.results["RED"].tobytes()
        assert res.stats["chunks"] == 3
        assert client.status == "running"  # not closed by the sweep
        again = sweep(SCENE, THETA0, chunk_points=3, dask=client)
        assert again.results["RED"].tobytes() == threads.results["RED"].tobytes()
    finally:
        client.close()
        cluster.close()


@pytest.mark.parametrize("bad", ["", "  ", 3, object()])
def test_a_dask_that_is_no_address_and_no_client_is_refused(bad):
    from scalebeam_sym.errors import InputError

    with pytest.raises(InputError, match="or a distributed.Client"):
        sweep(SCENE, THETA0, dask=bad)


def test_a_local_cluster_leaves_dasks_global_scheduler_alone():
    """The sweep's client is not dask's default: while it runs, and after, a dask
    computation elsewhere in the process uses the scheduler it had (a default client sets
    the global one, and a close that fails half-way would leave it pointing at a client
    that is gone: every later xarray or dask call then fails)."""
    import dask

    from scalebeam_sym.results.progress import Progress

    seen = []

    class Watch(Progress):
        def update(self, n=1):
            seen.append(dask.config.get("scheduler", None))
            super().update(n)

    before = dask.config.get("scheduler", None)
    sweep(SCENE, THETA0, workers=2, chunk_points=3, dask="local",
          progress=lambda total, label, unit: Watch(total, label, unit))
    assert seen and set(seen) == {before}
    assert dask.config.get("scheduler", None) == before
    assert dask.delayed(sum)([1, 2]).compute() == 3
