"""What every load kind declares and the pieces of a run they share.

A :class:`Load` is a value: its scene keys, the key of its end curvature (bounded by
ψ_lock), whether it needs the natural frequency, how it runs one scene into a
:class:`~scalebeam_sym.results.result.Result`, how it evaluates a batch of points for a
sweep, its named results (a :class:`~scalebeam_sym.results.schema.Schema`: the run's
scalars and the sweep's columns are two views of it), the quantities it differentiates
and the figure that shows it.  The scene, run, sweep, sensitivities, design, compare, the
figures and the paper check ask the load; none of them compares its name.

A load takes the scene as an argument and reads only its public attributes (``infos``,
``engages``, ``dissipates``, ``rtol``, ``points``, ``user``, ``key``, ...): the scene layer
sits above this one.
"""
from __future__ import annotations

import math
from typing import Any, ClassVar, Mapping

import numpy as np

from ..errors import InputError
from ..evaluators.backends import get_backend
from ..evaluators.model import law_notes
from ..evaluators.registry import EffectInfo, call
from ..results.result import Result
from ..results.schema import Schema
from ..symbols import Key

#: the end curvature (ramp) or amplitude (sine, free) a scene gets when it sets none, as a
#: fraction of 1/eta (the paper's "psi_lock = 0.9/eta")
DEFAULT_END_FRACTION = 0.9

#: the amplitude of the loads that oscillate: one key for all of them
AMPLITUDE = Key("load", "amplitude", "float", unit="rad", lower=0.0,
                meaning="sine amplitude A (default 0.9/eta; must stay below psi_lock)")


