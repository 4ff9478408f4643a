"""Imposed curvature histories: a ramp at constant ψ̇ and a sine ψ = A sin(Ωt).

Each load knows ψ(t), ψ̇(t), when the scales engage (ψ = ψ_e) and the time windows in
which they are engaged, so integrals start at engagement and never cross the jump of the
Heaviside factor.  Ω_n = π² √(E_B I_B/(ρ_B A L_B⁴)) is built from the model's I_B
(b cancels: I_B/A = H²/12).  All functions broadcast over arrays of parameters.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def natural_frequency(E_B, H, rho_B, L_B, backend: str = "numpy"):
    """Ω_n [rad/s] of the unscaled beam: π² √(E_B I_B/(ρ_B A L_B⁴)), A = b H (the
    generated ``omega_n``, derived from the model's I_B; b cancels)."""
    from ..evaluators.backends import get_backend
    from ..evaluators.registry import call

    vals = {"E_B": E_B, "H": H, "rho_B": rho_B, "L_B": L_B}
    return call(get_backend(backend), "omega_n", {k: np.asarray(v, float)
                                                  for k, v in vals.items()})


@dataclass(frozen=True)
class Ramp:
    """ψ(t) = ψ̇ t from 0 to ψ_end (ψ̇ > 0)."""

    psidot: float
    psi_end: float

    @property
    def duration(self) -> float:
        return self.psi_end / self.psidot

    def psi(self, t):
        return self.psidot * np.asarray(t, float)

    def psidot_at(self, t):
        return np.full_like(np.asarray(t, float), self.psidot)

    def time_of(self, psi):
        """t at which the ramp reaches ψ (engagement time for ψ = ψ_e)."""
        return np.asarray(psi, float) / self.psidot

    def samples(self, points: int) -> np.ndarray:
        """ψ on ``points`` uniform samples from 0 to ψ_end (the published grid)."""
        return np.linspace(0.0, self.psi_end, points)


@dataclass(frozen=True)
class Sine:
    """ψ(t) = A sin(Ωt) over ``cycles`` whole periods T = 2π/Ω."""

    amplitude: float
    omega: float
    cycles: int = 1

    @property
    def period(self) -> float:
        return 2 * math.pi / self.omega

    @property
    def duration(self) -> float:
        return self.cycles * self.period

    def psi(self, t):
        return self.amplitude * np.sin(self.omega * np.asarray(t, float))

    def psidot_at(self, t):
        return self.amplitude * self.omega * np.cos(self.omega * np.asarray(t, float))

    def samples(self, points: int) -> np.ndarray:
        """t on ``points`` uniform samples over all cycles, both ends included."""
        return np.linspace(0.0, self.duration, points)

    def quarter(self) -> tuple[float, float]:
        """The first loading quarter, t ∈ [0, T/4] (ψ from 0 to A)."""
        return 0.0, self.period / 4

    def engagement_phase(self, psi_e):
        """Phase φ_e = asin(ψ_e/A) at which ψ first reaches ψ_e (ψ_e ≤ A)."""
        return engagement_phase(psi_e, self.amplitude)

    def engaged_windows(self, psi_e) -> list[tuple[float, float]]:
        """Time windows of engagement, one per cycle: [t_e, T/2 − t_e] + kT.

        For ψ < 0 no scale engages (θ < 0 ≤ θ0), so each cycle has one window.
        """
        phi_e = float(self.engagement_phase(psi_e))
        T = self.period
        return [(k * T + phi_e / self.omega, k * T + (math.pi - phi_e) / self.omega)
                for k in range(self.cycles)]


def engagement_phase(psi_e, amplitude):
    """φ_e = asin(ψ_e/A), clipped to π/2 when the scales engage only at the peak or never."""
    ratio = np.clip(np.asarray(psi_e, float) / np.asarray(amplitude, float), 0.0, 1.0)
    return np.arcsin(ratio)


def clip_to_windows(lo, hi, windows) -> tuple[np.ndarray, np.ndarray]:
    """Intersections of intervals [lo_i, hi_i] with disjoint windows: (lo, hi) arrays of
    shape (intervals, windows), empty overlaps returned with lo == hi."""
    lo = np.asarray(lo, float)[:, None]
    hi = np.asarray(hi, float)[:, None]
    w = np.asarray(windows, float).reshape(-1, 2)
    a = np.maximum(lo, w[None, :, 0])
    b = np.minimum(hi, w[None, :, 1])
    b = np.maximum(a, b)
    return a, b


__all__ = ["Ramp", "Sine", "natural_frequency", "engagement_phase", "clip_to_windows"]
