"""scalebeam fit SCENE DATA.csv --free m,Lambda [--bounds m=0.2:3] [--start m=0.5]
[--tie "Lambda=2*m"] [--json] [--out DIR]: fit scene inputs to measured data.

The data CSV has a header row.  For a ramp: psi, Mbar, optional psidot (several rates in
one file) and sigma; for a sine's loops the same, psidot with its sign; for a free
vibration the peaks: t, psi_mid and optional sigma; for a sine whose film has state the
loops of its periodic cycle: t, omega (several frequencies in one file), Mbar and
optional sigma.  Least squares (scipy's trust-region
reflective) with the exact Jacobian of the generated gradient kernels where the data are
M̄, forward differences for a ring-down; estimates, standard errors, correlations, tied
inputs, residual RMS, χ²/dof and warnings about parameters the data cannot determine.
Bad input: one line, exit 2, nothing written; --out writes <scene>_fit.json and
<scene>_fit.png (or --figure-format png|pdf|svg at --dpi N), all or none.
"""
from __future__ import annotations

import contextlib
import json
from pathlib import Path

from . import add_figure_options, figure_options, out_dir


#: the one-line help of the command (read without building its options)
HELP = ("fit scene inputs (m, Lambda, ...) to measured M̄(ψ) curves, sine loops or "
        "ring-down peaks")
#: the library's arguments whose flag is not their name
FLAGS = {"derivatives": "--jacobian", "tied": "--tie"}
#: --jacobian's words → fit()'s ``derivatives`` (auto: the best the data's model has)
DERIVATIVES = {"auto": None, "exact": "exact", "2-point": "difference"}
#: the library's hints that have a command-line form of their own
HINTS = {"fit with derivatives='difference'": "fit with --jacobian 2-point"}


def add_parser(sub, name):
    p = sub.add_parser(name, help=HELP)
    p.add_argument("scene", help="scene TOML file or built-in name (its values are the start)")
    p.add_argument("data", help="CSV with a header: psi, Mbar[, psidot][, sigma] (a ramp, a "
                                "sine's loops), t, psi_mid[, sigma] (ring-down peaks) or "
                                "t, omega, Mbar[, sigma] (a sine's loops with a film with "
                                "state)")
    p.add_argument("--free", required=True, metavar="NAMES",
                   help="comma-separated scene inputs to fit, e.g. m,Lambda")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=LO:HI",
                   help="bounds of a free input (repeatable or comma-separated; an empty "
                        "side keeps the key's own limit; default: the key's valid range)")
    p.add_argument("--start", action="append", default=[], metavar="NAME=VALUE",
                   help="start values replacing the scene's (repeatable or comma-separated)")
    p.add_argument("--tie", action="append", default=[], metavar="NAME=EXPR",
                   help="an input that follows the free ones, e.g. \"Lambda=2*m\" "
                        "(repeatable; the expression's grammar is a scene law's)")
    p.add_argument("--jacobian", choices=tuple(DERIVATIVES), default="auto",
                   help="auto (default: exact where the data are M̄, differences for "
                        "ring-down peaks), exact (generated gradient kernels) or 2-point "
                        "finite differences")
    p.add_argument("--profile", action="store_true",
                   help="also each parameter's profile-likelihood interval (68%%)")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--out", metavar="DIR", type=out_dir,
                   help="write the fit's JSON and figure to DIR")
    p.add_argument("--backend", choices=("auto", "numpy", "c"), default="auto",
                   help="auto (default): C when a compiler works, else NumPy")
    add_figure_options(p, "the fit's figure")
    return p


def _summary(r) -> str:
    lines = [f"fit of {', '.join(r.free)} to {len(r.fitted)} points (scene {r.scene}, "
             f"{r.jacobian} Jacobian, backend {r.backend})"]
    for n in r.free:
        se = r.standard_errors[n]
        unit = "" if r.units.get(n, "1") == "1" else f" {r.units[n]}"
        lines.append(f"  {n:<12} {r.estimates[n]:.12g} ± {se:.3g}{unit}")
        if r.intervals:
            lo, hi = (f"{x:.6g}" if x is not None else "open" for x in r.intervals[n])
            lines.append(f"  {'':<12} profile 68% [{lo}, {hi}]{unit}")
    for n, t in r.tied.items():
        unit = "" if t["unit"] == "1" else f" {t['unit']}"
        lines.append(f"  {n:<12} {t['value']:.12g} ± {t['standard_error']:.3g}{unit} "
                     f"(tied: {t['expression']})")
    if len(r.free) > 1:
        lines.append("  correlation " + "; ".join(
            f"{a},{b} {r.correlation['matrix'][i][j]:+.4f}"
            for i, a in enumerate(r.free) for j, b in enumerate(r.free) if j > i))
    lines.append(f"  residual RMS {r.residual_rms:.6g}")
    if r.weighted:
        lines.append(f"  chi2/dof     {r.chi2_dof:.6g} (dof {r.dof})")
    lines.append(f"  converged    {r.converged} ({r.message}; {r.n_evals} evaluations, "
                 f"{r.n_jacobian_evals} Jacobians)")
    lines += [f"  warning: {w}" for w in r.warnings]
    return "\n".join(lines)


def run(args) -> int:
    from ..grammar import parse_fit_bounds, parse_names, parse_ties, parse_values
    from ...errors import InputError
    from ...analysis.fitting import fit
    from ...results.transaction import OutputTransaction
    from ...scene.scene import load_scene

    free = parse_names(args.free)
    if not free:
        raise InputError("--free names no parameter: e.g. --free m,Lambda", key="free",
                         value=args.free)
    bounds = parse_fit_bounds(args.bounds, "--bounds")
    start = parse_values(args.start, "--start")
    tied = parse_ties(args.tie, free, "--tie")
    scene = load_scene(args.scene)
    out_dir = Path(args.out) if args.out else None
    figures = figure_options(args, out_dir is not None)
    written = []
    with OutputTransaction(out_dir) if out_dir else contextlib.nullcontext() as tx:
        result = fit(scene, args.data, free, bounds=bounds, backend=args.backend,
                     derivatives=DERIVATIVES[args.jacobian], start=start,
                     profile=args.profile, tied=tied)
        if tx is not None:
            from ...plot.files import fit_files

            written += [tx.write(path, data) for path, data in fit_files(result, out_dir,
                                                                       **figures).items()]
    if args.json:
        print(json.dumps(result.to_dict(), allow_nan=False))
    else:
        print(_summary(result))
        for path in written:
            print(f"  wrote {path}")
    return 0
