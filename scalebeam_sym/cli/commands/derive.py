"""scalebeam derive [--check]: the same as python -m derive, from an installed checkout."""
from __future__ import annotations

from pathlib import Path


#: the one-line help of the command (read without building its options)
HELP = "regenerate generated/ from the symbolic model"


def add_parser(sub, name):
    p = sub.add_parser(name, help=HELP)
    p.add_argument("--check", action="store_true",
                   help="exit 1 if generated/ differs from a fresh derive (writes nothing)")
    p.add_argument("--out", type=Path, default=None, help="output directory")
    return p


def run(args) -> int:
    from scalebeam_derive.__main__ import main

    argv = (["--check"] if args.check else []) + (["--out", str(args.out)] if args.out else [])
    return main(argv)