class Load:
    """One load kind.  Subclasses set the class attributes and implement :meth:`run` (and
    :meth:`batch`, :meth:`gradient` where the kind supports sweeps and sensitivities)."""

    #: the value of ``[load] kind`` that selects it
    kind: ClassVar[str]
    #: one line for ``scalebeam keys`` and the docs
    meaning: ClassVar[str] = ""
    #: the ``[load]`` keys the load defines (the parameter table may add others)
    keys: ClassVar[tuple[Key, ...]] = ()
    #: ``[load]`` keys of the parameter table it uses: path → why (used only while an
    #: effect depends on the rate, for the rate)
    rate_key: ClassVar[str | None] = None
    #: the key of its end curvature, which must stay below ψ_lock
    end_key: ClassVar[str]
    #: keys a scene must set for this load
    required: ClassVar[tuple[str, ...]] = ()
    #: a valid value of each required key, which a new scene's template sets (an example
    #: that runs, not advice)
    example: ClassVar[Mapping[str, Any]] = {}
    #: whether its values include Ω_n (and T_n)
    needs_natural_frequency: ClassVar[bool] = False
    #: its points are computed one at a time in Python (an ODE whose right-hand side holds
    #: the GIL): a sweep runs them on processes, not threads
    pointwise: ClassVar[bool] = False
    #: its named results, their units and the views that show them: its run's scalars
    #: and its sweep's columns are both made from it (none declared: it has none)
    schema: ClassVar[Schema] = Schema(())
    #: the run figure of the plot layer that shows it
    figure: ClassVar[str] = "moment_vs_psi"
    #: the plot layer's set of files for a run ("run": JSON, CSV, PNG of the curves)
    files: ClassVar[str] = "run"
    #: whether damping measures of a steady cycle exist for it (loss factor, tan δ)
    cyclic: ClassVar[bool] = False
    #: what a fit of this load compares with measured data (the analysis layer's fit
    #: models): "moment" (M̄ at the data's (ψ, ψ̇)), "peaks" (the extrema of a ring-down)
    fit_data: ClassVar[str] = "moment"
    #: whether its rate ψ̇ changes sign along the path (a cycle: a fit's data may have
    #: either sign), or is positive (a monotone loading)
    signed_rate: ClassVar[bool] = False
    #: whether its run can take long and reports its progress (a ring-down: in simulated
    #: periods); only then is :meth:`run` passed a ``progress``, so a load whose run
    #: takes no such argument still runs
    reports_progress: ClassVar[bool] = False
    #: whether it integrates the state of an effect that has one (a film's memory)
    with_state: ClassVar[bool] = False
    #: what a fit compares where an effect has state (M̄ at a point has a history then):
    #: None, refused (a fit with state is not available for it)
    fit_data_with_state: ClassVar[str | None] = None

    def fit_kind(self, remembers: bool) -> str:
        """What a fit of this load compares with measured data, with an effect's state
        or without (:attr:`fit_data`, :attr:`fit_data_with_state`)."""
        return self.fit_data_with_state if remembers and self.fit_data_with_state \
            else self.fit_data

    @property
    def quantities(self) -> tuple[str, ...]:
        """The quantities whose exact sensitivities it has, in report order (its schema's
        exact ones)."""
        return self.schema.exact

    # ---------------------------------------------------------------- scene
    @property
    def end_name(self) -> str:
        """The model value of its end curvature (``psi_end`` or ``amplitude``)."""
        return self.end_key.partition(".")[2]

    def used_keys(self, infos, user: Mapping[str, Any]) -> dict[str, str]:
        """Its keys the scene uses with these effects, with why."""
        used = {k.path: "load" for k in self.keys}
        if self.rate_key and any(i.rate_dependent for i in infos):
            used[self.rate_key] = "load (rate of the dissipation)"
        return used

    def end_assumption(self, scene) -> list[str]:
        """What the scene assumes by the default of this load's end curvature."""
        if self.end_key in scene.user:
            return []
        return [f"{self.end_name} = 0.9/eta (the paper's 'psi_lock = 0.9/eta'), below the "
                "true locking curvature"]

    def assumptions(self, scene) -> list[str]:
        """What the scene's results assume by this load beyond its defaults."""
        return []

    def derive_values(self, vals: dict[str, Any], natural_frequency) -> None:
        """Add the load's derived values (Ω_n, T_n, Ω) to ``vals`` in place;
        ``natural_frequency(vals)`` evaluates Ω_n."""
        if self.needs_natural_frequency:
            om_n = np.asarray(natural_frequency(vals), float)
            vals["omega_n"] = _num(om_n)
            vals["T_n"] = _num(2 * np.pi / om_n)

    def peak_rate(self, vals: Mapping[str, Any], natural_frequency) -> np.ndarray:
        """The largest |ψ̇| the load reaches (rad/s), for the check of a scene's own law."""
        raise NotImplementedError

    def check_sensitivities(self, scene) -> None:
        """Refuse sensitivities this load does not have (one line)."""
        if not self.quantities:
            raise InputError(f"sensitivities need a load with exact derivatives (ramp or "
                             f"sine quantities); load.kind = {self.kind!r} has none")

    # ---------------------------------------------------------------- evaluation
    def run(self, scene, v: Mapping[str, Any], backend: str, progress=None) -> Result:
        """The Result of one scene with its resolved values ``v``.  ``progress``: None,
        or (where :attr:`reports_progress`) a factory ``(total, label, unit) ->
        scalebeam_sym.results.progress.Progress`` for the run's progress, which the load
        makes, updates and closes (on an error and an interrupt too)."""
        raise NotImplementedError

    def batch(self, scene, v: Mapping[str, Any], shape: tuple, backend: str
              ) -> dict[str, Any]:
        """The scalar results at every point of resolved array values ``v`` (a sweep's
        block), plus ``_stats``."""
        raise NotImplementedError

    def energies(self, scene, v: Mapping[str, Any], backend: str):
        """Its energies at every point of ``v`` (U_el, W_D and what the load reports)."""
        raise InputError(f"a {self.kind} load has no closed energy integrals")

    def published_samples(self, values: Mapping[str, Any], end, omega=None,
                          points: int | None = None):
        """(ψ, ψ̇) of the authors' scripts for this load (their trapezoid rule's grid)."""
        raise InputError(f"the authors' method has no {self.kind} load")

    def min_chunk_points(self, scene, default: int) -> int:
        """The smallest chunk of a sweep worth a thread of its own (``default`` for points
        of about a microsecond)."""
        return default

    def gradient(self, scene, v: Mapping[str, Any], backend: str, per_point: bool = False):
        """(values, d[q][arg], err[q][arg], gradient) of its quantities in the model's
        arguments; ``gradient`` is the numerics' Gradient (its ``converged`` and
        ``engaged``), which ``analysis.sensitivity.model_gradient`` reads."""
        self.check_sensitivities(scene)
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<load {self.kind!r}>"


# ---------------------------------------------------------------- shared pieces of a run
def part_name(info: EffectInfo) -> str:
    """The Result curve holding an effect's M̄ part (a variant effect's is its token's:
    ``Mbar_<token>`` whatever the law)."""
    return f"Mbar_{info.label}"


def moment_term(be, info: EffectInfo, psi, psidot, v: Mapping[str, Any]) -> np.ndarray:
    """One effect's M̄ term (engaged form, no Heaviside factor) from the generated code."""
    term = np.asarray(call(be, info.moment, v, psi=psi, psidot=psidot), float)
    return np.broadcast_to(term, np.shape(psi))


