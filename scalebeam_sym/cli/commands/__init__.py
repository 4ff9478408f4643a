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


def dpi_number(text: str) -> float:
    """The type of ``--dpi N``: a number (an integer stays one); its range is the
    library's to check."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number: valid is dots per "
                                         "inch, e.g. --dpi 300") from None
    return int(x) if x.is_integer() else x


def add_figure_options(p, what: str = "the figures") -> None:
    """``--figure-format`` and ``--dpi`` of a command that writes figures with --out."""
    from ...plot.formats import DEFAULT_DPI, DPI_RANGE, FIGURE_FORMATS

    p.add_argument("--figure-format", choices=FIGURE_FORMATS, default=None,
                   help=f"the format of {what} written with --out: png (default), pdf or "
                        "svg (vector, for a paper)")
    p.add_argument("--dpi", type=dpi_number, default=None, metavar="N",
                   help=f"dots per inch of {what}, {DPI_RANGE[0]} to {DPI_RANGE[1]} "
                        f"(default {DEFAULT_DPI}; a PNG's pixels, a PDF's or SVG's raster "
                        "parts)")


def figure_options(args, writes: bool, why: str = "needs --out DIR") -> dict:
    """The library's ``figure_format`` and ``dpi`` from the command's flags, checked
    before any work; a flag given where no figure is written is refused (``why``)."""
    from ...errors import InputError
    from ...plot.formats import DEFAULT_DPI, DEFAULT_FORMAT, check_figure_options

    given = [(flag, key) for flag, key in (("--figure-format", "figure_format"),
                                           ("--dpi", "dpi")) if getattr(args, key) is not None]
    if given and not writes:
        flag, key = given[0]
        raise InputError(f"{flag} {why}: no figure is written otherwise", key=key,
                         value=getattr(args, key))
    fmt, dpi = check_figure_options(DEFAULT_FORMAT if args.figure_format is None
                                    else args.figure_format,
                                    DEFAULT_DPI if args.dpi is None else args.dpi)
    return {"figure_format": fmt, "dpi": dpi}
