"""Progress of long runs on stderr: a bar with rate and time left on a terminal, a few
plain lines otherwise, nothing when quiet.

A small printer of our own rather than tqdm: the three behaviours above (and the
throttling that keeps a non-terminal log to about ten lines) fit in this module, and a
dependency for them would be one more thing to install on every Dask worker.

Use: ``p = make_progress(total, "sweep", unit="points")``, then ``p.update(n)`` per step
(``p.note(text)`` to say what runs now, ``p.restart(text)`` for work that starts over)
and ``p.close()`` (or ``with make_progress(...) as p:``).  ``make_progress(...,
quiet=True)`` gives a :class:`Progress` that prints nothing, so callers need no
branches.
"""
from __future__ import annotations

import math
import os
import shutil
import sys
import time
from typing import TextIO


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    s = int(round(seconds))
    if s < 60:
        return f"{s}s"
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s // 3600}h{s % 3600 // 60:02d}m"


def _count(x: float) -> str:
    for div, suffix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(x) >= div:
            return f"{x / div:.3g}{suffix}"
    return f"{x:.3g}" if x != int(x) else f"{int(x)}"


class Progress:
    """Counts ``done`` of ``total`` and reports it; the base class reports nothing."""

    def __init__(self, total: int, label: str = "", unit: str = "", stream: TextIO | None = None,
                 clock=time.monotonic):
        self.total = max(int(total), 0)
        self.label = label
        self.unit = unit
        self.stream = stream
        self.done = 0
        #: what runs now (``note``), shown after the counts
        self.status = ""
        self._clock = clock
        self._t0 = clock()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def elapsed(self) -> float:
        return self._clock() - self._t0

    @property
    def rate(self) -> float:
        """Units per second since the start (0 before any)."""
        t = self.elapsed
        return self.done / t if t > 0 else 0.0

    @property
    def remaining(self) -> float:
        """Seconds left at the rate so far (inf before any progress)."""
        r = self.rate
        return (self.total - self.done) / r if r > 0 else math.inf

    def update(self, n: int = 1) -> None:
        self.done = min(self.total, self.done + int(n))
        self._show(final=False)

    def note(self, status: str) -> None:
        """Say what runs now, without counting a step: a bar shows it at once, plain
        lines with their next count."""
        self.status = status
        self._show(final=False)

    def restart(self, status: str = "") -> None:
        """Count again from 0, for work that starts over (a rerun): the rate and the time
        left are measured from now, and ``status`` says why."""
        self.done = 0
        self.status = status
        self._t0 = self._clock()
        self._restarted()
        self._show(final=False)

    def close(self) -> None:
        self.status = ""  # the last line is the total, not the last step's name
        self._show(final=True)

    def _restarted(self) -> None:
        pass

    def _show(self, final: bool) -> None:
        pass

    def text(self) -> str:
        """One status line: label, done/total, percent, rate, elapsed and time left."""
        pct = 100.0 * self.done / self.total if self.total else 100.0
        unit = f" {self.unit}" if self.unit else ""
        return (f"{self.label}: {_count(self.done)}/{_count(self.total)}{unit} ({pct:.0f}%), "
                f"{_count(self.rate)}{unit}/s, {_duration(self.elapsed)} elapsed, "
                f"{_duration(self.remaining if self.done < self.total else 0)} left"
                + (f"; {self.status}" if self.status else ""))


#: plain progress lines start only for work still running after this many seconds
QUIET_BELOW = 2.0


class LineProgress(Progress):
    """Plain lines for logs: at most about ``lines`` of them, and one at the end; nothing
    at all for work that finishes within ``quiet_below`` seconds (a short command's stderr
    stays its one line of error, or empty)."""

    def __init__(self, *a, lines: int = 10, min_interval: float = 2.0,
                 quiet_below: float | None = None, **kw):
        super().__init__(*a, **kw)
        self._t0 = self._clock()
        #: when the work began (a restart keeps it: the quiet start is the work's)
        self._begun = self._t0
        self._quiet_below = QUIET_BELOW if quiet_below is None else quiet_below
        self._next = self.total / lines if self.total else math.inf
        self._step = self._next
        self._min_interval = min_interval
        self._last = -math.inf
        self._shown = -1
        self._say = False
        self._closed = False

    def _restarted(self) -> None:
        self._next, self._shown = self._step, -1
        self._say = True  # the restart is said at once

    def _show(self, final: bool) -> None:
        if self._closed:
            return
        now = self._clock()
        if now - self._begun < self._quiet_below:
            self._closed = final
            return
        if final:
            self._closed = True
            if self._shown == self.done:
                return  # the last line said it already
        elif not self._say and (self.done < self._next or
                                now - self._last < self._min_interval):
            return
        while self._next <= self.done:
            self._next += self._step or math.inf
        self._last, self._shown, self._say = now, self.done, False
        print(f"[{self.label}] {self.text().split(': ', 1)[1]}", file=self.stream, flush=True)


class BarProgress(Progress):
    """A bar redrawn in place (carriage return), at most ``fps`` times a second."""

    def __init__(self, *a, width: int = 24, fps: float = 8.0, **kw):
        super().__init__(*a, **kw)
        self._width = width
        self._interval = 1.0 / fps
        self._last = -math.inf
        self._closed = False

    def _restarted(self) -> None:
        self._last = -math.inf  # the restart is drawn at once

    def _show(self, final: bool) -> None:
        if self._closed:
            return
        now = self._clock()
        if not final and now - self._last < self._interval:
            return
        self._last = now
        frac = self.done / self.total if self.total else 1.0
        fill = int(round(frac * self._width))
        bar = "#" * fill + "-" * (self._width - fill)
        line = f"{self.label} [{bar}] {self.text().split(': ', 1)[1]}"
        # within the terminal's width: a wrapped line could not be redrawn in place
        cols = shutil.get_terminal_size(fallback=(100, 24)).columns
        print(f"\r{line[:max(cols - 1, 20)]}\033[K", end="\n" if final else "",
              file=self.stream, flush=True)
        if final:
            self._closed = True


def make_progress(total: int, label: str, unit: str = "", *, quiet: bool = False,
                  stream: TextIO | None = None) -> Progress:
    """A bar when ``stream`` (default stderr) is a terminal, plain lines otherwise, and a
    silent :class:`Progress` when ``quiet``."""
    if quiet:
        return Progress(total, label, unit)
    stream = stream or sys.stderr
    tty = hasattr(stream, "isatty") and stream.isatty() and os.environ.get("TERM") != "dumb"
    cls = BarProgress if tty else LineProgress
    return cls(total, label, unit, stream=stream)


__all__ = ["Progress", "LineProgress", "BarProgress", "make_progress"]
