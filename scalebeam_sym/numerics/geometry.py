"""The geometry stage: per-point facts of a load path that depend on the geometry alone.

ψ_lock, θ at rest, whether and where the scales engage (ψ_e, θ(ψ_e) = θ0) and the end
point of the path are computed once per distinct geometry row of a batch (kinematic
parameters, θ0, end curvature) and spread over the batch, so a sweep over fluid
parameters solves its roots once.  Every evaluator is called by argument name
(registry.call): a kinematic relation with new parameters needs no change here.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..evaluators.backends import get_backend
from ..errors import ModelDomainError
from ..evaluators.registry import call, kinematic_params
from .points import distinct_points
from .roots import psi_engage, psi_lock


@dataclass
class Geometry:
    """Per-point geometry of a batch (arrays of the batch shape)."""

    psi_lock: np.ndarray
    #: engagement curvature (NaN where the scales never engage on the path)
    psi_e: np.ndarray
    #: whether the scales engage before the end of the path (θ0 < θ(end))
    engaged: np.ndarray
    #: whether they are engaged at the end point itself (θ(end) ≥ θ0, H(0) = 1)
    engaged_at_end: np.ndarray
    #: distinct geometry rows solved
    rows: int = 0

    def start(self, end) -> np.ndarray:
        """Lower limit of an engaged term's integral: ψ_e, or the end (empty) if never."""
        return np.where(self.engaged, self.psi_e, end)


def kinematic_values(values: Mapping[str, Any]) -> dict[str, Any]:
    """The kinematics' parameters out of a mapping of values."""
    return {n: values[n] for n in kinematic_params()}


def geometry(values: Mapping[str, Any], end, shape: tuple, *, engagement: bool,
             backend: str = "numpy") -> Geometry:
    """The geometry of the paths to ``end`` for every point of ``shape``.

    ``values`` holds the kinematic parameters and, with ``engagement``, θ0.  θ0 below θ
    at rest (θ(0), computed) is refused: the scales would start engaged and pre-stressed,
    which the energies (counted from engagement on) do not model.
    """
    if not engagement and any(n not in values for n in kinematic_params()):
        # no engaged term and no kinematics given (a bare beam): nothing locks
        n = int(np.prod(shape))
        never = np.zeros(shape, bool)
        return Geometry(np.full(shape, np.inf), np.full(shape, np.nan), never, never.copy(),
                        min(n, 1))
    kin = kinematic_values(values)
    names = list(kin)
    cols = [np.asarray(kin[n], float) for n in names]
    if engagement:
        cols.append(np.asarray(values["theta0"], float))
    cols.append(np.asarray(end, float))
    u, inv = distinct_points(shape, *cols)
    n_rows = max(np.size(x) for x in u)
    # the kinematics as distinct_points gives them (a shared value stays a scalar, so a
    # sweep that keeps them solves ψ_lock once per process, see roots.psi_lock)
    pl = np.broadcast_to(np.asarray(psi_lock(dict(zip(names, u[:len(names)])), backend),
                                    float), (n_rows,)).copy()
    u = [np.broadcast_to(np.asarray(x, float), (n_rows,)) for x in u]
    ukin = dict(zip(names, u[:len(names)]))
    uend = u[-1]
    be = get_backend(backend)
    if engagement:
        th0 = u[len(names)]
        rest = np.asarray(call(be, "theta", ukin, psi=np.zeros(n_rows)), float)
        if np.any(th0 < rest):
            i = int(np.argmax(th0 < rest))
            raise ModelDomainError(
                f"theta0 = {th0[i]:.6g} rad is below theta(0) = {rest[i]:.6g} rad: the "
                "scales would start engaged and pre-stressed at psi = 0, which the energies "
                "(from engagement on) do not model")
        th_end = np.asarray(call(be, "theta", ukin, psi=uend), float)
        engaged = th0 < th_end
        at_end = th0 <= th_end
        psi_e = np.full(n_rows, np.nan)
        psi_e[engaged & (th0 == rest)] = 0.0  # engaged from rest: no root to solve
        solve = engaged & (th0 != rest)
        if solve.any():
            sub = {k: v[solve] for k, v in ukin.items()}
            psi_e[solve] = np.atleast_1d(psi_engage(sub, th0[solve], backend, pl[solve]))
    else:
        engaged = np.zeros(n_rows, bool)
        at_end = np.zeros(n_rows, bool)
        psi_e = np.full(n_rows, np.nan)

    def spread(x):
        return x.reshape(shape) if inv is None else x[inv].reshape(shape)
    return Geometry(spread(pl), spread(psi_e), spread(engaged), spread(at_end), n_rows)


__all__ = ["Geometry", "geometry", "kinematic_values"]
