"""The up and down frequency sweeps of a test rig, read off a continued response curve.

A rig sweeps Ω slowly, so the beam stays on a stable periodic state and follows it
while it exists; where that branch ends at a fold it jumps, at the same Ω, to the
other branch there. On a curve continued by arclength the branches are its runs that
are monotone in Ω (between folds). Sweeping up from the curve's lowest Ω follows a run
to its end and jumps to a run that covers that Ω, never the one the fold turns into
(the branch between two folds, which a rig does not see), preferring a stable one;
sweeping down from the highest Ω does the same the other way. A curve without folds is
its own up and down sweep.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class RigSweep:
    """One direction's path: Ω/Ω_n and the response along it, and its jumps."""

    omega_ratio: np.ndarray
    response: np.ndarray
    #: (Ω/Ω_n, response before, response after) of each jump
    jumps: list[tuple[float, float, float]] = field(default_factory=list)


def _runs(r: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of the curve monotone in r (a fold's point ends
    one run and starts the next)."""
    if r.size < 2:
        return [(0, r.size - 1)] if r.size else []
    d = np.sign(np.diff(r))
    out, start = [], 0
    for i in range(1, d.size):
        if d[i] != 0 and d[start] != 0 and d[i] != d[start]:
            out.append((start, i))
            start = i
        elif d[start] == 0:
            start = i
    out.append((start, r.size - 1))
    return out


def _on(r, y, stable, run, at: float):
    """(response, stable) of ``run`` interpolated at r = ``at``, or None where it does not
    cover it."""
    i, j = run
    rr, yy = r[i:j + 1], y[i:j + 1]
    if not rr.min() <= at <= rr.max():
        return None
    order = np.argsort(rr)
    value = float(np.interp(at, rr[order], yy[order]))
    near = i + int(np.argmin(np.abs(rr - at)))
    return value, bool(stable[near])


def sweep(r, y, stable, up: bool = True) -> RigSweep:
    """The rig's path over the curve (``r`` = Ω/Ω_n in arclength order, ``y`` the
    response measure, ``stable`` per point), upward from the lowest r or downward from
    the highest."""
    r, y = np.asarray(r, float), np.asarray(y, float)
    stable = np.asarray(stable, bool)
    runs = _runs(r)
    if not runs:
        return RigSweep(np.empty(0), np.empty(0))
    sign = 1.0 if up else -1.0
    start = int(np.argmin(r)) if up else int(np.argmax(r))
    cur = next(k for k, (i, j) in enumerate(runs) if i <= start <= j)
    xs: list[float] = []
    ys: list[float] = []
    jumps: list[tuple[float, float, float]] = []
    at = float(r[start])
    for _ in range(len(runs) + 1):  # each run is entered at most once
        i, j = runs[cur]
        seg = np.arange(i, j + 1)
        keep = sign * (r[seg] - at) >= 0
        seg = seg[keep][np.argsort(sign * r[seg][keep])]
        if xs:  # the jump's landing point, then the run onward
            xs.append(at)
            ys.append(_on(r, y, stable, runs[cur], at)[0])
        xs += r[seg].tolist()
        ys += y[seg].tolist()
        end = float(r[seg[-1]]) if seg.size else at
        # the run's end: the curve's end in this direction, or a fold
        if end == (r.max() if up else r.min()):
            break
        adjacent = {cur - 1, cur + 1}
        options = []
        for k, run in enumerate(runs):
            got = None if k == cur or k in adjacent else _on(r, y, stable, run, end)
            rr = r[run[0]:run[1] + 1]
            # a branch that covers the fold's Ω and goes on in the sweep's direction
            if got is not None and (rr.max() > end if up else rr.min() < end):
                options.append((not got[1], abs(got[0] - ys[-1]), k, got[0]))
        if not options:
            break
        options.sort()
        _, _, cur, landing = options[0]
        jumps.append((end, float(ys[-1]), float(landing)))
        at = end
    return RigSweep(np.asarray(xs), np.asarray(ys), jumps)


__all__ = ["RigSweep", "sweep"]
