"""Periodic orbits of a forced flow with a relaxing state (a film's memory, its structure at the span's nodes): the state slaved to the mechanical start.

The flow's vector is x = (z, s): z the mechanical state (a, a'), s the state of the
effect at every node (hundreds of numbers).  Shooting on all of x would difference the
flow map in each of them for every Jacobian.  Instead the state is solved for at each
mechanical start: S(z, r) is the state the period returns with z held as its start,

    s = s_T(z, s, r),

and the periodic orbits are the fixed points of the reduced map P(z, r) = z_T(z, S(z, r))
of size 2 × modes, on which numerics/periodic.py shoots and continues unchanged.

*Exact, not approximate*: a fixed point of P with s = S(z) returns both z and s, so it is
a periodic orbit of the full flow, and a periodic orbit (z, s) of the full flow has
s = S(z) where S is unique (the state relaxes: its map at fixed z is a contraction).
With the full monodromy J = [[A, B], [C, D]] (A = ∂z_T/∂z, D = ∂s_T/∂s, ...), P's
monodromy is the Schur complement A + B (I − D)⁻¹ C, and det(J − I) = det(D − I) ·
det(∂P/∂z − I) with det(D − I) ≠ 0: P has the multiplier 1 exactly where the full
flow has it, so its folds are the flow's and a stability lost through +1 is seen at the
same point.  The state's own multipliers (those of D, the relaxation over one period)
are inside the unit circle; the others of P agree with the flow's near +1.

*Solving S*: cycles of the full flow at fixed z.  Each component of s is scaled by the
secant of its own residual g = s_T − s over the first two cycles, 1/(1 − slope) (exact
where s_T is affine in s and each node's state ends by its own start: the state's rates
are linear in it, τ' = (μγ̇ − τ)/λ, λ_s' = (1 − λ_s)/t_b − k_b|γ̇|λ_s), and the scaled
steps are mixed by Anderson's acceleration, which takes out the rest: the nodes couple
through the beam's motion, a few integrals over the span, so the coupling has a low
rank.  A residual that grows tenfold restarts with plain cycles, which converge as the
state relaxes.  The last start is kept as the next call's first guess, so differences
of P near a point settle in one to three cycles.  S is solved until |g| is below
``tol`` per component: P is then good to the integration's own error.
"""
from __future__ import annotations

from typing import Any, Callable

import numpy as np

from .periodic import FlowFailed

FullFlow = Callable[[np.ndarray, float], "tuple[np.ndarray, Any]"]

#: cycles of the flow at one mechanical start before S counts as not found: the secant
#: settles an affine map in two, a state that relaxes by 0.9 a period in a plain cycle
#: needs about 170 for 1e-8 (the secant is what makes that affordable)
MAX_STATE_CYCLES = 40
#: the secant's slope of s_T in s kept within (LOWEST_SLOPE, HIGHEST_SLOPE): a state that
#: relaxes ends between 0 and its start's whole value (slightly below 0 where the beam's
#: motion feeds back); outside, a plain cycle
LOWEST_SLOPE, HIGHEST_SLOPE = -0.5, 0.999
#: a component's slope is measured from two starts this many tolerances apart or more
SLOPE_SPAN = 100.0
#: past steps Anderson's mixing combines (the beam couples the nodes through a few
#: integrals over the span: the coupling has about that rank)
MEMORY = 6
#: a residual this many times the smallest so far restarts with plain cycles
RESTART_GROWTH = 10.0


class SlavedFlow:
    """The reduced flow map P(z, r) = z_T(z, S(z, r)) of a ``full`` flow map
    ``full(x, r) -> (x_T, extra)`` on x = (z, s), z of size ``nz``; ``tol`` the
    largest |s_T − s| of each state component at which S counts as solved, ``start`` the
    first guess of S (the state at rest).  ``extra`` gains ``state_cycles``, the cycles
    S took."""

    def __init__(self, full: FullFlow, nz: int, tol: np.ndarray, start: np.ndarray,
                 max_cycles: int = MAX_STATE_CYCLES):
        self.full, self.nz = full, int(nz)
        self.tol = np.asarray(tol, float)
        self._guess = np.asarray(start, float).copy()
        self.max_cycles = int(max_cycles)
        #: cycles of the full flow over all calls
        self.cycles = 0

    @property
    def state(self) -> np.ndarray:
        """The state S of the last call (the orbit's state after a converged point): the
        next call's first guess."""
        return self._guess.copy()

    def __call__(self, z: np.ndarray, r: float):
        nz = self.nz
        z = np.asarray(z, float)
        s = self._guess.copy()
        scale = None  # the secant's 1/(1 - slope) per component, from the first two cycles
        last = None
        hist_s: list[np.ndarray] = []
        hist_f: list[np.ndarray] = []
        best = worst = np.inf
        for k in range(1, self.max_cycles + 1):
            xT, extra = self.full(np.concatenate([z, s]), r)
            self.cycles += 1
            g = xT[nz:] - s
            if not np.all(np.isfinite(g)):
                raise FlowFailed("the state after one period is not finite")
            worst = float(np.max(np.abs(g) / self.tol))
            if worst <= 1.0:
                self._guess = s
                return xT[:nz], {**extra, "state_cycles": k}
            if scale is None and last is not None:
                ds, dg = s - last[0], g - last[1]
                with np.errstate(divide="ignore", invalid="ignore"):
                    slope = 1.0 + dg / ds  # of s_T in s
                ok = (np.abs(ds) > SLOPE_SPAN * self.tol) & np.isfinite(slope)
                slope = np.clip(np.where(ok, slope, 0.0), LOWEST_SLOPE, HIGHEST_SLOPE)
                scale = 1.0 / (1.0 - slope)
            if worst > RESTART_GROWTH * best:
                # the accelerated steps went astray: plain cycles from here (the state
                # relaxes, so they converge)
                scale, hist_s, hist_f = np.ones_like(s), [], []
            best = min(best, worst)
            f = g if scale is None else scale * g
            last = (s, g)
            step = f
            if hist_s:
                # Anderson's mixing of the last steps (Walker & Ni 2011): the combination
                # of the past residual changes that best cancels this residual
                dS = np.array([s - h for h in hist_s]).T
                dF = np.array([f - h for h in hist_f]).T
                gamma = np.linalg.lstsq(dF, f, rcond=None)[0]
                step = f - (dS + dF) @ gamma
            hist_s, hist_f = ([s] + hist_s)[:MEMORY], ([f] + hist_f)[:MEMORY]
            s = s + step
        raise FlowFailed(f"the film's state did not repeat within {self.max_cycles} "
                         f"periods at this start (|s_T - s| {worst:.3g} times its "
                         "tolerance)")


__all__ = ["SlavedFlow", "MAX_STATE_CYCLES"]
