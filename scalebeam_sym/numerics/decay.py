"""Decay of a ring-down: peaks, logarithmic decrement, damping ratio and frequency per cycle.

From the extrema of a signal (times and values, both signs; of each run of same-signed
extrema only the largest, so that the ripples of higher modes are not counted as cycles),
each cycle between two successive positive peaks p_i, p_{i+1} gives the logarithmic decrement δ = ln(p_i/p_{i+1}),
the damping ratio ζ = δ/√(4π² + δ²) (exact for a linear viscously damped oscillator), the
frequency 2π/(t_{i+1} − t_i) and the amplitude (p_i + p_{i+1})/2; the negative peaks
give the same from |values|.  For a linear oscillator the two agree; a stiffness that
differs between the signs of ψ makes them differ, and :func:`asymmetry` says by how much.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class CycleDecay:
    """Per-cycle decay of one sign's peaks (arrays of one entry per cycle)."""

    t: np.ndarray
    amplitude: np.ndarray
    log_decrement: np.ndarray
    zeta: np.ndarray
    frequency: np.ndarray

    def as_dict(self) -> dict:
        return {"t": self.t, "amplitude": self.amplitude, "log_decrement": self.log_decrement,
                "zeta": self.zeta, "frequency": self.frequency}


def zeta_from_decrement(delta) -> np.ndarray:
    """ζ = δ/√(4π² + δ²)."""
    delta = np.asarray(delta, float)
    return delta / np.sqrt(4 * np.pi**2 + delta**2)


def cycles(times, peaks) -> CycleDecay:
    """Per-cycle decay from successive peaks of one sign (values taken as |peaks|)."""
    t = np.asarray(times, float)
    p = np.abs(np.asarray(peaks, float))
    if t.size < 2:
        e = np.empty(0)
        return CycleDecay(e, e, e, e, e)
    delta = np.log(p[:-1] / p[1:])
    return CycleDecay(0.5 * (t[:-1] + t[1:]), 0.5 * (p[:-1] + p[1:]), delta,
                      zeta_from_decrement(delta), 2 * np.pi / np.diff(t))


def principal_extrema(times, values):
    """(times, values) of the largest |extremum| of every run of same-signed extrema: the
    turning points of the fundamental, without the ripples of the higher modes."""
    t = np.asarray(times, float)
    v = np.asarray(values, float)
    if v.size == 0:
        return t, v
    sign = np.sign(v)
    starts = np.flatnonzero(np.concatenate([[True], sign[1:] != sign[:-1]]))
    ends = np.append(starts[1:], v.size)
    pick = np.array([s + int(np.argmax(np.abs(v[s:e]))) for s, e in zip(starts, ends)])
    return t[pick], v[pick]


def split_peaks(times, values):
    """(times, values) of the positive and of the negative principal extrema."""
    t, v = principal_extrema(times, values)
    pos, neg = v > 0, v < 0
    return (t[pos], v[pos]), (t[neg], v[neg])


def asymmetry(positive: CycleDecay, negative: CycleDecay) -> dict:
    """How the two signs' decay differs: the ratio of their mean ζ and of their mean
    frequency over the cycles both have, and the ratio of the first negative to the first
    positive peak amplitude."""
    n = min(positive.zeta.size, negative.zeta.size)
    if n == 0:
        return {"zeta_ratio": None, "zeta_relative_difference": None, "frequency_ratio": None}
    zp, zn = float(np.mean(positive.zeta[:n])), float(np.mean(negative.zeta[:n]))
    fp, fn = float(np.mean(positive.frequency[:n])), float(np.mean(negative.frequency[:n]))
    ratio = zn / zp if zp != 0 else None
    return {"zeta_positive_mean": zp, "zeta_negative_mean": zn,
            "zeta_ratio": ratio,
            "zeta_relative_difference": (zn - zp) / zp if zp != 0 else None,
            "frequency_ratio": fn / fp if fp else None}


__all__ = ["CycleDecay", "cycles", "split_peaks", "principal_extrema", "asymmetry", "zeta_from_decrement"]
