"""Exact derivatives of U_el and W_D of ramp and sine loads in every model argument.

The integrands' derivatives come from the generated gradient kernels (the registry's
``moment_gradient``/``energy_gradient``: value and ∂/∂(each argument) in one pass), and the
limits' from the Leibniz rule:

* ramp, an engaged term W = ∫_{ψ_e}^{ψ_end} M̄ dψ:
  ∂W/∂a = ∫ ∂M̄/∂a dψ − M̄(ψ_e)·∂ψ_e/∂a, ∂W/∂ψ_end = M̄(ψ_end); ψ_e solves θ(ψ_e) = θ0,
  so ∂ψ_e/∂θ0 = 1/θ'(ψ_e) and ∂ψ_e/∂p = −(∂θ/∂p)/θ'(ψ_e) for a kinematic parameter p
  (``grad_theta``).  A term active from ψ = 0 has no lower-limit term.
* U_el(ψ_end) = Σ Ū: ∂Ū/∂a at ψ_end and ∂Ū/∂ψ·∂ψ_end.  The engaged spring's Ū is 0 at
  engagement, so its step H(θ − θ0) adds no term.
* sine ψ = A sin φ: the quarter integrals ∫_{φ_e}^{π/2} g dφ, g = M̄(A sin φ, sAΩ cos φ)·sA cos φ
  (s = ±1 rising/falling), differentiate under the integral to ∂g/∂a = ∂M̄/∂a·sA cos φ,
  ∂g/∂A = (∂M̄/∂ψ sin φ + ∂M̄/∂ψ̇ sΩ cos φ)·sA cos φ + M̄ s cos φ, ∂g/∂Ω = ∂M̄/∂ψ̇ (A cos φ)²;
  the lower limit φ_e = asin(ψ_e/A) adds −M̄(ψ_e, sAΩ cos φ_e)·s·(∂ψ_e/∂x − (ψ_e/A)∂A/∂x)
  (its cos φ_e cancels: no 1/0 as ψ_e → A).

Where the scales never engage an engaged term is 0 and so are its derivatives (one-sided
at the θ0 where engagement stops: the derivative jumps there, the value does not).
θ0 = θ(0) (engaged from rest) gives the derivative for θ0 increasing, the only side the
model admits.  Interior integrals use quadrature_many on the value integral's starting
mesh, with errors per output; ``converged`` is False where any missed ``rtol``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..evaluators.backends import get_backend
from ..evaluators.registry import (EffectInfo, args_of, call, call_outputs, effects_of,
                        function)
from .energy import (branch_distance, falling_mirrors_rising, lock_phase_distance,
                     sine_panels)
from .geometry import geometry
from .points import common_shape
from .quadrature import graded_panels
from .quadrature_many import integrate_many

#: the name of the end of the path among the derivatives (the ramp's ψ_end, the sine's A)
RAMP_END = "psi_end"
SINE_END = "amplitude"


@dataclass
class Gradient:
    """∂(quantity)/∂(model argument) per point, for every quantity of a load.

    ``d[q][a]`` is ∂q/∂a (arrays of the batch shape), q the quantities of the load
    (ramp: U_el, W_D; sine: U_peak, W_quarter, W_cycle) and per dissipated effect
    (``parts[effect][q]``); ``error[q][a]`` its quadrature error estimate.
    """

    d: dict[str, dict[str, np.ndarray]]
    error: dict[str, dict[str, np.ndarray]]
    converged: np.ndarray
    parts: dict[str, dict[str, dict[str, np.ndarray]]] = field(default_factory=dict)
    stats: dict = field(default_factory=dict)
    #: the quantities themselves, from the same pass (``values[q]``, ``value_errors[q]``)
    values: dict[str, np.ndarray] = field(default_factory=dict)
    value_errors: dict[str, np.ndarray] = field(default_factory=dict)
    #: whether the scales engage on the path (the geometry stage's answer)
    engaged: np.ndarray | None = None


def _infos(effects: Sequence[str], be=None) -> list[EffectInfo]:
    reg = effects_of(be)
    return [reg[e] for e in effects]


def _flat_values(vals: Mapping[str, Any], shape) -> dict[str, Any]:
    P = int(np.prod(shape))
    out = {}
    for k, v in vals.items():
        a = np.asarray(v, float)
        out[k] = float(a.reshape(-1)[0]) if a.size == 1 else np.broadcast_to(a, shape).reshape(P)
    return out


def _kin_args() -> tuple[str, ...]:
    return tuple(a for a in args_of("grad_theta") if a != "psi")


def engagement_gradient(be, vals: Mapping[str, Any], psi_e, engaged) -> dict[str, np.ndarray]:
    """∂ψ_e/∂a for θ0 and the kinematic parameters (0 where never engaged)."""
    g = call_outputs(be, "grad_theta", vals, psi=np.where(engaged, psi_e, 0.0))
    slope = np.asarray(g["d_psi"], float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = {"theta0": np.where(engaged, 1.0 / slope, 0.0)}
        for p in _kin_args():
            out[p] = np.where(engaged, -np.asarray(g[f"d_{p}"], float) / slope, 0.0)
    return out


def _add(into: dict, key: str, value) -> None:
    into[key] = into.get(key, 0.0) + value


def _stored_gradient(be, infos, vals, end, engaged_at_end, end_name):
    """(U_el at ``end``, its derivatives) from the stored effects' gradient kernels."""
    dU: dict[str, Any] = {}
    U = np.zeros(np.shape(end))
    for info in infos:
        if not info.stored:
            continue
        g = call_outputs(be, info.energy_gradient, vals, psi=end)
        on = engaged_at_end if info.engaged_only else True
        U = U + np.where(on, np.asarray(g["U"], float), 0.0)
        for a in args_of(info.energy_gradient, be):
            key = end_name if a == "psi" else a
            _add(dU, key, np.where(on, np.asarray(g[f"d_{a}"], float), 0.0))
    return U, dU


