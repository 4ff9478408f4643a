"""Run a sweep chunk by chunk into a sink: arrays in memory, or a Zarr store on disk.

:func:`run_sweep` checks the whole grid first (the scene resolved on every chunk, no
integral yet), so a bad value fails before any output exists; then one probe point tells
the sink which variables to expect; then the chunks not already in the sink are
evaluated by :func:`scalebeam_sym.sweeps.grid.evaluate_points` on threads, on
processes (a load computed point by point, :func:`~.grid.pointwise`) or on Dask, and
each finished chunk goes to the sink: from the worker that computed it where the
sink says it can take chunks at once (``concurrent_put``, the arrays in memory), from the
calling thread otherwise (a Zarr store).
"""
from __future__ import annotations

import math
import os
import threading
from contextlib import nullcontext
from pathlib import Path
from typing import Any, Mapping, Protocol, Sequence

import numpy as np

from ..errors import InputError
from ..scene.scene import Scene
from ..evaluators.c.turns import Turns
from ..evaluators.model import law_notes
from . import chunks as ch
from .grid import (DEFAULT_BACKEND, Axis, check_in_memory, check_on_disk, evaluate_chunk,
                   gradient_inputs, evaluate_points, min_chunk_points, pointwise, prepare,
                   resolve_block, scene_values, sweep_long_names, sweep_notes, sweep_units)
from .result import SweepResult
from .sizes import ZARR_HINT


class Sink(Protocol):
    """Where finished chunks go.  A sink with a true ``concurrent_put`` attribute takes
    ``put`` from several threads at once (each chunk a disjoint block); one with a true
    ``any_tiling`` takes a staggered plan's blocks (any other gets a regular plan)."""

    def start(self, plan: ch.ChunkPlan) -> set[int]:
        """Prepare for the plan's chunks; returns the chunks already there (skip them)."""

    def prepare(self, variables: Mapping[str, np.dtype]) -> None:
        """Make room for these variables (called once, before the first ``put``)."""

    def put(self, k: int, block: tuple[slice, ...], results: Mapping[str, np.ndarray],
            summary: dict) -> None:
        """Store chunk ``k``."""

    def summaries(self) -> list[dict]:
        """The summaries of every stored chunk (including those found by ``start``)."""


#: bytes of Python objects and text per value when a result is turned into CSV or JSON
TEXT_BYTES_PER_VALUE = 80
#: the store formats written as text
TEXT_FORMATS = ("csv", "json")

#: the most threads a sweep of a vectorized load runs on; more workers are processes.  A
#: chunk's Python and NumPy between its GIL-free C calls run one thread at a time (the
#: turns, evaluators/c/turns.py): about a fifth of a chunk's time on the bench's
#: 1500 x 1500 ramp map (benchmark/executors.py), so threads stop gaining near five;
#: processes have no shared part but pay their start and the pickling of the results
THREAD_WORKERS_MAX = 4

#: grids above this many points learn their variables before the first chunk
PROBE_ABOVE = 1_000_000


