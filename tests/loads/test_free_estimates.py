"""A free vibration's error estimates of its peaks, amplitudes, ζ and frequencies bound
the true errors, and a run whose estimates miss their bound says so."""
from __future__ import annotations

import numpy as np
import pytest

import scalebeam_sym as sb
from scalebeam_sym.loads import ringdown_estimates as est

SCENE = {"effects": ["bending", "scales", "fluid"],
         "load": {"kind": "free", "amplitude": 0.15, "periods": 6}}


def _run(rtol, **kw):
    return sb.run(sb.Scene.from_dict({**SCENE, "rtol": rtol}), **kw)


def _true_errors(r, ref):
    s, t = r.scalars, ref.scalars
    out = {"peaks.t": np.abs(np.subtract(s["peaks"]["t"], t["peaks"]["t"])),
           "peaks.psi_mid": np.abs(np.subtract(s["peaks"]["psi_mid"], t["peaks"]["psi_mid"]))}
    for name in ("amplitude", "zeta", "frequency"):
        for sign in ("positive", "negative"):
            out[f"{name}.{sign}"] = np.abs(np.subtract(s[name][sign], t[name][sign]))
    return out


def _estimates(r):
    e = r.scalars["errors"]
    return {f"{k}.{part}": np.asarray(v, float) for k, parts in e.items()
            for part, v in parts.items()}


@pytest.mark.parametrize("rtol", [1e-6, 1e-8])
def test_the_estimates_bound_the_error_against_a_run_at_1e_12(rtol):
    r, ref = _run(rtol), _run(1e-12)
    true, bound = _true_errors(r, ref), _estimates(r)
    assert set(true) == set(bound)
    for k in true:
        # the reference's own error (~1e-12 of the scale) is below what is compared
        assert np.all(true[k] <= bound[k] + 1e-11 * np.max(np.abs(bound[k]) + 1e-300)), k
    assert r.scalars["converged"] is True


def test_an_estimate_from_a_companion_at_the_same_rtol_does_not_bound_the_error(monkeypatch):
    # the tamper check of the test above: a companion that is the run itself estimates 0
    monkeypatch.setattr(est, "COMPANION_RTOL_RATIO", 1.0)
    r, ref = _run(1e-6), _run(1e-12)
    true, bound = _true_errors(r, ref), _estimates(r)
    assert any(np.any(true[k] > bound[k]) for k in true)


def test_a_run_whose_estimates_miss_their_bound_is_not_converged_and_says_why(monkeypatch):
    # a safety factor of 1e4 puts every estimate past 10 rtol of its scale
    monkeypatch.setattr(est, "SAFETY", 1e4)
    r = _run(1e-8)
    assert r.scalars["converged"] is False
    assert r.scalars["error_estimate"] > 10 * 1e-8
    assert any("error estimates (from the same run at rtol/10) miss" in n for n in r.notes)


def test_bending_kelvin_voigt_and_the_film_keep_their_energy_balance_over_long_runs():
    # the documented length: any run within the budget; 400 periods here at the default
    # rtol, where a step tolerance of rtol itself drifted to about 140 rtol (bending)
    cases = [{"effects": ["bending"]},
             {"effects": ["bending", "kelvin_voigt"], "beam": {"tau_B": 1e-3}},
             {"effects": ["bending", "scales", "fluid"]}]
    for c in cases:
        r = sb.run(sb.Scene.from_dict({**c, "load": {"kind": "free", "periods": 400}}),
                   backend="c")
        assert r.scalars["energy_error"] <= 10 * r.meta["rtol"], c
        assert r.scalars["converged"] is True, (c, r.notes)
