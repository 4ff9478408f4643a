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
            cluster.close()
            shutil.rmtree(scratch, ignore_errors=True)
            raise
        for loop in {id(x): x for x in (cluster.loop, client.loop)}.values():
            _quiet(loop)

        def close():
            try:
                client.close()
                cluster.close()
            finally:
                shutil.rmtree(scratch, ignore_errors=True)
        return client, close
    try:
        client = distributed.Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - whatever answers there is not a scheduler
        # (a closed port, a time-out, or a service whose bytes dask reads as a 3 EiB frame)
        why = str(exc).splitlines()[0][:120] if str(exc) else type(exc).__name__
        raise CannotRun(f"dask = {address!r}: no scheduler answered ({why})",
                        argument="dask", key="dask", value=address) from None
    return client, client.close


def _quiet(loop) -> None:
    """No report of the unretrieved exceptions of this cluster's own tasks: after an
    interrupt, the scheduler's comm of a scatter to a worker that went away ends in a
    KeyError that asyncio prints with its traceback when the task is collected."""
    aio = getattr(loop, "asyncio_loop", None)
    if aio is not None:
        aio.call_soon_threadsafe(aio.set_exception_handler, lambda _loop, _context: None)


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
