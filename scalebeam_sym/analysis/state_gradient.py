"""Sensitivities of a load whose film has state, by differences of its runs.

The state's exact derivatives are not derived (its rates would need their own
sensitivity equations); the derivatives in the model's arguments are central differences
of the load's quantities instead, each argument perturbed alone in the resolved values,
so that the scene's input chain (scene/chain.py) composes them exactly as it composes
the exact ones.  The arguments are those of the same film without state (the stateless
gradient's) and the state form's own parameters (λ_M, t_b, k_b, μ∞, ...).

Steps: relative h = rtol^(1/3) (a central difference's truncation, h², against the runs'
error over the step, rtol/h); an argument at 0 (θ0 = θ(0)) steps forward only, by
√rtol, as the model admits no θ0 below θ(0).  Error estimates: the difference between
the quotients at h and 2h (a third of it for the central h² term, all of it for the
forward one) plus the runs' error over the step.
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

#: a central quotient's relative step is rtol**CENTRAL_POWER, a forward one's
#: rtol**FORWARD_POWER
CENTRAL_POWER, FORWARD_POWER = 1.0 / 3.0, 0.5


class DifferenceGradient:
    """What ``Load.gradient`` returns in its last place: converged and engaged flags."""

    def __init__(self, converged, engaged):
        self.converged, self.engaged = converged, engaged


def state_params(scene, v: Mapping[str, Any]) -> list[str]:
    """The parameters of the state forms whose switches are all nonzero somewhere in
    ``v`` (λ_M, t_b, k_b, μ∞, ... as the forms take them)."""
    out: list[str] = []
    for info in scene.infos:
        for form in (info.memory.forms if info.memory is not None else ()):
            if all(np.any(np.asarray(v.get(s, 0.0), float) != 0.0) for s in form.switches):
                out += [p for p in form.params if p in v]
    return list(dict.fromkeys(out))


def difference_gradient(scene, v: Mapping[str, Any], backend: str, per_point: bool = False):
    """(values, d[q][arg], err[q][arg], gradient flags) of the load's quantities at the
    resolved values ``v`` whose film has state, by differences (module docstring)."""
    loading = scene.loading
    qs = list(loading.quantities)
    switches = {s for i in scene.infos if i.memory is not None for s in i.memory.switches}
    plain = {k: (np.zeros_like(np.asarray(x, float)) if k in switches else x)
             for k, x in v.items()}
    _, d0, _, g0 = loading.gradient(scene, plain, backend, per_point)
    args = list(dict.fromkeys([a for q in d0.values() for a in q] + state_params(scene, v)))
    shape = np.broadcast_shapes(*(np.shape(np.asarray(x)) for x in v.values()
                                  if isinstance(x, (int, float, np.ndarray))))
    rtol = scene.rtol

    def run(vals):
        flat = loading.batch(scene, vals, shape, backend)
        return ({q: np.asarray(flat[q], float) for q in qs},
                np.asarray(flat.get("converged", True), bool))

    values, conv = run(v)
    d = {q: {} for q in qs}
    err = {q: {} for q in qs}
    for arg in args:
        x = np.asarray(v[arg], float)
        forward = x == 0.0
        h = np.where(forward, rtol ** FORWARD_POWER, rtol ** CENTRAL_POWER * np.abs(x))
        quot = {}
        for k in (1, 2):
            up, c_up = run({**v, arg: x + k * h})
            down, c_dn = run({**v, arg: np.where(forward, x, x - k * h)})
            conv = conv & c_up & c_dn
            quot[k] = {q: (up[q] - down[q]) / np.where(forward, k * h, 2 * k * h)
                       for q in qs}
        for q in qs:
            d[q][arg] = quot[1][q]
            truncation = np.abs(quot[1][q] - quot[2][q]) * np.where(forward, 1.0, 1.0 / 3.0)
            noise = 2.0 * rtol * np.abs(values[q]) / h
            err[q][arg] = truncation + noise
    flags = DifferenceGradient(conv if per_point else bool(np.all(conv)), g0.engaged)
    return values, d, err, flags


__all__ = ["difference_gradient", "state_params", "CENTRAL_POWER", "FORWARD_POWER"]
