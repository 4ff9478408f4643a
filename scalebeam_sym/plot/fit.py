"""PNG of a fit: the data and the fitted M̄ against ψ̄ = ψ/π (one curve per rate), and the
residuals in a second panel.  :func:`fit_figure` returns the Figure, :func:`render_fit_png`
its PNG bytes, so the caller writes them atomically."""
from __future__ import annotations

import numpy as np

from .base import _for_plot, _plot_scale, _scaled, new_figure, no_axes, png_bytes


def render_fit_png(result, dpi: int = 120) -> bytes:
    """:func:`fit_figure` as PNG bytes."""
    return png_bytes(fit_figure(result), dpi)


def fit_figure(result, ax=None):
    """The figure of a :class:`~scalebeam_sym.analysis.fitting.FitResult`."""
    no_axes(ax, "a fit (data and residuals)")
    psi = np.asarray(result.data["psi"], float)
    Mb = np.asarray(result.data["Mbar"], float)
    rate = np.asarray(result.data["psidot"], float)
    fitted = np.asarray(result.fitted, float)
    resid = np.asarray(result.residuals, float)
    fig = new_figure((6.4, 6.0))
    ax = fig.add_subplot(2, 1, 1)
    ax2 = fig.add_subplot(2, 1, 2, sharex=ax)
    scale, rscale = _plot_scale(Mb, fitted), _plot_scale(resid)
    for k, r in enumerate(np.unique(rate)):
        sel = rate == r
        order = np.argsort(psi[sel])
        x = psi[sel][order] / np.pi
        colour = f"C{k % 10}"
        ax.plot(x, _for_plot(Mb[sel][order], scale), "o", ms=3, color=colour,
                label=f"data, $\\dot\\psi$ = {r:g} rad/s")
        ax.plot(x, _for_plot(fitted[sel][order], scale), "-", color=colour, lw=1.2)
        ax2.plot(x, _for_plot(resid[sel][order], rscale), ".-", color=colour, lw=0.8)
    est = ", ".join(f"{n} = {result.estimates[n]:.6g}" for n in result.free)
    ax.set_title(f"fit of {', '.join(result.free)}: {est}", fontsize=9)
    ax.set_ylabel(_scaled(r"$\bar M$", scale))
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    ax2.axhline(0.0, color="k", lw=0.6)
    ax2.set_xlabel(r"$\bar\psi = \psi/\pi$")
    ax2.set_ylabel(_scaled(r"$\bar M_{fit} - \bar M_{data}$", rscale))
    ax2.set_title(f"residuals (RMS {result.residual_rms:.3g})", fontsize=9)
    ax2.grid(alpha=0.3)
    return fig


__all__ = ["render_fit_png", "fit_figure"]
