"""The figure of a design: the objective's quantity over the first two design variables
(a line for one), the infeasible region shaded, each constraint's boundary drawn and the
optimum marked.  :func:`design_figure` returns the Figure, :func:`render_design_png` its
PNG bytes (matplotlib Agg, no pyplot state).  The quantity's unit is its load's
(the schema's), and the legend of a line stands beside the axes."""
from __future__ import annotations

import numpy as np

from .base import LEGEND_WIDTH, axis_label, one_panel, outside_legend, png_bytes


def quantity_label(load: str, quantity: str) -> str:
    """The axis label of a load's named result, with the unit its schema declares."""
    from ..loads import get

    return axis_label(quantity, get(load).schema.unit(quantity))


def render_design_png(result, landscape, dpi: int = 120) -> bytes:
    """:func:`design_figure` as PNG bytes."""
    return png_bytes(design_figure(result, landscape), dpi)


def design_figure(result, landscape, ax=None):
    """The figure of ``result`` (a DesignResult) over ``landscape`` (design.landscape)."""
    q = result.quantity
    names = list(landscape["axes"])
    z = np.asarray(landscape["results"][q], float)
    infeasible = np.zeros(z.shape, bool)
    for c in landscape["constraints"]:
        v = np.asarray(landscape["results"][c.quantity], float)
        infeasible |= ~(c.margin(v) >= 0)
    fig, ax = one_panel(ax, (6.4 + (LEGEND_WIDTH if len(names) == 1 else 0.0), 4.8))
    opt = result.optimum
    label = quantity_label(result.load, q)
    if len(names) == 1:
        x = landscape["axes"][names[0]]
        ax.plot(x, z, "k-", lw=1.5, label=label)
        if infeasible.any():
            ax.fill_between(x, 0, 1, where=infeasible, transform=ax.get_xaxis_transform(),
                            color="0.85", step="mid", label="infeasible")
        ax.plot([opt[names[0]]], [result.values[q]], "r*", ms=14, label="optimum")
        if result.goal.startswith("target"):
            ax.axhline(float(result.goal.rpartition("=")[2]), color="C0", ls=":",
                       label="target")
        ax.set_xlabel(axis_label(names[0]))
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    else:
        x, y = (landscape["axes"][n] for n in names)
        mesh = ax.pcolormesh(x, y, np.ma.masked_invalid(z).T, shading="auto", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label=label)
        if infeasible.any():
            ax.contourf(x, y, infeasible.T.astype(float), levels=[0.5, 1.5], colors="none",
                        hatches=["//"])
            ax.text(0.01, 0.01, "hatched: infeasible", transform=ax.transAxes, fontsize=8,
                    color="w")
        for i, c in enumerate(landscape["constraints"]):
            v = np.asarray(landscape["results"][c.quantity], float)
            if np.nanmin(v) < c.bound < np.nanmax(v):
                cs = ax.contour(x, y, v.T, levels=[c.bound], colors="w", linestyles="--")
                ax.clabel(cs, fmt={c.bound: c.text}, fontsize=8)
        ax.plot([opt[names[0]]], [opt[names[1]]], "r*", ms=16, mec="k")
        ax.set_xlabel(axis_label(names[0]))
        ax.set_ylabel(axis_label(names[1]))
    fixed = {k: v for k, v in opt.items() if k not in names}
    sub = f" ({', '.join(f'{k} = {v:.4g}' for k, v in fixed.items())})" if fixed else ""
    where = ", ".join(f"{k} = {opt[k]:.4g}" for k in names)
    cons = "".join(f", {c.text}" for c in landscape["constraints"])
    ax.set_title(f"{result.scene}: {result.goal}{cons}{sub}\noptimum {where}, "
                 f"{q} = {result.values[q]:.4g}", fontsize=10)
    if len(names) == 1:
        outside_legend(ax)
    return fig
