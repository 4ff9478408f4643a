"""The tornado plot of a run's elasticities (p/q ∂q/∂p), one panel per quantity.

Matplotlib with the Agg canvas and no pyplot state; :func:`tornado_figure` returns the
Figure (of a run's or a :class:`Sensitivities`' elasticities), :func:`render_tornado_png`
a run's as PNG bytes, so the caller writes every file of a run at once.  Bars are the
inputs by decreasing |elasticity| of the first panel's quantity, each labelled with its
scene key, its unit and (when short) its meaning (:func:`input_label`); the bar length is
the dimensionless elasticity.  The inputs and quantities come from the result, never
from a list.
"""
from __future__ import annotations

import numpy as np

from .base import DIMENSIONLESS, new_figure, png_bytes

#: a key's meaning goes on its bar when it is at most this many characters
MEANING_MAX = 32
#: the x-axis of every panel: what a bar's length is
ELASTICITY = rf"elasticity $(p/q)\,\partial q/\partial p$ {DIMENSIONLESS}"


def input_label(name: str) -> str:
    """A bar's label: the scene key, its unit and its meaning when short, e.g.
    "mu0 (Pa s): zero-shear viscosity"; the name alone for an input no key describes."""
    from ..scene.keys import KEYS

    key = next((k for k in KEYS.values() if k.name == name), None)
    if key is None:
        return name
    text = name if key.unit == "1" else f"{name} ({key.unit})"
    meaning = (key.meaning or "").strip()
    return f"{text}: {meaning}" if meaning and len(meaning) <= MEANING_MAX else text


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
    labels = [input_label(n) for n in order]
    size = (3.4 * max(1, len(quantities)) + 0.055 * max(map(len, labels), default=0),
            0.32 * len(order) + 1.8)
    fig = new_figure(size) if ax is None else ax.figure
    for k, q in enumerate(quantities):
        if ax is None or k:
            ax = fig.add_subplot(1, len(quantities), k + 1)
        vals = np.array([el[n][q] if el[n][q] is not None else np.nan for n in order])
        colors = np.where(vals >= 0, "tab:blue", "tab:red")
        ax.barh(np.arange(len(order)), np.nan_to_num(vals), color=colors)
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_yticks(np.arange(len(order)))
        ax.set_yticklabels(labels if k == 0 else [""] * len(order), fontsize=8)
        ax.set_title(f"{q}: p/{q} d{q}/dp", fontsize=9)
        ax.set_xlabel(ELASTICITY, fontsize=8)
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle(f"elasticities, scene {scene}", fontsize=10)
    return fig


__all__ = ["render_tornado_png", "tornado_figure", "input_label", "ELASTICITY"]
