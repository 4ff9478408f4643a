"""A design's and a comparison's repr and HTML (optimum, value, status; each mechanism's
loss factor at Ω_n) and the comparison's table as a DataFrame, value for value."""
from __future__ import annotations

import numpy as np
import pytest

import scalebeam_sym as sb


@pytest.fixture(scope="module")
def best():
    return sb.design("default", maximize="RED", vary={"theta0_deg": (5, 40)},
                     backend="numpy")


@pytest.fixture(scope="module")
def comparison():
    return sb.compare(backend="numpy")


def test_design_repr_and_html(best):
    text = repr(best)
    assert text.startswith("<DesignResult default: ramp, maximize RED")
    assert f"theta0_deg = {best.optimum['theta0_deg']:.6g}" in text
    assert f"RED = {best.values['RED']:.6g}" in text
    assert f"feasible = {best.feasible}" in text and f"converged = {best.converged}" in text
    assert len(text) < 400 and "<th>RED</th>" in best._repr_html_()
    assert "starts" in best.to_dict()


def test_comparison_repr_names_every_mechanism(comparison):
    text = repr(comparison)
    assert text.startswith(f"<Comparison {len(comparison.mechanisms)} mechanisms")
    for m in comparison.mechanisms:
        assert f"{m.label} = loss factor {m.loss_factor_at_n:.6g}" in text
    assert "amplitude = " in text and " rad (" in text and len(text) < 800
    h = comparison._repr_html_()
    assert h.count("<tr>") == len(comparison.mechanisms) + 3 and len(h) < 1024


def test_comparison_to_dataframe_is_its_table(comparison):
    pytest.importorskip("pandas")
    df = comparison.to_dataframe()
    assert list(df.columns) == ["mechanism", "axis", "x", "loss_factor", "tan_delta"]
    n = sum(len(m.omega_ratio) + len(m.amplitude) for m in comparison.mechanisms)
    assert len(df) == n
    for m in comparison.mechanisms:
        om = df[(df.mechanism == m.label) & (df.axis == "omega_ratio")]
        assert np.array_equal(om.x.to_numpy(), m.omega_ratio)
        assert np.array_equal(om.loss_factor.to_numpy(), m.loss_factor_omega)
        assert np.array_equal(om.tan_delta.to_numpy(), m.tan_delta_omega)
        am = df[(df.mechanism == m.label) & (df.axis == "amplitude")]
        assert np.array_equal(am.loss_factor.to_numpy(), m.loss_factor_amplitude)
        assert am.tan_delta.isna().all()
