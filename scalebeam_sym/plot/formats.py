"""Figure files: the formats a figure is written in (PNG, PDF, SVG) and its resolution,
checked, and a Figure's bytes in one of them, the same bytes for the same figure.

``figure_format``: "png" (raster, ``dpi`` pixels per inch), "pdf" or "svg" (vector: the
figure's size is its inches, and ``dpi`` sets only the resolution of a raster part such
as a map's mesh when matplotlib rasterizes it).  ``dpi`` lies in :data:`DPI_RANGE`:
below 50 dots per inch the 8-point text of a figure is under 6 pixels high and cannot be
read; above 1200 (the resolution journals ask of line art at most) a 10-inch figure is
12 000 pixels wide, about 250 MB of pixels in memory before it is compressed.

PDF and SVG carry no creation date and SVG's element ids are salted with a fixed text,
so a figure written twice is the same bytes (with the same matplotlib).
"""
from __future__ import annotations

import io
import math
import numbers

from ..errors import InputError

#: the formats a figure file may be written in; the first is the default
FIGURE_FORMATS = ("png", "pdf", "svg")
DEFAULT_FORMAT = "png"
#: dots per inch of a figure when nothing says otherwise
DEFAULT_DPI = 120
#: the dots per inch a figure may be written at (see the module's docstring)
DPI_RANGE = (50, 1200)
#: what matplotlib writes as the date of a vector file (None: none at all)
_NO_DATE = {"pdf": {"CreationDate": None}, "svg": {"Date": None}}


def check_figure_options(figure_format: str = DEFAULT_FORMAT, dpi: float = DEFAULT_DPI
                         ) -> tuple[str, float]:
    """(figure_format, dpi) when both are valid, else one :class:`InputError` naming the
    argument, the value and the valid range."""
    if not isinstance(figure_format, str) or figure_format not in FIGURE_FORMATS:
        valid = ", ".join(repr(f) for f in FIGURE_FORMATS)
        raise InputError(f"figure_format = {figure_format!r} is not a figure format: "
                         f"valid are {valid}", argument="figure_format", key="figure_format",
                         value=figure_format, valid=valid)
    lo, hi = DPI_RANGE
    ok = (isinstance(dpi, numbers.Real) and not isinstance(dpi, bool)
          and math.isfinite(float(dpi)) and lo <= float(dpi) <= hi)
    if not ok:
        raise InputError(f"dpi = {dpi!r} is out of range: valid range [{lo}, {hi}] dots "
                         "per inch", argument="dpi", key="dpi", value=dpi,
                         valid=f"[{lo}, {hi}]")
    return figure_format, dpi


def figure_name(stem: str, figure_format: str = DEFAULT_FORMAT) -> str:
    """The file name of a figure: ``stem`` with the format's extension."""
    return f"{stem}.{figure_format}"


def figure_bytes(fig, figure_format: str = DEFAULT_FORMAT, dpi: float = DEFAULT_DPI) -> bytes:
    """The figure, laid out tight, as the bytes of a ``figure_format`` file (the caller
    writes them atomically)."""
    from matplotlib import rc_context

    figure_format, dpi = check_figure_options(figure_format, dpi)
    fig.tight_layout()
    buf = io.BytesIO()
    if figure_format == "png":
        fig.savefig(buf, format="png", dpi=dpi)
    else:
        # a fixed salt: SVG's clip-path and hatch ids are otherwise random per write
        with rc_context({"svg.hashsalt": "scalebeam-figure"}):
            fig.savefig(buf, format=figure_format, dpi=dpi,
                        metadata=_NO_DATE[figure_format])
    return buf.getvalue()


__all__ = ["FIGURE_FORMATS", "DEFAULT_FORMAT", "DEFAULT_DPI", "DPI_RANGE",
           "check_figure_options", "figure_name", "figure_bytes"]
