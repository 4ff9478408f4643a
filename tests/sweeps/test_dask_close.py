"""Closing a local cluster that an interrupt left half-way: dask's close fails (a nanny
caught while its worker (re)starts), and the close still ends the worker processes and
removes the scratch, in that order (a live worker would write there again)."""
import subprocess
import sys

from scalebeam_sym.sweeps.executors import dask_cluster


class _FailingCluster:
    """A cluster whose close raises as dask's does on a nanny in ``Status.init``."""

    def close(self, timeout=None):
        raise AssertionError("Status.init")


class _Client:
    def close(self):
        raise OSError("the scheduler went away")


def _writes_there(path):
    import pathlib
    import time

    p = pathlib.Path(path)
    while True:
        p.mkdir(exist_ok=True)
        (p / "spill").write_text("x")
        time.sleep(0.01)


def _worker(target, *args, name=dask_cluster.WORKER_NAME + " (from Nanny)"):
    import multiprocessing

    p = multiprocessing.get_context("spawn").Process(target=target, args=args, name=name,
                                                     daemon=True)
    p.start()
    return p


def test_a_close_that_fails_still_ends_the_workers_then_removes_the_scratch(tmp_path):
    scratch = tmp_path / "scalebeam-dask-x"
    scratch.mkdir()
    worker = _worker(_writes_there, str(scratch))  # a stand-in: writes while it lives
    try:
        dask_cluster._close_local(_Client(), _FailingCluster(), str(scratch))
        assert not worker.is_alive()
        assert not scratch.exists()
    finally:
        worker.kill()


def test_workers_of_another_cluster_and_other_children_are_left_alone(tmp_path):
    import time

    other = _worker(time.sleep, 60)  # another cluster's worker, running before
    mine = _worker(time.sleep, 60)
    child = _worker(time.sleep, 60, name="a process of the caller's")
    try:
        dask_cluster.end_workers(spared={other}, wait=10.0, quiet=0.2)
        assert not mine.is_alive()
        assert other.is_alive() and child.is_alive()
    finally:
        for p in (other, mine, child):
            p.kill()


def test_an_error_between_two_chunks_closes_the_executor_at_once(monkeypatch):
    """The executor is a generator; its clean-up (a cluster's close) must run when the
    consumer fails between chunks, not when the generator is collected."""
    import numpy as np
    import pytest

    from scalebeam_sym.sweeps import driver, grid

    closed = []

    def executor(address, scene, axes, plan, todo, backend, workers, gradients=()):
        try:
            for k in todo:
                yield k, grid.evaluate_chunk(scene, axes, plan.block(k), backend, gradients)
        finally:
            closed.append(True)

    class Bar:
        def __init__(self, *a):
            pass

        def update(self, n):
            raise KeyboardInterrupt  # the signal, arriving between two chunks

        def close(self):
            pass

    monkeypatch.setattr(dask_cluster, "run_blocks_dask", executor)
    held = []
    with pytest.raises(KeyboardInterrupt) as info:
        driver.sweep("default", {"psidot": np.geomspace(0.1, 10, 4)}, workers=1,
                     chunk_points=1, dask="local", progress=Bar)
    held.append(info)  # the traceback (and with it the executor's frame) still alive
    assert closed == [True]
