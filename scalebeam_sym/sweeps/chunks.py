"""Chunks of a sweep's grid and their execution on a thread pool (or Dask).

A chunk is a hyper-rectangle of the grid: the trailing axes whole, one axis cut, the
leading axes one value wide.  Such a chunk is also a contiguous range of the grid's
points in C order, and the chunks tile the grid regularly, so a chunk is exactly one
Zarr chunk of every output variable.  Arrays in memory take any tiling, and threads
taking turns get a staggered one (:func:`staggered`: a short first chunk).

Threads suffice: the C evaluators are called through ctypes, which releases the GIL for
the call, and NumPy releases it inside its large array operations, so the Python glue
between them is the only serial part (``scalebeam bench`` measures the scaling).
"""
from __future__ import annotations

import math
import os
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Iterator

#: below this many points per chunk the fixed cost of a vectorized call (resolving the
#: scene, the geometry, some 25 small C calls: about 1.3 ms) starts to show: on the bench's
#: 400 x 400 (θ0, ψ̇) ramp sweep, one thread, 5 000/20 000/40 000/80 000-point chunks cost
#: 1.15/0.94/0.88/0.86 µs a point in one bench run; a 200 x 200 sweep on 2 threads took
#: 29 ms in two chunks, 37 ms in one
MIN_CHUNK_POINTS = 16_384
#: above it a chunk's working arrays (quadrature nodes × points) grow past tens of MiB
MAX_CHUNK_POINTS = 262_144
#: chunks per worker when the grid allows: evens out chunks of unequal cost (in the same
#: bench run, 400 x 400 on 2 threads: 0.65/0.55/0.56 µs a point in 8/4/2 chunks)
CHUNKS_PER_WORKER = 2


