"""scalebeam run [SCENE.toml] [--json] [--out DIR] [--quiet] [--explain-law]: simulate a
scene (default: built-in), or with --explain-law print what the toolkit finds in the
scene's own law and run nothing.

With --json one JSON object goes to stdout; with --out the files the scene's
``output.write`` lists (JSON, CSV of the curves, PNG plot) are written to DIR as one
output transaction: all or none ("png" in it means the figures, in --figure-format
png|pdf|svg at --dpi N).  Invalid scenes end in one line on stderr and exit code
2; an unwritable DIR in one line and exit code 3, before the simulation starts.  A load
whose run can take long (a free vibration) shows its progress on stderr
(scalebeam_sym.results.progress: a bar on a terminal, a few plain lines otherwise, none
with --quiet or for a run of a second or two).
"""
from __future__ import annotations

import contextlib
from pathlib import Path

from . import add_figure_options, figure_options, out_dir


#: the one-line help of the command (read without building its options)
HELP = ("simulate a scene: a ramp, sine or free load (default scene "
        "when none is given)")


def add_parser(sub, name):
    p = sub.add_parser(name, help=HELP)
    p.add_argument("scene", nargs="?", default=None,
                   help="scene TOML file or the name of a built-in scene (scalebeam_sym/scenes; "
                   "default: the built-in default)")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--out", metavar="DIR", type=out_dir,
                   help="write the scene's JSON/CSV files and figures to DIR")
    p.add_argument("--sensitivities", action="store_true",
                   help="add exact derivatives of RED, W_D, U_el (sine: the quarter and cycle "
                   "quantities and the loss factor) in every input, elasticities, and with "
                   "--out a tornado plot of the elasticities")
    p.add_argument("--backend", choices=("auto", "numpy", "c"), default="auto",
                   help="auto (default): C when a compiler works, else NumPy with a notice")
    add_figure_options(p, "the figures (the scene's output.write has \"png\")")
    p.add_argument("--quiet", action="store_true",
                   help="no progress on stderr (a free vibration's simulated periods)")
    p.add_argument("--explain-law", action="store_true",
                   help="print what the toolkit finds in the scene's own law (its stress, "
                   "limits at rest, series branches, singular rates) and run nothing")
    return p


def _summary(result) -> str:
    d = result.to_dict()
    lines = [f"scene {d['scene']}: effects {', '.join(d['effects'])}; load {d['load']['kind']}"
             + (f"; backend {d['backend']}" if d.get("backend") else "")]
    keys = ("U_el", "W_D", "RED", "beta", "psi_engage", "omega_n", "W_quarter", "W_cycle",
            "RED_quarter", "RED_cycle", "loss_factor", "zeta_eq", "SDC", "tan_delta",
            "error_estimate", "converged", "energy_error")
    for k in keys:
        if k in d:
            val = d[k]
            lines.append(f"  {k:<15} {val:.12g}" if isinstance(val, float) else
                         f"  {k:<15} {val}")
    lines += _per_cycle_lines(d, getattr(result, "units", {}) or {})
    if "elasticities" in d:
        lines.append(_elasticity_lines(d))
    for n in d["notes"]:
        lines.append(f"  note: {n}")
    return "\n".join(lines)


def _finite_or_null(tree):
    import math

    if isinstance(tree, dict):
        return {k: _finite_or_null(v) for k, v in tree.items()}
    if isinstance(tree, list):
        return [_finite_or_null(v) for v in tree]
    if isinstance(tree, float) and not math.isfinite(tree):
        return None
    return tree


#: results given per cycle (a ring-down's), summarized by their first and last cycle
PER_CYCLE = ("zeta", "frequency", "amplitude")


def _per_cycle_lines(d: dict, units: dict) -> list[str]:
    """The first and the last cycle of each per-cycle result, per sign of the swing."""
    lines = []
    for k in PER_CYCLE:
        by_sign = d.get(k)
        if not isinstance(by_sign, dict):
            continue
        unit = "" if units.get(k, "1") == "1" else f" {units[k]}"
        for sign, seq in by_sign.items():
            vals = [x for x in (seq or []) if x is not None]
            if vals:
                lines.append(f"  {k + ' ' + sign:<19} {vals[0]:.6g}{unit} (cycle 1) .. "
                             f"{vals[-1]:.6g}{unit} (cycle {len(seq)})")
    return lines


def _elasticity_lines(d: dict) -> str:
    """The elasticities of the first quantity, largest first (the tornado as text)."""
    el = d["elasticities"]
    q = next(iter(next(iter(el.values())))) if el else None
    if q is None:
        return "  elasticities: none"
    rows = sorted(el.items(), key=lambda kv: -abs(kv[1][q] or 0.0))
    out = [f"  elasticities of {q} (p/{q} d{q}/dp), largest first:"]
    out += [f"    {name:<12} {vals[q]:+.6g}" if vals[q] is not None else f"    {name:<12} n/a"
            for name, vals in rows]
    return "\n".join(out)


def run(args) -> int:
    import sys

    from ...results.progress import make_progress
    from ...results.transaction import OutputTransaction
    from ...scene.scene import load_scene
    from ...analysis.run import run as simulate
    from ...plot.files import run_files

    out_dir = Path(args.out) if args.out else None
    scene = load_scene(args.scene)
    if args.explain_law:
        from ...analysis.law_view import explain_law, explanation_text

        e = explain_law(scene)
        if args.json:
            import json

            # JSON has no inf: an infinite limit is null, its expression says "oo"
            print(json.dumps(_finite_or_null(e), indent=1, allow_nan=False))
        else:
            print("\n".join(explanation_text(e)))
        return 0
    figures = figure_options(args, out_dir is not None and "png" in scene.write,
                             "needs --out DIR and a scene whose output.write has \"png\"")
    written = []
    progress = None if args.quiet else (
        lambda total, label, unit: make_progress(total, label, unit, stream=sys.stderr))
    with OutputTransaction(out_dir) if out_dir else contextlib.nullcontext() as tx:
        result = simulate(scene, backend=args.backend, sensitivities=args.sensitivities,
                          progress=progress)
        if tx is not None:
            for path, data in run_files(result, scene.write, out_dir, scene=scene,
                                        **figures).items():
                written.append(tx.write(path, data))
    if args.json:
        print(result.to_json())
    else:
        print(_summary(result))
        for path in written:
            print(f"  wrote {path}")
    return 0
