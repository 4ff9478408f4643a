"""The hysteresis loop of a sine scene: M̄ against ψ over one steady cycle, per effect.

ψ = A sin φ, ψ̇ = AΩ cos φ for φ = Ωt ∈ [0, 2π].  The phases include the engagement
phases φ_e and π − φ_e twice each, once on either side of the jump, so the loop shows
the jump of an engaged term as a vertical segment instead of smearing it over a sample
interval; the ``engaged`` column says which side a sample is on.  The area inside the
total loop is W_cycle (∮ M̄ dψ; the stored parts enclose none).
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..evaluators.backends import get_backend
from ..evaluators.registry import call


def loop_phases(scene, A: float, psi_e: float | None, points: int):
    """(φ, engaged) of the loop's samples: a uniform grid of [0, 2π] with each
    engagement phase twice, before and after its jump."""
    phi = np.linspace(0.0, 2 * np.pi, max(int(points), 8))
    inside = np.ones(phi.shape, bool)
    if scene.engages:
        if psi_e is None:
            inside = np.zeros(phi.shape, bool)
        else:
            phi_e = float(np.arcsin(np.clip(psi_e / A, 0.0, 1.0)))
            edges = [phi_e, np.pi - phi_e] if phi_e > 0 else [np.pi]
            phi = phi[~np.isin(phi, edges)]
            # each engagement phase twice, before the jump and after it (at φ_e = 0 the
            # cycle starts engaged: only the release at π has two sides)
            extra = [phi_e, phi_e, np.pi - phi_e, np.pi - phi_e] if phi_e > 0 else \
                [np.pi, np.pi]
            side = [False, True, True, False] if phi_e > 0 else [True, False]
            inside = np.concatenate([(phi >= phi_e) & (phi <= np.pi - phi_e), side])
            rank = np.concatenate([np.zeros(phi.size), np.arange(1, len(extra) + 1)])
            phi = np.concatenate([phi, extra])
            order = np.lexsort((rank, phi))
            phi, inside = phi[order], inside[order]
    return phi, inside


def loop_curves(scene, v: Mapping[str, Any], psi_e: float | None, points: int,
                backend: str = "numpy", state_moments=None) -> dict[str, np.ndarray]:
    """Columns of the loop: ``phi``, ``psi``, ``psidot``, ``engaged`` (0/1), ``Mbar`` and
    ``Mbar_<label>`` per effect; ``psi_e`` None when nothing engages on the cycle; an
    effect with state takes its engaged-form M̄ at the loop's phases (loop_phases) from
    ``state_moments`` (by effect name: its periodic cycle's)."""
    be = get_backend(backend)
    A, om = float(v["amplitude"]), float(v["omega"])
    phi, inside = loop_phases(scene, A, psi_e, points)
    psi, rate = A * np.sin(phi), A * om * np.cos(phi)
    if scene.engages and psi_e is not None:
        # the jump sits at ψ_e itself, not at A sin(asin(ψ_e/A)) rounded
        phi_e = float(np.arcsin(np.clip(psi_e / A, 0.0, 1.0)))
        edges = [phi_e, np.pi - phi_e] if phi_e > 0 else [np.pi]
        psi = np.where(np.isin(phi, edges), psi_e, psi)
    cols: dict[str, np.ndarray] = {"phi": phi, "psi": psi, "psidot": rate,
                                   "engaged": inside.astype(float)}
    parts = {}
    for info in scene.infos:
        given = (state_moments or {}).get(info.name)
        term = np.broadcast_to(np.asarray(
            given if given is not None else call(be, info.moment, v, psi=psi, psidot=rate),
            float), psi.shape)
        parts[f"Mbar_{info.label}"] = np.where(inside, term, 0.0) if info.engaged_only \
            else term
    cols["Mbar"] = sum(parts.values())
    cols.update(parts)
    return cols


def loop_area(cols: Mapping[str, np.ndarray], name: str = "Mbar") -> float:
    """∮ M̄ dψ of a loop by the trapezoid rule on its samples (a plot's cross-check,
    not a result: W_cycle is integrated to the scene's tolerance)."""
    m, psi = np.asarray(cols[name]), np.asarray(cols["psi"])
    return float(np.sum(0.5 * (m[1:] + m[:-1]) * np.diff(psi)))


__all__ = ["loop_curves", "loop_phases", "loop_area"]