@dataclass(frozen=True)
class ChunkPlan:
    """A regular tiling of a grid of ``shape`` by chunks of ``chunk_shape``; with a
    ``lead`` > 0 (see :func:`staggered`), the first chunk along the cut axis is ``lead``
    wide and the others follow it, so that the last one is short too."""

    shape: tuple[int, ...]
    chunk_shape: tuple[int, ...]
    lead: int = 0

    @property
    def cut_axis(self) -> int | None:
        """The axis the chunks cut (the last one not whole), None for one chunk."""
        cut = [ax for ax, (n, c) in enumerate(zip(self.shape, self.chunk_shape)) if c < n]
        return cut[-1] if cut else None

    @property
    def counts(self) -> tuple[int, ...]:
        """Chunks along each axis."""
        out = [-(-n // c) for n, c in zip(self.shape, self.chunk_shape)]
        if self.lead:
            ax = self.cut_axis
            out[ax] = 1 + -(-(self.shape[ax] - self.lead) // self.chunk_shape[ax])
        return tuple(out)

    def __len__(self) -> int:
        return math.prod(self.counts)

    @property
    def chunk_points(self) -> int:
        return math.prod(self.chunk_shape)

    def block(self, k: int) -> tuple[slice, ...]:
        """Chunk ``k`` (C order over the chunk grid) as one slice per axis."""
        if not 0 <= k < len(self):
            raise IndexError(k)
        out = []
        cut = self.cut_axis if self.lead else None
        counts = self.counts
        for ax in reversed(range(len(self.shape))):
            n, c = self.shape[ax], self.chunk_shape[ax]
            k, i = divmod(k, counts[ax])
            if ax == cut:  # the lead, then whole chunks after it
                lo, hi = (0, self.lead) if i == 0 else (self.lead + (i - 1) * c,
                                                         self.lead + i * c)
            else:
                lo, hi = i * c, (i + 1) * c
            out.append(slice(lo, min(n, hi)))
        return tuple(reversed(out))

    def points(self, k: int) -> int:
        return math.prod(s.stop - s.start for s in self.block(k))


def plan_chunks(shape: tuple[int, ...], chunk_points: int) -> ChunkPlan:
    """Chunks of at most ``chunk_points`` points (at least one grid row of one value)."""
    chunk = [1] * len(shape)
    room = max(1, int(chunk_points))
    for ax in reversed(range(len(shape))):
        if shape[ax] <= room:
            chunk[ax] = shape[ax]
            room //= max(shape[ax], 1)
        else:
            chunk[ax] = room
            break
    return ChunkPlan(tuple(shape), tuple(max(c, 1) for c in chunk))


#: the lead chunk of a staggered plan is this fraction of a chunk: small, so that the
#: second thread waits little for the first chunk's Python (a turn, turns.py), and big
#: enough that its C call (about 6 times its Python on the bench's ramp maps)
#: outlasts the second chunk's Python.  The 400 x 400 map on two threads, best of 15
#: interleaved: 70.3 ms regular, 67.1/65.2/66.5 ms with a lead of 0.15/0.25/0.35
LEAD_FRACTION = 0.25


def staggered(plan: ChunkPlan) -> ChunkPlan:
    """``plan`` with a short first chunk (LEAD_FRACTION of a chunk along the cut axis)
    and the rest shifted after it, for threads taking turns: the second worker starts
    after the lead's Python instead of a whole chunk's, and the last chunk, now short,
    ends the sweep sooner.  Only a plan whose grid is one row of chunks (the axes before
    the cut axis one value wide) is staggered; any other is returned as it is."""
    ax = plan.cut_axis
    if plan.lead or ax is None or math.prod(plan.shape[:ax]) != 1:
        return plan
    lead = int(plan.chunk_shape[ax] * LEAD_FRACTION)
    if lead < 1:
        return plan
    return ChunkPlan(plan.shape, plan.chunk_shape, lead)


def default_workers() -> int:
    return os.cpu_count() or 1


def default_chunk_points(total: int, workers: int, min_points: int = MIN_CHUNK_POINTS) -> int:
    """Chunk size for ``total`` points on ``workers``: a grid too small to split
    profitably (below 2 × ``min_points``) is one chunk; otherwise about CHUNKS_PER_WORKER
    chunks per worker, within [``min_points``, MAX_CHUNK_POINTS] (smaller where one chunk
    per worker needs it), and a multiple of the workers in number."""
    if workers <= 1 and total <= MAX_CHUNK_POINTS:
        return total
    if total < 2 * min_points:
        return total
    per = min(CHUNKS_PER_WORKER, max(1, total // (workers * min_points)))
    n = workers * per
    size = -(-total // n)
    if size > MAX_CHUNK_POINTS:
        n = workers * -(-total // (workers * MAX_CHUNK_POINTS))
        size = -(-total // n)
    return size


#: chunks per worker for a load computed point by point (a second or more a point): small
#: chunks keep the workers evenly busy, and a chunk's fixed cost is nothing beside a point
POINTWISE_CHUNKS_PER_WORKER = 16


def pointwise_chunk_points(total: int, workers: int) -> int:
    """Chunk size for ``total`` points of a load computed point by point on ``workers``:
    about POINTWISE_CHUNKS_PER_WORKER chunks per worker, one point at least."""
    return max(1, -(-total // (max(workers, 1) * POINTWISE_CHUNKS_PER_WORKER)))


def run_blocks(fn: Callable[[int], Any], todo: Iterable[int], workers: int,
               window: int | None = None) -> Iterator[tuple[int, Any]]:
    """``(k, fn(k))`` for every chunk index in ``todo``, in the order they finish.

    One worker runs in the calling thread.  More run on a thread pool with at most
    ``window`` (default 2 × workers) chunks in flight, so that finished chunks wait for
    the consumer in bounded number; an exception or interrupt cancels the rest.
    """
    todo = list(todo)
    if workers <= 1 or len(todo) <= 1:
        for k in todo:
            yield k, fn(k)
        return
    pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="sweep")
    yield from run_on_pool(pool, lambda k: pool.submit(fn, k), todo, window or 2 * workers)


def run_on_pool(pool, submit: Callable[[int], Any], todo: Iterable[int], window: int
                ) -> Iterator[tuple[int, Any]]:
    """``(k, result)`` for every chunk index in ``todo`` as its future finishes on
    ``pool`` (``submit(k)`` gives the future), at most ``window`` in flight; the pool is
    shut down at the end, and an exception or interrupt cancels the chunks not started
    and waits for the running ones."""
    try:
        pending: dict = {}
        it = iter(todo)
        for k in it:
            pending[submit(k)] = k
            if len(pending) >= window:
                break
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for f in sorted(done, key=lambda f: pending[f]):
                k = pending.pop(f)
                yield k, f.result()
                nxt = next(it, None)
                if nxt is not None:
                    pending[submit(nxt)] = nxt
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


__all__ = ["ChunkPlan", "plan_chunks", "staggered", "default_chunk_points",
           "default_workers", "pointwise_chunk_points", "run_blocks", "run_on_pool",
           "MIN_CHUNK_POINTS", "MAX_CHUNK_POINTS"]
