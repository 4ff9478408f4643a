"""Free vibration of a scale-covered beam as a Result (``[load] kind = "free"``).

The ring-down, the decay analysis and the quasi-static comparison are in
:mod:`scalebeam_sym.loads.ringdown`; this module assembles the result: curves ``t``,
``t_over_Tn``, ``psi_mid``, ``psi_mode_<k>`` and the energies as fractions of the
initial one; scalars ``omega_n``, ``peaks``, per cycle ``amplitude``,
``log_decrement``, ``zeta``, ``frequency`` (each for the positive and the negative
peaks), ``asymmetry``, ``energy_error``, ``quadrature_error`` and ``quasi_static``;
with a film that has a yield stress, its plug (loads/plug.py).
"""
from __future__ import annotations

from typing import Any, ClassVar, Mapping

import numpy as np

from ..evaluators.backends import get_backend
from ..evaluators.model import law_notes
from ..numerics import decay
from .ringdown import (ENERGY_ERROR_FACTOR, balanced, check_cost, comparison, integrated,
                       ring_down, scene_int)
from .ringdown_estimates import companion_estimates
from ..results.result import Result
from ..results.schema import BOTH, CONVERGED, ERRORS, ESTIMATE, RUN, SWEEP, Quantity, Schema
from ..symbols import Key
from .base import AMPLITUDE, Load, non_finite
from .plug import report_plug


#: the free vibration's named results.  Per sign (the positive and the negative peaks) the
#: run shows every cycle, the sweep the first; the layouts are the order its run's JSON
#: and its sweep's columns have always had
_per_sign = lambda name, unit, meaning, views=(RUN,), errors=(): Quantity(  # noqa: E731
    name, unit, meaning, shown=(), parts=views, parts_key=name, part_errors=errors)
SCHEMA = Schema(
    quantities=(
        Quantity("omega_n", "rad/s", "natural frequency of the first mode"),
        Quantity("T_n", "s", "natural period 2 pi/Omega_n", shown=(RUN,)),
        Quantity("peaks", "s, rad", "times (s) and mid-span psi (rad) of the extrema",
                 shown=(), parts=(RUN,), parts_key="peaks", part_errors=(RUN,)),
        _per_sign("amplitude", "rad", "mean peak of each cycle", errors=(RUN,)),
        _per_sign("log_decrement", "1", "logarithmic decrement of each cycle"),
        _per_sign("zeta", "1", "damping ratio of each cycle", BOTH, (RUN,)),
        _per_sign("frequency", "rad/s", "2 pi over the length of each cycle", BOTH, (RUN,)),
        Quantity("frequency_over_omega_n", "1", "frequency/Omega_n (sweep: of the first "
                 "positive cycle)", shown=(SWEEP,), parts=(RUN,),
                 parts_key="frequency_over_omega_n"),
        _per_sign("asymmetry", "1", "the positive against the negative peaks' decay"),
        Quantity("energy_error", "1", "largest drift of the energy balance, relative"),
        Quantity("quadrature_error", "1", "largest estimate of the modal quadrature",
                 shown=(RUN,)),
        Quantity("panels", "1", "panels of the modal quadrature", shown=(RUN,)),
        Quantity("rhs_evaluations", "1", "evaluations of the ODE's right-hand side",
                 shown=(RUN,)),
        Quantity("modes", "1", "the odd modes k of the model", shown=(RUN,)),
        Quantity("psi_engage", "rad", "curvature at which the scales engage", shown=(RUN,)),
        Quantity("psi_lock", "rad", "locking curvature", shown=(RUN,)),
        Quantity("quasi_static", "1", "the decay against the quasi-static loss factor",
                 shown=(RUN,)),
        Quantity("plug", "rad", "intervals [a, b] of psi in [-amplitude, amplitude] where "
                 "the film's yield stress would hold the beam at rest (a film with one "
                 "only): a stretch of the span that stops there stays bent", shown=(RUN,)),
    ),
    run_order=("omega_n", "T_n", "peaks", "amplitude", "log_decrement", "zeta", "frequency",
               "frequency_over_omega_n", "asymmetry", "energy_error", "quadrature_error",
               "panels", "rhs_evaluations", "modes", "psi_engage", "psi_lock",
               "quasi_static", "plug", ERRORS, ESTIMATE, CONVERGED),
    sweep_orders=(("zeta_*", "frequency_*", "frequency_over_omega_n", "energy_error",
                   "omega_n", CONVERGED),),
)


