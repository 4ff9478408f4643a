"""Files of a free-vibration run: the time history, the decay envelope and the backbone.

``output_files(result, write, out_dir)`` renders, in memory, ``<scene>.json``, the time
history ``<scene>.csv`` and ``<scene>_history.png`` (mid-span ψ against t/T_n with the
peaks, and the energies below: kinetic, stored, dissipated and their sum, each over the
initial energy), the decay envelope ``<scene>_envelope.csv`` (every extremum), and the
backbone ``<scene>_backbone.csv`` / ``<scene>_backbone.png`` (ζ and ω/Ω_n per cycle
against the cycle's amplitude, from the positive and from the negative peaks).  The
figures are PNG unless ``figure_format`` says "pdf" or "svg" (:mod:`.formats`).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .base import DIMENSIONLESS, LEGEND_WIDTH, new_figure, no_axes, outside_legend, png_bytes
from .formats import DEFAULT_DPI, DEFAULT_FORMAT, figure_bytes, figure_name
from ..results.result import Result, csv_text

#: the energy curves of a ring-down (each over the initial energy) and their labels
ENERGIES = (("E_kinetic", "kinetic", "tab:blue"), ("E_stored", "stored", "tab:green"),
            ("E_dissipated", "dissipated", "tab:red"))

SIGNS = ("positive", "negative")


def envelope_csv(result: Result) -> str:
    p = result.scalars["peaks"]
    t = np.asarray(p["t"], float)
    return csv_text(["t", "t_over_Tn", "psi_mid"],
                    [t, t * result.scalars["omega_n"] / (2 * np.pi), p["psi_mid"]])


def backbone_columns(result: Result) -> tuple[list[str], list[np.ndarray]]:
    """Per-cycle rows of both signs: sign (+1/−1), amplitude, log decrement, ζ, ω, ω/Ω_n."""
    s = result.scalars
    cols: list[list[float]] = [[], [], [], [], [], []]
    for sign, label in ((1.0, "positive"), (-1.0, "negative")):
        n = len(s["zeta"][label])
        cols[0] += [sign] * n
        for i, key in enumerate(("amplitude", "log_decrement", "zeta", "frequency",
                                 "frequency_over_omega_n"), start=1):
            cols[i] += list(np.asarray(s[key][label], float))
    names = ["sign", "amplitude", "log_decrement", "zeta", "frequency",
             "frequency_over_omega_n"]
    return names, [np.asarray(c, float) for c in cols]


def history_png(result: Result, dpi: int = 120) -> bytes:
    """:func:`history_figure` as PNG bytes."""
    return png_bytes(history_figure(result), dpi)


def history_figure(result: Result, ax=None):
    """Mid-span ψ against t/T_n, with the peaks of both signs (the decay envelope), and
    below it the energies over the initial energy with their sum, which stays 1."""
    no_axes(ax, "the ring-down (curvature and energies)")
    s = result.scalars
    fig = new_figure((7.0 + LEGEND_WIDTH, 6.8))
    ax = fig.add_subplot(2, 1, 1)
    tt = np.asarray(result.curves["t_over_Tn"])
    ax.plot(tt, result.curves["psi_mid"], "k-", lw=0.8, label=r"$\psi$ at mid-span")
    pt = np.asarray(s["peaks"]["t"], float) * s["omega_n"] / (2 * np.pi)
    pv = np.asarray(s["peaks"]["psi_mid"], float)
    for sel, style, lab in ((pv > 0, "r.-", "positive peaks"), (pv < 0, "b.-",
                                                                 "negative peaks")):
        ax.plot(pt[sel], pv[sel], style, lw=0.8, ms=4, label=lab)
    ax.set_xlabel(r"$t/T_n$")
    ax.set_ylabel(r"$\psi_{mid}$ (rad)")
    ax.set_title(f"free vibration, {'+'.join(result.effects)}, "
                 f"{result.load['modes']} mode(s)")
    outside_legend(ax)
    ax.grid(alpha=0.3)
    energy_panel(fig.add_subplot(2, 1, 2, sharex=ax), result)
    return fig


def energy_panel(ax, result: Result) -> None:
    """Kinetic, stored and dissipated energy over the initial energy against t/T_n on
    ``ax``, and their sum (1 while the energy balance holds)."""
    tt = np.asarray(result.curves["t_over_Tn"], float)
    total = np.zeros_like(tt)
    for key, label, colour in ENERGIES:
        e = np.asarray(result.curves[key], float)
        total = total + e
        ax.plot(tt, e, "-", color=colour, lw=0.9, label=label)
    worst = float(np.nanmax(np.abs(total - 1.0))) if total.size else 0.0
    ax.plot(tt, total, "k--", lw=1.2, label=f"sum (max |sum − 1| = {worst:.1e})")
    ax.set_xlabel(r"$t/T_n$")
    ax.set_ylabel(f"energy / initial energy {DIMENSIONLESS}")
    ax.set_title("energy balance", fontsize=10)
    outside_legend(ax)
    ax.grid(alpha=0.3)


def backbone_png(result: Result, dpi: int = 120) -> bytes:
    """:func:`backbone_figure` as PNG bytes."""
    return png_bytes(backbone_figure(result), dpi)


def backbone_figure(result: Result, ax=None):
    """ζ and ω/Ω_n per cycle against the cycle's amplitude, both signs."""
    no_axes(ax, "the backbone (damping ratio and frequency)")
    s = result.scalars
    fig = new_figure((7.0 + LEGEND_WIDTH, 6.0))
    ax1 = fig.add_subplot(2, 1, 1)
    ax2 = fig.add_subplot(2, 1, 2, sharex=ax1)
    for label, style in (("positive", "r.-"), ("negative", "b.-")):
        A = np.asarray(s["amplitude"][label], float)
        ax1.plot(A, s["zeta"][label], style, label=f"from {label} peaks")
        ax2.plot(A, s["frequency_over_omega_n"][label], style, label=f"from {label} peaks")
    qs = s.get("quasi_static", {}).get("cycles", [])
    if qs:
        ax1.plot([r["amplitude"] for r in qs], [r["zeta_span"] for r in qs], "ks",
                 mfc="none", label="quasi-static sine cycle (span)")
    ax1.set_ylabel(rf"damping ratio $\zeta$ {DIMENSIONLESS}")
    ax2.set_ylabel(r"$\omega/\Omega_n$")
    ax1.set_xlabel("cycle amplitude (rad)")
    ax2.set_xlabel("cycle amplitude (rad)")
    for ax in (ax1, ax2):
        outside_legend(ax)
        ax.grid(alpha=0.3)
    ax1.set_title("damping ratio and frequency against amplitude (backbone)")
    return fig


def output_files(result: Result, write, out_dir: Path, *,
                 figure_format: str = DEFAULT_FORMAT, dpi: float = DEFAULT_DPI
                 ) -> dict[Path, bytes | str]:
    """The files of a free-vibration run, rendered in memory ("png" in ``write``: the
    figures, in ``figure_format`` at ``dpi``)."""
    stem = result.scene
    files: dict[Path, bytes | str] = {}
    if "json" in write:
        files[out_dir / f"{stem}.json"] = result.to_json(indent=1) + "\n"
    if "csv" in write:
        files[out_dir / f"{stem}.csv"] = result.to_csv()
        files[out_dir / f"{stem}_envelope.csv"] = envelope_csv(result)
        files[out_dir / f"{stem}_backbone.csv"] = csv_text(*backbone_columns(result))
    if "png" in write:
        for name, build in (("history", history_figure), ("backbone", backbone_figure)):
            files[out_dir / figure_name(f"{stem}_{name}", figure_format)] = figure_bytes(
                build(result), figure_format, dpi)
    return files


__all__ = ["output_files", "history_png", "backbone_png", "history_figure", "backbone_figure",
           "energy_panel", "envelope_csv", "backbone_columns", "ENERGIES"]
