"""Figures of damping: a sine run's hysteresis loop (and the loop less its stored parts),
a sweep's loss factor and tan δ, a comparison of mechanisms.

Matplotlib with the Agg canvas and no pyplot state; each ``*_figure`` function returns the
Figure and its ``render_*_png`` the PNG bytes, so the caller writes all files atomically.
Curves are named from the result's columns (``Mbar_<label>``), never from a list of known
effects; which parts store energy and which dissipate it is the model's to say
(:func:`loop_parts`: the scene's effect infos, or the run's dissipated work per effect).
"""
from __future__ import annotations

import numpy as np

from .base import (DIMENSIONLESS, LEGEND_WIDTH, MBAR, axis_label, new_figure, no_axes,
                   one_panel, outside_legend, png_bytes)


def render_loop_png(result, dpi: int = 120) -> bytes:
    """:func:`loop_figure` as PNG bytes."""
    return png_bytes(loop_figure(result), dpi)


def loop_figure(result, ax=None):
    """M̄ against ψ over one cycle (``result.tables["loop"]``): the total, each effect's
    part, and the engagement (ψ_e, and the jumps) marked."""
    cols = result.tables["loop"]
    fig, ax = one_panel(ax, (6.4 + LEGEND_WIDTH, 4.8))
    psi = np.asarray(cols["psi"])
    ax.plot(psi, cols["Mbar"], "k-", lw=2, label=r"$\bar M$ (total)")
    for name, m in cols.items():
        if name.startswith("Mbar_"):
            ax.plot(psi, m, "--", lw=1, label=name[5:].replace("_", " "))
    psi_e = result.scalars.get("psi_engage")
    if psi_e is not None:
        ax.axvline(psi_e, color="tab:red", lw=0.8, ls=":",
                   label=rf"engagement $\psi_e$ = {psi_e:.4g}")
        on = np.asarray(cols["engaged"]) > 0
        jump = np.flatnonzero(np.diff(on.astype(int)) != 0)
        for k in jump:
            ax.plot(psi[k:k + 2], np.asarray(cols["Mbar"])[k:k + 2], "o", color="tab:red",
                    ms=3)
    s = result.scalars
    title = f"hysteresis loop, $\\Omega/\\Omega_n$ = {result.load['omega_ratio']:g}"
    if "loss_factor" in s:
        title += f"\nloss factor {s['loss_factor']:.4g}, tan $\\delta$ {s['tan_delta']:.4g}"
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(r"$\psi$ (rad)")
    ax.set_ylabel(MBAR)
    ax.grid(alpha=0.3)
    outside_legend(ax, fontsize=7)
    return fig


def loop_parts(result, scene=None) -> tuple[list[str], list[str]] | None:
    """The columns of a run's loop (``Mbar_<label>``) that store energy and those that
    dissipate it, as (stored, dissipating); None when the run has no loop or cannot say.

    Which effect dissipates is the model's: the effect infos of ``scene`` (the run's
    scene) when given, else the run's dissipated work per effect (``W_parts``: one entry
    for each effect whose info says it dissipates)."""
    cols = result.tables.get("loop")
    if cols is None:
        return None
    if scene is not None:
        dissipating = {i.label for i in scene.infos if i.dissipated}
    elif isinstance(result.scalars.get("W_parts"), dict):
        dissipating = set(result.scalars["W_parts"])
    else:
        return None
    parts = [n for n in cols if n.startswith("Mbar_")]
    return ([n for n in parts if n[5:] not in dissipating],
            [n for n in parts if n[5:] in dissipating])


def has_dissipated_loop(result, scene=None) -> bool:
    """Whether a run has :func:`dissipated_loop_figure`: a loop with a stored part to take
    off and a dissipating part left to show."""
    split = loop_parts(result, scene)
    return split is not None and all(split)


def dissipated_loop(result, scene=None) -> np.ndarray:
    """M̄ less its stored parts over the loop's samples: the dissipating parts' sum."""
    cols = result.tables["loop"]
    stored, _ = loop_parts(result, scene)
    return np.asarray(cols["Mbar"], float) - sum(np.asarray(cols[n], float) for n in stored)


def render_dissipated_loop_png(result, scene=None, dpi: int = 120) -> bytes:
    """:func:`dissipated_loop_figure` as PNG bytes."""
    return png_bytes(dissipated_loop_figure(result, scene=scene), dpi)


