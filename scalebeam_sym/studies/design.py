"""Inverse design: the inputs (within bounds) that maximize a quantity or hit a target.

``design(scene, maximize="RED", vary={"theta0_deg": (0, 55)})`` runs SLSQP
(scipy.optimize) from several deterministic starts on the design variables scaled to
[0, 1], with the exact gradients of :func:`scalebeam_sym.analysis.sensitivity.sensitivities`
(one call per point gives the objective, every constraint and their gradients), and
returns the best feasible end point as a :class:`DesignResult`.  Several starts because
RED is not concave in θ0: it rises, falls, and is flat (0) once the scales stop
engaging.  ``target=("RED", 0.3)`` minimizes (RED − 0.3)².  Constraints are tuples
``("U_el", ">=", 0.05)`` or :class:`Constraint` objects (the text ``"U_el>=0.05"`` is the
command line's, :func:`scalebeam_sym.cli.grammar.parse_constraint`).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from .design_spec import Constraint, check_constraint, check_quantity, check_target, check_vary
from ..errors import InputError
from ..results.summary import Summary, capped, number
from ..scene.scene import Scene, load_scene
from ..analysis.sensitivity import check_derivatives, sensitivities

#: a constraint's margin (scaled by its bound) counts as met above −FEASIBLE_TOL ...
FEASIBLE_TOL = 1e-6
#: ... and as active (the optimum sits on it) within ±ACTIVE_TOL
ACTIVE_TOL = 1e-6
#: SLSQP stops when the scaled objective changes by less than this (near an interior
#: optimum the scaled variables are then within ~sqrt(2 FTOL / curvature) of it)
FTOL = 1e-12
MAXITER = 200
#: the end point is a KKT point when the scaled objective's gradient (objective and
#: variables of order one) is a non-negative combination of the active constraints' and
#: bounds' gradients to this (SLSQP's ends reach ~1e-8)
KKT_TOL = 1e-5

@dataclass
class StartResult:
    """One SLSQP run: where it started and ended (physical units)."""

    start: dict[str, float]
    end: dict[str, float]
    objective: float
    feasible: bool
    success: bool
    message: str
    iterations: int


@dataclass(repr=False)
class DesignResult(Summary):
    """The optimum of a design and how it was found (plain values, JSON-ready)."""

    scene: str
    load: str
    goal: str
    quantity: str
    optimum: dict[str, float]
    objective: float
    values: dict[str, float]
    gradient: dict[str, float]
    gradients: dict[str, dict[str, float]]
    bounds: dict[str, list[float]]
    active_bounds: dict[str, str]
    constraints: list[dict[str, Any]]
    active_constraints: list[str]
    feasible: bool
    converged: bool
    message: str
    #: largest residual of the KKT conditions at the optimum (scaled objective and
    #: variables; converged needs it below KKT_TOL)
    kkt_residual: float
    n_evaluations: int
    gradient_method: str
    starts: list[StartResult] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    #: the sensitivities' notes at the optimum
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        from ..results.result import jsonable

        return jsonable(asdict(self))

    def _summary(self):
        rows = capped([(n, number(v)) for n, v in self.optimum.items()], 6)
        rows.append((self.quantity, number(self.values.get(self.quantity))))
        rows += [("active", ", ".join(self.active_constraints + list(self.active_bounds))
                  or "none"), ("feasible", str(self.feasible)),
                 ("converged", str(self.converged)), ("kkt_residual", number(self.kkt_residual)),
                 ("evaluations", str(self.n_evaluations))]
        return f"{self.scene}: {self.load}, {self.goal}", rows


def starts_01(n: int, k: int) -> np.ndarray:
    """k deterministic starts in [0, 1]^n: the centres of k equal strata per variable,
    paired by fixed permutations (a Latin hypercube; the stratum centres for n = 1)."""
    centres = (np.arange(k) + 0.5) / k
    rng = np.random.default_rng(0)
    cols = [centres] + [rng.permutation(centres) for _ in range(n - 1)]
    return np.column_stack(cols)


class Evaluator:
    """Quantities and their gradients in the scaled variables, one model call per point."""

    def __init__(self, scene: Scene, bounds: Mapping[str, tuple], backend: str,
                 exact: bool = True):
        self.scene, self.backend, self.exact = scene, backend, exact
        self.names = list(bounds)
        self.lo = np.array([bounds[n][0] for n in self.names])
        self.span = np.array([bounds[n][1] - bounds[n][0] for n in self.names])
        self.cache: dict[tuple, tuple] = {}
        self.calls = 0

    def physical(self, x01) -> dict[str, float]:
        x = self.lo + self.span * np.clip(np.asarray(x01, float), 0.0, 1.0)
        return {n: float(v) for n, v in zip(self.names, x)}

    def __call__(self, x01) -> tuple[dict[str, float], dict[str, np.ndarray] | None]:
        """(values, d value/d x01 per quantity, or None for values only)."""
        p = self.physical(x01)
        key = tuple(p.values())
        if key not in self.cache:
            self.calls += 1
            self.cache[key] = self._exact(p) if self.exact else self._values(p)
        return self.cache[key]

    def _exact(self, p):
        s = sensitivities(self.scene, backend=self.backend, overrides=p)
        missing = [n for n in self.names if n not in s.sensitivities]
        if missing:
            raise InputError(f"vary: {missing[0]} is not an input of this scene's energies "
                             f"(inputs: {', '.join(s.sensitivities)})", argument="vary",
                             key=missing[0], valid=", ".join(s.sensitivities))
        g = {q: np.array([s.sensitivities[n][q] for n in self.names]) * self.span
             for q in s.values}
        vals = dict(s.values)
        if not s.converged:
            vals = {q: math.nan for q in vals}  # never optimize on an unconverged point
        return vals, g

    def _values(self, p):
        from ..sweeps.grid import scalar_results

        v = self.scene.resolve(p)
        r = scalar_results(self.scene, v, (), self.backend)
        conv = bool(np.all(r.get("converged", True)))
        return {q: (float(np.asarray(r[q]).reshape(-1)[0]) if conv else math.nan)
                for q in self.scene.loading.quantities if q in r}, None


def design(scene: Scene | str | Mapping[str, Any] | None = None, *,
           maximize: str | None = None, target: tuple[str, float] | None = None,
           vary: Mapping[str, tuple[float, float]],
           constraints: Sequence[Constraint | tuple[str, str, float]] = (),
           starts: int = 5, backend: str = "auto", derivatives: str = "exact"
           ) -> DesignResult:
    """The inputs in ``vary`` (scene key → (lower, upper)) that maximize the quantity
    ``maximize`` or bring ``target = (quantity, value)`` closest, subject to
    ``constraints``: each a tuple ``(quantity, ">=" or "<=", bound)``, e.g.
    ``("U_el", ">=", 0.03)``, or a :class:`Constraint`.

    ``derivatives="exact"`` (default) uses the exact sensitivities; ``"difference"`` lets
    SLSQP difference values instead (2-point, for comparison only).

    Units: the bounds, the optimum and the gradient's inputs are in the scene keys' SI
    units (``sb.keys()`` lists them; η is dimensionless); the quantities, the target and
    the constraints' bounds in the load's (U_el, W_D, RED: dimensionless).

    >>> r = design("default", target=("RED", 0.2), vary={"eta": (3.0, 7.0)}, starts=1,
    ...            backend="numpy")
    >>> round(r.optimum["eta"], 3), round(r.values["RED"], 4), r.converged
    (5.876, 0.2, True)
    >>> r = design("default", maximize="RED", vary={"eta": (2.0, 10.0)}, starts=1,
    ...            constraints=[("U_el", ">=", 0.107)], backend="numpy")
    >>> round(r.optimum["eta"], 3), r.active_constraints
    (6.461, ['U_el>=0.107'])
    """
    from scipy.optimize import minimize

    from ..evaluators.backends import backend_name

    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    quantities = scene.loading.quantities
    if not quantities:
        raise InputError(f"a design needs a load with exact sensitivities, not load.kind = "
                         f"{scene.load!r}")
    if (maximize is None) == (target is None):
        raise InputError("a design needs exactly one of maximize=QUANTITY or "
                         "target=(QUANTITY, VALUE)", valid="exactly one of maximize, target")
    if isinstance(constraints, str):
        constraints = (constraints,)  # refused below, with the tuple to pass instead
    if target is not None:
        target = check_target(target, quantities)
        q = target[0]
    else:
        q = maximize
        check_quantity(q, quantities, "maximize")
    cons = [check_constraint(c, quantities) for c in constraints]
    if isinstance(starts, str) or not 1 <= int(starts) <= 1000:
        raise InputError(f"starts = {starts!r} is out of range: valid range [1, 1000]",
                         argument="starts", key="starts", value=starts, valid="[1, 1000]")
    check_derivatives(derivatives)
    bounds = check_vary(scene, vary)
    ev = Evaluator(scene, bounds, backend_name(backend), exact=derivatives == "exact")
    x0s = starts_01(len(bounds), int(starts))
    first = [ev(x)[0] for x in x0s]

    def typical(name: str, fallback: float = 1.0) -> float:
        # scale of a quantity over the starts, so that SLSQP sees numbers of order one
        m = max((abs(v.get(name, 0.0)) for v in first if math.isfinite(v.get(name, 0.0))),
                default=0.0)
        return m if m > 0 else fallback

    if q not in first[0]:
        raise InputError(f"{q} is not defined for this scene (values: {', '.join(first[0])})")
    if target is None:
        qs = typical(q)
        f_of = lambda v: -v[q] / qs  # noqa: E731
        df_of = lambda v, g: -g[q] / qs  # noqa: E731
    else:
        tv = float(target[1])
        qs = abs(tv) if tv != 0 else typical(q)
        f_of = lambda v: ((v[q] - tv) / qs) ** 2  # noqa: E731
        df_of = lambda v, g: 2 * (v[q] - tv) / qs**2 * g[q]  # noqa: E731
    cscale = [abs(c.bound) if c.bound != 0 else typical(c.quantity) for c in cons]
    sign = [1.0 if c.op == ">=" else -1.0 for c in cons]

    def fun(x):
        return f_of(ev(x)[0])

    def jac(x):
        v, g = ev(x)
        return df_of(v, g)

    scipy_cons = []
    for c, s, sg in zip(cons, cscale, sign):
        con = {"type": "ineq",
               "fun": (lambda x, c=c, s=s: c.margin(ev(x)[0][c.quantity]) / s)}
        if ev.exact:
            con["jac"] = lambda x, c=c, s=s, sg=sg: sg * ev(x)[1][c.quantity] / s
        scipy_cons.append(con)
    runs = []
    for x0 in x0s:
        with np.errstate(invalid="ignore"):
            r = minimize(fun, x0, jac=jac if ev.exact else "2-point", method="SLSQP",
                         bounds=[(0.0, 1.0)] * len(bounds), constraints=scipy_cons,
                         options={"ftol": FTOL, "maxiter": MAXITER})
        xe = np.clip(r.x, 0.0, 1.0)
        v = ev(xe)[0]
        feas = all(c.margin(v[c.quantity]) / s >= -FEASIBLE_TOL for c, s in zip(cons, cscale))
        runs.append((xe, StartResult(ev.physical(x0), ev.physical(xe), f_of(v),
                                     bool(feas and math.isfinite(f_of(v))), bool(r.success),
                                     str(r.message), int(r.nit))))
    return _result(scene, q, target, bounds, cons, cscale, ev, runs, derivatives, df_of)


def kkt_residual(grad_f: np.ndarray, active: Sequence[np.ndarray]
                 ) -> tuple[float, list[float]]:
    """(largest residual, multipliers) of grad f = sum lambda_i grad g_i, lambda >= 0
    (min f subject to g_i >= 0, only the active g_i), by non-negative least squares."""
    from scipy.optimize import nnls

    if not active:
        return float(np.max(np.abs(grad_f))), []
    A = np.column_stack(active)
    lam, _ = nnls(A, grad_f)
    return float(np.max(np.abs(A @ lam - grad_f))), [float(x) for x in lam]


def _result(scene, q, target, bounds, cons, cscale, ev, runs, derivatives, df_of
            ) -> DesignResult:
    warnings = []
    ok = [r for r in runs if r[1].feasible]
    if ok:
        xbest, best = min(ok, key=lambda r: r[1].objective)
    else:
        warnings.append("no start ended feasible: the least infeasible end point is reported")
        xbest, best = min(runs, key=lambda r: sum(max(0.0, -c.margin(ev(r[0])[0][c.quantity])
                                                      / s) for c, s in zip(cons, cscale)))
    # the gradient at the optimum is always the exact one (also after a 2-point design)
    s = sensitivities(ev.scene, backend=ev.backend, overrides=best.end)
    vals = dict(s.values)
    grads = {qq: {n: s.sensitivities[n][qq] for n in ev.names} for qq in vals}
    active_b = {}
    for i, n in enumerate(ev.names):
        if xbest[i] <= 1e-9:
            active_b[n] = "lower"
        elif xbest[i] >= 1 - 1e-9:
            active_b[n] = "upper"
    crep, active = [], []
    for c, sc in zip(cons, cscale):
        m = c.margin(vals[c.quantity])
        is_active = abs(m) / sc <= ACTIVE_TOL
        crep.append({"constraint": c.text, "quantity": c.quantity, "op": c.op,
                     "bound": c.bound, "value": vals[c.quantity], "margin": m,
                     "active": bool(is_active), "satisfied": bool(m / sc >= -FEASIBLE_TOL)})
        if is_active:
            active.append(c.text)
    finite = all(math.isfinite(x) for x in vals.values())
    # first-order optimality, checked with the exact gradients in the scaled variables
    gs = {qq: np.array([grads[qq][n] for n in ev.names]) * ev.span for qq in vals}
    act = [(1.0 if c.op == ">=" else -1.0) * gs[c.quantity] / sc
           for c, sc, r in zip(cons, cscale, crep) if r["active"]]
    eye = np.eye(len(ev.names))
    act += [eye[i] if active_b[n] == "lower" else -eye[i]
            for i, n in enumerate(ev.names) if n in active_b]
    kkt, _ = kkt_residual(df_of(vals, gs), act) if finite else (math.nan, [])
    kkt_ok = kkt <= KKT_TOL
    converged = bool(ok) and kkt_ok and s.converged and finite
    message = f"SLSQP: {best.message}"
    if not s.converged:
        warnings.append("the integrals at the optimum did not meet rtol")
    if not kkt_ok:
        warnings.append(f"the end point is not a KKT point (residual {kkt:.1e} > {KKT_TOL:g})")
    elif not best.success:
        message += f"; the KKT conditions hold at the end point (residual {kkt:.1e})"
    if target is None:
        goal, objective = f"maximize {q}", vals[q]
    else:
        goal, objective = f"target {q}={float(target[1]):g}", (vals[q] - float(target[1]))**2
    return DesignResult(
        scene.name, scene.load, goal, q, dict(best.end), objective, vals, grads[q], grads,
        {n: list(b) for n, b in bounds.items()}, active_b, crep, active,
        bool(ok), converged, message, kkt, ev.calls + 1,
        "exact" if derivatives == "exact" else "2-point (SLSQP finite differences)",
        [r[1] for r in runs], warnings, list(s.notes))



def landscape(result: DesignResult, scene: Scene | str | Mapping | None,
              points: int | None = None, backend: str = "auto") -> dict[str, Any]:
    """The quantities over a ``points``-per-axis grid (default 201 for one design
    variable, 41 for more) of the first two design variables (the others at the
    optimum), by :func:`scalebeam_sym.sweeps.driver.sweep`."""
    from ..sweeps.driver import sweep

    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    names = list(result.bounds)[:2]
    points = points or (201 if len(names) == 1 else 41)
    vary = {n: (np.linspace(*result.bounds[n], points) if n in names
                else [result.optimum[n]]) for n in result.bounds}
    sw = sweep(scene, vary, backend=backend)
    cons = [Constraint(c["quantity"], c["op"], c["bound"]) for c in result.constraints]
    shape = tuple(points for _ in names)
    res = {k: np.asarray(v, float).reshape(shape) for k, v in sw.results.items()
           if k in scene.loading.quantities}
    return {"axes": {n: sw.axes[n] for n in names}, "results": res, "constraints": cons}


__all__ = ["Constraint", "DesignResult", "StartResult", "design", "landscape",
           "check_constraint", "check_vary", "starts_01",
           "Evaluator", "kkt_residual", "ACTIVE_TOL", "FEASIBLE_TOL", "KKT_TOL"]
