"""The figure of a forced response: the first harmonic of mid-span ψ against Ω/Ω_n, the
stable branches drawn solid and the unstable ones dashed, the peaks of ψ over a period
with the free vibration's backbone through them, and the phase below.

``response_figure(result)`` reads the run's curves (``omega_ratio``, ``amplitude``,
``phase``, ``stable``); a point's stability colours the segment from it to the next, so a
branch between two folds shows as one dashed stretch.  ``response_curves_figure(results)``
draws the curves of several forcing levels on one figure, each in its colour, with the
free backbone of the strongest through their peaks.
"""
from __future__ import annotations

import numpy as np

from ..results.result import Result
from .base import LEGEND_WIDTH, new_figure, no_axes, outside_legend


def _segments(x, y, stable):
    """Runs of consecutive points of the same stability, each with the next point's
    first value, so the line is unbroken where it changes."""
    out, start = [], 0
    for i in range(1, len(x) + 1):
        if i == len(x) or stable[i] != stable[start]:
            end = min(i + 1, len(x))
            out.append((x[start:end], y[start:end], bool(stable[start])))
            start = i
    return out


def _jumps(ax, result: Result) -> None:
    """Arrows where a slow sweep up (down) jumps at a fold, from the branch that ends to
    the one it lands on (the run's ``sweep_up``/``sweep_down`` tables)."""
    for name, col, label in (("sweep_up", "tab:purple", "sweep up: jump"),
                             ("sweep_down", "tab:green", "sweep down: jump")):
        path = result.tables.get(name)
        if path is None:
            continue
        x, y = np.asarray(path["omega_ratio"], float), np.asarray(path["amplitude"], float)
        # a jump is a repeated Ω on the path: the end of one branch, then the landing
        at = np.flatnonzero(np.diff(x) == 0)
        for n, i in enumerate(at):
            ax.annotate("", xy=(x[i + 1], y[i + 1]), xytext=(x[i], y[i]),
                        arrowprops={"arrowstyle": "->", "color": col, "lw": 1.3})
            if n == 0:
                ax.plot([], [], color=col, lw=1.3, label=label)


def response_figure(result: Result, ax=None):
    """Amplitude (first harmonic of mid-span ψ) against Ω/Ω_n, stable solid, unstable
    dashed, and the phase lag behind the forcing below."""
    no_axes(ax, "the response curve (amplitude and phase)")
    c = result.curves
    r = np.asarray(c["omega_ratio"], float)
    amp = np.asarray(c["amplitude"], float)
    phase = np.asarray(c["phase"], float)
    stable = np.asarray(c["stable"], bool)
    fig = new_figure((6.4 + LEGEND_WIDTH, 6.4))
    top = fig.add_subplot(2, 1, 1)
    low = fig.add_subplot(2, 1, 2, sharex=top)
    seen = set()
    for xs, ys, ok in _segments(r, amp, stable):
        label = ("stable" if ok else "unstable") if ok not in seen else None
        seen.add(ok)
        top.plot(xs, ys, "b-" if ok else "r--", lw=1.4, label=label)
    for xs, ys, ok in _segments(r, phase, stable):
        low.plot(xs, ys, "b-" if ok else "r--", lw=1.2)
    top.plot(r, amp, "k.", ms=3, label="computed points")
    _jumps(top, result)
    bb = result.tables.get("backbone")
    if bb is not None and len(bb["psi_max"]):
        # the forced peaks of psi_mid follow the free vibration's backbone (same measure)
        top.plot(r, np.asarray(c["psi_max"], float), "-", color="0.55", lw=0.9,
                 label=r"peak $\psi_{mid}$ over a period")
        top.plot(bb["omega_ratio"], bb["psi_max"], "g:", lw=1.6,
                 label="free backbone (peak $\\psi_{mid}$, per cycle)")
    return _finish(fig, top, low, r"amplitude of $\psi_{mid}$ (rad)",
                   f"forced response, {'+'.join(result.effects)}, F = "
                   f"{result.load.get('force', float('nan')):g} rad")


def response_curves_figure(results, ax=None):
    """The response curves of several forced runs (several F) on one figure: the peak of
    mid-span ψ over a period against Ω/Ω_n per F, stable solid and unstable dashed, the
    free backbone of the run with the largest response dotted through the peaks, and
    the phase lag below."""
    no_axes(ax, "response curves (amplitude and phase)")
    results = sorted(results, key=lambda r: float(r.load.get("force", 0.0)))
    if not results:
        raise ValueError("response curves need at least one forced run")
    fig = new_figure((6.4 + LEGEND_WIDTH, 6.4))
    top = fig.add_subplot(2, 1, 1)
    low = fig.add_subplot(2, 1, 2, sharex=top)
    colours = [f"C{k % 10}" for k in range(len(results))]
    for res, col in zip(results, colours):
        c = res.curves
        r = np.asarray(c["omega_ratio"], float)
        peak = np.asarray(c["psi_max"], float)
        phase = np.asarray(c["phase"], float)
        stable = np.asarray(c["stable"], bool)
        top.plot([], [], "-", color=col, lw=1.4,
                 label=f"F = {float(res.load.get('force', float('nan'))):g} rad")
        for xs, ys, ok in _segments(r, peak, stable):
            top.plot(xs, ys, "-" if ok else "--", color=col, lw=1.4)
        for xs, ys, ok in _segments(r, phase, stable):
            low.plot(xs, ys, "-" if ok else "--", color=col, lw=1.2)
    strongest = max(results, key=lambda x: float(np.nanmax(np.asarray(x.curves["psi_max"],
                                                                         float))))
    bb = strongest.tables.get("backbone")
    if bb is not None and len(bb["psi_max"]):
        top.plot(bb["omega_ratio"], bb["psi_max"], "k:", lw=1.6,
                 label="free backbone (peak $\\psi_{mid}$, per cycle)")
    top.plot([], [], "k--", lw=1.0, label="unstable")
    return _finish(fig, top, low, r"peak $\psi_{mid}$ over a period (rad)",
                   f"forced response, {'+'.join(results[0].effects)}")


def _finish(fig, top, low, ylabel: str, title: str):
    """The labels, legend and grid both response figures share."""
    top.set_ylabel(ylabel)
    top.set_title(title)
    outside_legend(top)
    low.set_xlabel(r"$\Omega/\Omega_n$")
    low.set_ylabel("phase lag (rad)")
    for a in (top, low):
        a.grid(alpha=0.3)
    return fig


__all__ = ["response_figure", "response_curves_figure"]
