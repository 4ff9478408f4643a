"""Figures of a run (matplotlib, Agg, no global pyplot state), in the paper's symbols.

Ramp: M̄ against ψ̄ = ψ/π with its parts per effect.  Sine: M̄ against t/T_n, with the
imposed ψ̄(t) in a second panel.  :func:`run_figure` returns the matplotlib Figure
(a one-panel figure draws into a given Axes instead), :func:`render_png` its PNG bytes,
so the caller can write them atomically (:mod:`.formats` writes PDF and SVG).  Every
axis says its quantity and unit (:data:`DIMENSIONLESS` where it has none), and legends
stand outside the axes (:func:`outside_legend`), so they hide no curve.

Non-finite values (a point that overflowed, a null result) are left out of a plot and
counted on it, and values beyond what matplotlib's tick and colour arithmetic can
handle (|z| > 1e100 or < 1e-100) are drawn scaled by a power of ten, named in the label:
a plot never fails because of the numbers it shows.
"""
from __future__ import annotations

import math

import numpy as np

from ..results.result import Result
from .formats import figure_bytes

#: beyond these magnitudes matplotlib's limits and ticks overflow or underflow
_TOO_BIG, _TOO_SMALL = 1e100, 1e-100


def new_figure(size=(6.4, 4.8)):
    """A matplotlib Figure on its own Agg canvas (no pyplot state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    return fig


def one_panel(ax, size):
    """(figure, axes) to draw a one-panel figure on: ``ax`` and its figure when given,
    else a new figure of ``size`` with one Axes."""
    if ax is not None:
        return ax.figure, ax
    fig = new_figure(size)
    return fig, fig.add_subplot(1, 1, 1)


def no_axes(ax, what: str) -> None:
    """A one-line ValueError when ``ax`` is given to a figure of several panels."""
    if ax is not None:
        raise ValueError(f"ax= is for a one-panel figure; {what} has several panels: "
                         "call it without ax")


def png_bytes(fig, dpi: int) -> bytes:
    """The figure, laid out tight, as PNG bytes (the caller writes them atomically)."""
    return figure_bytes(fig, "png", dpi)


#: the unit written on the axis of a dimensionless quantity
DIMENSIONLESS = "(dimensionless)"
#: the label of M̄, the moment normalized as in the paper
MBAR = rf"$\bar M$ {DIMENSIONLESS}"
#: inches a figure is widened by to hold a legend beside its axes
LEGEND_WIDTH = 2.0


def outside_legend(ax, fontsize: float = 8, **kw):
    """The legend of ``ax`` beside it, right of the axes, where it covers no data."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                     fontsize=fontsize, frameon=False, **kw)


def _plot_scale(*arrays) -> float:
    """A power of ten to divide ``arrays`` by so that matplotlib can draw them (1.0 when
    their finite values are of ordinary size)."""
    finite = [np.abs(a[np.isfinite(a)]) for a in map(lambda x: np.asarray(x, float), arrays)]
    finite = np.concatenate([f for f in finite if f.size] or [np.zeros(0)])
    big = float(finite.max()) if finite.size else 0.0
    if big == 0.0 or _TOO_SMALL <= big <= _TOO_BIG:
        return 1.0
    return 10.0 ** math.floor(math.log10(big))


def _for_plot(a, scale: float) -> np.ndarray:
    """``a / scale`` with every non-finite value turned into NaN (matplotlib skips NaN)."""
    a = np.asarray(a, float)
    with np.errstate(all="ignore"):
        return np.where(np.isfinite(a), a / scale, np.nan)


def _scaled(label: str, scale: float) -> str:
    return label if scale == 1.0 else f"{label} / 1e{int(round(math.log10(scale)))}"



def _moment_vs_psi(result: Result, ax=None):
    fig, ax = one_panel(ax, (6.4 + LEGEND_WIDTH, 4.4))
    title = f"ramp, $\\dot\\psi$ = {result.load.get('psidot', float('nan')):g} rad/s"
    if "RED" in result.scalars:
        title += f", RED = {result.scalars['RED']:.6g}"
    _moment_axes(ax, result, np.asarray(result.curves["psi"]) / np.pi,
                 r"$\bar\psi = \psi/\pi$", title)
    return fig


def _moment_vs_time(result: Result, ax=None):
    no_axes(ax, "a run against time (moment and curvature)")
    fig = new_figure((6.4 + LEGEND_WIDTH, 6.0))
    ax, ax2 = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2, sharex=ax)
    tt = np.asarray(result.curves["t_over_Tn"])
    title = f"sine, $\\Omega/\\Omega_n$ = {result.load.get('omega_ratio', float('nan')):g}"
    if "RED_quarter" in result.scalars:
        title += f", RED (quarter) = {result.scalars['RED_quarter']:.6g}"
    _moment_axes(ax, result, tt, r"$t/T_n$", title)
    ax2.plot(tt, np.asarray(result.curves["psi"]) / np.pi, "b-")
    ax2.set_xlabel(r"$t/T_n$")
    ax2.set_ylabel(r"$\bar\psi = \psi/\pi$")
    ax2.grid(alpha=0.3)
    return fig


