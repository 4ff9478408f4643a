"""scalebeam sweep [SCENE] --vary KEY=START:STOP:N[:log] [--vary ...] [--json] [--out DIR]
[--format zarr|netcdf|npz|csv|json] [--resume] [--workers N] [--chunk POINTS]
[--dask ADDRESS|local] [--backend numpy|c] [--figure-format png|pdf|svg] [--dpi N]
[--quiet].

RED and the other scalar results over the outer-product grid, evaluated chunk by chunk
on every core (or on Dask).  --json prints one object with ``axes`` (key → values) and
``results`` (name → nested arrays of the grid's shape); --out without --format writes
``<scene>_sweep.json``, ``.csv`` and (one or two axes) a map of RED (PNG, or
--figure-format at --dpi) as one output transaction (all or none); --format writes ``<scene>_sweep.<ext>`` in that format only,
Zarr chunk by chunk (then --resume finishes an interrupted one).  A grid too large for
the memory is refused before any work.  Progress goes to stderr.
"""
from __future__ import annotations

import contextlib
import math
from pathlib import Path

from . import add_figure_options, address, check_out_dir, figure_options, names, out_dir
from ...errors import InputError
from ...sweeps.sizes import ZARR_HINT

#: --json prints every value; past this many points the text is no use on a terminal
JSON_MAX_POINTS = 100_000


#: the one-line help of the command (read without building its options)
HELP = "RED (and other scalars) of a scene over a parameter grid"
#: the library's arguments whose flag is not their name
FLAGS = {"chunk_points": "--chunk", "log": "--vary"}
#: the library's hints that have a command-line form of their own
HINTS = {ZARR_HINT: "write it chunk by chunk with --out DIR --format zarr, or use fewer "
                    "points per axis"}


def add_parser(sub, name):
    from ...sweeps.grid import DEFAULT_BACKEND
    from ...sweeps.stores import FORMATS

    p = sub.add_parser(name, help=HELP)
    p.add_argument("scene", nargs="?", default=None, help="scene TOML file or built-in name")
    p.add_argument("--vary", action="append", required=True, metavar="KEY=START:STOP:N[:log]",
                   help="one grid axis (repeatable); KEY is a scene key, e.g. delta_L, eta")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--out", metavar="DIR", type=out_dir, help="write the grid to DIR "
                   "(JSON, CSV and PNG unless --format says otherwise)")
    p.add_argument("--format", choices=FORMATS, default=None,
                   help="one output format; zarr is written chunk by chunk")
    p.add_argument("--resume", action="store_true",
                   help="finish an interrupted --format zarr sweep in DIR")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="threads (or Dask worker processes with --dask local); "
                        "default: every core")
    p.add_argument("--chunk", type=int, default=None, metavar="POINTS",
                   help="points per chunk (default: from the grid size and the workers)")
    p.add_argument("--dask", metavar="ADDRESS", default=None, type=address,
                   help="run the chunks on the Dask scheduler at ADDRESS, or 'local' for a "
                        "LocalCluster on this machine")
    p.add_argument("--backend", choices=("auto", "numpy", "c"), default=DEFAULT_BACKEND,
                   help="auto (default): C when a compiler works, else NumPy with a notice")
    p.add_argument("--gradients", nargs="?", const=True, default=False, metavar="KEYS",
                   type=names,
                   help="add the exact derivatives of the load's quantities (d<q>_d<key>) in "
                   "the varied keys, or in the comma-separated scene inputs KEYS")
    add_figure_options(p, "the sweep's figures (written without --format)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def _check_args(args, points: int) -> None:
    if args.json and points > JSON_MAX_POINTS:
        raise InputError(f"--json: the sweep has {points} points, too many to print usefully "
                         f"(at most {JSON_MAX_POINTS}): write it with --out DIR --format "
                         f"zarr (or netcdf, npz)")
    if args.format and not args.out:
        raise InputError(f"--format {args.format} needs --out DIR")
    if args.resume and args.format != "zarr":
        raise InputError("--resume needs --out DIR --format zarr (only Zarr is written "
                         "chunk by chunk)")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers = {args.workers} is out of range: valid range >= 1")
    if args.chunk is not None and args.chunk < 1:
        raise InputError(f"--chunk = {args.chunk} is out of range: valid range >= 1")


def run(args) -> int:
    import json
    import sys

    from ..grammar import parse_grid, parse_names
    from ...plot.files import sweep_files
    from ...results.progress import make_progress
    from ...results.transaction import OutputTransaction
    from ...scene.scene import load_scene
    from ...sweeps.driver import sweep
    from ...sweeps.stores import out_path

    out_dir = Path(args.out) if args.out else None
    if out_dir is not None:
        check_out_dir(out_dir)
    vary, log = parse_grid(args.vary)
    _check_args(args, math.prod(len(v) for v in vary.values()))
    figures = figure_options(args, out_dir is not None and not args.format,
                             "needs --out DIR without --format")
    scene = load_scene(args.scene)
    gradients = args.gradients if args.gradients is True else (
        parse_names(args.gradients) if args.gradients else False)
    progress = None if args.quiet else (
        lambda total, label, unit: make_progress(total, label, unit, stream=sys.stderr))
    files = out_dir is not None and not args.format  # JSON, CSV and PNG as one transaction
    with OutputTransaction(out_dir) if files else contextlib.nullcontext() as tx:
        res = sweep(scene, vary, backend=args.backend, log=log, workers=args.workers,
                    chunk_points=args.chunk, dask=args.dask, progress=progress,
                    gradients=gradients, resume=args.resume, format=args.format,
                    store=out_path(out_dir, scene.name, args.format) if args.format else None,
                    as_text=bool(args.json or files))
        doc = json.dumps(res.to_dict(), allow_nan=False) if args.json or files else None
        if tx is not None:
            for path, data in sweep_files(res, out_dir, doc, **figures).items():
                tx.write(path, data)
    if args.json:
        print(doc)
        return 0
    _print_summary(res)
    if res.store:
        print(f"  wrote {res.store}")
    return 0


def _print_summary(res) -> None:
    st = res.stats
    chunks = f"{st['chunks']} chunk{'s' if st['chunks'] != 1 else ''}"
    pool = st.get("pool", "threads")
    busy = max(1, min(st["workers"], st.get("computed_chunks", st["chunks"])))  # in use
    one = {"threads": "thread", "processes": "process"}
    where = "on Dask" if pool == "dask" else f"on {busy} {pool if busy != 1 else one[pool]}"
    print(f"sweep of scene {res.scene} ({res.load}), grid {' x '.join(map(str, res.shape))} "
          f"= {st['points']} points in {chunks} {where}, backend {st['backend']}")
    for k, v in res.axes.items():
        print(f"  axis {k}: {v[0]:.6g} .. {v[-1]:.6g} ({len(v)} values)")
    for k, r in res.ranges.items():
        if r is not None:
            print(f"  {k:<18} min {r[0]:.9g}  max {r[1]:.9g}")
    for n in res.notes:
        print(f"  note: {n}")
