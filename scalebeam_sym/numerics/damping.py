"""Damping of a steady sine cycle ψ = A sin Ωt as damping engineers report it.

From the cycle's dissipated work W_cycle = ∮ M̄ dψ (the dissipated effects' integrals of
:func:`scalebeam_sym.numerics.energy.sine`, per effect in ``W_parts``) and the stored
energy at the peak U_max = U_el(A):

* ``loss_factor`` η = W_cycle/(2π U_max), ``zeta_eq`` = W_cycle/(4π U_max) and the
  specific damping capacity ``SDC`` = W_cycle/U_max;
* the first harmonic of the whole moment M̄(t) (every effect, stored and dissipated), with
  φ = Ωt: ``M_storage`` = (1/(πA))∫₀^{2π} M̄ sin φ dφ (in phase with ψ),
  ``M_loss`` = (1/(πA))∫₀^{2π} M̄ cos φ dφ (in phase with ψ̇) and ``tan_delta`` =
  M_loss/M_storage.  Since dψ = A cos φ dφ, πA² M_loss = ∮ M̄ dψ = W_cycle whatever the
  law: the first harmonic carries all the loop area, which the tests use as a check of
  two independent integrations.

The harmonic integrals are taken quarter by quarter, each written over φ' ∈ [0, π/2] with
ψ = ±A sin φ', ψ̇ = ±AΩ cos φ', and an engaged term only over its engaged window
[φ_e, π/2] of the two positive quarters, so no integral straddles an engagement jump.
Every measure carries an absolute error estimate (``errors``), propagated from the
integrals' |K15 − G7| estimates and the rounding of U_max.  Nothing here names an effect:
kinds, engagement and argument names come from the registry.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..evaluators.backends import get_backend
from ..evaluators.registry import effects_of
from .energy import SineEnergy, sine
from .geometry import geometry
from .phase import harmonic_integrand, phase_integrand
from .points import common_shape, distinct_points
from .quadrature import integrate
from .quadrature_many import integrate_many

#: the measures of :class:`CycleMeasures`, in the order results list them
MEASURES = ("W_cycle", "U_max", "loss_factor", "zeta_eq", "SDC", "M_storage", "M_loss",
            "tan_delta")
#: relative rounding of a closed-form evaluation (U_max), a few ulps
_ROUNDING = 8 * np.finfo(float).eps


@dataclass
class CycleMeasures:
    """Per-cycle damping measures of sine loads, one entry per parameter point."""

    W_cycle: np.ndarray
    U_max: np.ndarray
    loss_factor: np.ndarray
    zeta_eq: np.ndarray
    SDC: np.ndarray
    M_storage: np.ndarray
    M_loss: np.ndarray
    tan_delta: np.ndarray
    #: absolute error estimate of each measure, by measure name
    errors: dict = field(default_factory=dict)
    converged: np.ndarray = None
    #: whole-cycle W of each dissipated effect (by effect name) and its error estimate
    W_parts: dict = field(default_factory=dict)
    W_parts_error: dict = field(default_factory=dict)

    def values(self) -> dict[str, np.ndarray]:
        """The measures by name (:data:`MEASURES`)."""
        return {k: getattr(self, k) for k in MEASURES}


@dataclass
class Harmonic:
    """The first harmonic of M̄(t) over one cycle, per point."""

    M_storage: np.ndarray
    M_loss: np.ndarray
    M_storage_error: np.ndarray
    M_loss_error: np.ndarray
    converged: np.ndarray
    #: what the rounding of ψ_e can move W_cycle by (a late engagement amplifies it)
    W_engagement_error: np.ndarray = None


def _quarters(engaged_only: bool) -> list[tuple[float, float]]:
    """(sign of ψ, sign of ψ̇) of the quarters a term acts in, each written over
    φ' ∈ [0, π/2]: rising, falling (ψ > 0), then ψ < 0 for a term active on both sides
    (an engaged term never is: θ < θ(0) ≤ θ0 there)."""
    positive = [(1.0, 1.0), (1.0, -1.0)]
    return positive if engaged_only else positive + [(-1.0, -1.0), (-1.0, 1.0)]


def _rows(info) -> list[tuple[float, float, float]]:
    """(s_ψ, s_r, storage row?) of the integrals of one term."""
    return [(sp_, sr, st) for sp_, sr in _quarters(info.engaged_only) for st in (1.0, 0.0)]


def _term_rows(be, info, rest, a0, A, om, c, pars, rtol):
    """The storage and loss integrals of one term over its quarters, on U distinct rows:
    (values (R, U), errors (R, U), |integrand| at the lower limit (R, U), converged (U,)),
    the rows in the order of :func:`_rows`."""
    fused = harmonic_integrand(be, info, rest)
    if fused is not None:
        return _fused_rows(fused, info, a0, A, om, c, pars, rtol)
    rows = _rows(info)
    R, U = len(rows), a0.size
    tile = lambda x: np.tile(x, R)  # noqa: E731
    col = lambda k: np.repeat([r[k] for r in rows], U)  # noqa: E731
    f = phase_integrand(be, info, rest)
    # the storage rows weigh M̄ by s_ψ sin φ' (= sin φ), the loss rows by s_r cos φ' (= cos φ)
    s_psi, s_rate, storage = col(0), col(1), col(2) > 0
    args = (tile(A), tile(om), s_psi, s_rate, np.where(storage, s_psi, 0.0),
            np.where(storage, 0.0, s_rate), *(tile(p) for p in pars))
    res = integrate(f, tile(a0), np.pi / 2, args=args, rtol=rtol, singular_distance=tile(c))
    edge = np.zeros((R, U))
    if info.engaged_only:
        with np.errstate(invalid="ignore"):
            edge = np.abs(np.asarray(f(tile(a0), *args), float)).reshape(R, U)
        edge = np.where(np.isfinite(edge), edge, 0.0)
    return (res.value.reshape(R, U), res.error.reshape(R, U), edge,
            res.converged.reshape(R, U).all(0))


def _fused_rows(f, info, a0, A, om, c, pars, rtol):
    """:func:`_term_rows` through the fused form: each quarter integrated once for both
    of its rows (M̄ evaluated once per node), every panel split while either misses
    rtol.  Within a quarter M̄ keeps its sign, so the L1 tolerance of integrate_many is
    the same as rtol·|value| of a single integral."""
    quarters = _quarters(info.engaged_only)
    Q, U = len(quarters), a0.size
    tile = lambda x: np.tile(x, Q)  # noqa: E731
    col = lambda k: np.repeat([q[k] for q in quarters], U)  # noqa: E731
    args = (tile(A), tile(om), col(0), col(1), *(tile(p) for p in pars))
    res = integrate_many(f, 2, tile(a0), np.pi / 2, args=args, rtol=rtol,
                         singular_distance=tile(c), max_rounds=60)

    def rows(x):  # (2, Q·U) outputs → (2Q, U) rows: per quarter, storage then loss
        return np.asarray(x, float).reshape(2, Q, U).transpose(1, 0, 2).reshape(2 * Q, U)
    edge = np.zeros((2 * Q, U))
    if info.engaged_only:
        with np.errstate(invalid="ignore"):
            edge = rows(np.abs(np.stack([np.asarray(o, float) for o in f(tile(a0), *args)])))
        edge = np.where(np.isfinite(edge), edge, 0.0)
    return rows(res.value), rows(res.error), edge, res.converged.reshape(Q, U).all(0)


def harmonic(effects: Sequence[str], values: Mapping[str, Any], amplitude, omega, *,
             rtol: float = 1e-10, backend: str = "numpy", state_terms=None) -> Harmonic:
    """M_storage and M_loss of ψ = A sin Ωt for the composition ``effects``, with error
    estimates, by direct integration of M̄(t) sin φ and M̄(t) cos φ over every quarter;
    an effect with state takes its integrals from its periodic cycle (``state_terms``
    by effect name, energy.sine's)."""
    be = get_backend(backend)
    reg = effects_of(be)
    infos = [reg[e] for e in effects]
    vals = {k: np.asarray(v, float) for k, v in values.items() if v is not None}
    A = np.asarray(amplitude, float)
    om = np.asarray(omega, float)
    shape = common_shape([A, om, *vals.values()])
    engaged_terms = any(i.engaged_only for i in infos)
    geo = geometry(vals, A, shape, engagement=engaged_terms, backend=backend)
    P = int(np.prod(shape))
    flat = lambda x: np.broadcast_to(np.asarray(x, float), shape).reshape(-1)  # noqa: E731
    Af, omf = flat(A), flat(om)
    with np.errstate(over="ignore"):  # a subnormal amplitude: ψ_lock/A = inf, c = inf
        c = np.arccosh(np.maximum(flat(geo.psi_lock) / Af, 1.0))
    if engaged_terms:
        pe = flat(np.where(geo.engaged, geo.psi_e, np.inf))
        phi_e = np.where(pe < Af, np.arcsin(np.clip(np.nan_to_num(pe, posinf=0.0) / Af,
                                                    0.0, 1.0)), np.pi / 2)
        dphi_e = _engagement_rounding(be, vals, shape, pe, phi_e, Af)
    S, L = np.zeros(P), np.zeros(P)
    eS, eL, eW = np.zeros(P), np.zeros(P), np.zeros(P)
    conv = np.ones(P, bool)
    for info in infos:
        a0 = phi_e if info.engaged_only else np.zeros(P)
        rest = list(info.moment_args[1:])
        # plain factors (derived: the manifest's linear_in) are set to 1 and multiplied
        # back, and only distinct rows are integrated: a sweep over Ω, τ_f or τ_B costs
        # one integral per geometry
        lin = [n for n in info.linear_in if n != "psidot"]
        rate_linear = "psidot" in info.linear_in
        factor = np.ones(P) * (omf if rate_linear else 1.0)
        for n in lin:
            factor = factor * flat(vals[n])
        pars = [np.zeros(P) if n == "psidot" else np.ones(P) if n in lin else flat(vals[n])
                for n in rest]
        # Ω enters a term only through ψ̇: a term of ψ alone (the elastic ones) or linear
        # in ψ̇ is one integral per geometry at every Ω
        cols, inv = distinct_points((P,), a0, Af, np.ones(P) if info.rate_separable else omf,
                                    c, *pars)
        cols = [np.atleast_1d(np.asarray(x, float)) for x in cols]
        U = max(x.size for x in cols)
        ua0, uA, uom, uc, *upars = (np.broadcast_to(x, (U,)) for x in cols)
        val, err, edge, ok = _term_rows(be, info, rest, ua0, uA, uom, uc, upars, rtol)
        spread = (lambda x: x) if inv is None else (lambda x: x[:, inv])  # noqa: E731
        val, err, edge = (spread(x) * np.abs(factor) for x in (val, err, edge))
        val = val * np.sign(factor)
        storage = np.array([r[2] > 0 for r in _rows(info)])
        if info.engaged_only:
            # the lower limit φ_e is known to rounding only: |integrand(φ_e)|·δφ_e
            edge = edge * dphi_e
            err = err + edge
            if info.dissipated:
                eW = eW + edge[~storage].sum(0) * Af
        ok = ok if inv is None else ok[inv]
        st = (state_terms or {}).get(info.name)
        if st is not None:
            on = np.broadcast_to(st.active, shape).reshape(-1)
            for rows, integral, error in ((storage, st.S, st.S_error),
                                          (~storage, st.L, st.L_error)):
                val[rows] = np.where(on, 0.0, val[rows])
                err[rows] = np.where(on, 0.0, err[rows])
                val[np.flatnonzero(rows)[0]] += np.where(on, flat(integral), 0.0)
                err[np.flatnonzero(rows)[0]] += np.where(on, flat(error), 0.0)
            ok = np.where(on, flat(st.converged) > 0, ok)
        S, eS = S + val[storage].sum(0), eS + err[storage].sum(0)
        L, eL = L + val[~storage].sum(0), eL + err[~storage].sum(0)
        conv &= ok
    back = lambda x: x.reshape(shape)  # noqa: E731
    with np.errstate(over="ignore", invalid="ignore"):  # a subnormal amplitude: flagged
        scale = 1.0 / (np.pi * Af)
        return Harmonic(back(S * scale), back(L * scale), back(eS * scale),
                        back(eL * scale), back(conv), back(eW))


def _engagement_rounding(be, vals, shape, pe, phi_e, A):
    """δφ_e: θ(ψ_e) = θ0 holds to the rounding of θ (ε|θ0|) and ψ_e is a float (ε|ψ_e|),
    so ψ_e is known to δψ = 4ε(|ψ_e| + |θ0|/θ'(ψ_e)), φ_e = asin(ψ_e/A) to
    δψ/(A cos φ_e).  Zero where ψ_e = 0 exactly (θ0 = θ(0)) or the scales never engage."""
    from ..evaluators.registry import call
    from .geometry import kinematic_values

    eps = np.finfo(float).eps
    th0 = np.broadcast_to(np.asarray(vals["theta0"], float), shape).reshape(-1)
    kin = {k: np.broadcast_to(np.asarray(x, float), shape).reshape(-1)
           for k, x in kinematic_values(vals).items()}
    on = np.isfinite(pe) & (pe > 0) & (pe < A)
    p = np.where(on, pe, 0.0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        slope = np.abs(np.asarray(call(be, "dtheta_dpsi", kin, psi=p), float))
        dpsi = 4 * eps * (p + np.abs(th0) / slope)
        dphi = dpsi / (A * np.cos(phi_e))
    return np.where(on & np.isfinite(dphi), dphi, 0.0)


def _ratio(num, num_err, den, den_err):
    """num/den with the propagated error (0/0 read as 0: nothing dissipated; an error
    past float64 is inf, which the caller reports as not converged)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        q = np.where(den != 0, num / den, np.where(num == 0, 0.0, np.inf))
        e = np.where(den != 0, (num_err + np.abs(q) * den_err) / np.abs(den), 0.0)
    return q, e


def cycle_measures(effects: Sequence[str], values: Mapping[str, Any], amplitude, omega, *,
                   rtol: float = 1e-10, backend: str = "numpy",
                   energy: SineEnergy | None = None) -> CycleMeasures:
    """Every per-cycle measure of ψ = A sin Ωt (see the module docstring); ``energy`` is
    the :func:`~scalebeam_sym.numerics.energy.sine` result of the same arguments, if the
    caller has it already."""
    e = energy if energy is not None else sine(effects, values, amplitude, omega, rtol=rtol,
                                               backend=backend)
    h = harmonic(effects, values, amplitude, omega, rtol=rtol, backend=backend,
                 state_terms=e.state_terms)
    shape = np.broadcast_shapes(np.shape(e.W_cycle), np.shape(h.M_loss))
    bc = lambda x: np.broadcast_to(np.asarray(x, float), shape).copy()  # noqa: E731
    W, eW = bc(e.W_cycle), bc(e.W_cycle_error) + bc(h.W_engagement_error)
    U = bc(e.U_peak)
    eU = _ROUNDING * np.abs(U)
    eta, e_eta = _ratio(W, eW, 2 * np.pi * U, 2 * np.pi * eU)
    tan, e_tan = _ratio(bc(h.M_loss), bc(h.M_loss_error), bc(h.M_storage),
                        bc(h.M_storage_error))
    errors = {"W_cycle": eW, "U_max": eU, "loss_factor": e_eta, "zeta_eq": e_eta / 2,
              "SDC": 2 * np.pi * e_eta, "M_storage": bc(h.M_storage_error),
              "M_loss": bc(h.M_loss_error), "tan_delta": e_tan}
    return CycleMeasures(W, U, eta, eta / 2, 2 * np.pi * eta, bc(h.M_storage),
                         bc(h.M_loss), tan, errors,
                         np.broadcast_to(e.converged & h.converged, shape).copy(),
                         dict(e.W_parts), dict(e.W_parts_error))


def judged_scale(name: str, values: Mapping[str, Any]):
    """The size an error estimate of measure ``name`` is judged against (and made
    relative to): a component of the first harmonic (``M_storage``, ``M_loss``) against
    the harmonic's magnitude, since one may be zero where the other is not (the M_loss of
    an elastic cycle is zero to rounding); ``tan_delta`` against sqrt(1 + tan²δ), so that
    the phase δ = atan(tan δ) is known to rtol; every other measure against itself.  A
    number for numbers, an array for arrays (a sweep's block)."""
    if name in ("M_storage", "M_loss"):
        return np.hypot(values["M_storage"], values["M_loss"])
    if name == "tan_delta":
        return np.hypot(1.0, values["tan_delta"])  # sqrt(1 + t²), no overflow
    return np.abs(values[name])


__all__ = ["MEASURES", "judged_scale", "CycleMeasures", "Harmonic", "harmonic", "cycle_measures"]
