"""scalebeam sweep [SCENE] --vary KEY=START:STOP:N[:log] [--vary ...] [--json] [--out DIR].

RED and the other scalar results over the outer-product grid, evaluated vectorized.
--json prints one object with ``axes`` (key → values) and ``results`` (name → nested
arrays of the grid's shape); --out writes ``<scene>_sweep.json``, ``.csv`` and (one or two
axes) a ``.png`` map of RED, atomically.
"""
from __future__ import annotations

from pathlib import Path

from ..errors import InputError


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

    from ..io import atomic_write_many
    from ..numerics.sweep import sweep
    from ..scene import load_scene

    out_dir = Path(args.out) if args.out else None
    if out_dir is not None and out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--out = {args.out!r} is not a directory")
    scene = load_scene(args.scene)
    res = sweep(scene, args.vary, backend=args.backend)
    if out_dir is not None:
        from ..plots import render_sweep_png

        files = {out_dir / f"{res.scene}_sweep.json": json.dumps(res.to_dict()) + "\n",
                 out_dir / f"{res.scene}_sweep.csv": res.to_csv()}
        png = render_sweep_png(res)
        if png is not None:
            files[out_dir / f"{res.scene}_sweep.png"] = png
        from ..plots_damping import render_damping_sweep_png

        png = render_damping_sweep_png(res)
        if png is not None:
            files[out_dir / f"{res.scene}_damping.png"] = png
        atomic_write_many(files)
    if args.json:
        print(json.dumps(res.to_dict(), allow_nan=False))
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
