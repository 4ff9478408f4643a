"""What a fit compares with the data, one problem per kind of data (a load's ``fit_data``).

Each problem holds the residuals r_i = (model_i − measured_i)/σ_i (σ_i = 1 without a
``sigma`` column) of the free inputs x, the Jacobian ∂r/∂x scipy is given, and the values
of the scene at x (its ties applied: :mod:`.fit_ties`).

- :class:`MomentProblem` (ramps, sine loops): the scene's total M̄ at the data's (ψ_i,
  ψ̇_i), composed exactly as a run composes it.  Its exact Jacobian comes from the
  generated gradient kernels (the registry's ``moment_gradient``: ∂M̄/∂argument at fixed
  ψ) contracted through the scene's resolution (:func:`~scalebeam_sym.scene.chain.
  input_chain`).  The engagement step H(θ − θ0) is differentiated as zero: its derivative
  is a Dirac mass at the engagement curvature, which a data point meets with probability
  zero.  On a loop the rate changes sign; the data's ``psidot`` carries it.
- :class:`PeakProblem` (ring-downs): the extrema of mid-span ψ of the scene's free
  vibration, each data peak matched once, at the start values, to the run's extremum of
  its sign nearest in time (the n-th peak stays the n-th while the parameters move).  A
  ring-down has no exact derivatives: forward differences with the relative step
  √rtol, where the truncation error h·|f''|/2 and the integration's noise ~rtol·|f|/h
  balance (a derivative good to about √rtol, 1e-5 at the default rtol).
"""
from __future__ import annotations

from typing import Any, ClassVar, Mapping, Sequence

import numpy as np

from ..errors import InputError
from ..evaluators import registry
from ..evaluators.backends import backend_name
from ..scene.chain import input_chain, scene_inputs
from ..scene.scene import Scene, SceneError
from .fit_ties import Tie, make_ties


class Problem:
    """What every fit problem shares: the free names, their start, the ties, the scene's
    values at a trial point (one-entry cache) and the weights."""

    #: the data column the model is compared with
    measured_column: ClassVar[str]
    #: the ``derivatives`` it supports, the first its best
    derivatives: ClassVar[tuple[str, ...]]

    def __init__(self, scene: Scene, data: Mapping[str, np.ndarray], free: Sequence[str],
                 start: Mapping[str, float] | None, backend: str,
                 tied: Mapping[str, Any] | None):
        self.scene, self.free = scene, tuple(free)
        self.backend = backend_name(backend)
        self.be = scene.backend(self.backend)  # the scene's model: its own law included
        self.data = dict(data)
        self.measured = data[self.measured_column]
        self.sigma = data.get("sigma")
        self.weights = 1.0 / self.sigma if self.sigma is not None else \
            np.ones_like(self.measured)
        self.base = dict(start or {})
        self.ties: tuple[Tie, ...] = ()
        #: the derivatives the fit uses (its choice: fit sets it)
        self.chosen = self.derivatives[0]
        self._cache: tuple[bytes, dict] | None = None

    def _check_free(self, valid: Sequence[str], tied) -> None:
        for n in self.free:
            if n not in valid:
                raise InputError(f"free: {n!r} is not an input the model depends on here: "
                                 f"valid are {', '.join(valid)}", argument="free", key=n,
                                 valid=", ".join(valid))
        if len(set(self.free)) != len(self.free):
            raise InputError("free names a parameter twice", argument="free",
                             value=self.free)
        if not self.free:
            raise InputError("free names no parameter", argument="free", value=self.free,
                             valid=", ".join(valid))
        self.ties = make_ties(tied, self.free, valid)

    def free_values(self, x) -> dict[str, float]:
        return {n: float(xi) for n, xi in zip(self.free, x)}

    def values(self, x) -> dict[str, Any]:
        """The scene's resolved values with the free inputs at ``x`` and the tied ones
        following them."""
        key = np.asarray(x, float).tobytes()
        if self._cache is None or self._cache[0] != key:
            p = self.free_values(x)
            over = {**self.base, **p, **{t.name: t.value(p) for t in self.ties}}
            self._cache = (key, self.scene.resolve(over))
        return self._cache[1]

    def model(self, x) -> np.ndarray:
        raise NotImplementedError

    def residuals(self, x) -> np.ndarray:
        try:
            return (self.model(x) - self.measured) * self.weights
        except SceneError:
            # a trial point the scene refuses (the trust region shrinks away from it)
            return np.full_like(self.measured, np.nan)

    def reported_data(self) -> dict[str, np.ndarray]:
        """The data as the result reports them (the columns the model used)."""
        return dict(self.data)


