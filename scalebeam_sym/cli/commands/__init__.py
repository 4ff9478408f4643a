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


def names(text: str) -> str:
    """The type of an option naming things (``--gradients KEYS``): an empty text is
    refused (it would silently mean none)."""
    if not text.strip(",").strip():
        raise argparse.ArgumentTypeError("'' names nothing: give comma-separated names, "
                                         "e.g. eta,theta0_deg")
    return text


def address(text: str) -> str:
    """The type of ``--dask ADDRESS``: an empty address is refused (it would silently run
    on threads)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("'' is empty: valid is a scheduler address "
                                         "(tcp://host:port) or 'local'")
    return text
