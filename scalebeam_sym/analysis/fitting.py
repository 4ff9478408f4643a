"""Fit scene inputs to measured data by least squares: M̄(ψ) curves of a ramp, the loops
of a sine, the peaks of a ring-down (what the scene's load compares: its ``fit_data``).

The residuals and their Jacobian are the problem's (:mod:`.fit_problems`): the exact
Jacobian of the generated gradient kernels for M̄, forward differences for a ring-down.
Inputs are free (fitted), fixed (the scene's value, or ``start``), bounded (``bounds``)
or tied to the free ones by an expression (``tied``: :mod:`.fit_ties`).

Uncertainties come from the Jacobian J at the optimum (linearized): cov = (JᵀJ)⁻¹·s².
Without ``sigma``, s² = Σr²/(N − p) (the residual variance estimates the noise); with
``sigma`` the σ_i are taken as the true standard deviations, s² = 1 (the χ² convention;
χ²/dof near 1 says they were right).  A parameter the data cannot determine (a
near-singular column-normalized J, or a correlation above 0.99) is reported in
``warnings``; its standard error is then not meaningful.  With ``profile=True`` each
parameter also gets its profile-likelihood interval, where the cost minimized over the
others rises by Δχ² = 1.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import InputError
from ..results.summary import Summary, capped, number, pandas
from .fit_data import check_data
from .fit_problems import PROBLEMS, MomentProblem, Problem
from .sensitivity import check_derivatives
from ..scene.scene import Scene, load_scene

#: |correlation| above which two parameters are reported as not separately identifiable
CORRELATION_LIMIT = 0.99
#: condition number of the column-normalized Jacobian above which it is near-singular
CONDITION_LIMIT = 1e8
#: FitResult.jacobian of each ``derivatives`` (the method scipy is given)
JACOBIAN_OF = {"exact": "exact", "difference": "2-point"}
#: FitResult.jacobian of a problem that differences itself (a ring-down's peaks)
OWN_DIFFERENCES = "forward differences, relative step sqrt(rtol)"


@dataclass(repr=False)
class FitResult(Summary):
    """What a fit found, as plain values (``to_dict`` is what ``scalebeam fit --json``
    prints)."""

    scene: str
    free: list[str]
    units: dict[str, str]
    start: dict[str, float]
    bounds: dict[str, list[float]]
    estimates: dict[str, float]
    standard_errors: dict[str, float]
    correlation: dict[str, Any]
    residual_rms: float
    chi2: float | None
    chi2_dof: float | None
    dof: int
    weighted: bool
    converged: bool
    message: str
    n_evals: int
    n_jacobian_evals: int
    jacobian: str
    condition_number: float
    warnings: list[str]
    backend: str
    data: dict[str, list[float]] = field(repr=False)
    fitted: list[float] = field(repr=False)
    residuals: list[float] = field(repr=False)
    #: with ``profile=True``: name -> [lower, upper] of the profile-likelihood interval
    #: (68.3 %, one parameter); a side is None where the profile stays below the level
    #: up to the parameter's bound
    intervals: dict[str, list[float | None]] | None = None
    #: what was compared (the load's ``fit_data``): "moment" or "peaks", and the column
    #: of the data that was measured
    model: str = "moment"
    measured: str = "Mbar"
    #: tied inputs: name -> {"expression", "value", "standard_error" (linearized), "unit"}
    tied: dict[str, dict[str, Any]] = field(default_factory=dict)
    #: residuals in units of sigma (the data's, else the estimate s from the residuals)
    normalized_residuals: list[float] = field(default_factory=list, repr=False)

    def to_dict(self) -> dict[str, Any]:
        from ..results.result import jsonable

        return jsonable(dict(self.__dict__))

    def to_dataframe(self):
        """One row per data point: the data's columns, ``fitted`` (the model's value
        there), ``residuals`` and ``normalized_residuals`` (in σ), as a
        ``pandas.DataFrame`` (needs pandas)."""
        pd = pandas()
        cols = {k: np.asarray(v) for k, v in self.data.items()}
        cols.update(fitted=np.asarray(self.fitted), residuals=np.asarray(self.residuals),
                    normalized_residuals=np.asarray(self.normalized_residuals))
        return pd.DataFrame(cols)

    def _summary(self):
        def interval(n):
            if not self.intervals:
                return ""
            lo, hi = self.intervals[n]
            return f"  (profile [{number(lo)}, {number(hi)}])"

        rows = capped([(n, f"{number(self.estimates[n], self.units.get(n))} ± "
                           f"{number(self.standard_errors[n])}{interval(n)}")
                       for n in self.free], 8)
        rows += [(n, f"{number(t['value'], t.get('unit'))} ± {number(t['standard_error'])} "
                     f"(tied: {t['expression']})") for n, t in self.tied.items()]
        rows += [("points", str(len(self.residuals))), ("residual_rms", number(self.residual_rms)),
                 ("chi2_dof", number(self.chi2_dof)), ("converged", str(self.converged)),
                 ("backend", self.backend)]
        if self.warnings:
            rows.append(("warnings", str(len(self.warnings))))
        return f"{self.scene}: fit of {', '.join(self.free)}", rows


def _key_of(scene: Scene, name: str):
    from ..scene.keys import BY_NAME

    extra = {p.partition(".")[2]: p for p in scene.extra_keys}
    return scene.key(BY_NAME.get(name) or extra[name])


def _default_bounds(scene: Scene, name: str) -> tuple[float, float]:
    k = _key_of(scene, name)
    return float(k.lower), float(k.upper)


def _check_bounds(scene: Scene, name: str, lo, hi) -> tuple[float, float]:
    k = _key_of(scene, name)
    klo, khi = _default_bounds(scene, name)
    lo = klo if lo is None else float(lo)
    hi = khi if hi is None else float(hi)
    rng = f"{k.range_text()}{'' if k.unit == '1' else ' ' + k.unit}"
    for side, x in (("lower", lo), ("upper", hi)):
        if x not in (klo, khi) and not bool(k.contains(x)):
            raise InputError(f"bounds: {side} bound {x!r} of {name} is out of range: valid "
                             f"range {rng}", argument="bounds", key=name, value=x, valid=rng)
        if x in (-np.inf, np.inf) and x not in (klo, khi) or np.isnan(x):
            raise InputError(f"bounds: {side} bound {x!r} of {name} is not valid: valid "
                             f"range {rng}", argument="bounds", key=name, value=x, valid=rng)
    if not lo < hi:
        raise InputError(f"bounds of {name}: lower {lo!r} must be below upper {hi!r}",
                         argument="bounds", key=name, value=(lo, hi), valid="lower < upper")
    return lo, hi


def _bound_pair(name: str, b: Any) -> tuple:
    """(lower, upper) of ``bounds[name]``: numbers or None; text is refused."""
    valid = "(lower, upper), numbers or None (the key's own limit)"
    if isinstance(b, str):
        raise InputError(f"bounds: {name} = {b!r} is text: pass {valid}", argument="bounds",
                         key=name, value=b, valid=valid,
                         hint="the text form is read by scalebeam_sym.cli.grammar."
                              "parse_fit_bounds")
    try:
        lo, hi = b
    except (TypeError, ValueError):
        raise InputError(f"bounds: {name} = {b!r} is not {valid}", argument="bounds",
                         key=name, value=b, valid=valid) from None
    for x in (lo, hi):
        if x is not None and (isinstance(x, str) or not isinstance(x, (int, float, np.number))):
            raise InputError(f"bounds: {name} = {b!r} is not {valid}", argument="bounds",
                             key=name, value=b, valid=valid)
    return lo, hi


def _uncertainty(J: np.ndarray, r: np.ndarray, dof: int, weighted: bool):
    """Standard errors, correlation matrix and condition number (column-normalized)."""
    p = J.shape[1]
    norms = np.linalg.norm(J, axis=0)
    s2 = 1.0 if weighted else float(r @ r) / dof
    if not np.all(norms > 0):
        return np.full(p, np.inf), np.full((p, p), np.nan), np.inf
    _, S, Vt = np.linalg.svd(J / norms, full_matrices=False)
    cond = float(S[0] / S[-1]) if S[-1] > 0 else np.inf
    if not np.isfinite(cond):
        return np.full(p, np.inf), np.full((p, p), np.nan), np.inf
    cov_n = (Vt.T / S**2) @ Vt
    dn = np.sqrt(np.diag(cov_n))
    se = dn / norms * np.sqrt(s2)
    corr = cov_n / np.outer(dn, dn)
    np.fill_diagonal(corr, 1.0)
    return se, corr, cond


def _warnings(free, norms_zero, corr, cond, x, se, start, lb, ub) -> list[str]:
    out = []
    for n, z in zip(free, norms_zero):
        if z:
            out.append(f"{n} is not identifiable: the model does not change with it at the "
                       "data points (a zero column of the Jacobian)")
    if cond > CONDITION_LIMIT and not any(norms_zero):
        out.append(f"the Jacobian is near-singular (condition number {cond:.3g} after "
                   "scaling its columns): the data do not determine the free parameters "
                   "separately; their standard errors are not meaningful")
    p = len(free)
    for i in range(p):
        for j in range(i + 1, p):
            c = corr[i, j]
            if np.isfinite(c) and abs(c) > CORRELATION_LIMIT:
                out.append(f"{free[i]} and {free[j]} are correlated at {c:.4f} (|corr| > "
                           f"{CORRELATION_LIMIT}): the data determine mainly a combination "
                           "of the two, each alone only to its (inflated) standard error; "
                           "fix one or add data (another rate, a wider psi range)")
    for n, xi, e, z in zip(free, x, se, norms_zero):
        if not z and np.isfinite(e) and e > abs(xi):
            out.append(f"{n} is poorly determined: its standard error {e:.3g} exceeds "
                       f"|{n}| = {abs(xi):.3g}")
    for n, xi, x0, lo, hi in zip(free, x, start, lb, ub):
        # "at" a bound: closer to it than the fit could resolve on the scale of the values
        near = 1e-8 * max(abs(x0), abs(xi))
        if any(np.isfinite(b) and abs(xi - b) <= max(near, 1e-8 * abs(b)) for b in (lo, hi)):
            out.append(f"{n} = {xi:.12g} is at its bound: the optimum may lie beyond it and "
                       "its standard error is not meaningful")
    return out


def _free_names(free: Any) -> tuple[str, ...]:
    """The names in ``free``; text (the command line's ``m,Lambda``) is refused."""
    valid = "a sequence of scene input names, e.g. ('m', 'Lambda')"
    if isinstance(free, str):
        raise InputError(f"free = {free!r} is text: pass {valid}", argument="free",
                         key="free", value=free, valid=valid)
    names = tuple(free)
    bad = next((n for n in names if not isinstance(n, str)), None)
    if bad is not None:
        raise InputError(f"free: {bad!r} is not a name: pass {valid}", argument="free",
                         key="free", value=bad, valid=valid)
    return names


def _start_values(start: Mapping[str, Any] | None) -> dict[str, Any]:
    """``start`` as a dict of numbers (arrays pass through); text is refused."""
    out = dict(start or {})
    for n, x in out.items():
        if isinstance(x, str):
            raise InputError(f"start: {n} = {x!r} is text: pass a number", argument="start",
                             key=n, value=x, valid="a number")
    return out


#: scipy's least_squares as every fit here runs it (the fit and each profile point)
LSQ = dict(method="trf", x_scale="jac", ftol=1e-14, xtol=1e-14, gtol=1e-14)
#: the rise of the cost that bounds a one-parameter 68.3 % interval: Δχ² = 1 (weighted);
#: unweighted, the residual variance s² = SSR/dof stands for σ²
PROFILE_LEVEL = 1.0
#: the most doublings of the step outward from the optimum before a side is called open
PROFILE_STEPS = 40


def _cost(prob: "Problem", x: np.ndarray) -> float:
    r = prob.residuals(x)
    return float(r @ r)


def _profile_cost(prob, x_opt, i: int, theta: float, lb, ub) -> float:
    """The least cost with parameter ``i`` held at ``theta`` and the others refitted
    (from the optimum)."""
    from scipy.optimize import least_squares

    rest = [j for j in range(x_opt.size) if j != i]

    def full(y):
        x = np.array(x_opt, float)
        x[i] = theta
        x[rest] = y
        return x
    if not rest:
        return _cost(prob, full(np.empty(0)))
    how = prob.jac(prob.chosen)
    jac = (lambda y: how(full(y))[:, rest]) if callable(how) else how
    y0 = np.clip(x_opt[rest], lb[rest], ub[rest])
    res = least_squares(lambda y: prob.residuals(full(y)), y0, jac=jac,
                        bounds=(lb[rest], ub[rest]), max_nfev=100 * len(rest), **LSQ)
    return _cost(prob, full(res.x))


def _profile_side(prob, x_opt, i, step, bound, target, lb, ub) -> float | None:
    """Where the profile cost crosses ``target`` beyond the optimum in the direction of
    ``step``, or None if it stays below up to ``bound``."""
    from scipy.optimize import brentq

    f = lambda t: _profile_cost(prob, x_opt, i, t, lb, ub) - target  # noqa: E731
    inner, h = float(x_opt[i]), float(step)
    for _ in range(PROFILE_STEPS):
        outer = inner + h
        if (outer - bound) * np.sign(h) >= 0:
            outer = bound
        if f(outer) > 0:
            # to 1e-12 of the parameter's own scale (a step of a poorly determined
            # parameter may be many times its value)
            tol = 1e-12 * max(abs(inner), abs(outer), np.finfo(float).tiny)
            return float(brentq(f, inner, outer, xtol=tol, rtol=1e-12))
        if outer == bound:
            return None
        inner, h = outer, 2 * h
    return None


def profile_intervals(prob, x_opt, se, lb, ub, dof: int, weighted: bool
                      ) -> dict[str, list[float | None]]:
    """The profile-likelihood interval of each free parameter: where the cost, minimised
    over the other parameters, rises by PROFILE_LEVEL (times s² when unweighted)."""
    cost = _cost(prob, x_opt)
    rise = PROFILE_LEVEL * (1.0 if weighted else cost / dof)
    out = {}
    for i, n in enumerate(prob.free):
        h = se[i] if np.isfinite(se[i]) and se[i] > 0 else 0.1 * max(abs(x_opt[i]), 1e-12)
        out[n] = [_profile_side(prob, x_opt, i, -h, lb[i], cost + rise, lb, ub),
                  _profile_side(prob, x_opt, i, h, ub[i], cost + rise, lb, ub)]
    return out


def _derivatives(prob: Problem, derivatives: str | None) -> str:
    """The problem's best derivatives when None; one it lacks is refused in one line."""
    if derivatives is None:
        return "exact" if getattr(prob, "exact", False) else prob.derivatives[-1]
    check_derivatives(derivatives)
    if derivatives not in prob.derivatives:
        valid = ", ".join(map(repr, prob.derivatives))
        raise InputError(f"derivatives = {derivatives!r}: a fit to {prob.measured_column} "
                         f"data has {valid} only", argument="derivatives",
                         key="derivatives", value=derivatives, valid=valid)
    return derivatives


def fit(scene: Scene | str | Mapping[str, Any], data: Mapping[str, Any] | str | os.PathLike,
        free: Sequence[str], bounds: Mapping[str, tuple] | None = None,
        backend: str = "auto", derivatives: str | None = None,
        start: Mapping[str, float] | None = None, max_nfev: int | None = None,
        profile: bool = False, tied: Mapping[str, Any] | None = None) -> FitResult:
    """Fit the scene inputs ``free`` (a sequence of names, e.g. ``("m", "Lambda")``) to
    ``data`` (a dict of arrays, a DataFrame or a CSV path) by least squares.

    What the data are depends on the scene's load: M̄(ψ) for a ramp (columns ``psi`` in
    rad, ``Mbar``, optional ``psidot`` in rad/s, ``sigma``), a loop for a sine (the same,
    ``psidot`` with its sign), the peaks of a ring-down for a free vibration (``t`` in s,
    ``psi_mid`` in rad with its sign, optional ``sigma``); for a sine whose film has
    state (λ_M or t_b > 0 in the scene or ``start``), loops of its periodic cycle at one
    or more frequencies (``t`` in s from ψ = 0 rising, ``omega`` in rad/s, ``Mbar``,
    optional ``sigma``), e.g. λ_M fitted to loops at two frequencies.  The fit starts from the
    scene's values with ``start`` (name → number, SI) overriding them.  ``bounds`` maps a
    name to (lower, upper), either side None for the scene key's own limit (the
    default).  ``tied`` maps an input that is not free to a SymPy expression in the free
    names, or to a callable of their dict (``{"Lambda": lambda p: 2 * p["m"]}``); it
    follows them and gets a propagated standard error.  ``derivatives`` is "exact"
    (generated gradient kernels), "difference" (finite differences), or None: exact
    where the data's model has them (M̄), else differences (a ring-down).  With
    ``profile``, each parameter also gets its profile-likelihood interval
    (``intervals``): exact where the model is nonlinear in it, where the standard error
    is only the linearization.

    >>> r = fit("default", "data.csv", free=("mu0",), profile=True)   # doctest: +SKIP
    >>> r.estimates["mu0"], r.intervals["mu0"]                        # doctest: +SKIP
    """
    from scipy.optimize import least_squares

    from .fit_data import read_data

    if derivatives is not None:
        check_derivatives(derivatives)
    scene = scene if isinstance(scene, Scene) else load_scene(scene)
    # a film with state at the start: M̄ has a history, which the load's own fit reads
    remembers = scene.remembers(scene.resolve(_start_values(start)))
    kind, signed = scene.loading.fit_kind(remembers), scene.loading.signed_rate
    data = (read_data(data, kind, signed) if isinstance(data, (str, os.PathLike))
            else check_data(data, kind=kind, signed_rate=signed))
    free = _free_names(free)
    bounds = {n: _bound_pair(n, b) for n, b in (bounds or {}).items()}
    prob = PROBLEMS[kind](scene, data, free, _start_values(start), backend, tied)
    prob.chosen = chosen = _derivatives(prob, derivatives)
    unknown = [n for n in bounds if n not in free]
    if unknown:
        raise InputError(f"bounds: {unknown[0]!r} is not a free parameter: free are "
                         f"{', '.join(free)}", argument="bounds", key=unknown[0],
                         valid=", ".join(free))
    bl = [_check_bounds(scene, n, *bounds.get(n, (None, None))) for n in free]
    lb, ub = np.array([b[0] for b in bl]), np.array([b[1] for b in bl])
    for n, x0, lo, hi in zip(free, prob.x0, lb, ub):
        if not lo <= x0 <= hi:
            raise InputError(f"start: {n} = {float(x0)!r} is outside its bounds "
                             f"[{float(lo)!r}, {float(hi)!r}]", argument="start", key=n,
                             value=float(x0), valid=f"[{float(lo)!r}, {float(hi)!r}]",
                             hint="set the start (start=) or widen the bounds (bounds=)")
    if hasattr(prob, "bounds"):
        prob.bounds(lb, ub)
    N, p = prob.measured.size, len(free)
    if N <= p:
        raise InputError(f"{N} data points cannot determine {p} free parameters: need "
                         "more points than parameters")
    r0 = prob.residuals(prob.x0)
    bad = np.flatnonzero(~np.isfinite(r0))
    if bad.size:
        _refuse_start(prob, bad[0])
    res = least_squares(prob.residuals, prob.x0, jac=prob.jac(chosen), bounds=(lb, ub),
                        max_nfev=max_nfev or 200 * (p + 1), **LSQ)
    x = res.x
    r = prob.residuals(x)
    J = prob.jacobian(x) if callable(prob.jac(chosen)) else res.jac
    dof = N - p
    weighted = prob.sigma is not None
    se, corr, cond = _uncertainty(J, r, dof, weighted)
    zero = ~(np.linalg.norm(J, axis=0) > 0)
    warns = _warnings(free, zero, corr, cond, x, se, prob.x0, lb, ub)
    fitted = prob.model(x)
    finite = bool(np.all(np.isfinite(x)) and np.all(np.isfinite(r)))
    converged = bool(res.status > 0 and finite)
    message = res.message if finite else "the fit ended at a non-finite point"
    resid = fitted - prob.measured
    chi2 = float(r @ r) if weighted else None
    s_hat = 1.0 if weighted else float(np.sqrt(r @ r / dof))
    intervals = (profile_intervals(prob, np.asarray(x, float), se, lb, ub, dof, weighted)
                 if profile and converged else None)
    return FitResult(
        scene=scene.name, free=list(free), units=prob.units,
        start=dict(zip(free, map(float, prob.x0))),
        bounds={n: [float(a), float(b)] for n, a, b in zip(free, lb, ub)},
        estimates=dict(zip(free, map(float, x))),
        standard_errors=dict(zip(free, map(float, se))),
        correlation={"names": list(free), "matrix": corr.tolist()},
        residual_rms=float(np.sqrt(np.mean(resid**2))), chi2=chi2,
        chi2_dof=chi2 / dof if weighted else None, dof=dof, weighted=weighted,
        converged=converged, message=message, n_evals=int(res.nfev),
        n_jacobian_evals=int(res.njev or 0),
        jacobian=JACOBIAN_OF[chosen] if isinstance(prob, MomentProblem) else OWN_DIFFERENCES,
        condition_number=float(cond), warnings=warns, backend=prob.be.name,
        data={k: np.asarray(a).tolist() for k, a in prob.reported_data().items()},
        fitted=fitted.tolist(), residuals=resid.tolist(), intervals=intervals,
        model=kind, measured=prob.measured_column,
        tied=_tied_report(prob, x, se, corr),
        normalized_residuals=(r / s_hat if s_hat > 0 else r).tolist())


def _refuse_start(prob: Problem, i: int):
    """The one line for a data row the model has no value at, at the start values."""
    if isinstance(prob, MomentProblem):
        lock = float(np.asarray(prob.values(prob.x0).get("psi_lock", np.nan)))
        raise InputError(f"data row {i + 1}: psi = {float(prob.psi[i])!r} is out of range "
                         f"at the start values: valid range [0, psi_lock) = [0, {lock:.12g})"
                         " rad (the model is not finite there)")
    raise InputError(f"data row {i + 1}: the model has no finite value there at the start "
                     "values", argument="data")


def _tied_report(prob: Problem, x, se, corr) -> dict[str, dict[str, Any]]:
    """Each tie's value and its standard error gᵀ·cov·g (linearized)."""
    p = prob.free_values(x)
    cov = corr * np.outer(se, se)
    out = {}
    for t in prob.ties:
        g = np.array([t.gradient(p).get(n, 0.0) for n in prob.free])
        var = float(g @ cov @ g) if np.all(np.isfinite(cov)) else float("inf")
        out[t.name] = {"expression": t.text, "value": t.value(p),
                       "standard_error": float(np.sqrt(max(var, 0.0))),
                       "unit": prob.units.get(t.name, "1")}
    return out


__all__ = ["FitResult", "Problem", "MomentProblem", "fit", "OWN_DIFFERENCES", "CORRELATION_LIMIT", "CONDITION_LIMIT",
           "JACOBIAN_OF", "PROFILE_LEVEL", "profile_intervals"]
