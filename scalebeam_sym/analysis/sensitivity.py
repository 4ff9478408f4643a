"""Exact sensitivities of a scene's energies to every numeric input it uses.

``sensitivities(scene)`` returns ∂q/∂p for the load's quantities q (ramp: RED, W_D, U_el;
sine: RED_quarter, RED_cycle, W_quarter, W_cycle, U_el at the peak, loss_factor) and every
input p of the scene (SI per unit of p; θ0 per degree, as the scene gives it), and the
elasticities p/q·∂q/∂p.  The derivatives in the model's arguments come from
numerics.gradients (generated gradient kernels and the Leibniz terms), those of the
arguments in the inputs from scene_chain (the groups' generated gradients, η = l/d, the
default end 0.9/η, Ω = ratio·Ω_n): nothing is differenced, except where the film has
state, whose derivatives in the model's arguments are differences of runs
(analysis/state_gradient.py) composed through the same chain.

Error estimates are the quadrature estimates carried through the chain (absolute values
of the chain factors); ``converged`` says whether every interior integral met rtol.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..evaluators.backends import backend_name
from ..errors import InputError
from ..loads import all_quantities
from ..scene.scene import Scene, load_scene
from ..scene.chain import input_chain, unused_inputs
from ..results.summary import Summary, capped, number, pandas

@dataclass(repr=False)
class Sensitivities(Summary):
    """∂q/∂p, elasticities and their error estimates, by input then quantity."""

    scene: str
    load: str
    values: dict[str, float]
    inputs: dict[str, dict]
    sensitivities: dict[str, dict[str, float]]
    elasticities: dict[str, dict[str, float | None]]
    errors: dict[str, dict[str, float]]
    converged: bool
    notes: list[str] = field(default_factory=list)
    #: derivatives in the model's own arguments (η, θ0 in rad, the groups, ...)
    model: dict[str, dict[str, float]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        from ..results.result import jsonable

        return jsonable({"scene": self.scene, "load": self.load, "values": self.values,
                         "inputs": self.inputs, "sensitivities": self.sensitivities,
                         "elasticities": self.elasticities,
                         "sensitivity_errors": self.errors,
                         "sensitivities_converged": self.converged,
                         "model_sensitivities": self.model, "notes": self.notes})

    def to_dataframe(self):
        """One row per input: its ``value``, ``unit`` and ``source``, then ``d<q>`` (∂q/∂p)
        and ``elasticity_<q>`` of every quantity q, as a ``pandas.DataFrame`` indexed by
        the input (needs pandas)."""
        pd = pandas()
        rows = {}
        for n, info in self.inputs.items():
            row = {"value": info["value"], "unit": info["unit"], "source": info["source"]}
            row.update({f"d{q}": d for q, d in self.sensitivities[n].items()})
            row.update({f"elasticity_{q}": e for q, e in self.elasticities[n].items()})
            rows[n] = row
        return pd.DataFrame.from_dict(rows, orient="index")

    def _summary(self):
        rows = [(q, number(v)) for q, v in self.values.items()]
        rows = capped(rows, 6)
        first = next(iter(self.values), None)
        if first is not None:
            top = sorted(self.elasticities, key=lambda n: -abs(self.elasticities[n][first] or 0))
            rows.append((f"largest elasticities of {first}", ", ".join(
                f"{n} {number(self.elasticities[n][first])}" for n in top[:3])))
        rows += [("inputs", str(len(self.inputs))), ("converged", str(self.converged))]
        return f"{self.scene}: {self.load}", rows


def _f(x) -> float:
    return float(np.asarray(x, float).reshape(-1)[0])


def model_gradient(scene: Scene, v: Mapping[str, Any], backend: str, per_point: bool = False):
    """(values, d[q][arg], err[q][arg], converged, notes) in the model's arguments, as the
    scene's load differentiates its quantities; ``converged`` per point with
    ``per_point``, else for all points together."""
    notes: list[str] = []
    if scene.remembers(v):
        # the state's exact derivatives are not derived: differences of runs instead,
        # composed through the same input chain
        from .state_gradient import difference_gradient

        values, d, err, g = difference_gradient(scene, v, backend, per_point)
        keys = ", ".join(f"{k} = {x:g}" for k, x in scene.memory_keys(v))
        notes.append(f"the film has state ({keys}): its derivatives are central "
                     "differences of runs in each model argument (relative step "
                     "rtol^(1/3); forward at 0), their errors estimated from the steps h "
                     "and 2h, not exact")
    else:
        values, d, err, g = scene.loading.gradient(scene, v, backend, per_point)
    conv = np.asarray(g.converged, bool) if per_point else bool(np.all(g.converged))
    engaged = bool(np.all(g.engaged))
    if scene.engages and not engaged:
        notes.append("the scales never engage: the engaged terms and their derivatives are 0 "
                     "(one-sided at the theta0 where engagement stops)")
    if scene.engages and _f(v["theta0"]) == 0.0:
        notes.append("theta0 = theta(0): derivatives in theta0_deg are for theta0 increasing "
                     "(the model admits no theta0 below theta(0))")
    return values, d, err, conv, notes


def sensitivities(scene: Scene | str | Mapping[str, Any] | None = None,
                  backend: str = "auto", overrides: Mapping[str, Any] | None = None
                  ) -> Sensitivities:
    """The scene's :class:`Sensitivities`, with ``overrides`` (bare or dotted key →
    value, as Scene.resolve takes them) replacing its values; overridden keys are inputs
    (``eta`` then replaces ``l``).

    Units: ``sensitivities[p][q]`` = ∂q/∂p is in the unit of q per unit of p, each input
    p in the SI unit its ``inputs[p]["unit"]`` says (``theta0_deg`` in degrees); the
    load's quantities (U_el, W_D, RED, ...) are dimensionless.  ``elasticities`` (p/q)
    ∂q/∂p are dimensionless.

    >>> s = sensitivities("default", backend="numpy")
    >>> s.inputs["mu0"]["unit"], round(s.sensitivities["mu0"]["W_D"], 6)   # per Pa s
    ('Pa s', 0.018416)
    >>> round(s.elasticities["mu0"]["W_D"], 9)   # W_D is proportional to mu0
    1.0
    >>> round(s.elasticities["l"]["RED"], 4)     # RED rises 2.14 % per 1 % of l
    2.1428
    """
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    scene.loading.check_sensitivities(scene)
    overrides = dict(overrides or {})
    v = scene.resolve(overrides)
    backend = backend_name(backend)
    vals, d, err, conv, notes = model_gradient(scene, v, backend)
    args = sorted({a for q in d.values() for a in q})
    chain = input_chain(scene, v, args, backend, overrides=tuple(overrides))
    sens, errs, elast = {}, {}, {}
    qs = [q for q in scene.loading.quantities if q in d]
    by_q = {q: chain.contract(d[q]) for q in qs}
    err_q = {q: chain.contract(err.get(q, {}), absolute=True) for q in qs}
    inputs = {}
    for n in chain.inputs:
        p = _f(v[n]) if n in v else None
        inputs[n] = {"value": p, "unit": chain.units[n], "source": chain.sources[n]}
        sens[n] = {q: _f(by_q[q][n]) for q in qs}
        errs[n] = {q: _f(err_q[q][n]) for q in qs}
        elast[n] = {q: (p * sens[n][q] / _f(vals[q]) if _f(vals[q]) != 0 else None)
                    for q in qs}
    if not conv:
        notes.append(f"a derivative's integral did not meet rtol = {scene.rtol:g}; its error "
                     "estimate is in sensitivity_errors (near locking it is at the rounding "
                     "floor, relative eps/(1 - psi/psi_lock), which no refinement lowers)")
    bad = [n for n in chain.inputs for q in qs if not math.isfinite(sens[n][q])]
    if bad:
        conv = False
        notes.append(f"a derivative is not finite (in {', '.join(sorted(set(bad))[:3])}): "
                     "not converged")
    skipped = unused_inputs(scene, v, chain, tuple(overrides))
    if skipped:
        notes.append(f"inputs without effect on the energies: {', '.join(skipped)}")
    model = {q: {a: _f(x) for a, x in d[q].items()} for q in qs}
    return Sensitivities(scene.name, scene.load, {q: _f(vals[q]) for q in qs}, inputs, sens,
                         elast, errs, conv, notes, model)


def gradient_name(quantity: str, name: str) -> str:
    """The sweep result holding ∂quantity/∂name."""
    return f"d{quantity}_d{name}"


def gradient_input(result: str) -> str | None:
    """The input a sweep result named by :func:`gradient_name` differentiates in (None
    for any other result); the longest quantity matches first (RED_quarter before RED)."""
    qs = sorted(all_quantities(), key=len, reverse=True)
    return next((result[len(gradient_name(q, "")):] for q in qs
                 if result.startswith(gradient_name(q, ""))), None)


def gradient_arrays(scene: Scene, v: Mapping[str, Any], shape: tuple, wrt: tuple[str, ...],
                    backend: str, overrides=()) -> dict[str, np.ndarray]:
    """∂q/∂p for the load's quantities q and the inputs ``wrt``, vectorized over the
    points of the resolved array values ``v`` (a sweep's block), and ``converged`` of
    the derivatives' integrals; names from :func:`gradient_name`."""
    vals, d, _, conv_all, _ = model_gradient(scene, v, backend, per_point=True)
    args = sorted({a for q in d.values() for a in q})
    chain = input_chain(scene, v, args, backend, overrides=tuple(overrides))
    unknown = [p for p in wrt if p not in chain.inputs]
    if unknown:
        raise InputError(f"gradients: {unknown[0]!r} is not an input of this scene's "
                         f"energies: valid {', '.join(chain.inputs)}", argument="gradients",
                         key=unknown[0], valid=", ".join(chain.inputs))
    out: dict[str, np.ndarray] = {}
    for q in scene.loading.quantities:
        if q not in d:
            continue
        by = chain.contract(d[q])
        for p in wrt:
            out[gradient_name(q, p)] = np.broadcast_to(np.asarray(by[p], float), shape)
    out["_converged"] = np.broadcast_to(np.asarray(conv_all, bool), shape)
    return out


#: how a fit or a design gets its derivatives: the exact ones (generated gradient
#: kernels through the scene's input chain) or the optimizer's finite differences of values
DERIVATIVES = ("exact", "difference")


def check_derivatives(derivatives: str) -> str:
    """``derivatives`` if it is one of :data:`DERIVATIVES`, else a one-line InputError."""
    if derivatives not in DERIVATIVES:
        raise InputError(f"derivatives = {derivatives!r} is not valid: valid are "
                         f"{', '.join(map(repr, DERIVATIVES))}", argument="derivatives",
                         key="derivatives", value=derivatives,
                         valid=", ".join(DERIVATIVES))
    return derivatives


__all__ = ["Sensitivities", "sensitivities", "model_gradient",
           "gradient_arrays", "gradient_name", "gradient_input", "DERIVATIVES",
           "check_derivatives"]
