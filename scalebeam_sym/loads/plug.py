"""The plug of a path: where the scene's films would hold the beam at rest.

A film whose stress has a finite limit at rest (an ideal yield stress, τ_y sign(γ̇) + ...)
carries any moment between its limits at ψ̇ → 0±; where that interval holds the stored
moment, a beam stopped with no load stays bent (numerics/hold.py).  A regularized law
(its stress → 0 at rest) holds nothing, and a scene without one gets no plug.
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..numerics.hold import REST_RATE, held_intervals, margin
from .base import moment_parts, part_name

#: samples of the path's range: an interval narrower than a step may be missed, its
#: ends are refined by Brent's method to 1e-12 of the range
SAMPLES = 2001
#: the film's interval at rest, relative to the stored moment, below which it holds nothing
RELATIVE_WIDTH = 1e-12


def _moments(scene, v: Mapping[str, Any], backend: str):
    def at(psi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # the parts at ψ̇ = ±0 (engagement applied): the springs' do not depend on ψ̇
        with np.errstate(all="ignore"):
            up = moment_parts(scene, psi, REST_RATE, v, backend)
            down = moment_parts(scene, psi, -REST_RATE, v, backend)
        zero = np.zeros(np.shape(psi))
        stored = sum((up[part_name(i)] for i in scene.infos if i.stored), zero)
        films = [part_name(i) for i in scene.infos if i.dissipated]
        return (stored, sum((up[k] for k in films), zero),
                sum((down[k] for k in films), zero))
    return at


def plug(scene, v: Mapping[str, Any], lo: float, hi: float, backend: str
         ) -> list[list[float]] | None:
    """The intervals ``[a, b]`` (rad) of ψ ∈ [lo, hi] where the scene's films hold the
    beam at rest, or None when no film carries a moment at rest anywhere there (no yield
    stress: nothing to report)."""
    if not scene.dissipates or not hi > lo:
        return None
    at = _moments(scene, v, backend)
    psi = np.linspace(lo, hi, SAMPLES)
    stored, up, down = at(psi)
    width = up - down
    ok = np.isfinite(width) & np.isfinite(stored)
    # a viscous film's moment at a rate of 1e-200 is of that order, a yield stress's is
    # of the order of the moments: below 1e-12 of the stored moment it holds nothing
    scale = float(np.max(np.abs(stored[ok]), initial=0.0))
    if not np.any(ok & (width > RELATIVE_WIDTH * scale)):
        return None

    def margin_at(x: np.ndarray) -> np.ndarray:
        s, u, d = at(x)
        return np.where(np.isfinite(s) & np.isfinite(u) & np.isfinite(d), margin(s, u, d),
                        -np.inf)

    out = []
    for a, b in held_intervals(margin_at, psi):
        # an interval where the film carries nothing is held by no film (a disengaged
        # stretch where nothing pushes either): not a plug
        mid = np.array([0.5 * (a + b)])
        _, u, d = at(mid)
        if float(u[0] - d[0]) > 0.0:
            out.append([a, b])
    return out


def plug_note(intervals: list[list[float]]) -> str | None:
    """One line saying where the film holds the beam, or None for no such interval."""
    if not intervals:
        return None
    where = ", ".join(f"[{a:.6g}, {b:.6g}]" for a, b in intervals)
    return (f"the film's yield stress would hold the beam at rest for psi in {where} rad "
            "(plug): stopped there with no load, it stays")


def report_plug(out, notes: list[str], scene, v: Mapping[str, Any], lo: float, hi: float,
                backend: str) -> None:
    """Put the plug of ψ ∈ [lo, hi] into a load's results ``out`` (its ``plug``) and its
    note into ``notes``, where the scene has one."""
    held = plug(scene, v, lo, hi, backend)
    if held is None:
        return
    out.set("plug", held)
    note = plug_note(held)
    if note:
        notes.append(note)


__all__ = ["SAMPLES", "RELATIVE_WIDTH", "plug", "plug_note", "report_plug"]
