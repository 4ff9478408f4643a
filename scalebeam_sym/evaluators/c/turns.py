"""Turns at Python for the threads of a sweep: one runs its Python at a time, and an
integrator's GIL-free C call hands the turn on for its duration.

Two threads that both run a chunk's Python (resolving the scene, the geometry, the
assembly) share one GIL, and passing it back and forth between them every few
microseconds costs more than taking turns: measured on the bench's 200 × 200 and
400 × 400 (θ0, ψ̇) sweeps on two threads, the chunks' Python took 3–5 times its time
alone when both ran it at once.  With turns, a thread waits (without asking for the GIL)
while the other runs its Python, and runs its own while the other is in the C driver.
Only threads inside :meth:`Turns.turn` wait; everything else, and a call from any other
thread, runs as before.
"""
from __future__ import annotations

import threading
from contextlib import contextmanager
from typing import Iterator

_current = threading.local()


class Turns:
    """A turn shared by the worker threads of one sweep (one lock per sweep, so a sweep
    started inside another's chunk never waits for the outer one's turn)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()

    @contextmanager
    def turn(self) -> Iterator[None]:
        """Run the block in this thread's turn (handed on by :func:`handed_on`)."""
        outer = getattr(_current, "turns", None)
        if outer is self:  # already this thread's turn
            yield
            return
        self._lock.acquire()
        _current.turns = self
        try:
            yield
        finally:
            _current.turns = outer
            self._lock.release()


@contextmanager
def handed_on() -> Iterator[None]:
    """Around a long GIL-free call: the calling thread's turn, if it holds one, goes to
    the next thread for the duration, and is taken back after."""
    turns = getattr(_current, "turns", None)
    if turns is None:
        yield
        return
    turns._lock.release()
    try:
        yield
    finally:
        turns._lock.acquire()


def holding() -> bool:
    """Whether the calling thread runs in a turn."""
    return getattr(_current, "turns", None) is not None


__all__ = ["Turns", "handed_on", "holding"]