class MomentProblem(Problem):
    """M̄ at the data's (ψ, ψ̇): a ramp's curves or a sine's loops."""

    measured_column: ClassVar[str] = "Mbar"
    derivatives: ClassVar[tuple[str, ...]] = ("exact", "difference")

    def __init__(self, scene, data, free, start=None, backend="auto", tied=None):
        super().__init__(scene, data, free, start, backend, tied)
        self.psi = data["psi"]
        v0 = scene.resolve(self.base)
        for key, value in scene.memory_keys(v0):
            # M̄ at the data's (ψ, ψ̇) has no history: it would be the viscous film's
            raise InputError(f"a fit to M̄ data of an effect with state is not available yet "
                             f"({key} = {value:g})", key=key, value=value, valid="0",
                             hint=f"fit with {key} = 0, or compare runs of the scene")
        rate = any(i.rate_dependent for i in scene.infos)
        if "psidot" in data:
            self.psidot = data["psidot"]
        elif rate and "psidot" not in v0:
            raise InputError(f"the scene's {scene.load} load has no constant rate: the data "
                             "need a psidot column")
        else:
            self.psidot = np.full_like(self.psi, float(v0.get("psidot", 1.0)))
        # the data's rate is a variable of the data, as ψ is, not an input to fit
        self.variables = ("psi", "psidot") if "psidot" in data else ("psi",)
        self.args = sorted({a for i in scene.infos for a in i.moment_args
                            if a not in self.variables})
        chain = input_chain(scene, v0, self.args, self.backend)
        valid = [n for n in chain.inputs if not (n == "psidot" and "psidot" in data)]
        self._check_free(valid, tied)
        # the start: the scene's values, then start=, then the ties
        v0 = self.values([float(np.asarray(v0[n])) for n in self.free])
        self.x0 = np.array([float(np.asarray(v0[n])) for n in self.free])
        self.units = {n: chain.units[n] for n in self.free + tuple(t.name for t in self.ties)}
        self.exact = all(i.moment_gradient for i in scene.infos)

    def model(self, x) -> np.ndarray:
        from .run import moment_parts

        return moment_parts(self.scene, self.psi, self.psidot, self.values(x),
                            self.be)["Mbar"]

    def residuals(self, x) -> np.ndarray:
        r = super().residuals(x)
        try:
            lock = self.values(x).get("psi_lock")
        except SceneError:
            return r
        if lock is not None and self.scene.engages:
            # beyond locking the model has no value (the scales cannot rotate further)
            r = np.where(self.psi < lock, r, np.nan)
        return r

    def jacobian(self, x) -> np.ndarray:
        """∂r_i/∂x_j from the gradient kernels, the scene's input chain and the ties."""
        v = self.values(x)
        be, psi = self.be, self.psi
        grads: dict[str, np.ndarray] = {}
        engaged = None
        if self.scene.engages:
            engaged = np.asarray(registry.call(be, "theta", v, psi=psi)) >= v["theta0"]
        for info in self.scene.infos:
            if not info.moment_gradient:
                raise InputError(f"no gradient kernel for {info.name}",
                                 hint="fit with derivatives='difference'")
            outs = registry.call_outputs(be, info.moment_gradient, v, psi=psi,
                                         psidot=self.psidot)
            for a in info.moment_args[1:]:
                if a in self.variables:
                    continue
                g = np.broadcast_to(np.asarray(outs[f"d_{a}"], float), psi.shape)
                if info.engaged_only:
                    # dH/dθ0 is a Dirac mass at engagement: zero at every data point
                    g = np.where(engaged, g, 0.0)
                grads[a] = grads.get(a, 0.0) + g
        d = input_chain(self.scene, v, list(grads), self.backend).contract(grads)
        col = lambda n: np.broadcast_to(np.asarray(d.get(n, 0.0), float), psi.shape)  # noqa: E731
        cols = {n: col(n).copy() for n in self.free}
        p = self.free_values(x)
        for t in self.ties:
            dt = col(t.name)
            for n, g in t.gradient(p).items():
                cols[n] = cols[n] + g * dt
        return np.stack([cols[n] for n in self.free], axis=1) * self.weights[:, None]

    def jac(self, derivatives: str):
        return self.jacobian if derivatives == "exact" else "2-point"

    def reported_data(self) -> dict[str, np.ndarray]:
        return {**self.data, "psidot": self.psidot}


