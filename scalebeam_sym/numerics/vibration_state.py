"""Free vibration with an effect that has state (a film's memory, its structure).

The state lives at the material points of the half span: the Kronrod nodes of the fixed
panels (numerics/vibration.py), which do not move with the engagement boundary.  Each
node's state follows the effect's generated rates (registry.MemoryInfo) at the node's
own ψ and ψ̇; where the node is disengaged the film is not sheared (ψ̇ = 0 in its rates)
and its state relaxes.  In τ = Ω_n t the ODE's vector is (a, a', D, state per node), D
the dissipated energy, so that kinetic + stored (beam, scales, film) + D = initial is
the run's check.

The effect's moment, stored energy and dissipation are integrated over the same layout
as the stateless terms: the fixed panels cut at the engagement roots, so no panel
straddles the moment's jump.  A cut piece of a panel has nodes that are not material
points: its state is the polynomial through the INTERPOLATION_NODES fixed nodes nearest
to it on its own side of the boundary (the state is smooth on each side: the film
engages and disengages along the moving boundary, where its stress is continuous and its
profile kinked).  The span's error is estimated by the caller from a run with twice the
panels (loads/ringdown.py), as the G7 estimate does not see the interpolation.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..evaluators.registry import EffectInfo, MemoryInfo
from .memory import ATOL_SHARE, StateTerms
from .memory_paths import path_scales
from .vibration import DOMAIN_MARGIN, ModalModel, RhsBudgetExceeded

#: fixed nodes the state of a cut piece of a panel is interpolated from (the nearest on
#: its side of the engagement boundary): degree 7, the rule's G7 order
INTERPOLATION_NODES = 8
#: the state's shortest time times Ω_n below which the run is stiff (the state relaxes
#: within a hundredth of a radian of the vibration): an implicit integrator takes it
STIFF_DEBORAH = 1e-2


def state_effect(infos, values: Mapping[str, Any]) -> EffectInfo | None:
    """The effect that has state at ``values`` (None: none has)."""
    return next((i for i in infos if i.memory is not None and i.memory.active(values)),
                None)


@dataclass
class StateModalModel(ModalModel):
    """A :class:`ModalModel` whose effect with state carries it at the span's nodes."""

    #: the model's Deborah number λΩ_n (its state's shortest time times Ω_n)
    deborah: float = field(default=0.0, init=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        info = state_effect(self.infos, self.values)
        if info is None:
            raise ValueError("StateModalModel: no effect has state at these values")
        self.state_info = info
        self.form: MemoryInfo = info.memory.at(self.values)
        self.terms = StateTerms(self.be, self.form, self.values)
        self.ns = self.terms.n
        self.term_infos = [i for i in self.infos if i is not info]
        self.deborah = self.form.time(self.values) * self.omega_n
        #: whether a cut panel's state was interpolated during the run (more panels then
        #: make it finer; see loads/ringdown.py)
        self.interpolated = False

    @property
    def method(self) -> str:
        """Radau where the state relaxes much faster than the beam swings (stiff),
        else DOP853."""
        return "Radau" if self.deborah < STIFF_DEBORAH else "DOP853"

    @property
    def companion_panels(self) -> int:
        # the G7 estimate does not see the state's interpolation on cut panels: the
        # companion run has twice the panels, so that its difference covers it
        return 2 * self.panels

    # ------------------------------------------------------------ the state vector
    @property
    def nodes_count(self) -> int:
        return 15 * self.panels

    def size(self) -> int:
        return 2 * self.modes + 1 + self.ns * self.nodes_count

    def state_of(self, y: np.ndarray) -> np.ndarray:
        """The state at the fixed nodes, (state variables × nodes)."""
        return np.asarray(y[2 * self.modes + 1:], float).reshape(self.ns, self.nodes_count)

    def initial_state(self, amplitude: float) -> np.ndarray:
        """At rest in the first mode's shape, the state at rest at every node."""
        y = np.zeros(self.size())
        y[0] = amplitude / self.s_mid[0]
        y[2 * self.modes + 1:] = np.repeat(np.asarray(self.form.initial, float),
                                           self.nodes_count)
        return y

    def state_scales(self, amplitude: float) -> np.ndarray:
        """The scale of each state variable over a swing of ``amplitude`` (its rate from
        rest at the peak rate A Ω_n over a period, or its start: memory_paths.path_scales)."""
        psi = np.linspace(0.0, abs(amplitude), 9)
        scale, _ = path_scales(self.be, self.form, self.values, psi, abs(amplitude) * self.omega_n,
                           2 * np.pi / self.omega_n)
        return scale

    def tolerances(self, amplitude: float, energy: float, step: float) -> np.ndarray:
        """Absolute tolerances of the vector: the amplitude for (a, a'), the energy for D,
        a share of each state variable's scale (memory.ATOL_SHARE) for the state."""
        m = self.modes
        atol = np.empty(self.size())
        atol[:2 * m] = step * amplitude
        atol[2 * m] = step * energy
        atol[2 * m + 1:] = np.repeat(ATOL_SHARE * step * self.state_scales(amplitude),
                                     self.nodes_count)
        return atol

    # ------------------------------------------------------------ span terms
    def _engaged(self, psi: np.ndarray) -> np.ndarray:
        if not self.state_info.engaged_only:
            return np.ones(psi.shape, bool)
        return (psi >= self.psi_e) & (psi > 0)

    def _where(self, psi: np.ndarray, engaged: np.ndarray) -> np.ndarray:
        """The ψ the effect's function sees: its own where engaged; where disengaged
        (the film not sheared, its moment 0) clipped into the kinematics' domain, which
        a swing beyond the lock on the side the effect never engages leaves (its state's
        rates are then those of a film at rest, defined there)."""
        if not self.state_info.bounded_by_lock:
            return psi
        lock = float(self.values.get("psi_lock", np.inf)) * (1 - DOMAIN_MARGIN)
        return np.where(engaged, psi, np.clip(psi, -lock, lock))

    def _state_on(self, layout, roots: np.ndarray, st: np.ndarray) -> np.ndarray:
        """The state at the nodes of ``layout`` (the fixed panels cut at ``roots``): the
        fixed nodes' own where a panel is uncut, interpolated on a cut piece."""
        if roots.size == 0:
            return st
        xi = layout[0]
        fixed = self._fixed
        xf = self._layout(np.empty(0))[0].ravel()
        lo, hi = self.panel_bounds(roots)
        centre = 0.5 * (lo + hi)
        cuts = np.concatenate([[0.0], np.sort(roots), [0.5]])
        out = np.empty((self.ns, xi.size))
        for p in range(xi.shape[0]):
            sl = slice(15 * p, 15 * (p + 1))
            j = int(np.searchsorted(fixed, centre[p], side="right")) - 1
            if lo[p] == fixed[j] and hi[p] == fixed[j + 1]:
                out[:, sl] = st[:, 15 * j:15 * (j + 1)]
                continue
            r = int(np.searchsorted(cuts, centre[p], side="right")) - 1
            inside = np.flatnonzero((xf > cuts[r]) & (xf < cuts[r + 1]))
            if inside.size == 0:  # a side thinner than a node's gap: the nearest nodes
                inside = np.arange(xf.size)
            near = inside[np.argsort(np.abs(xf[inside] - centre[p]),
                                     kind="stable")[:INTERPOLATION_NODES]]
            out[:, sl] = st[:, near] @ _lagrange(xf[near], xi[p]).T
            self.interpolated = True
        return out

    def state_forces(self, layout, roots, a, adot, st):
        """(generalized forces, dissipated power per τ, relative G7 estimate, the
        state's rates at the fixed nodes where the layout is uncut, else None) of the
        effect with state on ``layout``."""
        _, wk, _, S = layout
        psi = S @ a
        rate = self.omega_n * (S @ adot)
        eng = self._engaged(psi)
        sc = self._state_on(layout, roots, st)
        rates, at = self.terms(self._where(psi, eng), np.where(eng, rate, 0.0), sc)
        M = np.where(eng, np.asarray(at[self.form.moment], float), 0.0)
        F, rel = self.project(layout, M)
        diss = np.broadcast_to(np.asarray(at[self.form.dissipation], float), psi.shape)
        power = 2.0 * float(wk.ravel() @ diss) / self.omega_n
        # uncut, the layout's nodes are the fixed ones: their rates are the state's
        return F, power, rel, rates if roots.size == 0 else None

    def rhs(self, tau: float, y: np.ndarray) -> np.ndarray:
        """d/dτ of y = (a, a', D, state at the fixed nodes)."""
        m = self.modes
        a, adot = y[:m], y[m:2 * m]
        if self.n_rhs >= self.rhs_budget:
            raise RhsBudgetExceeded(tau, self.n_rhs)
        roots = self.engagement_roots(a)
        layout = self._layout(roots)
        F, power, rel = self.forces_on(layout, a, adot)
        st = self.state_of(y)
        Fs, Ps, rels, rates = self.state_forces(layout, roots, a, adot, st)
        self.n_rhs += 1
        self.max_quad_error = max(self.max_quad_error, rel, rels)
        plain = self._layout(np.empty(0))
        psi_f = plain[3] @ a
        if rates is None:
            rate_f = self.omega_n * (plain[3] @ adot)
            eng_f = self._engaged(psi_f)
            rates, _ = self.terms(self._where(psi_f, eng_f), np.where(eng_f, rate_f, 0.0),
                                  st)
        out = np.empty_like(y)
        out[:m] = adot
        out[m:2 * m] = -self.c * (F + Fs)
        out[2 * m] = power + Ps
        out[2 * m + 1:] = np.concatenate([np.broadcast_to(np.asarray(r, float),
                                                          psi_f.shape) for r in rates]
                                         ) / self.omega_n
        return out

    def film_stored(self, y: np.ndarray) -> float:
        """The effect's stored energy over the span at ``y`` (E_B I_B L_B/d²)."""
        m = self.modes
        a = np.asarray(y[:m], float)
        roots = self.engagement_roots(a)
        layout = self._layout(roots)
        _, wk, _, S = layout
        psi = S @ a
        sc = self._state_on(layout, roots, self.state_of(y))
        _, at = self.terms(self._where(psi, self._engaged(psi)), np.zeros(psi.shape), sc)
        u = np.broadcast_to(np.asarray(at[self.form.stored], float), psi.shape)
        return 2.0 * float(wk.ravel() @ u)

    def stored_state(self, y: np.ndarray) -> float:
        """The stored energy of every effect at ``y``: the beam's and scales' (of ψ) and
        the effect's with state."""
        return self.stored(np.asarray(y[:self.modes], float)) + self.film_stored(y)


def _lagrange(xs: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The Lagrange basis of the distinct nodes ``xs`` at the points ``at`` (points ×
    nodes), in the barycentric form; a point on a node gets that node's row."""
    d = xs[:, None] - xs[None, :]
    np.fill_diagonal(d, 1.0)
    w = 1.0 / np.prod(d, axis=1)
    diff = at[:, None] - xs[None, :]
    hit = diff == 0.0
    diff = np.where(hit, 1.0, diff)
    out = np.prod(diff, axis=1, keepdims=True) * w / diff
    rows = hit.any(axis=1)
    out[rows] = hit[rows]
    return out


__all__ = ["StateModalModel", "state_effect", "INTERPOLATION_NODES", "STIFF_DEBORAH"]
