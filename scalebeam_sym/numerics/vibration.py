"""Free vibration of a simply supported beam: modes, span quadrature, right-hand side.

The deflection is w = Σ_k W_k sin(kπx/L_B) over the odd modes k = 1, 3, ..., and mode k
carries the curvature angle ψ with amplitude a_k = d (kπ/L_B)² W_k, so that
ψ(ξ) = Σ a_k sin(kπξ) with ξ = x/L_B (model/modes.py).  In the time τ = Ω_n t the
Galerkin equations are

    a_k'' = −c_k ∫₀¹ M̄(ψ, Ω_n ψ') sin(kπξ) dξ,     D' = ∫₀¹ M̄_dissipated ψ' dξ,

with c_k the generated ``modal_force_factor`` and D the dissipated energy (in the energy
scale E_B I_B L_B/d², an extra state of the ODE).  The total energy is
Σ κ_k a_k'² + ∫₀¹ Ū(ψ) dξ + D, κ_k the generated ``modal_kinetic_factor``.

M̄ is the sum of the called effects' generated terms, evaluated at every quadrature node
(all nodes and modes in one call per effect); engaged terms count where θ(ψ) ≥ θ0 and
ψ > 0, i.e. where ψ ≥ ψ_e (θ increases on (−ψ_lock, ψ_lock), so θ(ψ) = θ0 has the one
root ψ_e; numerics/roots.py).  The odd modes are symmetric about mid-span, so the span
integral is twice the integral over [0, ½].  That half is cut into fixed panels and, at
every evaluation, also at each root in ξ of ψ(ξ) = ψ_e (the engagement boundary, where
the film's term jumps): no panel straddles the jump, and Gauss–Kronrod 15 on each panel
converges geometrically.  Its |K15 − G7| estimate is tracked over the run.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..evaluators.backends import get_backend
from ..evaluators.registry import EffectInfo, call
from .quadrature import KRONROD_NODES, KRONROD_WEIGHTS, _GAUSS_IDX, GAUSS7_WEIGHTS

_G7_ON_15 = np.zeros(15)
_G7_ON_15[_GAUSS_IDX] = GAUSS7_WEIGHTS


#: a run stops this close (relative) to a bound of its terms' domain in ψ: near ψ_lock
#: the kinematics' θ' grows like 1/√(1 − ψ/ψ_lock), about 700 here, and is infinite at it
DOMAIN_MARGIN = 1e-6


def odd_modes(count: int) -> np.ndarray:
    """The mode numbers 1, 3, ..., 2·count − 1."""
    return 2.0 * np.arange(count) + 1.0


class RhsBudgetExceeded(Exception):
    """The integration took more right-hand-side evaluations than its budget."""

    def __init__(self, tau: float, evaluations: int):
        super().__init__(f"{evaluations} evaluations at tau = {tau:g}")
        self.tau, self.evaluations = float(tau), int(evaluations)


@dataclass
class ModalModel:
    """The generalized forces of the called effects on the odd modes of the beam.

    ``values`` holds every argument of the effects' generated terms (groups, η, θ0, ...)
    and ``omega_n``; ``psi_e`` is the engagement curvature (None: no engaged effect).
    """

    infos: Sequence[EffectInfo]
    values: Mapping[str, Any]
    modes: int = 1
    psi_e: float | None = None
    backend: str = "auto"
    panels: int = 2
    #: largest |K15 − G7| of a generalized force over the run, relative to the largest
    #: ∫|M̄ sin(kπξ)| dξ (a conservative estimate of the quadrature's relative error)
    max_quad_error: float = field(default=0.0, init=False)
    n_rhs: int = field(default=0, init=False)
    #: the most right-hand-side evaluations allowed (RhsBudgetExceeded beyond)
    rhs_budget: float = field(default=float("inf"), init=False)

    def domain(self) -> tuple[float, float]:
        """(lower, upper): the ψ range the active terms are defined on.  A term that uses
        the kinematics (``bounded_by_lock``) needs |ψ| < ψ_lock where it acts: an engaged
        term on the engaged side ψ ≥ ψ_e > 0 only, any other term on both sides."""
        lock = float(self.values.get("psi_lock", np.inf))
        lower, upper = -np.inf, np.inf
        for info in self.infos:
            if not info.bounded_by_lock:
                continue
            if info.engaged_only:
                if self.psi_e is not None and np.isfinite(self.psi_e):
                    upper = lock
            else:
                lower, upper = -lock, lock
        return lower, upper

    @property
    def clip(self) -> tuple[float, float] | None:
        """The ψ range the terms defined on both sides of zero see (None: no clipping)."""
        return self._clip

    def bounded_labels(self, lower_side: bool) -> list[str]:
        """The labels of the terms that bound ψ on that side (for a note)."""
        return [i.label for i in self.infos if i.bounded_by_lock
                and not (lower_side and i.engaged_only)]

    def span_extremes(self, a: np.ndarray) -> tuple[float, float]:
        """(min, max) of ψ(ξ) = Σ a_k sin(kπξ) over the half span, on the grid of the
        engagement brackets (exact at mid-span, where one mode has its extreme)."""
        psi = self._S_grid @ a
        return float(psi.min()), float(psi.max())

    def __post_init__(self) -> None:
        self.be = get_backend(self.backend)
        self.k = odd_modes(self.modes)
        self.c = np.asarray(call(self.be, "modal_force_factor", {}, k=self.k), float)
        self.kappa = np.asarray(call(self.be, "modal_kinetic_factor", {}, k=self.k), float)
        self.s_mid = np.sin(self.k * np.pi / 2)  # ψ at mid-span = s_mid · a
        self.omega_n = float(self.values["omega_n"])
        self.engaged_terms = any(i.engaged_only for i in self.infos)
        # a dissipated term odd in the rate but not proportional to it (a rate law not
        # linear in the rate) may have a kink at zero rate (|γ̇|^n, a yield stress)
        # and at rates of its own (a floor): the integrators restart where mid-span
        # ψ' = 0, where with one mode the whole span is at rest, so that no step straddles
        # it, and keep a tighter step tolerance (loads.ringdown.step_rtol)
        self.nonlinear_rate = any(i.dissipated and "psidot" in i.odd_in
                                  and "psidot" not in i.linear_in for i in self.infos)
        # one sample per eighth of the shortest half-wave brackets every engagement root
        # that is not a near-double root
        n = 16 * self.modes + 1
        self._grid = np.linspace(0.0, 0.5, n)
        self._C_grid = np.cos(np.pi * np.outer(self._grid, self.k))
        self._S_grid = np.sin(np.pi * np.outer(self._grid, self.k))
        # a term defined on both sides of zero only within the lock sees ψ clipped to it:
        # nothing changes inside, and a step's trial stages beyond the bound (the run
        # stops at the bound: loads/ringdown.py) stay finite instead of NaN
        lower, upper = self.domain()
        self._clip = ((lower * (1 - DOMAIN_MARGIN), upper * (1 - DOMAIN_MARGIN))
                      if np.isfinite(lower) else None)
        # the effects whose terms are functions of (ψ, ψ̇) alone (a model with state
        # integrates the others itself: numerics/vibration_state.py)
        self.term_infos = list(self.infos)
        self.set_panels(self.panels)

    # ------------------------------------------------------------ span quadrature
    def set_panels(self, panels: int) -> None:
        """Use ``panels`` equal fixed panels on [0, ½] (besides the engagement cuts)."""
        self.panels = int(panels)
        self._fixed = np.linspace(0.0, 0.5, self.panels + 1)
        self._plain = None

    def _newton(self, a, coef, lo, hi, glo, target, deriv: int):
        """Roots of Σ coef_k d^deriv/dξ^deriv sin(kπξ) = target in the brackets [lo, hi]
        (the sign at lo is glo's): safeguarded Newton, vectorized over the brackets."""
        kpi = np.pi * self.k
        fun = (np.sin, np.cos, lambda z: -np.sin(z))
        x = 0.5 * (lo + hi)
        for _ in range(60):
            arg = np.outer(x, kpi)
            f = fun[deriv](arg) @ (coef * kpi**deriv) - target
            df = fun[deriv + 1](arg) @ (coef * kpi ** (deriv + 1))
            same = (f > 0) == (glo > 0)
            lo, hi = np.where(same, x, lo), np.where(same, hi, x)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = x - f / df
            ok = np.isfinite(step) & (step >= lo) & (step <= hi)
            new = np.where(f == 0, x, np.where(ok, step, 0.5 * (lo + hi)))
            done = np.all(np.abs(new - x) <= 4e-16)
            x = new
            if done:
                break
        return x

    def _brackets(self, xs, g):
        pos = g > 0
        idx = np.flatnonzero(pos[:-1] != pos[1:])
        return xs[idx], xs[idx + 1], g[idx]

    def engagement_roots(self, a: np.ndarray) -> np.ndarray:
        """The roots in (0, ½) of ψ(ξ) = ψ_e (where the engagement boundary crosses).

        With several modes the extrema of ψ(ξ) are found first (roots of ψ' bracketed on
        a grid); between two of them ψ is monotone, so every root of ψ = ψ_e is
        bracketed, also two close ones near a tangency."""
        if not self.engaged_terms:
            return np.empty(0)
        pe = float(self.psi_e)
        xs = self._grid
        if self.modes > 1:
            gd = self._C_grid @ (np.pi * self.k * a)
            lo, hi, glo = self._brackets(xs, gd)
            if lo.size:
                ext = self._newton(a, a, lo, hi, glo, 0.0, 1)
                xs = np.sort(np.concatenate([xs, ext]))
        g = np.sin(np.pi * np.outer(xs, self.k)) @ a - pe
        if pe == 0.0:
            # ψ(0) = 0 at the support: the side of ψ_e just inside is the slope's
            g[0] = float(np.dot(self.k, a))
        lo, hi, glo = self._brackets(xs, g)
        if lo.size == 0:
            return np.empty(0)
        return self._newton(a, a, lo, hi, glo, pe, 0)

    def nodes(self, a: np.ndarray):
        """Kronrod nodes (panels × 15) and the K15 and G7 weights of the half span."""
        return self._layout(self.engagement_roots(a))[:3]

    def panel_bounds(self, roots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds of the fixed panels cut at ``roots``."""
        br = self._fixed if roots.size == 0 else np.unique(np.concatenate([self._fixed,
                                                                            roots]))
        lo, hi = br[:-1], br[1:]
        keep = hi > lo
        return lo[keep], hi[keep]

    def _layout(self, roots: np.ndarray):
        """(nodes, K15 weights, G7 weights, sin(kπξ) at the nodes) of the fixed panels cut
        at ``roots``; the uncut layout is kept, as most evaluations use it."""
        if roots.size == 0 and self._plain is not None:
            return self._plain
        lo, hi = self.panel_bounds(roots)
        half = 0.5 * (hi - lo)
        xi = (0.5 * (lo + hi))[:, None] + half[:, None] * KRONROD_NODES
        # flat (nodes × modes) sine table, weights flat over the nodes
        S = np.sin(np.pi * xi.reshape(-1, 1) * self.k)
        out = (xi, half[:, None] * KRONROD_WEIGHTS, half[:, None] * _G7_ON_15, S)
        if roots.size == 0:
            self._plain = out
        return out

    def _terms(self, psi: np.ndarray, psidot: np.ndarray):
        """(M̄ of every effect summed, its dissipated part) at the nodes; engaged terms are
        evaluated on the engaged nodes only."""
        total = np.zeros(psi.shape)
        diss = np.zeros(psi.shape)
        engaged = (psi >= self.psi_e) & (psi > 0) if self.engaged_terms else None
        idx = np.flatnonzero(engaged) if self.engaged_terms else None
        for info in self.term_infos:
            if info.engaged_only:
                if idx.size == 0:
                    continue
                term = np.asarray(call(self.be, info.moment, self.values, psi=psi[idx],
                                       psidot=psidot[idx]), float)
                total[idx] += term
                if info.dissipated:
                    diss[idx] += term
                continue
            at = psi
            if self._clip is not None and info.bounded_by_lock:
                at = np.clip(psi, *self._clip)
            term = np.asarray(call(self.be, info.moment, self.values, psi=at,
                                   psidot=psidot), float)
            total += term
            if info.dissipated:
                diss += term
        return total, diss

    def forces(self, a: np.ndarray, adot: np.ndarray):
        """(∫₀¹ M̄ sin(kπξ) dξ per mode, dissipated power ∫₀¹ M̄_diss ψ' dξ) at the state
        (a, a' = da/dτ), and the relative quadrature error estimate."""
        return self.forces_on(self._layout(self.engagement_roots(a)), a, adot)

    def forces_on(self, layout, a: np.ndarray, adot: np.ndarray):
        """:meth:`forces` on a given ``layout`` (of :meth:`_layout`)."""
        xi, wk, wg, S = layout
        psi = S @ a
        psip = S @ adot
        M, Md = self._terms(psi, self.omega_n * psip)
        F, rel = self.project(layout, M)
        power = 2.0 * float(wk.ravel() @ (Md * psip))
        return F, power, rel

    def project(self, layout, M: np.ndarray) -> tuple[np.ndarray, float]:
        """(∫₀¹ M sin(kπξ) dξ per mode by K15 on ``layout``, the largest |K15 − G7| of
        a mode relative to the largest ∫|M sin(kπξ)| dξ) of M at the layout's nodes."""
        _, wk, wg, S = layout
        MS = (M[:, None] * S).reshape(wk.shape + (self.modes,))
        fk = 2.0 * np.einsum("pn,pnm->pm", wk, MS)
        fg = 2.0 * np.einsum("pn,pnm->pm", wg, MS)
        err = np.abs(fk - fg).sum(axis=0)
        top = float((2.0 * (wk.ravel() @ np.abs(MS).reshape(-1, self.modes))).max())
        return fk.sum(axis=0), (float(err.max() / top) if top > 0 else 0.0)

    # ------------------------------------------------------------ ODE and energies
    def rhs(self, tau: float, y: np.ndarray) -> np.ndarray:
        """d/dτ of y = (a, a', D)."""
        m = self.modes
        a, adot = y[:m], y[m:2 * m]
        if self.n_rhs >= self.rhs_budget:
            raise RhsBudgetExceeded(tau, self.n_rhs)
        F, power, rel = self.forces(a, adot)
        self.n_rhs += 1
        if rel > self.max_quad_error:
            self.max_quad_error = rel
        out = np.empty_like(y)
        out[:m] = adot
        out[m:2 * m] = -self.c * F
        out[2 * m] = power
        return out

    def stored(self, a: np.ndarray) -> float:
        """∫₀¹ Ū(ψ) dξ: the stored energy of the called effects (engaged terms where
        engaged), in E_B I_B L_B/d²."""
        xi, wk, _, S = self._layout(self.engagement_roots(a))
        psi = S @ a
        u = np.zeros(psi.shape)
        engaged = (psi >= self.psi_e) & (psi > 0) if self.engaged_terms else None
        for info in self.term_infos:
            if not info.stored:
                continue
            term = np.asarray(call(self.be, info.energy, self.values, psi=psi), float)
            u = u + (np.where(engaged, term, 0.0) if info.engaged_only else term)
        return 2.0 * float(np.sum(wk * u.reshape(wk.shape)))

    def stored_state(self, y: np.ndarray) -> float:
        """The stored energy at the ODE's vector ``y`` (of its ψ amplitudes here)."""
        return self.stored(np.asarray(y[:self.modes], float))

    #: the integrator of its ODE (scipy's solve_ivp method)
    method = "DOP853"

    @property
    def companion_panels(self) -> int | None:
        """The fewest panels of the run that estimates this one's error at a tighter
        rtol (None: its own choice, as the K15 - G7 estimate holds the span quadrature to
        its tolerance during a run)."""
        return None

    def kinetic(self, adot: np.ndarray) -> float:
        """Σ κ_k a_k'² (a' = da/dτ), in E_B I_B L_B/d²."""
        return float(np.sum(self.kappa * adot**2))

    def size(self) -> int:
        """The length of the ODE's vector (a, a', D)."""
        return 2 * self.modes + 1

    def tolerances(self, amplitude: float, energy: float, step: float) -> np.ndarray:
        """Absolute tolerances of the vector: ``step`` × the amplitude for (a, a'), ×
        the energy for D."""
        atol = np.full(self.size(), step * amplitude)
        atol[2 * self.modes] = step * energy
        return atol

    def initial_state(self, amplitude: float) -> np.ndarray:
        """At rest in the first mode's shape with mid-span ψ = ``amplitude``."""
        y = np.zeros(self.size())
        y[0] = amplitude / self.s_mid[0]
        return y

    def choose_panels(self, amplitude: float, rtol: float, max_panels: int = 256) -> int:
        """The fewest fixed panels (doubling from the current count) whose error estimate
        meets ``rtol`` at rest at the amplitude and in motion through ψ = amplitude/√2."""
        m = self.modes
        a0 = self.initial_state(amplitude)[:m]
        states = [(a0, np.zeros(m)), (a0 / np.sqrt(2), -a0 / np.sqrt(2))]
        while True:
            worst = max(self.forces(a, ad)[2] for a, ad in states)
            if worst <= rtol or self.panels >= max_panels:
                return self.panels
            self.set_panels(2 * self.panels)


__all__ = ["ModalModel", "RhsBudgetExceeded", "odd_modes", "DOMAIN_MARGIN"]
