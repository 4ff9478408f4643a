"""Sweep chunks on a pool of worker processes: for loads whose points hold the GIL, and
for any load on more workers than threads serve (``driver.THREAD_WORKERS_MAX``).

A free vibration integrates an ODE whose right-hand side is Python (scipy's
``solve_ivp``), point by point, so two threads would take turns at the GIL and run no
faster than one.  Its chunks go to ``workers`` processes instead, each running the same
``evaluate_points`` on the same block as a thread would, so the results are the same bit
for bit; so do a vectorized load's chunks on more workers than the threads' serial part
leaves room for.  The processes are spawned (fresh interpreters: a fork of a process that may
have threads can inherit a lock held by one of them); each gets the scene and the axes
once, a task carries only its block, and its result arrays come back by pickle.  As
with any spawned pool, a script that sweeps on processes needs the
``if __name__ == "__main__":`` guard around its entry point.
"""
from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Iterator, Sequence

from ...errors import CannotRun
from ..chunks import run_on_pool

#: what a worker process was given at its start: (scene, axes, backend, gradients)
_TASK: list = []


def _start(scene, axes, backend: str, gradients: tuple[str, ...]) -> None:
    _TASK[:] = [scene, axes, backend, gradients]


def _chunk(block):
    from ..grid import evaluate_chunk

    scene, axes, backend, gradients = _TASK
    return evaluate_chunk(scene, axes, block, backend, gradients)


def can_spawn() -> bool:
    """Whether this process may start worker processes (a daemonic one, e.g. a worker of
    another pool, may not: its sweeps stay on threads)."""
    import multiprocessing

    return not multiprocessing.current_process().daemon


def run_blocks_processes(scene, axes: Sequence, plan, todo: Sequence[int], backend: str,
                         workers: int, gradients: tuple[str, ...] = ()
                         ) -> Iterator[tuple[int, tuple]]:
    """``(k, (results, summary))`` for the chunks in ``todo`` as they finish on
    ``workers`` processes, at most 2 × workers in flight; an error or an interrupt cancels
    the chunks not started and waits for the running ones."""
    import multiprocessing

    pool = ProcessPoolExecutor(max_workers=workers,
                               mp_context=multiprocessing.get_context("spawn"),
                               initializer=_start,
                               initargs=(scene, list(axes), backend, tuple(gradients)))
    try:
        yield from run_on_pool(pool, lambda k: pool.submit(_chunk, plan.block(k)), todo,
                               2 * workers)
    except BrokenProcessPool:
        raise CannotRun(
            "a sweep worker process ended abruptly (killed, out of memory, or a script "
            "without the if __name__ == '__main__': guard that spawned processes need)",
            hint="workers=1 runs in this process") from None


__all__ = ["can_spawn", "run_blocks_processes"]
