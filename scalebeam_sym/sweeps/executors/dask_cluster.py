"""Sweep chunks on a Dask cluster (``dask.distributed``, the ``dask`` extra).

``address`` is a running scheduler (``tcp://host:8786``), ``"local"``: a
``LocalCluster`` of worker processes on this machine, one thread each, started for the
sweep and closed after it, or a ``distributed.Client`` of the caller's, used and left
open.  Each chunk is one task running the same
``evaluate_points`` on the same block as the thread pool would, so the results are the
same bit for bit.  The scene and the axes are scattered to the workers once; a task then
carries only its block (a few slices), and sends back its result arrays (the chunk's
points × the result variables × 8 bytes, plus a small summary).
"""
from __future__ import annotations

import itertools
import logging
import os
import uuid
from typing import Iterator, Sequence

from ...errors import CannotRun, UserError

#: seconds to wait for a scheduler to answer
CONNECT_TIMEOUT = 20


def need_distributed():
    """dask.distributed, or one line saying how to install it."""
    try:
        import distributed
    except ImportError:
        raise CannotRun("dask needs dask.distributed, which is not installed",
                        argument="dask", hint="pip install 'scalebeam-sym[dask]'") from None
    return distributed


def is_client(obj) -> bool:
    """Whether ``obj`` is a ``distributed.Client`` (without importing distributed)."""
    return type(obj).__name__ == "Client" and type(obj).__module__.startswith("distributed")


def connect(address, workers: int = 2):
    """(client, close): a client of the scheduler at ``address``, or of a new
    ``LocalCluster`` of ``workers`` processes for ``"local"``; a ``distributed.Client``
    given is used as it is and left open (its owner closes it)."""
    if is_client(address):
        return address, lambda: None
    distributed = need_distributed()
    if address == "local":
        import shutil
        import tempfile

        saved = dict(os.environ)
        # the workers' scratch (dask-scratch-space, their locks and spill files) in a
        # directory of this sweep's own, removed with the cluster
        scratch = tempfile.mkdtemp(prefix="scalebeam-dask-")
        before, spared = _clusters(), worker_processes()
        try:
            import dask

            # CRITICAL: the scheduler runs in this process and logs its errors with their
            # tracebacks, such as a scatter whose worker an interrupt took away; what
            # matters of a chunk comes back as its future's exception, in one line
            with dask.config.set({"temporary-directory": scratch}):
                cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1,
                                                   processes=True, dashboard_address=None,
                                                   silence_logs=logging.CRITICAL,
                                                   local_directory=scratch)
        except BaseException:
            # an interrupt while the workers start: the cluster half built is not ours
            # to hold yet, but its processes are running and writing to the scratch
            halves = _clusters() - before
            for half in halves:
                _close_local(None, half, scratch, spared)
            if not halves:
                # interrupted before dask listed the cluster: its workers may still run
                end_workers(spared)
                shutil.rmtree(scratch, ignore_errors=True)
            raise
        finally:
            # a nanny puts its workers' pre-spawn environment (OMP_NUM_THREADS=1,
            # MALLOC_TRIM_THRESHOLD_, ...) into the environment of the process that runs
            # it, dask's documented behaviour: the workers are spawned with it now, and
            # the caller's process (its later subprocesses, its BLAS) must not keep it
            if dict(os.environ) != saved:
                os.environ.clear()
                os.environ.update(saved)
        try:
            # not the default client: a default sets dask's global scheduler, which a
            # close that fails half-way (a pool closed under it) leaves behind, and every
            # later dask computation in the process then asks for a client that is gone
            client = distributed.Client(cluster, set_as_default=False)
        except BaseException:
            _close_local(None, cluster, scratch, spared)
            raise
        for loop in {id(x): x for x in (cluster.loop, client.loop)}.values():
            _quiet(loop)

        def close():
            _close_local(client, cluster, scratch, spared)
        return client, close
    try:
        client = distributed.Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - whatever answers there is not a scheduler
        # (a closed port, a time-out, or a service whose bytes dask reads as a 3 EiB frame)
        why = str(exc).splitlines()[0][:120] if str(exc) else type(exc).__name__
        raise CannotRun(f"dask = {address!r}: no scheduler answered ({why})",
                        argument="dask", key="dask", value=address) from None
    return client, client.close


#: seconds for the cluster to close, then for its worker processes to end when killed
CLOSE_TIMEOUT = 20
#: the name dask's nannies give their worker processes (multiprocessing children of the
#: process that runs the nannies, this one for a local cluster)
WORKER_NAME = "Dask Worker process"