#: the run figures by the name a load gives (``Load.figure``)
RUN_FIGURES = {"moment_vs_psi": _moment_vs_psi, "moment_vs_time": _moment_vs_time}


def run_figure(result: Result, ax=None):
    """The run's figure (a matplotlib Figure): the one its load names."""
    from ..loads import get

    return RUN_FIGURES[get(result.kind).figure](result, ax)


def render_png(result: Result, dpi: int = 120) -> bytes:
    """The run's figure as PNG bytes."""
    return png_bytes(run_figure(result), dpi)


def unit_text(unit: str) -> str:
    """A unit as an axis writes it: "(Pa s)", or :data:`DIMENSIONLESS` for "1"."""
    return DIMENSIONLESS if unit == "1" else f"({unit})"


def axis_label(name: str, unit: str | None = None) -> str:
    """The paper's symbol and unit of a scene key or a result, for axis labels; ``unit``
    (a result's declared unit) for a name the parameter table does not hold."""
    from ..symbols import PARAMS

    special = {"theta0_deg": r"$\theta_0$ (deg)", "omega_ratio": r"$\Omega/\Omega_n$",
               "psi_end": r"$\psi_{end}$ (rad)", "amplitude": r"$A$ (rad)",
               "RED": f"RED {DIMENSIONLESS}",
               "RED_quarter": f"RED (first quarter) {DIMENSIONLESS}",
               "U_el": rf"$U_{{el}}$ {DIMENSIONLESS}"}
    if name in special:
        return special[name]
    if name in PARAMS:
        p = PARAMS[name]
        return f"${p.latex}$ {unit_text(p.unit)}"
    return name if unit is None else f"{name} {unit_text(unit)}"


def render_sweep_png(sweep_result, quantity: str | None = None, dpi: int = 120) -> bytes | None:
    """:func:`sweep_figure` as PNG bytes (None where it has none)."""
    fig = sweep_figure(sweep_result, quantity)
    return None if fig is None else png_bytes(fig, dpi)


def sweep_figure(sweep_result, quantity: str | None = None, ax=None):
    """A line (one axis) or colour map (two axes) of a sweep's main result; None for more
    axes (nothing sensible to draw)."""
    q = quantity or sweep_result.main_quantity
    axes = list(sweep_result.axes.items())
    z = np.asarray(sweep_result.results[q], float)
    if len(axes) not in (1, 2):
        return None
    fig, ax = one_panel(ax, (6.4, 4.8))
    logs = set(sweep_result.log_axes)
    scale = _plot_scale(z)
    zp = _for_plot(z, scale)
    finite = np.isfinite(zp)
    label = _scaled(axis_label(q, getattr(sweep_result, "units", {}).get(q)), scale)
    if len(axes) == 1:
        (name, x), = axes
        ax.plot(x, zp, "k.-")
        ax.set_xlabel(axis_label(name))
        ax.set_ylabel(label)
        if name in logs:
            ax.set_xscale("log")
            if finite.any() and np.all(zp[finite] > 0):
                ax.set_yscale("log")
        ax.grid(alpha=0.3)
    else:
        (nx, x), (ny, y) = axes
        if finite.any():
            mesh = ax.pcolormesh(x, y, np.ma.masked_invalid(zp).T, shading="auto")
            fig.colorbar(mesh, ax=ax, label=label)
        ax.set_xlabel(axis_label(nx))
        ax.set_ylabel(axis_label(ny))
        if nx in logs:
            ax.set_xscale("log")
        if ny in logs:
            ax.set_yscale("log")
    if not finite.all():
        ax.text(0.5, 0.02, f"{int((~finite).sum())} of {finite.size} points not finite: "
                "not drawn", transform=ax.transAxes, ha="center", fontsize=8)
    ax.set_title(f"{sweep_result.scene}: {q} ({sweep_result.load})")
    return fig


def _moment_axes(ax, result, x, xlabel: str, title: str) -> None:
    """M̄ (total and per effect) against ``x`` on ``ax``."""
    keys = ["Mbar"] + [k for k in result.curves if k.startswith("Mbar_")]
    scale = _plot_scale(*(result.curves[k] for k in keys))
    ax.plot(x, _for_plot(result.curves["Mbar"], scale), "k-", lw=2, label=r"$\bar M$ (total)")
    # every effect's part, whatever effects the scene composed (curves "Mbar_<label>")
    for key in keys[1:]:
        ax.plot(x, _for_plot(result.curves[key], scale), "--", lw=1,
                label=key[5:].replace("_", " "))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(_scaled(MBAR, scale))
    ax.set_title(title)
    outside_legend(ax)
    ax.grid(alpha=0.3)


__all__ = ["render_png", "render_sweep_png", "run_figure", "sweep_figure", "axis_label",
           "unit_text", "new_figure", "png_bytes", "one_panel", "no_axes",
           "outside_legend", "DIMENSIONLESS", "MBAR", "LEGEND_WIDTH"]