def _path(be, infos, vals, end, end_name: str, backend: str):
    """(geometry, U_el at ``end``, its derivatives, ∂ψ_e/∂a) of a path to ``end``."""
    engaged_terms = any(i.engaged_only for i in infos)
    geo = geometry(vals, end, (end.size,), engagement=engaged_terms, backend=backend)
    U, dU = _stored_gradient(be, infos, vals, end, geo.engaged_at_end, end_name)
    dpe = engagement_gradient(be, vals, geo.psi_e, geo.engaged) if engaged_terms else {}
    return geo, U, dU, dpe


def ramp_gradient(effects: Sequence[str], values: Mapping[str, Any], psi_end, *,
                  rtol: float = 1e-10, backend: str = "numpy") -> Gradient:
    """∂U_el/∂a and ∂W_D/∂a (and per effect) of ramps to ``psi_end``, for every model
    argument a of the effects and for ``psi_end`` itself."""
    be = get_backend(backend)
    infos = _infos(effects, be)
    end = np.asarray(psi_end, float)
    shape = common_shape([end, *(np.asarray(v, float) for v in values.values())])
    P = int(np.prod(shape))
    vals = _flat_values(values, shape)
    endf = np.broadcast_to(end, shape).reshape(P)
    geo, U, dU, dpe = _path(be, infos, vals, endf, RAMP_END, backend)
    W = np.zeros(P)
    W_err = np.zeros(P)
    dW: dict[str, Any] = {}
    eW: dict[str, Any] = {}
    parts: dict[str, dict] = {}
    conv = np.ones(P, bool)
    calls = 0
    for info in infos:
        if not info.dissipated:
            continue
        fn = getattr(be, info.moment_gradient)
        args = list(info.moment_args)
        # the value first: W and its derivatives from one pass over the same nodes
        outs = ["Mbar"] + [f"d_{a}" for a in args[1:]]
        names = list(function(info.moment_gradient, be)["outputs"])
        idx = [names.index(o) for o in outs]

        def f(x, *pars, fn=fn, idx=idx):
            res = fn(x, *pars)
            return tuple(res[i] for i in idx)
        kernel = getattr(fn, "gk15", None)
        if kernel is not None:  # the generated C panel kernel, on the same outputs
            f.gk15 = lambda lo, hi, owner, *pars, kernel=kernel, idx=idx: tuple(
                r[idx] for r in kernel(lo, hi, owner, *pars))
        engaged = geo.engaged if info.engaged_only else np.ones(P, bool)
        a = np.where(geo.engaged, geo.psi_e, endf) if info.engaged_only else np.zeros(P)
        lock = geo.psi_lock - endf
        pars = tuple(vals[n] for n in args[1:])
        if info.branch:
            near = branch_distance(info, a, vals, backend)
            panels = graded_panels(a, endf, near, lock, rtol)
            res = integrate_many(f, len(outs), a, endf, args=pars, rtol=rtol, panels=panels)
        else:
            res = integrate_many(f, len(outs), a, endf, args=pars, rtol=rtol,
                                 singular_distance=lock)
        calls += res.n_calls
        mine_d: dict[str, Any] = {}
        mine_e: dict[str, Any] = {}
        w = np.where(engaged, res.value[0], 0.0)
        W, W_err = W + w, W_err + np.where(engaged, res.error[0], 0.0)
        for k, arg in enumerate(args[1:]):
            mine_d[arg] = np.where(engaged, res.value[k + 1], 0.0)
            mine_e[arg] = np.where(engaged, res.error[k + 1], 0.0)
        top = np.asarray(call(be, info.moment, vals, psi=endf), float)
        _add(mine_d, RAMP_END, np.where(engaged, top, 0.0))
        if info.engaged_only:
            low = np.asarray(call(be, info.moment, vals, psi=np.where(geo.engaged, geo.psi_e,
                                                                        0.0)), float)
            for p, dp in dpe.items():
                _add(mine_d, p, np.where(geo.engaged, -low * dp, 0.0))
        conv &= res.converged | ~engaged
        parts[info.name] = {"W": mine_d, "value": w}
        for k, v in mine_d.items():
            _add(dW, k, v)
        for k, v in mine_e.items():
            _add(eW, k, v)
    d = {"U_el": dU, "W_D": dW}
    # the Leibniz and end-point terms are pointwise values: no quadrature error of their own
    err = {"U_el": {k: np.zeros(P) for k in dU}, "W_D": {k: eW.get(k, np.zeros(P)) for k in dW}}
    return _shaped(Gradient(d, err, conv, parts, {"integrand_calls": calls},
                            {"U_el": U, "W_D": W}, {"U_el": np.zeros(P), "W_D": W_err},
                            geo.engaged), shape)


