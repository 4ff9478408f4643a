"""scalebeam compare [SET.toml] [--json] [--out DIR]: damping mechanisms side by side.

The loss factor of each mechanism of a comparison set (default: the built-in
``scenes/compare/set.toml``, which lists its mechanisms and how each is matched to the
reference) against Omega/Omega_n and against the amplitude, and a few measured sentences
on how they differ.  --out writes ``compare.png``, ``compare.json`` and ``compare.csv``
atomically.
"""
from __future__ import annotations

from pathlib import Path

from . import check_out_dir, out_dir


#: the one-line help of the command (read without building its options)
HELP = ("loss factor of damping mechanisms against frequency and "
        "amplitude (built-in set: scenes/compare/set.toml)")


def add_parser(sub, name):
    p = sub.add_parser(name, help=HELP)
    p.add_argument("set", nargs="?", default=None, help="comparison set TOML (default: "
                   "built-in compare/set.toml)")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--out", metavar="DIR", type=out_dir,
                   help="write compare.png/.json/.csv to DIR")
    p.add_argument("--backend", choices=("auto", "numpy", "c"), default="auto",
                   help="auto (default): C when a compiler works, else NumPy with a notice")
    return p


def _csv(c) -> str:
    from ...results.result import csv_text

    names, cols = [], []
    for m in c.mechanisms:
        tag = m.label.replace(",", "").replace(" ", "_").replace("=", "")
        names += ["omega_ratio", f"loss_factor[{tag}]", f"tan_delta[{tag}]"]
        cols += [m.omega_ratio, m.loss_factor_omega, m.tan_delta_omega]
    # one block per axis: frequency first, amplitude rows after with their own header
    text = csv_text(names, cols)
    names, cols = [], []
    for m in c.mechanisms:
        tag = m.label.replace(",", "").replace(" ", "_").replace("=", "")
        names += ["amplitude", f"loss_factor[{tag}]"]
        cols += [m.amplitude, m.loss_factor_amplitude]
    return text + "\n" + csv_text(names, cols)


def run(args) -> int:
    import json

    from ...studies.compare import compare, statements
    from ...results.transaction import atomic_write_many

    out_dir = Path(args.out) if args.out else None
    if out_dir is not None:
        check_out_dir(out_dir)
    from ...evaluators.backends import backend_name

    c = compare(args.set, backend=backend_name(args.backend))
    if out_dir is not None:
        from ...plot.damping import compare_series, render_compare_png

        atomic_write_many({out_dir / "compare.png": render_compare_png(compare_series(c)),
                           out_dir / "compare.json": json.dumps(c.to_dict()) + "\n",
                           out_dir / "compare.csv": _csv(c)})
    if args.json:
        print(json.dumps(c.to_dict(), allow_nan=False))
        return 0
    for s in statements(c):
        print(s)
    return 0
