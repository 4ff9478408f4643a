"""A sine run judges each damping measure's error against the size it is a part of: a
first-harmonic component against the harmonic, tan δ against sqrt(1 + tan²δ), so an
elastic cycle (the scales never engage: M_loss and tan δ zero to rounding) is converged
with an estimate below rtol, and a real shortfall still fails."""
import dataclasses
import math

import numpy as np
import pytest

import scalebeam_sym as sb
from scalebeam_sym.numerics.damping import judged_scale

NEVER = {"effects": ["bending", "scales", "fluid"], "scales": {"theta0_deg": 60.0},
         "load": {"kind": "sine", "omega_ratio": 1.0}}


def test_judged_scales():
    v = {"M_storage": 3.0, "M_loss": 4.0, "tan_delta": 4.0 / 3.0, "W_cycle": -2.0}
    assert judged_scale("M_loss", v) == judged_scale("M_storage", v) == 5.0
    assert judged_scale("tan_delta", v) == pytest.approx(math.sqrt(1 + 16 / 9), rel=1e-15)
    assert judged_scale("W_cycle", v) == 2.0
    assert judged_scale("M_loss", {"M_storage": 1.0, "M_loss": 0.0}) == 1.0


def test_an_elastic_cycle_is_converged_with_its_estimate_below_rtol():
    r = sb.run(NEVER, backend="numpy")
    assert r.scalars["M_loss"] == 0.0 and r.scalars["errors"]["M_loss"] > 0.0  # rounding
    assert r.scalars["converged"] is True
    assert r.scalars["error_estimate"] <= r.meta["rtol"]
    assert not any("did not meet" in n for n in r.notes)


def test_a_shortfall_against_the_harmonic_still_fails(monkeypatch):
    # the same cycle with the harmonic's error estimates inflated past rtol of its size:
    # the judgement must refuse it (the rule is not "a zero value always passes")
    from scalebeam_sym.numerics import damping

    real = damping.harmonic

    def inflated(*a, **kw):
        h = real(*a, **kw)
        big = np.asarray(h.M_storage, float) * 1e-6
        return dataclasses.replace(h, M_loss_error=big)

    monkeypatch.setattr(damping, "harmonic", inflated)
    r = sb.run(NEVER, backend="numpy")
    assert r.scalars["converged"] is False
    assert r.scalars["error_estimate"] >= 1e-6 * 0.99


def test_the_scales_are_finite_for_extreme_values():
    big = {"M_storage": 1e-300, "M_loss": 1e300, "tan_delta": 1e300}
    assert judged_scale("tan_delta", big) == 1e300
    assert judged_scale("M_loss", big) == 1e300


def test_a_sweep_judges_the_measures_as_the_run_does(monkeypatch):
    # the same elastic cycle in a sweep: converged like the run; and with the harmonic's
    # error inflated, not converged at any point, like the run
    from scalebeam_sym.numerics import damping

    vary = {"eta": np.linspace(4.5, 5.5, 3)}
    assert sb.sweep(NEVER, vary, backend="numpy").results["converged"].all()
    real = damping.harmonic
    monkeypatch.setattr(damping, "harmonic", lambda *a, **kw: dataclasses.replace(
        real(*a, **kw), M_loss_error=np.asarray(real(*a, **kw).M_storage, float) * 1e-6))
    assert not sb.sweep(NEVER, vary, backend="numpy").results["converged"].any()


def test_the_scales_work_on_arrays():
    v = {"M_storage": np.array([3.0, 1.0]), "M_loss": np.array([4.0, 0.0])}
    np.testing.assert_array_equal(judged_scale("M_loss", v), [5.0, 1.0])
