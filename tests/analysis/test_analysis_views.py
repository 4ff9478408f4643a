"""A fit's and the sensitivities' repr and HTML (estimates ± errors with units, RMS,
elasticities) and their tables as DataFrames, value for value."""
from __future__ import annotations

import numpy as np
import pytest

import scalebeam_sym as sb


@pytest.fixture(scope="module")
def fitted():
    r = sb.run("ramp_carreau", backend="numpy")
    data = {"psi": r.psi[::10], "Mbar": r.Mbar[::10] * 1.01}
    return sb.fit("ramp_carreau", data, free=["m"], start={"m": 1.2}, backend="numpy")


@pytest.fixture(scope="module")
def sens():
    return sb.sensitivities("default", backend="numpy")


def test_fit_repr_and_html(fitted):
    text = repr(fitted)
    assert text.startswith("<FitResult ramp_carreau: fit of m")
    assert (f"m = {fitted.estimates['m']:.6g} ± {fitted.standard_errors['m']:.6g}"
            in text)
    assert f"residual_rms = {fitted.residual_rms:.6g}" in text
    assert "points = 10" in text and "backend = numpy" in text
    assert f"converged = {fitted.converged}" in text and len(text) < 400
    h = fitted._repr_html_()
    assert "<th>m</th>" in h and "&lt;FitResult" not in h and len(h) < 1024


def test_fit_to_dataframe_is_data_fitted_residuals(fitted):
    pytest.importorskip("pandas")
    df = fitted.to_dataframe()
    assert list(df.columns) == [*fitted.data, "fitted", "residuals", "normalized_residuals"]
    for k, v in fitted.data.items():
        assert np.array_equal(df[k].to_numpy(), np.asarray(v, float))
    assert np.array_equal(df["fitted"].to_numpy(), np.asarray(fitted.fitted))
    assert np.array_equal(df["residuals"].to_numpy(), np.asarray(fitted.residuals))
    assert np.array_equal(df["normalized_residuals"].to_numpy(),
                          np.asarray(fitted.normalized_residuals))


def test_fit_to_dict_is_unchanged(fitted):
    assert set(fitted.to_dict()) == set(fitted.__dict__)


def test_sensitivities_repr_names_the_largest_elasticities(sens):
    text = repr(sens)
    assert text.startswith("<Sensitivities default: ramp")
    assert f"RED = {sens.values['RED']:.6g}" in text
    el = sens.elasticities
    top = max(el, key=lambda n: abs(el[n]["RED"] or 0))
    assert f"{top} {el[top]['RED']:.6g}" in text
    assert f"inputs = {len(sens.inputs)}" in text and "converged = True" in text
    assert len(text) < 500 and "<th>RED</th>" in sens._repr_html_()


def test_sensitivities_to_dataframe_by_input(sens):
    pytest.importorskip("pandas")
    df = sens.to_dataframe()
    assert list(df.index) == list(sens.inputs)
    for n in sens.inputs:
        assert df.loc[n, "unit"] == sens.inputs[n]["unit"]
        for q in sens.values:
            assert df.loc[n, f"d{q}"] == sens.sensitivities[n][q]
