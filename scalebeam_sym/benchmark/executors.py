"""Threads against what the machine gives processes, on a large sweep.

The grid is the (θ0, ψ̇) Carreau ramp map of :mod:`.sweeps` at ``executor_side`` squared
points, in the chunks a sweep on two workers picks.  Three callables, timed in turns:

* ``one``: ``sweep(workers=1)``;
* ``threads``: ``sweep(workers=2)``, the default executor;
* ``control``: the same chunks split between two independent worker processes (every
  other chunk each), started before the clock and sending nothing back but a checksum:
  what two processes give on this work with no cost of their own, the ceiling of any
  executor of two.

Ratios: ``sweep_threads2_vs_workers1``, ``machine_control_2_processes_vs_1`` and their
quotient ``sweep_threads_share_of_2_processes`` (1 means the threads get all the machine
gives).
"""
from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import numpy as np

#: what a control process was given at its start: (scene, axes)
_TASK: list = []


def _start(scene, axes) -> None:
    _TASK[:] = [scene, axes]


def _evaluate_blocks(blocks) -> float:
    """Evaluate the blocks here and return a checksum of RED (nothing else travels)."""
    from ..sweeps.grid import evaluate_chunk

    scene, axes = _TASK
    total = 0.0
    for b in blocks:
        results, _ = evaluate_chunk(scene, axes, b, "c")
        total += float(np.nansum(results["RED"]))
    return total


def run_executors(res) -> None:
    """The executor rows and ratios (size from ``res.config.executor_side``; 0: none)."""
    import multiprocessing

    from ..sweeps import chunks as ch
    from ..sweeps.driver import sweep
    from ..sweeps.grid import prepare
    from .measure import Row, best_times_in_turns, progress, rel_err
    from .sweeps import LOG, SCENE, _reference_points, _vary

    cfg = res.config
    s = cfg.executor_side
    if not s:
        return
    total = s * s
    vary = _vary(s, s)
    chosen = ch.default_chunk_points(total, 2)
    scene, axes = prepare(SCENE, vary, LOG)
    plan = ch.plan_chunks((s, s), chosen)
    blocks = [plan.block(k) for k in range(len(plan))]
    progress(f"executors: {s}x{s} on 1 and 2 threads, and 2 independent processes "
             f"(control), chunk {chosen}")
    spawn = multiprocessing.get_context("spawn")
    pools = [ProcessPoolExecutor(1, mp_context=spawn, initializer=_start,
                                 initargs=(scene, list(axes))) for _ in range(2)]
    try:
        def control():
            futures = [pool.submit(_evaluate_blocks, blocks[j::2])
                       for j, pool in enumerate(pools)]
            return sum(f.result() for f in futures)

        fns = {"one": lambda: sweep(scene, vary, log=LOG, workers=1, chunk_points=chosen),
               "threads": lambda: sweep(scene, vary, log=LOG, workers=2,
                                        chunk_points=chosen),
               "control": control}  # its warm-up call starts the processes
        # twice the usual turns: a ratio of two bests needs a quiet turn for each
        best, outs = best_times_in_turns(fns, 2 * cfg.repeats)
    finally:
        for pool in pools:
            pool.shutdown(cancel_futures=True)
    corners = [(0, 0), (s - 1, s - 1)]
    refs = _reference_points(scene, axes, corners)  # 50 digits
    errors = {k: rel_err([outs[k].results["RED"][p] for p in corners], refs)
              for k in ("one", "threads")}
    # the control computed the same chunks: its checksum is the threads' sum (then its
    # accuracy is theirs), or the comparison is not of the same work
    same = bool(np.isclose(outs["control"], float(np.nansum(outs["threads"].results["RED"])),
                           rtol=1e-12, atol=0.0))
    errors["control"] = errors["threads"] if same else np.inf
    case = f"carreau {s}x{s} executors"
    for key, method, setting in (("one", "sweep() (C, threads)", "workers 1"),
                                 ("threads", "sweep() (C, threads)", "workers 2"),
                                 ("control", "2 independent processes (control)",
                                  "every other chunk each, nothing sent back")):
        res.add(Row("sweeps", case, method, setting, errors[key], best[key] / total, total,
                    note=f"{len(blocks)} chunks of {chosen}"))
    threads, machine = best["one"] / best["threads"], best["one"] / best["control"]
    res.ratios[f"sweep_threads2_vs_workers1[{s}x{s}]"] = threads
    res.ratios[f"machine_control_2_processes_vs_1[{s}x{s}]"] = machine
    res.ratios[f"sweep_threads_share_of_2_processes[{s}x{s}]"] = threads / machine
    res.facts[f"executor_control_same_work[{s}x{s}]"] = same


__all__ = ["run_executors"]