class _Differences:
    """Forward differences of the residuals with the relative step ``self.step``,
    stepping away from a near bound (a model with no derivatives of its own)."""

    def _start_inputs(self, scene, tied) -> None:
        """The free inputs (any scene input: the model is a run), their start, units and
        the difference step √rtol."""
        v0 = scene.resolve(self.base)
        inputs = scene_inputs(scene, v0)
        self._check_free(list(inputs), tied)
        v0 = self.values([float(np.asarray(v0[n])) for n in self.free])
        self.x0 = np.array([float(np.asarray(v0[n])) for n in self.free])
        self.units = {n: inputs[n]["unit"] for n in self.free + tuple(t.name for t in self.ties)}
        self.exact = False
        self.step = float(np.sqrt(max(scene.rtol, np.finfo(float).eps)))

    def bounds(self, lb, ub) -> None:
        self._lb, self._ub = np.asarray(lb, float), np.asarray(ub, float)

    def jacobian(self, x) -> np.ndarray:
        """Forward differences of the residuals, stepping away from a near bound."""
        x = np.asarray(x, float)
        r0 = self.residuals(x)
        lb = getattr(self, "_lb", np.full(x.size, -np.inf))
        ub = getattr(self, "_ub", np.full(x.size, np.inf))
        J = np.empty((r0.size, x.size))
        for j in range(x.size):
            h = self.step * max(abs(x[j]), np.finfo(float).tiny)
            if x[j] + h > ub[j]:
                h = -h
            xj = x.copy()
            xj[j] += h
            J[:, j] = (self.residuals(xj) - r0) / (xj[j] - x[j])
        return J

    def jac(self, derivatives: str):
        return self.jacobian


