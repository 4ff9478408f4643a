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


def check_out_dir(out_dir: Path) -> None:
    """Refuse, before any work, an output directory that is a file or whose path the
    system refuses (a name too long, a component that is a file): one OutputError."""
    import os
    import stat

    from ...errors import OutputError
    from ...results.transaction import output_error

    try:
        st = os.stat(out_dir)
    except FileNotFoundError:
        return  # created when the command writes
    except OSError as exc:
        raise output_error(out_dir, exc) from None
    if not stat.S_ISDIR(st.st_mode):
        raise OutputError(f"cannot write {out_dir}: not a directory")
