"""CLI subcommands: each module has ``add_parser(subparsers)`` and ``run(args) -> int``."""
from __future__ import annotations

import argparse
from pathlib import Path


def out_dir(text: str) -> Path:
    """The type of every ``--out DIR``: ``~`` expanded; an empty name is refused (it would
    otherwise mean no output at all, or the working directory)."""
    if not text:
        raise argparse.ArgumentTypeError(
            "'' is empty: valid is the path of a directory (created if missing), "
            "e.g. --out results")
    return Path(text).expanduser()