# ---------------------------------------------------------------- the Result
def run_free(scene, v: Mapping[str, Any], backend: str = "auto", progress=None) -> Result:
    """Run a ``[load] kind = "free"`` scene and return its Result; ``progress``: None or
    a factory ``(total, label, unit) -> Progress``, told the simulated periods done."""

    rd = ring_down(scene, v, backend, progress=progress)
    (tp, vp), (tn, vn) = decay.split_peaks(rd.peak_t, rd.peak_psi)
    pos, neg = decay.cycles(tp, vp), decay.cycles(tn, vn)
    estimates = companion_estimates(scene, v, backend, rd, pos, neg)
    om_n = float(v["omega_n"])
    m = rd.model.modes
    curves: dict[str, np.ndarray] = {"t": rd.t, "t_over_Tn": rd.t * om_n / (2 * np.pi),
                                     "psi_mid": rd.psi_mid}
    for j, k in enumerate(rd.model.k):
        curves[f"psi_mode_{int(k)}"] = rd.modal[:, j]
    curves.update(E_kinetic=rd.kinetic / rd.energy0, E_stored=rd.stored / rd.energy0,
                  E_dissipated=rd.dissipated / rd.energy0)
    per_sign = {"positive": pos, "negative": neg}
    out = SCHEMA.values().set("omega_n", om_n).set("T_n", float(v["T_n"]))
    out.set("peaks", parts={"t": rd.peak_t, "psi_mid": rd.peak_psi},
            part_errors=estimates.errors["peaks"])
    for name in ("amplitude", "log_decrement", "zeta", "frequency"):
        out.set(name, parts={s: getattr(c, name) for s, c in per_sign.items()})
        if name in estimates.errors:
            out.set(name, part_errors=estimates.errors[name])
    out.set("frequency_over_omega_n",
            parts={s: c.frequency / om_n for s, c in per_sign.items()})
    out.set("asymmetry", parts=decay.asymmetry(pos, neg))
    out.set("energy_error", rd.energy_error).set("quadrature_error", rd.model.max_quad_error)
    out.set("panels", rd.model.panels).set("rhs_evaluations", rd.model.n_rhs)
    out.set("modes", [int(k) for k in rd.model.k])
    if rd.model.psi_e is not None and np.isfinite(rd.model.psi_e):
        out.set("psi_engage", rd.model.psi_e).set("psi_lock", float(v["psi_lock"]))
    notes: list[str] = []
    remembers = scene.remembers(v)
    if scene.dissipates and pos.zeta.size and not remembers:
        out.set("quasi_static", comparison(scene, v, rd, pos, neg, backend))
    elif remembers:
        notes.append("the film's state is carried at the span's fixed quadrature nodes "
                     "(E_stored includes the film's stored energy); the quasi-static "
                     "comparison is not given for a film with state")
    if rd.model.psi_e is not None and not np.isfinite(rd.model.psi_e):
        notes.append("the scales never engage: theta0 is at or beyond theta(psi_lock)")
    # every point of the span moves within the mid-span's first swing
    amp = abs(float(v["amplitude"]))
    report_plug(out, notes, scene, v, -amp, amp, backend)
    reached = integrated(rd)
    if not reached:
        notes.append(f"integrator: {rd.status}")
    elif not rd.status.startswith("The solver successfully"):
        notes.append(rd.status)  # reached, and how: at rest for good before the end
    # judged by the energy balance, an independent check of the whole run: the ODE keeps
    # rtol per step, and the balance over the run may drift to a few rtol
    bound = ENERGY_ERROR_FACTOR * scene.rtol
    bad = non_finite({k: out.value[k] for k in ("omega_n", "energy_error")})
    converged = bool(reached and not bad and balanced(rd, scene.rtol) and estimates.met)
    scalars = SCHEMA.nested(out.judge(
        error_estimate=max(float(rd.energy_error), estimates.worst), converged=converged))
    if reached and not bad and not balanced(rd, scene.rtol):
        notes.append(f"the energy balance misses its bound: energy_error = "
                     f"{rd.energy_error:.3g} > {ENERGY_ERROR_FACTOR:g} rtol = {bound:.3g} "
                     "(a smaller rtol, or fewer periods, meets it)")
    notes += estimates.notes
    nulls = _null_paths({**scalars, "quasi_static": out.value.get("quasi_static")})
    if nulls:
        few = min(pos.zeta.size, neg.zeta.size) == 0
        why = ("a decay needs two peaks of a sign, and the run has fewer of one sign "
               "(more periods give them)" if few else
               "a ratio to a zero zeta or frequency")
        notes.append(f"null (undefined): {', '.join(nulls)}: {why}")
    load = {"kind": FreeLoad.kind, "amplitude": float(v["amplitude"]), "periods":
            scene_int(scene, "load.periods"), "modes": m, "rtol": scene.rtol}
    assumptions = list(scene.assumptions())
    if "load.amplitude" not in scene.user:
        assumptions.append("amplitude = 0.9/eta (the paper's 'psi_lock = 0.9/eta'), below the "
                           "true locking curvature")
    assumptions.append("simply supported beam, odd modes sin(k pi x/L_B); starts at rest in "
                       "the first mode's shape; the section moment is the toolkit's M(psi, "
                       "psidot) at every x (no rotary inertia, no shear deformation)")
    be = get_backend(backend)
    return Result(scene=scene.name, effects=list(scene.effects), load=load, curves=curves,
                  scalars=scalars, parameters=scene.describe_parameters(v),
                  assumptions=assumptions, defaults_applied=scene.defaults_applied(),
                  ignored=dict(scene.ignored),
                  notes=list(scene.notes) + notes + law_notes(be),
                  meta={"model_effects": list(scene.model_effects),
                        "backend": be.name, "rtol": scene.rtol},
                  units={q.name: q.unit for q in scene.loading.schema.quantities})


