"""The figure of a fit: the model above the data and in the legend, residuals in σ, the
axes of what was fitted (M̄ against ψ̄, or peaks against t)."""
from __future__ import annotations

import numpy as np
import pytest

import scalebeam_sym as sb
from scalebeam_sym.plot.fit import fit_figure


def _loop_fit(sigma=None):
    s = sb.Scene.load("sine")
    loop = sb.run(s).tables["loop"]
    data = {k: np.asarray(loop[k], float) for k in ("psi", "psidot", "Mbar")}
    if sigma is not None:
        rng = np.random.default_rng(1)
        data["Mbar"] = data["Mbar"] + sigma * rng.standard_normal(data["psi"].size)
        data["sigma"] = np.full(data["psi"].size, sigma)
    return sb.fit(s, data, free=["mu0"], start={"mu0": 1.5})


def _lines(ax, prefix):
    return [ln for ln in ax.get_lines() if ln.get_label().startswith(prefix)]


def test_a_loops_figure_draws_the_fit_above_the_data_and_residuals_in_sigma():
    r = _loop_fit(sigma=1e-3)
    fig = fit_figure(r)
    top, bottom = fig.axes
    data, fits = _lines(top, "data"), _lines(top, "fit")
    assert len(data) == len(fits) == 1  # a loop is one curve, not one per rate
    assert fits[0].get_zorder() > data[0].get_zorder()
    assert {"data, a loop", "fit, a loop"} <= {t.get_text() for t in top.get_legend().texts}
    assert "sigma" in bottom.get_ylabel() and "psi" in bottom.get_xlabel()
    # the residual panel shows (fit - data)/sigma: the weighted residuals
    shown = np.concatenate([ln.get_ydata() for ln in bottom.get_lines()
                            if ln.get_linestyle() == "None"])
    np.testing.assert_allclose(np.sort(shown), np.sort(np.asarray(r.residuals) / 1e-3),
                               rtol=1e-12)


def test_an_unweighted_fit_says_its_sigma_is_estimated():
    r = _loop_fit()
    assert r"\hat\sigma" in fit_figure(r).axes[1].get_ylabel()


@pytest.mark.slow
def test_a_ring_down_fit_is_drawn_against_time():
    s = sb.Scene.load("free").replace(**{"load.periods": 3})
    pk = sb.run(s).scalars["peaks"]
    r = sb.fit(s, {"t": np.asarray(pk["t"])[1:], "psi_mid": np.asarray(pk["psi_mid"])[1:]},
               free=["mu0"], start={"mu0": 1.2})
    top, bottom = sb.figure(r).axes
    assert bottom.get_xlabel() == "t (s)" and "rad" in top.get_ylabel()
    assert len(_lines(top, "fit")) == 1
