"""How the model's arguments move with a scene's inputs: the Jacobian of Scene.resolve().

A scene's inputs are its numeric keys (SI, θ0 in degrees), set by the user or by default.
The generated functions take other arguments: η, θ0 in radians, the end curvature, the
groups K_s, τ_f, ... and the drive frequency Ω.  :func:`input_chain` gives, for every
model argument, its derivative in each input, evaluated at the scene's values (arrays
broadcast, so a sweep gets one chain per point):

* a group through its generated gradient kernel (``grad_group_<g>``, read off the
  manifest), its η through η's own chain;
* η = l/d when the scene gives l (the default), or η itself;
* θ0 = θ0_deg·π/180;
* the end curvature (``psi_end`` of a ramp, ``amplitude`` of a sine) when the scene sets
  it, else DEFAULT_END_FRACTION/η;
* Ω = omega_ratio·Ω_n(E_B, H, ρ_B, L_B), Ω_n through ``grad_omega_n``;
* any other argument that is itself an input (ψ̇, m, τ_B, a law's own parameters).

Nothing here names an effect or a fluid: groups and their parameters come from the
registry, and every derivative of a model formula from a generated kernel.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..evaluators import registry
from ..evaluators.backends import get_backend
from ..errors import InputError
from .scene import DEFAULT_END_FRACTION, Scene

#: keys that steer the computation, not the physics
_NOT_PHYSICAL = ("rtol", "points", "cycles")


@dataclass
class Chain:
    """The inputs (scene key names, in the scene's order) and, per model argument, its
    derivative in each input it depends on ({arg: {input: value or array}})."""

    inputs: tuple[str, ...]
    units: dict[str, str]
    sources: dict[str, str]
    by_arg: dict[str, dict[str, Any]]

    def contract(self, grads: Mapping[str, Any], absolute: bool = False) -> dict[str, Any]:
        """{input: dF/d input} from {model argument: ∂F/∂argument} (the chain rule; an
        argument without a chain, ψ itself, is skipped); ``absolute`` sums |chain factor|
        times ``grads`` (error estimates carried through the chain)."""
        out: dict[str, Any] = {n: 0.0 for n in self.inputs}
        for arg, g in grads.items():
            for n, c in self.by_arg.get(arg, {}).items():
                out[n] = out[n] + np.asarray(g, float) * (np.abs(c) if absolute else c)
        return out


def scene_inputs(scene: Scene, values: Mapping[str, Any], overrides=()) -> dict[str, dict]:
    """The scene's numeric inputs: name → {"value", "unit", "source"} (user, default, or
    "override" for the names in ``overrides``, e.g. a design variable), the keys that set
    tolerances and output sizes left out.  Setting η makes l = η d derived."""
    # the rows' values are for reports only: a sweep's arrays are not turned into lists
    rows = scene.describe_parameters({k: (v if np.ndim(v) == 0 else np.asarray(v).flat[0])
                                      for k, v in values.items()})
    out = {}
    for name, row in rows.items():
        if row["source"] in ("user", "default") and name not in _NOT_PHYSICAL:
            out[name] = row
    for name in overrides:
        name = name.rpartition(".")[2]
        if name in rows:
            out[name] = dict(rows[name], source="override")
    if "eta" in out and out["eta"]["source"] in ("user", "override"):
        out.pop("l", None)
    return out


def _add(into: dict[str, Any], scale, chain: Mapping[str, Any]) -> None:
    for k, v in chain.items():
        into[k] = into.get(k, 0.0) + scale * v


def input_chain(scene: Scene, values: Mapping[str, Any], args, backend: str = "numpy",
                overrides=()) -> Chain:
    """The :class:`Chain` of the model arguments ``args`` at the resolved ``values``
    (``values = scene.resolve(overrides)``; overridden keys are inputs)."""
    be = get_backend(backend)
    inputs = scene_inputs(scene, values, overrides)
    # the end of the path is an input only where the scene sets it (else 0.9/η)
    end_name = scene.loading.end_name
    end_is_input = end_name in inputs and inputs[end_name]["source"] in ("user", "override")
    if not end_is_input:
        inputs.pop(end_name, None)
    groups = registry.groups()
    memo: dict[str, dict[str, Any]] = {}

    def chain(arg: str) -> dict[str, Any]:
        if arg in memo:
            return memo[arg]
        out: dict[str, Any] = {}
        if arg in inputs:
            out[arg] = 1.0
        elif arg == "eta":
            d, l_ = np.asarray(values["d"], float), np.asarray(values["l"], float)
            out = {"l": 1.0 / d, "d": -l_ / d**2}
        elif arg == "theta0":
            out = {"theta0_deg": math.pi / 180.0}
        elif arg == end_name:
            eta = np.asarray(values["eta"], float)
            _add(out, -DEFAULT_END_FRACTION / eta**2, chain("eta"))
        elif arg in groups:
            grad = groups[arg].gradient
            parts = registry.call_outputs(be, grad, values)
            for p in registry.args_of(grad):
                _add(out, np.asarray(parts[f"d_{p}"], float), chain(p))
        elif arg == "omega":
            om = registry.call_outputs(be, "grad_omega_n", values)
            out["omega_ratio"] = np.asarray(om["omega_n"], float)
            ratio = np.asarray(values["omega_ratio"], float)
            for p in registry.args_of("grad_omega_n"):
                _add(out, ratio * np.asarray(om[f"d_{p}"], float), chain(p))
        elif arg == "d":
            out = {"d": 1.0}
        else:
            raise InputError(f"the model argument {arg!r} is not a scene input and has no "
                             "derivative in them")
        memo[arg] = {k: v for k, v in out.items() if k in inputs}
        return memo[arg]

    by_arg = {a: chain(a) for a in args}
    used = [n for n in inputs if any(n in c for c in by_arg.values())]
    return Chain(tuple(used), {n: inputs[n]["unit"] for n in used},
                 {n: inputs[n]["source"] for n in used}, by_arg)


def unused_inputs(scene: Scene, values: Mapping[str, Any], chain: Chain,
                  overrides=()) -> list[str]:
    """The scene's inputs that no model argument depends on (a reported ratio, ...)."""
    end_name = scene.loading.end_name
    return [n for n in scene_inputs(scene, values, overrides)
            if n not in chain.inputs and n != end_name]


__all__ = ["Chain", "input_chain", "scene_inputs", "unused_inputs"]