def _close_local(client, cluster, scratch: str, spared=frozenset()) -> None:
    """Close a local cluster whatever state an interrupt left it in, then remove its
    scratch once no worker process is left to write there (``client``: None for none;
    ``spared``: worker processes that were running before, another cluster's).

    A signal can arrive while the nannies start their workers; dask's close then fails
    an assertion on a nanny's state, leaves its process running, and its own exit hook
    tries again and prints the traceback.  So: close politely, kill the workers left,
    until none comes back (a nanny still starting spawns one late), remove the scratch
    (a live worker would write there again), and take the cluster off the list that
    exit hook walks."""
    import shutil

    # the nannies' start-up tasks that the kills below fail must not be reported at exit
    loop = getattr(cluster, "loop", None)
    if loop is not None:
        _quiet(loop)
    for step in (getattr(client, "close", lambda: None),
                 lambda: cluster.close(timeout=CLOSE_TIMEOUT)):
        try:
            step()
        except Exception:  # noqa: BLE001 - what is left is killed below
            pass
    _instances().discard(cluster)
    end_workers(spared)
    shutil.rmtree(scratch, ignore_errors=True)


def _instances():
    """dask's set of the clusters its exit hook closes (a weak set; empty without it)."""
    try:
        from distributed.deploy.spec import SpecCluster

        return SpecCluster._instances
    except (ImportError, AttributeError):
        return set()


def _clusters() -> set:
    """The clusters of this process now."""
    return set(_instances())


def worker_processes() -> set:
    """The dask worker processes this process has started and not yet reaped."""
    import multiprocessing

    return {p for p in multiprocessing.active_children()
            if p.name.startswith(WORKER_NAME)}


def end_workers(spared=frozenset(), wait: float = CLOSE_TIMEOUT, quiet: float = 0.5
                ) -> None:
    """Kill the dask worker processes running (but ``spared``) and reap them, until
    none has been seen for ``quiet`` s, for at most ``wait`` s.  A process object kills
    only its own process (not a pid another process may have by now)."""
    import time

    end = time.monotonic() + wait
    calm = time.monotonic() + quiet
    while time.monotonic() < end:
        left = worker_processes() - set(spared)
        for p in left:
            p.kill()
        for p in left:
            p.join(max(0.0, min(1.0, end - time.monotonic())))
        now = time.monotonic()
        if left:
            calm = now + quiet
        elif now >= calm:
            return
        time.sleep(0.05)


def _quiet(loop) -> None:
    """No report of the unretrieved exceptions of this cluster's own tasks: after an
    interrupt, the scheduler's comm of a scatter to a worker that went away ends in a
    KeyError that asyncio prints with its traceback when the task is collected."""
    aio = getattr(loop, "asyncio_loop", None)
    if aio is not None:
        # the handler is one attribute of the loop, set whatever thread runs it (a call
        # scheduled on it would not run on a loop that an interrupt has stopped)
        aio.set_exception_handler(lambda _loop, _context: None)


def run_blocks_dask(address, scene, axes: Sequence, plan, todo: Sequence[int],
                    backend: str, workers: int, gradients: tuple[str, ...] = ()
                    ) -> Iterator[tuple[int, tuple]]:
    """``(k, (results, summary))`` for the chunks in ``todo``, as they finish on Dask."""
    from ..grid import evaluate_chunk

    distributed = need_distributed()
    client, close = connect(address, workers)
    try:
        n = max(len(client.scheduler_info().get("workers", {})), 1)
        # hash=False: keys of this sweep's own, so that a Client reused by the next sweep
        # never finds them released with the last one's
        scene_f, axes_f = client.scatter([scene, list(axes)], broadcast=True, hash=False)
        tag = uuid.uuid4().hex[:8]
        it = iter(todo)
        window = 2 * n
        futures = {}

        def submit(k):
            f = client.submit(evaluate_chunk, scene_f, axes_f, plan.block(k), backend,
                              tuple(gradients), key=f"scalebeam-chunk-{tag}-{k}", pure=False)
            futures[f.key] = k
            return f

        first = [submit(k) for k in itertools.islice(it, window)]
        done = distributed.as_completed(first, loop=client.loop)  # not the default client's
        for f in done:
            k = futures.pop(f.key)
            try:
                out = f.result()
            except UserError:
                raise
            except Exception as exc:  # noqa: BLE001 - a worker's environment, not ours
                raise CannotRun(f"dask: chunk {k} failed on a worker ({type(exc).__name__}: "
                                f"{str(exc).splitlines()[0] if str(exc) else ''})",
                                argument="dask", hint="is scalebeam-sym installed on every "
                                "worker?") from exc
            nxt = next(it, None)
            if nxt is not None:
                done.add(submit(nxt))
            f.release()
            yield k, out
    finally:
        close()


__all__ = ["connect", "is_client", "need_distributed", "run_blocks_dask"]
