"""Sweeps of a load computed point by point (a free vibration: an ODE whose right-hand side
is Python) run on spawned processes: the same results bit for bit as one worker, small
chunks, a dead worker a one-line error, and the same from the command line."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from scalebeam_sym.errors import CannotRun
from scalebeam_sym.sweeps import chunks as ch
from scalebeam_sym.sweeps.grid import pointwise, prepare

#: a short ring-down (two periods, one mode): about 0.7 s a point here
from scalebeam_sym.sweeps.driver import sweep

pytestmark = pytest.mark.slow

FREE = {"effects": ["bending", "scales", "fluid"], "rtol": 1e-7,
        "load": {"kind": "free", "amplitude": 0.15, "periods": 2}}
VARY_TEXT = "theta0_deg=0:20:4"
VARY = {"theta0_deg": np.linspace(0, 20, 4)}  # the same grid


@pytest.fixture(scope="module")
def one_worker():
    return sweep(FREE, VARY, workers=1)


def test_only_the_pointwise_load_is_pointwise():
    assert pointwise(prepare(FREE, VARY)[0])
    assert not pointwise(prepare("ramp_carreau", {"psidot": np.linspace(1, 2, 2)})[0])
    assert not pointwise(prepare("sine", {"omega_ratio": np.linspace(1, 2, 2)})[0])


def test_pointwise_chunks_are_small_and_cover_the_grid():
    assert ch.pointwise_chunk_points(4, 2) == 1
    assert ch.pointwise_chunk_points(1000, 2) == 32  # 16 chunks a worker
    assert ch.pointwise_chunk_points(1, 8) == 1
    plan = ch.plan_chunks((1000,), ch.pointwise_chunk_points(1000, 2))
    assert len(plan) == 32 and sum(plan.points(k) for k in range(len(plan))) == 1000


def test_two_workers_run_processes_with_the_same_results(one_worker):
    two = sweep(FREE, VARY, workers=2)
    assert one_worker.stats["pool"] == "threads" and two.stats["pool"] == "processes"
    assert two.stats["chunks"] == 4 and two.stats["computed_chunks"] == 4
    assert set(two.results) == set(one_worker.results)
    for k, a in one_worker.results.items():
        assert a.tobytes() == two.results[k].tobytes(), k  # bit for bit, NaN included
    assert np.all(np.isfinite(two.results["zeta_positive"]))


def test_a_daemonic_process_sweeps_on_threads(monkeypatch, one_worker):
    # a worker of another pool may not start processes of its own
    import multiprocessing

    monkeypatch.setattr(multiprocessing.current_process(), "daemon", True, raising=False)
    res = sweep(FREE, VARY, workers=2)
    assert res.stats["pool"] == "threads"
    assert res.results["zeta_positive"].tobytes() == one_worker.results["zeta_positive"].tobytes()


class _DiesWhenUnpickled:
    """Sent to a worker as its scene: the worker process exits while it starts."""

    def __reduce__(self):
        return (os._exit, (3,))


def test_a_worker_that_dies_is_a_one_line_error():
    from scalebeam_sym.sweeps.executors.processes import run_blocks_processes

    scene, axes = prepare(FREE, VARY)
    plan = ch.plan_chunks((4,), 1)
    with pytest.raises(CannotRun, match="worker process ended abruptly") as err:
        list(run_blocks_processes(_DiesWhenUnpickled(), axes, plan, range(4), "numpy", 2))
    assert "\n" not in str(err.value)


def test_cli_sweeps_a_pointwise_load_on_processes(tmp_path, one_worker):
    # the whole path from the command line: spawned workers, results back by pickle, the
    # JSON the same as one worker's in this process
    scene = tmp_path / "free.toml"
    scene.write_text('effects = ["bending", "scales", "fluid"]\nrtol = 1e-7\n'
                     '[load]\nkind = "free"\namplitude = 0.15\nperiods = 2\n')
    proc = subprocess.run([sys.executable, "-m", "scalebeam_sym", "sweep", str(scene),
                           "--vary", VARY_TEXT, "--workers", "2", "--json", "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["stats"]["pool"] == "processes"
    got = np.array(doc["results"]["zeta_positive"], float)
    assert got.tobytes() == one_worker.results["zeta_positive"].tobytes()


def test_more_workers_than_threads_serve_go_to_processes_with_the_same_results(monkeypatch):
    # a vectorized load on more workers than THREAD_WORKERS_MAX runs on processes; the
    # limit is lowered here so that two workers are "more" on this machine
    from scalebeam_sym.sweeps import driver

    vary = {"eta": np.linspace(3, 7, 4), "theta0_deg": np.linspace(0, 20, 3)}
    threads = sweep("ramp_carreau", vary, workers=2, chunk_points=3)
    assert threads.stats["pool"] == "threads"
    monkeypatch.setattr(driver, "THREAD_WORKERS_MAX", 1)
    procs = sweep("ramp_carreau", vary, workers=2, chunk_points=3)
    assert procs.stats["pool"] == "processes" and procs.stats["chunks"] == 4
    assert sorted(procs.results) == sorted(threads.results)
    for k in threads.results:
        np.testing.assert_array_equal(procs.results[k], threads.results[k], err_msg=k)