def _phase_gradient(fn, names: list[str], rest: list[str], sign: float):
    """φ ↦ the derivatives of g = M̄(A sin φ, sAΩ cos φ)·sA cos φ in every argument of
    ``rest`` but ψ̇, then in A and in Ω (see the module docstring); arguments (φ, A, Ω,
    *the kernel's arguments after ψ, ψ̇'s slot filled per node)."""
    k_rate = rest.index("psidot") if "psidot" in rest else None
    at = {n: i for i, n in enumerate(names)}
    others = [a for a in rest if a != "psidot"]

    def f(phi, A, om, *pars):
        c, sn = np.cos(phi), np.sin(phi)
        args = list(pars)
        if k_rate is not None:
            args[k_rate] = sign * A * om * c
        res = fn(A * sn, *args)
        w = sign * A * c
        out = [res[at["Mbar"]] * w] + [res[at[f"d_{a}"]] * w for a in others]
        dpsi = res[at["d_psi"]] * sn
        if k_rate is not None:
            drate = res[at["d_psidot"]]
            dpsi = dpsi + drate * (sign * om * c)
        out.append(dpsi * w + res[at["Mbar"]] * (sign * c))
        if k_rate is not None:
            out.append(drate * (A * c) ** 2)
        return tuple(out)
    return f, ["value"] + others + [SINE_END] + (["omega"] if k_rate is not None else [])