def moment_parts(scene, psi, psidot, v: Mapping[str, Any],
                 backend: str = "numpy", state_curves=None) -> dict[str, np.ndarray]:
    """M̄ parts of the scene's effects at (ψ, ψ̇), engagement applied, and their sum; an
    effect with state takes its M̄ from its run along the path (``state_curves``, by
    effect name: "psi" and "Mbar" at these ψ)."""
    be = get_backend(backend)
    psi = np.asarray(psi, float)
    parts: dict[str, np.ndarray] = {}
    engaged = None
    if scene.engages:
        engaged = np.asarray(call(be, "theta", v, psi=psi)) >= v["theta0"]  # H(0) = 1
    for info in scene.infos:
        curve = (state_curves or {}).get(info.name)
        if curve:
            # a ramp's run samples ψ in order (read back by ψ); a cycle's, at these times
            parts[part_name(info)] = (np.asarray(curve["Mbar"], float) if curve["psi"] is None
                                      else np.interp(psi, curve["psi"], curve["Mbar"]))
            continue
        term = moment_term(be, info, psi, psidot, v)
        if info.engaged_only:
            # where not engaged the term is exactly zero (no evaluation noise leaks in)
            term = np.where(engaged, term, 0.0)
        parts[part_name(info)] = term
    return {"Mbar": sum(parts.values()), **parts}


def rel(err: float, value: float) -> float:
    return float(err / abs(value)) if value else 0.0


def non_finite(tree, path: str = "") -> list[str]:
    """The dotted names of the non-finite numbers in a tree of scalars (None is a
    reported "not defined", not a failure)."""
    if isinstance(tree, dict):
        return [n for k, x in tree.items() for n in non_finite(x, f"{path}{k}.")]
    if isinstance(tree, (float, int)) and not isinstance(tree, bool):
        return [] if math.isfinite(tree) else [path.rstrip(".")]
    return []


def assemble(scene, v: Mapping[str, Any], load: dict, curves, scalars, notes,
             backend: str, assumptions: list[str] | None = None) -> Result:
    """The Result of a run, with the last line of defence: a NaN or an infinity is never
    reported as converged (β = U/W is infinite by definition when W = 0; it is reported
    as null already)."""
    bad = [n for n in non_finite(scalars) if n not in ("beta", "errors.beta")]
    if bad and scalars.get("converged"):
        scalars["converged"] = False
        notes = list(notes) + [f"an integral did not meet rtol = {scene.rtol:g}: "
                               f"{', '.join(bad[:3])} not finite, so the result is not "
                               "converged (an extreme parameter combination)"]
    be = get_backend(backend)
    return Result(scene=scene.name, effects=list(scene.effects), load=load, curves=curves,
                  scalars=scalars, parameters=scene.describe_parameters(v),
                  assumptions=scene.assumptions() if assumptions is None else assumptions,
                  defaults_applied=scene.defaults_applied(),
                  ignored=dict(scene.ignored),
                  notes=list(scene.notes) + list(notes) + law_notes(be),
                  meta={"model_effects": list(scene.model_effects),
                        "backend": be.name, "rtol": scene.rtol},
                  units={q.name: q.unit for q in scene.loading.schema.quantities})


def by_label(scene, values: Mapping[str, Any]) -> dict[str, float]:
    """Per-effect values by the effect's part name (EffectInfo.label)."""
    reg = {i.name: i for i in scene.infos}
    return {reg[k].label: float(np.asarray(x)) for k, x in values.items()}


def never_engaged_note(v, end_name: str, theta_end: float) -> str:
    return (f"the scales never engage: theta0 = {v['theta0']:.6g} rad is at or beyond "
            f"theta({end_name}) = {theta_end:.6g} rad; W_D = 0 and RED = 0 exactly")


def convergence_notes(scene, scalars: Mapping[str, Any],
                      estimates: Mapping[str, float]) -> list[str]:
    """Why a result is not converged (the quantity whose estimate misses rtol), or why a
    converged one reports an estimate above rtol (it is at the round-off floor)."""
    worst = max(estimates, key=lambda k: estimates[k]) if estimates else None
    est = scalars["error_estimate"]
    if not scalars["converged"]:
        return [f"an integral did not meet rtol = {scene.rtol:g}: error_estimate = {est:.3g}"
                f" (relative, of {worst}; it includes what rounding alone costs, which grows "
                "like eps/(1 - psi/psi_lock) near locking)"]
    if est > scene.rtol:
        return [f"error_estimate = {est:.3g} is above rtol = {scene.rtol:g} but at the "
                "round-off floor of the sums, which no refinement can lower"]
    return []


def red(U, W):
    """RED = W/(U + W), 0 where W = 0 (as numerics.energy reports it)."""
    U, W = np.asarray(U, float), np.asarray(W, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(W > 0, W / (U + W), 0.0)


def ratio_error(U, W, errs: Mapping[str, Any]) -> dict[str, Any]:
    total = np.asarray(U, float) + np.asarray(W, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(total > 0, np.asarray(U, float) / total**2, 0.0)
    return {k: f * np.asarray(e, float) for k, e in errs.items()}


def _num(x):
    a = np.asarray(x, float)
    return float(a) if a.ndim == 0 else a


__all__ = ["Load", "AMPLITUDE", "DEFAULT_END_FRACTION", "part_name", "moment_term",
           "moment_parts", "assemble", "by_label", "never_engaged_note", "convergence_notes",
           "rel", "non_finite", "red", "ratio_error"]