#: the odd modes of the loads that vibrate (free and forced share the key)
MODES = Key("load", "modes", "int", lower=1, upper=50, lower_open=False, upper_open=False,
            default=1, source="scene",
            meaning="odd modes k = 1, 3, ... of a free or forced vibration")


class FreeLoad(Load):
    kind: ClassVar[str] = "free"
    meaning: ClassVar[str] = ("free vibration from rest in the first mode's shape, mid-span "
                              "psi = amplitude at t = 0")
    keys: ClassVar[tuple[Key, ...]] = (
        AMPLITUDE,
        Key("load", "periods", "int", lower=1, upper=100_000, lower_open=False,
            upper_open=False, default=20, source="scene",
            meaning="length of a free vibration in periods T_n = 2 pi/Omega_n"),
        MODES,
    )
    end_key: ClassVar[str] = "load.amplitude"
    needs_natural_frequency: ClassVar[bool] = True
    pointwise: ClassVar[bool] = True
    schema: ClassVar[Schema] = SCHEMA
    figure: ClassVar[str] = "ringdown"
    files: ClassVar[str] = "vibration"
    fit_data: ClassVar[str] = "peaks"
    signed_rate: ClassVar[bool] = True
    reports_progress: ClassVar[bool] = True
    with_state: ClassVar[bool] = True

    def end_assumption(self, scene) -> list[str]:
        # the run adds the amplitude's default itself, after the model's assumptions
        return []

    def peak_rate(self, vals: Mapping[str, Any], natural_frequency) -> np.ndarray:
        om_n = vals["omega_n"] if "omega_n" in vals else natural_frequency(vals)
        return np.asarray(vals["amplitude"], float) * np.asarray(om_n, float)

    def run(self, scene, v: Mapping[str, Any], backend: str, progress=None) -> Result:
        check_cost(scene, backend, v)
        backend = scene.backend(backend)  # the scene's model, its own law included
        return run_free(scene, v, backend, progress)

    def batch(self, scene, v: Mapping[str, Any], shape: tuple, backend: str
              ) -> dict[str, Any]:
        check_cost(scene, backend, v)
        backend = scene.backend(backend)  # the scene's model, its own law included
        per_sign, rest, conv, stats = sweep_point_results(scene, v, shape, backend)
        out = SCHEMA.values()
        for name, parts in per_sign.items():
            out.set(name, parts=parts)
        for name, x in rest.items():
            out.set(name, x)
        out.judge(converged=conv)
        return {**SCHEMA.flat(out), "_stats": stats}


