"""Turns at Python for a sweep's threads: never two threads in their turn at once, the
integrators' C calls hand the turn on, and only threaded sweeps on the C backend use them.
"""
import contextlib
import threading
import time

import numpy as np
import pytest

import scalebeam_sym.evaluators.c.bind as cbind
import scalebeam_sym.sweeps.driver as driver
from scalebeam_sym.sweeps.driver import sweep
from scalebeam_sym.evaluators.c.turns import Turns, handed_on, holding

VARY = {"theta0_deg": np.linspace(5, 45, 8), "psidot": np.geomspace(0.1, 10, 6)}
SCENE = {"fluid": {"model": "carreau", "m": 1.25}}


def _in_turns(turns, n_threads, body):
    """Run ``body(i)`` in a turn on each of n threads; re-raise the first failure."""
    errors = []

    def run(i):
        try:
            with turns.turn():
                body(i)
        except BaseException as e:  # noqa: BLE001 — handed to the test thread
            errors.append(e)
    threads = [threading.Thread(target=run, args=(i,)) for i in range(n_threads)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10)
        assert not t.is_alive(), "a thread never got its turn"
    if errors:
        raise errors[0]


def test_two_threads_never_run_in_their_turn_at_once():
    turns, inside, overlaps = Turns(), [], []
    lock = threading.Lock()

    def body(i):
        for _ in range(50):
            with lock:
                inside.append(i)
                if len(inside) > 1:
                    overlaps.append(list(inside))
            time.sleep(0.0002)  # releases the GIL: without turns the other thread runs
            with lock:
                inside.remove(i)
            with handed_on():
                time.sleep(0.0002)
    _in_turns(turns, 2, body)
    assert not overlaps


def test_a_handed_on_turn_lets_the_other_thread_run():
    # thread 0 waits, inside handed_on, for thread 1 to have run in its turn: without the
    # hand-on thread 1 could not take the turn before thread 0's wait timed out
    turns, ran, first = Turns(), threading.Event(), threading.Event()
    waited = []

    def body(i):
        if i == 0:
            first.set()
            with handed_on():
                waited.append(ran.wait(2))
        else:
            ran.set()
    t0 = threading.Thread(target=_in_turns, args=(turns, 1, body))
    t0.start()
    assert first.wait(5)
    _in_turns(turns, 1, lambda i: body(1))
    t0.join(10)
    assert not t0.is_alive() and waited == [True], "the turn was not handed on"


def test_the_turn_is_given_back_after_an_error_and_nested_turns_do_not_wait():
    turns = Turns()

    def body(i):
        with turns.turn():  # the same turn again in the same thread
            assert holding()
        raise ValueError("boom")
    with pytest.raises(ValueError, match="boom"):
        _in_turns(turns, 1, body)
    _in_turns(turns, 2, lambda i: None)  # free again
    assert not holding()
    with handed_on():  # outside any turn: nothing to hand on
        assert not holding()


@pytest.fixture
def spied(monkeypatch):
    """Whether each chunk ran in a turn, and whether each integrator call found one."""
    from conftest import need_c

    need_c()  # loaded (and self-tested) before the spies
    seen = {"chunks": [], "calls": []}
    orig = driver.evaluate_chunk

    def chunk(*a, **k):
        seen["chunks"].append(holding())
        return orig(*a, **k)

    @contextlib.contextmanager
    def spy():
        seen["calls"].append(holding())
        with handed_on():
            yield
    monkeypatch.setattr(driver, "evaluate_chunk", chunk)
    # the bound C integrators look the name up in cbind at every call
    monkeypatch.setattr(cbind, "handed_on", spy)
    return seen


def test_a_threaded_c_sweep_takes_turns_and_its_driver_hands_them_on(spied):
    res = sweep(SCENE, VARY, backend="c", workers=2, chunk_points=12)
    assert res.stats["chunks"] == 4 and all(spied["chunks"])
    assert spied["calls"] and all(spied["calls"])
    one = sweep(SCENE, VARY, backend="c", workers=1, chunk_points=12)
    for k, v in res.results.items():
        assert np.array_equal(v, one.results[k], equal_nan=True), k


def test_one_worker_and_the_numpy_backend_take_no_turns(spied):
    sweep(SCENE, VARY, backend="c", workers=1, chunk_points=12)
    sweep(SCENE, VARY, backend="numpy", workers=2, chunk_points=12)
    assert len(spied["chunks"]) == 8 and not any(spied["chunks"])


def test_a_chunk_that_fails_in_its_turn_stops_the_sweep_and_blocks_nothing(monkeypatch):
    from scalebeam_sym.errors import ModelDomainError

    orig = driver.evaluate_chunk
    calls = []

    def failing(scene, axes, block, *a, **k):
        calls.append(block)
        if len(calls) == 2:  # the second chunk fails inside its turn
            raise ModelDomainError("boom in a chunk")
        return orig(scene, axes, block, *a, **k)
    monkeypatch.setattr(driver, "evaluate_chunk", failing)
    done = []

    def run():
        with pytest.raises(ModelDomainError, match="boom in a chunk"):
            sweep(SCENE, VARY, backend="c", workers=2, chunk_points=12)
        done.append(True)
    t = threading.Thread(target=run)
    t.start()
    t.join(60)
    assert done and not t.is_alive(), "the failed sweep never returned"
    monkeypatch.setattr(driver, "evaluate_chunk", orig)
    res = sweep(SCENE, VARY, backend="c", workers=2, chunk_points=12)  # nothing held
    assert res.stats["chunks"] == 4 and res.results["converged"].all()