def dissipated_loop_figure(result, ax=None, scene=None):
    """The loop with its stored (elastic) parts taken off: M̄ − M̄_stored against ψ, and
    each dissipating part, so that a weak film's loop, thin beside the stored moment,
    shows its area (W_cycle, ∮ M̄ dψ: the stored parts enclose none)."""
    if not has_dissipated_loop(result, scene):
        raise ValueError("this run has no loop with both stored and dissipating parts")
    cols = result.tables["loop"]
    stored, dissipating = loop_parts(result, scene)
    fig, ax = one_panel(ax, (6.4 + LEGEND_WIDTH, 4.8))
    psi = np.asarray(cols["psi"], float)
    rest = dissipated_loop(result, scene)
    names = ", ".join(n[5:].replace("_", " ") for n in stored)
    ax.plot(psi, rest, "k-", lw=2, label=rf"$\bar M$ less its stored parts ({names})")
    if len(dissipating) > 1:
        for n in dissipating:
            ax.plot(psi, cols[n], "--", lw=1, label=n[5:].replace("_", " "))
    ax.axhline(0.0, color="0.5", lw=0.6)
    big = max(float(np.max(np.abs(np.asarray(cols[n], float)))) for n in stored + ["Mbar"])
    small = float(np.max(np.abs(rest))) if rest.size else 0.0
    s = result.scalars
    title = (rf"loop less its stored parts, $\Omega/\Omega_n$ = "
             f"{result.load['omega_ratio']:g}")
    if s.get("W_cycle") is not None:
        title += f"\n$W_{{cycle}}$ = {s['W_cycle']:.4g} (the area)"
    if big > 0:
        title += rf", max |shown| / max |$\bar M$| = {small / big:.3g}"
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(r"$\psi$ (rad)")
    ax.set_ylabel(rf"$\bar M - \bar M_{{stored}}$ {DIMENSIONLESS}")
    ax.grid(alpha=0.3)
    outside_legend(ax, fontsize=7)
    return fig


def render_damping_sweep_png(sweep_result, dpi: int = 120) -> bytes | None:
    """:func:`damping_sweep_figure` as PNG bytes (None where it has none)."""
    fig = damping_sweep_figure(sweep_result)
    return None if fig is None else png_bytes(fig, dpi)


def damping_sweep_figure(sweep_result, ax=None):
    """Loss factor and tan δ against the one axis of a sine sweep (log–log where the axis
    is logarithmic and the values positive); None for other sweeps."""
    r = sweep_result.results
    from ..loads import get

    if not get(sweep_result.load).cyclic or len(sweep_result.axes) != 1 or \
            "loss_factor" not in r:
        return None
    (name, x), = sweep_result.axes.items()
    fig, ax = one_panel(ax, (6.4 + LEGEND_WIDTH, 4.8))
    eta, tan = np.asarray(r["loss_factor"], float), np.asarray(r["tan_delta"], float)
    ax.plot(x, eta, "k.-", label=r"loss factor $W_{cycle}/(2\pi U_{max})$")
    ax.plot(x, tan, "b.--", label=r"$\tan\delta = M_{loss}/M_{storage}$")
    if name in sweep_result.log_axes:
        ax.set_xscale("log")
    if np.all(eta > 0) and np.all(tan > 0):
        ax.set_yscale("log")
    ax.set_xlabel(axis_label(name))
    ax.set_ylabel(f"loss factor, tan $\\delta$ {DIMENSIONLESS}")
    ax.set_title(f"{sweep_result.scene}: damping per cycle")
    ax.grid(alpha=0.3, which="both")
    outside_legend(ax)
    return fig


def compare_series(comparison) -> list[tuple]:
    """The lines of :func:`compare_figure` for a comparison of mechanisms (its
    ``mechanisms``): each labelled with the keys it set to match the reference."""
    return [(m.label + "".join(f", {k} = {v:.3g}" for k, v in m.overrides.items()),
             m.omega_ratio, m.loss_factor_omega, m.amplitude, m.loss_factor_amplitude)
            for m in comparison.mechanisms]


def render_compare_png(series, dpi: int = 120) -> bytes:
    """:func:`compare_figure` as PNG bytes."""
    return png_bytes(compare_figure(series), dpi)


def compare_figure(series, ax=None):
    """Two panels, loss factor against Ω/Ω_n and against the amplitude A, one line per
    mechanism: ``series`` = [(label, x_omega, eta_omega, x_amplitude, eta_amplitude)]."""
    no_axes(ax, "a comparison (frequency and amplitude)")
    fig = new_figure((10.0 + LEGEND_WIDTH, 4.4))
    left, right = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    styles = ("-", "--", "-.", ":")
    for k, (label, xo, yo, xa, ya) in enumerate(series):
        # distinct dashes: mechanisms matched at one point can overlie each other
        ls = styles[k % len(styles)]
        left.plot(xo, yo, ls, lw=1.6, label=label)
        right.plot(xa, ya, ls, lw=1.6, label=label)
    left.set_xscale("log")
    left.set_yscale("log")
    left.set_xlabel(r"$\Omega/\Omega_n$")
    right.set_xlabel(r"amplitude $A$ (rad)")
    right.set_yscale("log")
    for ax in (left, right):
        ax.set_ylabel(f"loss factor {DIMENSIONLESS}")
        ax.grid(alpha=0.3, which="both")
    left.set_title("frequency response (A fixed)", fontsize=10)
    right.set_title(r"amplitude response ($\Omega = \Omega_n$)", fontsize=10)
    outside_legend(right, fontsize=7)
    return fig


__all__ = ["render_loop_png", "render_damping_sweep_png", "render_compare_png",
           "render_dissipated_loop_png", "loop_parts", "has_dissipated_loop",
           "dissipated_loop", "dissipated_loop_figure", "loop_figure", "damping_sweep_figure", "compare_figure", "compare_series"]
