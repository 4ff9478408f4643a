"""scalebeam sweep [SCENE] --vary KEY=START:STOP:N[:log] [--vary ...] [--json] [--out DIR].

RED and the other scalar results over the outer-product grid, evaluated vectorized.
--json prints one object with ``axes`` (key → values) and ``results`` (name → nested
arrays of the grid's shape); --out writes ``<scene>_sweep.json``, ``.csv`` and (one or two
axes) a ``.png`` map of RED as one output transaction: all or none.  A grid too large for
the memory is refused before any work; an unwritable DIR before the sweep starts.
"""
from __future__ import annotations

import contextlib
from pathlib import Path


def add_parser(sub, name):
    p = sub.add_parser(name, help="RED (and other scalars) of a scene over a parameter grid")
    p.add_argument("scene", nargs="?", default=None, help="scene TOML file or built-in name")
    p.add_argument("--vary", action="append", required=True, metavar="KEY=START:STOP:N[:log]",
                   help="one grid axis (repeatable); KEY is a scene key, e.g. delta_L, eta")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--out", metavar="DIR", help="write JSON, CSV (and PNG) of the grid to DIR")
    p.add_argument("--backend", choices=("auto", "numpy", "c"), default="auto",
                   help="auto (default): C when a compiler works, else NumPy with a notice")
    return p


def run(args) -> int:
    import json

    import numpy as np

    from ..io import OutputTransaction
    from ..numerics.sweep import sweep
    from ..scene import load_scene

    out_dir = Path(args.out) if args.out else None
    scene = load_scene(args.scene)
    with OutputTransaction(out_dir) if out_dir else contextlib.nullcontext() as tx:
        res = sweep(scene, args.vary, backend=args.backend)
        doc = json.dumps(res.to_dict(), allow_nan=False) if tx is not None or args.json \
            else None
        if tx is not None:
            from ..plots import render_sweep_png

            tx.write(out_dir / f"{res.scene}_sweep.json", doc + "\n")
            tx.write(out_dir / f"{res.scene}_sweep.csv", res.csv_chunks())
            png = render_sweep_png(res)
            if png is not None:
                tx.write(out_dir / f"{res.scene}_sweep.png", png)
    if args.json:
        print(doc)
        return 0
    print(f"sweep of scene {res.scene} ({res.load}), grid {' x '.join(map(str, res.shape))} "
          f"= {res.stats['points']} points")
    for k, v in res.axes.items():
        print(f"  axis {k}: {v[0]:.6g} .. {v[-1]:.6g} ({len(v)} values)")
    for k, v in res.results.items():
        a = np.asarray(v, float)
        if a.size and np.isfinite(a).any():
            print(f"  {k:<18} min {np.nanmin(a):.9g}  max {np.nanmax(a):.9g}")
    for n in res.notes:
        print(f"  note: {n}")
    return 0