class PeakProblem(_Differences, Problem):
    """The extrema of a ring-down's mid-span ψ at the data's peak times."""

    measured_column: ClassVar[str] = "psi_mid"
    derivatives: ClassVar[tuple[str, ...]] = ("difference",)

    def __init__(self, scene, data, free, start=None, backend="auto", tied=None):
        from ..loads.ringdown import check_cost

        super().__init__(scene, data, free, start, backend, tied)
        check_cost(scene)  # an oversize ring-down is refused before the first one runs
        self.t = data["t"]
        self._start_inputs(scene, tied)
        self._ring: tuple[bytes, Any] | None = None
        self.index = self._match(self.ring(self.x0))

    def ring(self, x):
        """The ring-down at ``x`` (one-entry cache: residuals and model share it)."""
        from ..loads.ringdown import ring_down

        key = np.asarray(x, float).tobytes()
        if self._ring is None or self._ring[0] != key:
            self._ring = (key, ring_down(self.scene, self.values(x), self.be))
        return self._ring[1]

    def _match(self, rd) -> np.ndarray:
        """Each data peak's index among the run's extrema: the nearest of its sign."""
        pt, pp = np.asarray(rd.peak_t, float), np.asarray(rd.peak_psi, float)
        end = float(rd.t[-1])
        half = float(np.median(np.diff(pt))) if pt.size > 1 else end
        idx = np.empty(self.t.size, int)
        for i, (t, y) in enumerate(zip(self.t, self.measured)):
            if t > end + 0.5 * half:
                raise InputError(f"data row {i + 1}: t = {t:.6g} s is beyond the ring-down's "
                                 f"end at {end:.6g} s: raise load.periods", key="load.periods",
                                 value=float(t), valid=f"t <= {end:.6g} s")
            same = np.flatnonzero(np.sign(pp) == np.sign(y))
            if not same.size:
                raise InputError(f"data row {i + 1}: the run has no extremum of the sign of "
                                 f"psi_mid = {y:.6g} rad")
            j = same[np.argmin(np.abs(pt[same] - t))]
            if abs(pt[j] - t) > 0.5 * half:
                raise InputError(f"data row {i + 1}: no extremum of the run within half a "
                                 f"half-period of t = {t:.6g} s (the nearest of its sign is at "
                                 f"{pt[j]:.6g} s): the data are not this scene's peaks at the "
                                 "start values (set start= nearer)", argument="data")
            idx[i] = j
        dup = np.flatnonzero(np.diff(idx) == 0)
        if dup.size:
            raise InputError(f"data rows {dup[0] + 1} and {dup[0] + 2} are the same extremum "
                             f"of the run (t = {pt[idx[dup[0]]]:.6g} s): one row per peak",
                             argument="data")
        return idx

    def model(self, x) -> np.ndarray:
        peaks = np.asarray(self.ring(x).peak_psi, float)
        if self.index.max() >= peaks.size:
            return np.full(self.index.size, np.nan)  # the run lost a peak: step back
        return peaks[self.index]

class CycleProblem(_Differences, Problem):
    """M̄ of a sine's periodic cycle at the data's times, each row at its own frequency:
    the film's state makes M̄ at (ψ, ψ̇) depend on the path's history, so a loop is
    run, not evaluated (one periodic cycle per frequency in the data, by shooting).  Its
    derivatives are forward differences with the relative step √rtol, as a ring-down's:
    the cycle's error estimate is held to rtol, so a difference quotient is good to about
    √rtol."""

    measured_column: ClassVar[str] = "Mbar"
    derivatives: ClassVar[tuple[str, ...]] = ("difference",)

    def __init__(self, scene, data, free, start=None, backend="auto", tied=None):
        super().__init__(scene, data, free, start, backend, tied)
        self.t, self.omega = data["t"], data["omega"]
        self._start_inputs(scene, tied)
        self.loops = {float(w): np.flatnonzero(self.omega == w) for w in np.unique(self.omega)}

    def model(self, x) -> np.ndarray:
        from ..loads.base import moment_parts
        from ..numerics.energy import sine

        v = self.values(x)
        A = float(v["amplitude"])
        out = np.empty(self.t.size)
        for om, rows in self.loops.items():
            t = np.mod(self.t[rows], 2 * np.pi / om)  # later cycles repeat the periodic one
            times = np.unique(t)
            run = sine(self.scene.model_effects, v, A, om, rtol=self.scene.rtol,
                       backend=self.be.name, samples=times)
            if not bool(np.all(run.converged)):
                return np.full(self.t.size, np.nan)  # a trial point the cycle misses
            curves = {n: {"psi": None, "Mbar": np.asarray(st.curve["Mbar"], float)[
                np.searchsorted(st.curve["t"], t)]} for n, st in run.state_terms.items()}
            psi, psidot = A * np.sin(om * t), A * om * np.cos(om * t)
            out[rows] = moment_parts(self.scene, psi, psidot, v, self.be,
                                     state_curves=curves)["Mbar"]
        return out


#: the problem of each kind of fit data (a load's ``fit_data``, ``fit_data_with_state``)
PROBLEMS = {"moment": MomentProblem, "peaks": PeakProblem, "cycle": CycleProblem}

__all__ = ["Problem", "CycleProblem", "MomentProblem", "PeakProblem", "PROBLEMS"]