def available_memory() -> int:
    """Bytes of memory available to this process (MemAvailable; physical otherwise)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 1 << 62


class MemorySink:
    """Whole result arrays in memory (the Python API's :class:`SweepResult`).

    ``text_bytes_per_value`` is what the caller will spend per value afterwards (text
    for CSV or JSON), so that the refusal to start is honest about it; ``memory``
    overrides the available memory (tests).
    """

    #: chunks may be put from the worker threads at once (disjoint blocks of the arrays)
    concurrent_put = True
    #: any tiling of the grid will do (a store on disk wants its regular chunks)
    any_tiling = True

    def __init__(self, text_bytes_per_value: float = 0.0, memory: int | None = None):
        self.text = text_bytes_per_value
        self.memory = memory
        self.arrays: dict[str, np.ndarray] = {}
        self._summaries: list[dict] = []

    def start(self, plan):
        self.plan = plan
        return set()

    def prepare(self, variables):
        points = math.prod(self.plan.shape)
        per_point = sum(np.dtype(d).itemsize for d in variables.values()) + self.text * (
            len(variables) + len(self.plan.shape))
        need, have = points * per_point, (self.memory if self.memory is not None
                                          else available_memory())
        if need > 0.8 * have:
            raise InputError(
                f"the sweep's {points} points need about {need / 2**30:.3g} GiB in memory, "
                f"more than the {have / 2**30:.3g} GiB available", value=points,
                valid=f"sweeps that fit in {have / 2**30:.3g} GiB", hint=ZARR_HINT)
        self.arrays = {k: np.empty(self.plan.shape, d) for k, d in variables.items()}

    def put(self, k, block, results, summary):
        for name, a in results.items():
            self.arrays[name][block] = a
        self._summaries.append(summary)

    def summaries(self):
        return self._summaries


def merge_stats(parts: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Sum the integer stats of the chunks; keep a text stat when every chunk agrees."""
    out: dict[str, Any] = {}
    for p in parts:
        for k, v in p.items():
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                if out.get(k, v) == v:
                    out[k] = v
                else:
                    out[k] = "varies by chunk"
            else:
                out[k] = int(out.get(k, 0)) + int(v)
    return out


def merge_ranges(parts: Sequence[Mapping[str, Any]]) -> dict[str, list | None]:
    out: dict[str, list | None] = {}
    for p in parts:
        for k, r in p.items():
            if r is None:
                out.setdefault(k, None)
            elif out.get(k) is None:
                out[k] = list(r)
            else:
                out[k] = [min(out[k][0], r[0]), max(out[k][1], r[1])]
    return out


def _can_spawn() -> bool:
    from .executors.processes import can_spawn  # multiprocessing: only for a pointwise load

    return can_spawn()


def run_sweep(scene: Scene, axes: Sequence[Axis], *, backend: str = DEFAULT_BACKEND,
              workers: int | None = None, chunk_points: int | None = None,
              dask: Any = None, progress: Any = None, sink: Sink | None = None,
              plan: ch.ChunkPlan | None = None, gradients: tuple[str, ...] = ()
              ) -> SweepResult:
    """Evaluate the grid of ``axes`` chunk by chunk into ``sink`` (default: memory).

    ``progress``: None, True (a bar or lines on stderr), or a factory
    ``(total, label, unit) -> Progress``.  The returned
    :class:`SweepResult` holds the arrays when the sink is in memory and none otherwise;
    its ``stats`` and ``ranges`` cover the whole grid either way.
    """
    from ..evaluators.backends import get_backend

    shape = tuple(len(a.values) for a in axes)
    total = math.prod(shape)
    if workers is None:
        workers = 2 if dask is not None else ch.default_workers()
    if workers < 1:
        raise InputError(f"workers = {workers} is out of range: valid range >= 1",
                         argument="workers", key="workers", value=workers, valid=">= 1")
    if chunk_points is not None and chunk_points < 1:
        raise InputError(f"chunk_points = {chunk_points} is out of range: valid range >= 1",
                         argument="chunk_points", key="chunk_points", value=chunk_points,
                         valid=">= 1")
    stored = getattr(sink, "stored_chunk_shape", lambda: None)()
    if plan is None and stored is not None and len(stored) == len(shape):
        plan = ch.ChunkPlan(shape, tuple(stored))  # a resumed store keeps its chunks
    # a load computed point by point runs on processes (threads would share one GIL), in
    # small chunks; the rest on threads, in chunks of many points, up to the number of
    # threads their serial part leaves room for (THREAD_WORKERS_MAX), and on processes
    # beyond it
    one_by_one = pointwise(scene)
    processes = (one_by_one or workers > THREAD_WORKERS_MAX) and dask is None and \
        workers > 1 and _can_spawn()
    if plan is None and not chunk_points:
        chunk_points = (ch.pointwise_chunk_points(total, workers) if one_by_one else
                        ch.default_chunk_points(total, workers, min_chunk_points(scene)))
    plan = plan or ch.plan_chunks(shape, chunk_points)
    # the whole grid is checked before anything is computed or written, in blocks of
    # bounded size however small the chunks are
    check = ch.plan_chunks(shape, max(plan.chunk_points, ch.MAX_CHUNK_POINTS))
    for k in range(len(check)):
        resolve_block(scene, axes, check.block(k))
    be = get_backend(backend)  # compile (once) here, not in every worker at once
    backend = be.name
    sink = sink if sink is not None else MemorySink()
    # threads whose chunks spend their time in GIL-free integrator calls take turns at
    # the Python between them (turns.py); a load computed point by point is Python
    # throughout and gains nothing
    turns = Turns() if (workers > 1 and dask is None and getattr(be, "gil_free", False)
                        and not processes) else None
    if turns and getattr(sink, "any_tiling", False):
        plan = ch.staggered(plan)  # the second thread's first turn comes sooner
    have = sink.start(plan)
    todo = [k for k in range(len(plan)) if k not in have]
    variables = None
    if total > PROBE_ABOVE:
        # a big grid learns its variables from an empty block (no integral), so that a
        # sink that cannot hold them refuses before any work
        probe, _ = evaluate_points(scene, axes, tuple(slice(0, 0) for _ in shape), backend,
                                   gradients)
        variables = {k: v.dtype for k, v in probe.items()}
        sink.prepare(variables)
    if progress is True:
        from ..results.progress import make_progress as progress
    bar = progress(sum(plan.points(k) for k in todo), "sweep", "points") if (
        progress and todo) else None
    lock = threading.Lock()
    # in the worker where the sink allows it: the copy runs beside the other workers'
    # chunks instead of queueing for the GIL in the calling thread while they hold it
    in_worker = getattr(sink, "concurrent_put", False)

    def place(k: int, results, summary) -> None:
        nonlocal variables
        with lock:  # the first chunk to finish tells the sink its variables
            if variables is None:
                variables = {n: v.dtype for n, v in results.items()}
                sink.prepare(variables)
        sink.put(k, plan.block(k), results, summary)

    def work(k: int):
        with turns.turn() if turns else nullcontext():
            results, summary = evaluate_chunk(scene, axes, plan.block(k), backend,
                                               gradients)
        if in_worker:  # a copy that releases the GIL: beside the other's turn
            place(k, results, summary)
            return None
        return results, summary

    done = None
    try:
        if dask is not None:
            from .executors.dask_cluster import run_blocks_dask

            done = run_blocks_dask(dask, scene, axes, plan, todo, backend, workers, gradients)
        elif processes and len(todo) > 1:
            from .executors.processes import run_blocks_processes

            done = run_blocks_processes(scene, axes, plan, todo, backend, workers, gradients)
        else:
            processes = False
            done = ch.run_blocks(work, todo, workers)
        finished = set()
        for k, item in done:
            finished.add(k)
            if item is not None:
                place(k, *item)
            if bar:
                bar.update(plan.points(k))
        if finished != set(todo):  # an executor that lost a chunk must not pass silently
            raise RuntimeError(f"sweep chunks never finished: {sorted(set(todo) - finished)}")
    finally:
        # an executor's own clean-up (its cluster, its pool, their scratch) runs now, also
        # when the error or the signal came here between two chunks: a generator left
        # suspended would run it only when collected, at exit perhaps never
        getattr(done, "close", lambda: None)()
        if bar:
            bar.close()
    getattr(sink, "finish", lambda: None)()  # e.g. a store's consolidated metadata
    summaries = sink.summaries()
    if variables is None:  # nothing left to compute (a finished store resumed)
        variables = getattr(sink, "variables", None) or {}
    stats = merge_stats([s["stats"] for s in summaries])
    ran = scene.backend(backend)  # what ran: the scene's law may have run in NumPy
    stats.update(points=total, chunks=len(plan), chunk_shape=list(plan.chunk_shape),
                 computed_chunks=len(todo), workers=workers,
                 backend=ran.name,
                 pool="dask" if dask is not None else "processes" if processes else "threads")
    return SweepResult(scene.name, scene.load, list(scene.effects),
                       {a.name: a.values for a in axes}, getattr(sink, "arrays", {}), stats,
                       sweep_notes(stats, scene.rtol)
                       + law_notes(ran) + getattr(sink, "notes", lambda: [])(),
                       tuple(a.name for a in axes if a.log),
                       ranges=merge_ranges([s["ranges"] for s in summaries]),
                       units=sweep_units(scene, axes, list(variables or ())),
                       long_names=sweep_long_names(scene, axes, list(variables or ())),
                       scene_values=scene_values(scene))


def sweep(scene: Scene | str | Mapping | None, vary: Mapping[str, Any],
          backend: str = DEFAULT_BACKEND, *, log: Sequence[str] = (),
          workers: int | None = None,
          chunk_points: int | None = None, dask: Any = None,
          progress: Any = None, gradients: bool | Sequence[str] = False,
          store: str | os.PathLike | None = None, format: str | None = None,
          resume: bool = False, as_text: bool = False) -> SweepResult:
    """Evaluate the scene's scalar results over the grid given by ``vary`` (scene key →
    1-D values, one axis each; ``log``: the keys whose axes are logarithmic, as the
    figures draw them), e.g. ``sweep("ramp", {"eta": np.linspace(3, 7, 5)})``.

    The grid is split into chunks of points (``chunk_points``, default from the grid's
    size and ``workers``) evaluated on ``workers`` threads (default: every core), or on
    a Dask cluster (``dask``: a scheduler address, "local", or a ``distributed.Client``
    of your own, which the sweep uses and leaves open); the result is the same
    bit for bit whatever the chunking.  ``progress``: True for progress on stderr, a
    factory ``(total, label, unit) -> scalebeam_sym.results.progress.Progress``, or None.
    ``gradients``: True for the exact derivatives of the load's quantities in the varied
    keys (results ``d<q>_d<key>``), or the scene inputs to differentiate in.

    ``store``: where the result goes besides the returned value.  A Zarr store (``format``
    "zarr", the default for a path ending in ``.zarr``) is written chunk by chunk, so a
    grid larger than memory fits, and ``resume=True`` computes only the chunks a store of
    the same sweep lacks; the returned result then holds no arrays (open the store with
    ``sweeps.stores.open_dataset``).  Any other format ("netcdf", "npz", "csv", "json", or
    the path's suffix) is written once, atomically, from the result in memory.
    ``as_text``: the caller will turn the result into text (CSV or JSON) afterwards, so
    the refusal of a grid too large for the memory counts that text too (a CSV or JSON
    store always does).  Everything is checked before any work: the values of the whole
    grid, the memory, the optional packages a store or ``dask`` needs.

    >>> s = sweep("dry", {"eta": [3.0, 4.0, 5.0]}, backend="numpy")
    >>> s.shape, [round(float(u), 4) for u in s.results["U_el"]]   # U_el in units of 1
    ((3,), [0.0769, 0.0624, 0.0565])
    """
    from . import stores

    scene, axes = prepare(scene, vary, log)
    wrt = gradient_inputs(gradients, axes)
    common = dict(backend=backend, workers=workers, chunk_points=chunk_points, dask=dask,
                  progress=progress, gradients=wrt)
    fmt = _store_format(store, format)
    from .executors.dask_cluster import is_client

    if dask is not None and not (isinstance(dask, str) and dask.strip()) and \
            not is_client(dask):
        raise InputError(f"dask = {dask!r} is not a scheduler address: valid is "
                         "'tcp://host:port', 'local' or a distributed.Client",
                         argument="dask", key="dask", value=dask,
                         valid="'tcp://host:port', 'local' or a distributed.Client")
    if dask is not None:
        from .executors.dask_cluster import need_distributed

        need_distributed()
    if resume and fmt != "zarr":
        raise InputError("resume=True needs a Zarr store (only Zarr is written chunk by "
                         "chunk)", argument="resume", key="resume", value=resume,
                         valid="True with store=<path>.zarr", hint="store='out.zarr'")
    if fmt == "zarr":
        stores.need("zarr")
        check_on_disk(scene, axes, store, len(wrt))
        sink = stores.ZarrSink(Path(store), scene, axes, backend, resume=resume,
                               gradients=wrt)
        res = run_sweep(scene, axes, sink=sink, **common)
        res.store = str(store)
        return res
    check_in_memory(scene, axes, len(wrt))
    if fmt is not None and fmt == "netcdf":
        stores.need("xarray")
    text = as_text or fmt in TEXT_FORMATS
    res = run_sweep(scene, axes, sink=MemorySink(TEXT_BYTES_PER_VALUE if text else 0.0),
                    **common)
    if fmt is not None:
        stores.write(res, Path(store), fmt)
        res.store = str(store)
    return res


def _store_format(store, fmt: str | None) -> str | None:
    """The format of a sweep's ``store``: ``fmt``, else the path's suffix."""
    from .stores import FORMATS, SUFFIX

    if store is None:
        if fmt is not None:
            raise InputError(f"format = {fmt!r} needs store=<path>", argument="format",
                             key="format", value=fmt, valid="a format with a store path")
        return None
    if fmt is None:
        by_suffix = {v: k for k, v in SUFFIX.items()}
        fmt = by_suffix.get(Path(store).suffix)
        if fmt is None:
            raise InputError(f"store = {str(store)!r}: its suffix names no format: give "
                             f"format= one of {', '.join(FORMATS)}", argument="store",
                             key="store", value=str(store), valid=", ".join(SUFFIX.values()))
    if fmt not in FORMATS:
        raise InputError(f"format = {fmt!r} is not a format: valid are {', '.join(FORMATS)}",
                         argument="format", key="format", value=fmt, valid=", ".join(FORMATS))
    return fmt


__all__ = ["sweep", "run_sweep", "MemorySink", "Sink", "merge_stats", "merge_ranges",
           "available_memory"]
