"""Files of a free-vibration run: the time history, the decay envelope and the backbone.

``output_files(result, write, out_dir)`` renders, in memory, ``<scene>.json``, the time
history ``<scene>.csv`` and ``<scene>_history.png`` (mid-span ψ against t/T_n with the
peaks), the decay envelope ``<scene>_envelope.csv`` (every extremum), and the backbone
``<scene>_backbone.csv`` / ``<scene>_backbone.png`` (ζ and ω/Ω_n per cycle against the
cycle's amplitude, from the positive and from the negative peaks).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .base import new_figure, no_axes, one_panel, png_bytes
from ..results.result import Result, csv_text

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
    """Mid-span ψ against t/T_n, with the peaks of both signs (the decay envelope)."""
    s = result.scalars
    fig, ax = one_panel(ax, (7.0, 4.2))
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
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)
    return fig


def backbone_png(result: Result, dpi: int = 120) -> bytes:
    """:func:`backbone_figure` as PNG bytes."""
    return png_bytes(backbone_figure(result), dpi)


def backbone_figure(result: Result, ax=None):
    """ζ and ω/Ω_n per cycle against the cycle's amplitude, both signs."""
    no_axes(ax, "the backbone (damping ratio and frequency)")
    s = result.scalars
    fig = new_figure((7.0, 6.0))
    ax1, ax2 = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2)
    for label, style in (("positive", "r.-"), ("negative", "b.-")):
        A = np.asarray(s["amplitude"][label], float)
        ax1.plot(A, s["zeta"][label], style, label=f"from {label} peaks")
        ax2.plot(A, s["frequency_over_omega_n"][label], style, label=f"from {label} peaks")
    qs = s.get("quasi_static", {}).get("cycles", [])
    if qs:
        ax1.plot([r["amplitude"] for r in qs], [r["zeta_span"] for r in qs], "ks",
                 mfc="none", label="quasi-static sine cycle (span)")
    ax1.set_ylabel(r"$\zeta$")
    ax2.set_ylabel(r"$\omega/\Omega_n$")
    ax2.set_xlabel("cycle amplitude (rad)")
    for ax in (ax1, ax2):
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    ax1.set_title("damping ratio and frequency against amplitude (backbone)")
    return fig


def output_files(result: Result, write, out_dir: Path) -> dict[Path, bytes | str]:
    """The files of a free-vibration run, rendered in memory."""
    stem = result.scene
    files: dict[Path, bytes | str] = {}
    if "json" in write:
        files[out_dir / f"{stem}.json"] = result.to_json(indent=1) + "\n"
    if "csv" in write:
        files[out_dir / f"{stem}.csv"] = result.to_csv()
        files[out_dir / f"{stem}_envelope.csv"] = envelope_csv(result)
        files[out_dir / f"{stem}_backbone.csv"] = csv_text(*backbone_columns(result))
    if "png" in write:
        files[out_dir / f"{stem}_history.png"] = history_png(result)
        files[out_dir / f"{stem}_backbone.png"] = backbone_png(result)
    return files


__all__ = ["output_files", "history_png", "backbone_png", "history_figure", "backbone_figure",
           "envelope_csv", "backbone_columns"]
