"""Error estimates of a ring-down's peaks and cycles, from a companion run.

The same ring-down at rtol/COMPANION_RTOL_RATIO gives, by its difference, an estimate of
the run's error in every peak and in the amplitude, ζ and frequency of every cycle; the
estimates are judged as the energy balance is, against ENERGY_ERROR_FACTOR x rtol.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..numerics import decay
from .ringdown import ENERGY_ERROR_FACTOR, ring_down


#: the companion run that estimates the errors runs at rtol/COMPANION_RTOL_RATIO
COMPANION_RTOL_RATIO = 10.0
#: an estimate is SAFETY x |run − companion|: the companion's own error is about a tenth
#: of the run's (DOP853's error is proportional to rtol; measured 0.08 to 0.12 on the
#: built-in scenes), so the run's true error is at most 1.1 x the difference; 2 bounds it
#: while the companion's error is below half of the run's
SAFETY = 2.0


@dataclass
class Estimates:
    """Error estimates of a ring-down's peaks and cycles, and the verdict on them."""

    errors: dict[str, dict[str, np.ndarray]]
    #: the largest estimate relative to its scale (see :func:`companion_estimates`)
    worst: float
    met: bool
    notes: list[str]


def companion_estimates(scene, v: Mapping[str, Any], backend, rd, pos, neg) -> Estimates:
    """Error estimates of the peaks (t, ψ), and per cycle of the amplitude, ζ and the
    frequency: SAFETY x the largest difference over the run from the same ring-down at
    rtol/10 (one bound for every entry of a quantity).  Judged as
    the energy balance is (a global error of an ODE run): within ENERGY_ERROR_FACTOR x
    rtol of its scale, which is T_n for a time, the initial amplitude for ψ, the value
    itself for a frequency, and 1 (critical damping) for ζ, which may be 0."""
    comp = ring_down(scene, v, backend, rtol=scene.rtol / COMPANION_RTOL_RATIO, samples=2,
                     panels=rd.model.companion_panels)
    T, A = float(v["T_n"]), float(v["amplitude"])
    bound = ENERGY_ERROR_FACTOR * scene.rtol
    if comp.peak_t.size != rd.peak_t.size:
        inf = {"t": np.full(rd.peak_t.size, np.inf), "psi_mid": np.full(rd.peak_t.size,
                                                                         np.inf)}
        errs = {"peaks": inf}
        for name in ("amplitude", "zeta", "frequency"):
            errs[name] = {s: np.full(getattr(c, name).size, np.inf)
                          for s, c in (("positive", pos), ("negative", neg))}
        return Estimates(errs, np.inf, False, [
            f"the peaks are not resolved: the same run at rtol/{COMPANION_RTOL_RATIO:g} "
            f"finds {comp.peak_t.size} extrema, this one {rd.peak_t.size} (a smaller rtol "
            "resolves them)"])
    (tp, vp), (tn, vn) = decay.split_peaks(comp.peak_t, comp.peak_psi)
    cpos, cneg = decay.cycles(tp, vp), decay.cycles(tn, vn)
    errs = {"peaks": {"t": _grown(rd.peak_t - comp.peak_t),
                      "psi_mid": _grown(rd.peak_psi - comp.peak_psi)}}
    scaled: dict[str, float] = {
        "peak times": _worst(errs["peaks"]["t"], T),
        "peaks": _worst(errs["peaks"]["psi_mid"], A)}
    for name in ("amplitude", "zeta", "frequency"):
        errs[name] = {}
        for sign, c, cc in (("positive", pos, cpos), ("negative", neg, cneg)):
            e = _grown(getattr(c, name) - getattr(cc, name))
            errs[name][sign] = e
            scale = (A if name == "amplitude" else 1.0 if name == "zeta"
                     else np.abs(getattr(c, name)))
            scaled[f"{name} ({sign})"] = _worst(e, scale)
    worst = max(scaled.values()) if scaled else 0.0
    misses = [f"{k} {x:.2g}" for k, x in scaled.items() if not x <= bound]
    notes = [] if not misses else [
        f"error estimates (from the same run at rtol/{COMPANION_RTOL_RATIO:g}) miss "
        f"{ENERGY_ERROR_FACTOR:g} rtol = {bound:.3g} of their scale: "
        + ", ".join(misses) + " (a smaller rtol meets them)"]
    return Estimates(errs, worst, not misses, notes)


def _grown(diff: np.ndarray) -> np.ndarray:
    """SAFETY x the largest |difference| of the run, for every entry: the difference at
    one peak or cycle may cancel by chance where the error does not (seen at single
    entries, by factors of 5, also at the first), so one bound serves the whole run."""
    d = np.abs(np.asarray(diff, float))
    return np.full(d.shape, SAFETY * float(d.max())) if d.size else d


def _worst(err: np.ndarray, scale) -> float:
    """The largest err/scale (0 for none; inf for a non-finite one)."""
    err = np.asarray(err, float)
    if err.size == 0:
        return 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        r = err / np.maximum(np.asarray(scale, float), 1e-300)
    return float(np.max(r)) if np.all(np.isfinite(r)) else float("inf")


__all__ = ["Estimates", "companion_estimates", "COMPANION_RTOL_RATIO", "SAFETY"]