def sweep_point_results(scene, v: Mapping[str, Any], shape: tuple, backend: str = "auto"
                        ) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, np.ndarray],
                                   dict[str, Any]]:
    """The first cycle of a free vibration at every point of resolved (array) values
    ``v``, one ring-down per point (a free vibration does not vectorize): (ζ and ω from
    the positive and from the negative peaks, by quantity and sign; ω/Ω_n of the positive
    peaks, the energy error and Ω_n; whether each point converged, judged as a run is;
    the block's stats)."""
    per_sign = {n: {s: np.full(shape, np.nan) for s in ("positive", "negative")}
                for n in ("zeta", "frequency")}
    rest = {n: np.full(shape, np.nan)
            for n in ("frequency_over_omega_n", "energy_error", "omega_n")}
    conv = np.zeros(shape, bool)
    arrays = {k: np.broadcast_to(np.asarray(x, float), shape) for k, x in v.items()
              if isinstance(x, (int, float, np.ndarray))}
    for idx in np.ndindex(shape):
        vi = {**v, **{k: float(a[idx]) for k, a in arrays.items()}}
        rd = ring_down(scene, vi, backend)
        (tp, vp), (tn, vn) = decay.split_peaks(rd.peak_t, rd.peak_psi)
        pos, neg = decay.cycles(tp, vp), decay.cycles(tn, vn)
        met = companion_estimates(scene, vi, backend, rd, pos, neg).met
        for sign, c in (("positive", pos), ("negative", neg)):
            if c.zeta.size:
                per_sign["zeta"][sign][idx] = c.zeta[0]
                per_sign["frequency"][sign][idx] = c.frequency[0]
        rest["omega_n"][idx] = vi["omega_n"]
        rest["frequency_over_omega_n"][idx] = (per_sign["frequency"]["positive"][idx] /
                                               vi["omega_n"])
        rest["energy_error"][idx] = rd.energy_error
        # as the run judges it, and a first positive cycle to report
        conv[idx] = (integrated(rd) and balanced(rd, scene.rtol) and met
                     and bool(np.isfinite(per_sign["zeta"]["positive"][idx])))
    return per_sign, rest, conv, {"ring_downs": int(np.prod(shape))}


def _null_paths(tree, prefix: str = "") -> list[str]:
    """The dotted paths of the None values in a result's nested scalars (lists of
    cycles as ``name[*]``, each path once)."""
    out: list[str] = []
    if isinstance(tree, dict):
        for k, v in tree.items():
            out += _null_paths(v, f"{prefix}{k}." if prefix or k else "")
    elif isinstance(tree, (list, tuple)):
        for v in tree:
            out += _null_paths(v, prefix[:-1] + "[*].")
    elif tree is None and prefix:
        out.append(prefix[:-1])
    return list(dict.fromkeys(out))


__all__ = ["FreeLoad", "SCHEMA", "MODES", "run_free", "ENERGY_ERROR_FACTOR",
           "sweep_point_results"]
