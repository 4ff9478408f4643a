"""scalebeam design [SCENE] (--maximize Q | --target Q=V) --vary KEY=LOWER:UPPER [...]
[--constraint "Q>=V" ...] [--starts N] [--json] [--out DIR] [--backend auto|numpy|c]
[--figure-format png|pdf|svg] [--dpi N].

Inverse design: the inputs within the bounds that maximize a quantity of the load (ramp:
RED, W_D, U_el; sine: RED_quarter, RED_cycle, W_quarter, W_cycle, U_el, loss_factor) or
bring it to a target, subject to the constraints, by SLSQP from several starts with exact
gradients (:mod:`scalebeam_sym.studies.design`).  --out writes ``<scene>_design.json`` and
``<scene>_design.png`` (or --figure-format at --dpi; the quantity over the first two design variables, the optimum
and the constraint boundaries marked) as one output transaction: all or none.
"""
from __future__ import annotations

import contextlib
from pathlib import Path

from . import add_figure_options, check_out_dir, figure_options, out_dir


#: the one-line help of the command (read without building its options)
HELP = ("inverse design: inputs that maximize a quantity or hit "
        "a target, under constraints")
#: the library's arguments whose flag is not their name
FLAGS = {"constraints": "--constraint"}


def add_parser(sub, name):
    p = sub.add_parser(name, help=HELP)
    p.add_argument("scene", nargs="?", default=None, help="scene TOML file or built-in name")
    goal = p.add_mutually_exclusive_group(required=True)
    goal.add_argument("--maximize", metavar="QUANTITY", help="e.g. RED, W_D, loss_factor")
    goal.add_argument("--target", metavar="QUANTITY=VALUE",
                      help="minimize (QUANTITY - VALUE)^2, e.g. RED=0.3")
    p.add_argument("--vary", action="append", required=True, metavar="KEY=LOWER:UPPER",
                   help="one design variable and its bounds (repeatable), e.g. eta=2:10")
    p.add_argument("--constraint", action="append", default=[], metavar="Q>=V|Q<=V",
                   help="an inequality on a quantity (repeatable), e.g. 'U_el>=0.05'")
    p.add_argument("--starts", type=int, default=5, metavar="N",
                   help="optimizer starts (a deterministic Latin hypercube; default 5)")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--out", metavar="DIR", type=out_dir,
                   help="write the JSON and the figure to DIR")
    p.add_argument("--backend", choices=("auto", "numpy", "c"), default="auto",
                   help="auto (default): C when a compiler works, else NumPy with a notice")
    add_figure_options(p, "the design's figure")
    return p


def run(args) -> int:
    import json

    from ..grammar import parse_constraint, parse_design_vary, parse_target
    from ...studies.design import design
    from ...results.transaction import OutputTransaction
    from ...scene.scene import load_scene

    out_dir = Path(args.out) if args.out else None
    if out_dir is not None:
        check_out_dir(out_dir)
    figures = figure_options(args, out_dir is not None)
    scene = load_scene(args.scene)
    vary = parse_design_vary(args.vary)
    target = parse_target(args.target) if args.target else None
    constraints = [parse_constraint(c) for c in args.constraint]
    with OutputTransaction(out_dir) if out_dir else contextlib.nullcontext() as tx:
        res = design(scene, maximize=args.maximize, target=target, vary=vary,
                     constraints=constraints, starts=args.starts, backend=args.backend)
        doc = json.dumps(res.to_dict(), allow_nan=False)
        if tx is not None:
            from ...plot.files import design_files

            for path, data in design_files(res, out_dir, scene, args.backend, doc,
                                           **figures).items():
                tx.write(path, data)
    if args.json:
        print(doc)
    else:
        _print_summary(res)
    return 0


def _print_summary(res) -> None:
    print(f"design of scene {res.scene} ({res.load}): {res.goal}"
          f"{' (converged)' if res.converged else ' (NOT converged)'}")
    for n, x in res.optimum.items():
        lo, hi = res.bounds[n]
        at = f", at its {res.active_bounds[n]} bound" if n in res.active_bounds else ""
        print(f"  {n:<12} = {x:.9g}   in [{lo:g}, {hi:g}]{at}; "
              f"d{res.quantity}/d{n} = {res.gradient[n]:.3e}")
    for q, v in res.values.items():
        print(f"  {q:<12} = {v:.9g}")
    for c in res.constraints:
        state = "active" if c["active"] else ("met" if c["satisfied"] else "VIOLATED")
        print(f"  constraint {c['constraint']}: {c['value']:.9g} ({state})")
    print(f"  {len(res.starts)} starts, {res.n_evaluations} evaluations; {res.message}")
    for w in res.warnings:
        print(f"  warning: {w}")
