"""The figure of a fit: the data with the fitted model drawn above them (and in the
legend), and the residuals in units of σ in a second panel.

What is drawn follows what was fitted (``FitResult.model``): M̄ against ψ̄ = ψ/π, one
curve per rate for a ramp's curves, in the data's order for a sine's loops (the rate
changes sign along them); the extrema of mid-span ψ against t for a ring-down.  The
residuals are (model − data)/σ: the data's σ, else the estimate s = √(Σr²/dof) from the
residuals themselves (said on the axis).  :func:`fit_figure` returns the Figure,
:func:`render_fit_png` its PNG bytes, so the caller writes them atomically.
"""
from __future__ import annotations

import numpy as np

from .base import _for_plot, _plot_scale, _scaled, new_figure, no_axes, png_bytes

#: at most this many distinct rates are drawn as curves of their own (more: a loop)
MAX_RATE_CURVES = 8
#: the fitted model is drawn above the data
_DATA_Z, _FIT_Z = 2, 3


def render_fit_png(result, dpi: int = 120) -> bytes:
    """:func:`fit_figure` as PNG bytes."""
    return png_bytes(fit_figure(result), dpi)


def _normalized(result) -> tuple[np.ndarray, str]:
    """The residuals in units of σ, and what σ is."""
    r = np.asarray(result.normalized_residuals or [], float)
    if r.size != len(result.residuals):
        # a result without them (an older JSON): in units of the residual RMS
        rms = result.residual_rms or 1.0
        return np.asarray(result.residuals, float) / rms, "RMS"
    return r, r"$\sigma$" if result.weighted else r"$\hat\sigma$ = s"


def _moment_panels(result, ax, ax2, r_sigma) -> None:
    psi = np.asarray(result.data["psi"], float)
    Mb = np.asarray(result.data["Mbar"], float)
    rate = np.asarray(result.data["psidot"], float)
    fitted = np.asarray(result.fitted, float)
    scale = _plot_scale(Mb, fitted)
    rates = np.unique(rate)
    curves = rates.size <= MAX_RATE_CURVES and np.all(rate > 0)
    groups = [(rate == r, f"$\\dot\\psi$ = {r:g} rad/s") for r in rates] if curves \
        else [(np.ones(psi.size, bool), "a loop")]
    for k, (sel, what) in enumerate(groups):
        # a ramp's curve in increasing ψ; a loop in its own order (round the cycle)
        order = np.argsort(psi[sel], kind="stable") if curves else np.arange(sel.sum())
        x = psi[sel][order] / np.pi
        colour = f"C{k % 10}"
        ax.plot(x, _for_plot(Mb[sel][order], scale), "o", ms=3, color=colour, mfc="none",
                zorder=_DATA_Z, label=f"data, {what}")
        ax.plot(x, _for_plot(fitted[sel][order], scale), "-", color=colour, lw=1.4,
                zorder=_FIT_Z, label=f"fit, {what}")
        ax2.plot(x, r_sigma[sel][order], ".", ms=3, color=colour)
    ax.set_ylabel(_scaled(r"$\bar M$ (dimensionless)", scale))
    ax2.set_xlabel(r"$\bar\psi = \psi/\pi$ (dimensionless)")


def _peak_panels(result, ax, ax2, r_sigma) -> None:
    t = np.asarray(result.data["t"], float)
    y = np.asarray(result.data["psi_mid"], float)
    fitted = np.asarray(result.fitted, float)
    ax.plot(t, y, "o", ms=4, mfc="none", color="C0", zorder=_DATA_Z, label="data: peaks")
    ax.plot(t, fitted, "-", marker=".", ms=4, lw=1.0, color="C1", zorder=_FIT_Z,
            label="fit: the run's extrema")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_ylabel(r"mid-span $\psi$ at the extrema (rad)")
    ax2.plot(t, r_sigma, ".", ms=4, color="C1")
    ax2.set_xlabel("t (s)")


#: the panels of each kind of fit data (FitResult.model)
_PANELS = {"moment": _moment_panels, "peaks": _peak_panels}


def fit_figure(result, ax=None):
    """The figure of a :class:`~scalebeam_sym.analysis.fitting.FitResult`: data and
    fitted model above, residuals in units of σ below."""
    no_axes(ax, "a fit (data and residuals)")
    fig = new_figure((6.4, 6.0))
    ax = fig.add_subplot(2, 1, 1)
    ax2 = fig.add_subplot(2, 1, 2, sharex=ax)
    r_sigma, unit = _normalized(result)
    _PANELS[getattr(result, "model", "moment")](result, ax, ax2, r_sigma)
    est = ", ".join(f"{n} = {result.estimates[n]:.6g}" for n in result.free)
    ax.set_title(f"fit of {', '.join(result.free)}: {est}", fontsize=9)
    ax.legend(fontsize=7, loc="best", framealpha=0.7)
    ax.grid(alpha=0.3)
    ax2.axhline(0.0, color="k", lw=0.6)
    for level in (-2, -1, 1, 2):
        ax2.axhline(level, color="0.6", lw=0.5, ls=":" if abs(level) == 2 else "--")
    ax2.set_ylabel(f"(fit − data) / {unit}")
    chi = f", $\\chi^2$/dof {result.chi2_dof:.3g}" if result.chi2_dof is not None else ""
    ax2.set_title(f"residuals in units of {unit} (RMS {result.residual_rms:.3g}{chi})",
                  fontsize=9)
    ax2.grid(alpha=0.3)
    return fig


__all__ = ["render_fit_png", "fit_figure", "MAX_RATE_CURVES"]