def sine_gradient(effects: Sequence[str], values: Mapping[str, Any], amplitude, omega, *,
                  rtol: float = 1e-10, backend: str = "numpy", mirror: bool = True
                  ) -> Gradient:
    """∂U_peak, ∂W_quarter and ∂W_cycle of ψ = A sin(Ωt) in every model argument, in
    ``amplitude`` and in ``omega``."""
    be = get_backend(backend)
    infos = _infos(effects, be)
    A0 = np.asarray(amplitude, float)
    om0 = np.asarray(omega, float)
    shape = common_shape([A0, om0, *(np.asarray(v, float) for v in values.values())])
    P = int(np.prod(shape))
    vals = _flat_values(values, shape)
    A = np.broadcast_to(A0, shape).reshape(P)
    om = np.broadcast_to(om0, shape).reshape(P)
    geo, U, dU, dpe = _path(be, infos, vals, A, SINE_END, backend)
    c = lock_phase_distance(geo.psi_lock, A)
    dq: dict[str, Any] = {}
    dc: dict[str, Any] = {}
    eq: dict[str, Any] = {}
    ec: dict[str, Any] = {}
    parts: dict[str, dict] = {}
    conv = np.ones(P, bool)
    calls = 0
    for info in infos:
        if not info.dissipated:
            continue
        fn = getattr(be, info.moment_gradient)
        names = list(function(info.moment_gradient, be)["outputs"])
        rest = list(info.moment_args[1:])
        # ψ̇'s slot is filled per node by the phase integrand
        pars = tuple(0.0 if n == "psidot" else vals[n] for n in rest)
        engaged = geo.engaged if info.engaged_only else np.ones(P, bool)
        psi_e = np.where(geo.engaged, geo.psi_e, A) if info.engaged_only else np.zeros(P)
        phi_e = np.where(psi_e < A, np.arcsin(np.clip(np.nan_to_num(psi_e) / A, 0.0, 1.0)),
                         np.pi / 2)
        panels = sine_panels(be, info, phi_e, A, om, c, vals, rtol) if info.branch else None
        falling = not (mirror and falling_mirrors_rising(info))

        def quarter(sign, amp):
            nonlocal calls
            f, keys = _phase_gradient(fn, names, rest, sign)
            res = integrate_many(f, len(keys), phi_e, np.pi / 2, args=(amp, om, *pars),
                                 rtol=rtol, panels=panels,
                                 singular_distance=None if panels is not None else c)
            calls += res.n_calls
            return ({k: res.value[i] for i, k in enumerate(keys)},
                    {k: res.error[i] for i, k in enumerate(keys)}, res.converged)
        # (derivatives, errors, converged), whether in the first quarter, factor of ∂/∂A
        up = quarter(1.0, A)
        pieces = [(up, True, 1.0), (quarter(-1.0, A) if falling else up, False, 1.0)]
        if not info.engaged_only:
            # the negative half, ψ = −A sin φ: its amplitude is −A, so ∂/∂A flips sign
            pieces.append((quarter(1.0, -A), False, -1.0))
            pieces.append((quarter(-1.0, -A), False, -1.0))
        mine_q: dict[str, Any] = {}
        mine_c: dict[str, Any] = {}
        err_q: dict[str, Any] = {}
        err_c: dict[str, Any] = {}
        for (d, e, converged), first, flip in pieces:
            conv &= converged | ~engaged
            for k, v in d.items():
                v = v * (flip if k == SINE_END else 1.0)
                v = np.where(engaged, v, 0.0)
                _add(mine_c, k, v)
                _add(err_c, k, np.where(engaged, e[k], 0.0))
                if first:
                    _add(mine_q, k, v)
                    _add(err_q, k, np.where(engaged, e[k], 0.0))
        if info.engaged_only:
            pe = np.where(geo.engaged, geo.psi_e, 0.0)
            cos_e = np.cos(phi_e)
            for sign, first in ((1.0, True), (-1.0, False)):
                rate = {"psidot": sign * A * om * cos_e} if "psidot" in rest else {}
                low = np.asarray(call(be, info.moment, vals, psi=pe, **rate), float) * sign
                moves = dict(dpe)
                moves[SINE_END] = -pe / A
                for p, dp in moves.items():
                    term = np.where(geo.engaged, -low * dp, 0.0)
                    _add(mine_c, p, term)
                    if first:
                        _add(mine_q, p, term)
        parts[info.name] = {"W_quarter": mine_q, "W_cycle": mine_c}
        for tgt, src in ((dq, mine_q), (dc, mine_c), (eq, err_q), (ec, err_c)):
            for k, v in src.items():
                _add(tgt, k, v)
    wq, wc = dq.pop("value", np.zeros(P)), dc.pop("value", np.zeros(P))
    ewq, ewc = eq.pop("value", np.zeros(P)), ec.pop("value", np.zeros(P))
    for part in parts.values():
        part["value_quarter"] = part["W_quarter"].pop("value", 0.0)
        part["value_cycle"] = part["W_cycle"].pop("value", 0.0)
    d = {"U_peak": dU, "W_quarter": dq, "W_cycle": dc}
    err = {"U_peak": {k: np.zeros(P) for k in dU},
           "W_quarter": {k: eq.get(k, np.zeros(P)) for k in dq},
           "W_cycle": {k: ec.get(k, np.zeros(P)) for k in dc}}
    return _shaped(Gradient(d, err, conv, parts, {"integrand_calls": calls},
                            {"U_peak": U, "W_quarter": wq, "W_cycle": wc},
                            {"U_peak": np.zeros(P), "W_quarter": ewq, "W_cycle": ewc},
                            geo.engaged), shape)


def _shaped(g: Gradient, shape) -> Gradient:
    def fix(tree):
        if isinstance(tree, dict):
            return {k: fix(v) for k, v in tree.items()}
        return np.broadcast_to(np.asarray(tree, float), (int(np.prod(shape)),)).reshape(shape)
    g.d, g.error, g.parts = fix(g.d), fix(g.error), fix(g.parts)
    g.values, g.value_errors = fix(g.values), fix(g.value_errors)
    g.converged = np.asarray(g.converged).reshape(shape)
    if g.engaged is not None:
        g.engaged = np.asarray(g.engaged).reshape(shape)
    return g


def ratio_gradient(U, W, dU: Mapping[str, Any], dW: Mapping[str, Any]) -> dict[str, Any]:
    """∂RED/∂a for RED = W/(U + W): (U ∂W − W ∂U)/(U + W)², 0 where W = 0 and ∂W = 0."""
    U, W = np.asarray(U, float), np.asarray(W, float)
    total = U + W
    out = {}
    for k in sorted(set(dU) | set(dW)):
        du = np.asarray(dU.get(k, 0.0), float)
        dw = np.asarray(dW.get(k, 0.0), float)
        with np.errstate(divide="ignore", invalid="ignore"):
            out[k] = np.where(total > 0, (U / total) * (dw / total) - (W / total) * (du / total),
                              0.0)
    return out


__all__ = ["Gradient", "RAMP_END", "SINE_END", "ramp_gradient", "sine_gradient", "ratio_gradient",
           "engagement_gradient"]
