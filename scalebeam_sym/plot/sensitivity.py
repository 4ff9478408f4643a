"""PNG tornado plot of a run's elasticities (p/q ∂q/∂p), one panel per quantity.

Matplotlib with the Agg canvas and no pyplot state; :func:`tornado_figure` returns the
Figure (of a run's or a :class:`Sensitivities`' elasticities), :func:`render_tornado_png`
a run's as PNG bytes, so the caller writes every file of a run at once.  Bars are the inputs by decreasing |elasticity| of the first
panel's quantity; the inputs and quantities come from the result, never from a list.
"""
from __future__ import annotations

import numpy as np

from .base import new_figure, png_bytes


def render_tornado_png(result, dpi: int = 120, max_panels: int = 3) -> bytes:
    """:func:`tornado_figure` of a run as PNG bytes."""
    return png_bytes(tornado_figure(result.scalars["elasticities"], result.scene,
                                    max_panels=max_panels), dpi)


def tornado_figure(el, scene: str, ax=None, max_panels: int = 3):
    """Elasticities ``el`` (input → quantity → value) of the first ``max_panels``
    quantities as horizontal bars, one panel per quantity (``ax``: only for one)."""
    names = list(el)
    quantities = list(next(iter(el.values()))) if el else []
    quantities = quantities[:max_panels]
    first = quantities[0] if quantities else None
    order = sorted(names, key=lambda n: abs(el[n][first] or 0.0)) if first else names
    if ax is not None and len(quantities) != 1:
        raise ValueError(f"ax= is for a one-panel figure; these elasticities have "
                         f"{len(quantities)} panels: call it without ax")
    size = (3.4 * max(1, len(quantities)), 0.32 * len(order) + 1.6)
    fig = new_figure(size) if ax is None else ax.figure
    for k, q in enumerate(quantities):
        if ax is None or k:
            ax = fig.add_subplot(1, len(quantities), k + 1)
        vals = np.array([el[n][q] if el[n][q] is not None else np.nan for n in order])
        colors = np.where(vals >= 0, "tab:blue", "tab:red")
        ax.barh(np.arange(len(order)), np.nan_to_num(vals), color=colors)
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_yticks(np.arange(len(order)))
        ax.set_yticklabels(order if k == 0 else [""] * len(order), fontsize=8)
        ax.set_title(f"{q}: p/{q} d{q}/dp", fontsize=9)
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle(f"elasticities, scene {scene}", fontsize=10)
    return fig


__all__ = ["render_tornado_png", "tornado_figure"]
