"""One look at any result: the same few rows as a short text (``repr``) and as a short
HTML table (``_repr_html_``, for Jupyter), and the tabular views' pandas import.

A result class mixes in :class:`Summary` and gives :meth:`Summary._summary`: a title
(scene and load) and (label, text) rows of its main quantities with their units.  Neither
view ever prints an array: a grid of any size stays a few lines.
"""
from __future__ import annotations

import html
import math
from typing import Any, Iterable, Sequence

from ..errors import CannotRun

#: a line of the text view wraps after this many characters
WIDTH = 88


def number(x: Any, unit: str | None = None) -> str:
    """``x`` with 6 significant digits and its unit (none for a dimensionless ``'1'``);
    text and booleans as they are, None as null."""
    if x is None:
        return "null"
    if isinstance(x, (bool, str)) or not hasattr(x, "__float__"):
        return str(x)
    f = float(x)
    text = f"{f:.6g}" if math.isfinite(f) else str(f)
    return text if not unit or unit == "1" else f"{text} {unit}"


def span(values, unit: str | None = None) -> str:
    """``first … last (n)`` of a 1-D axis, never its values."""
    n = len(values)
    if n == 0:
        return "(0)"
    if n == 1:
        return f"{number(values[0], unit)} (1)"
    return f"{number(values[0])} … {number(values[-1], unit)} ({n})"


def text_view(kind: str, title: str, rows: Sequence[tuple[str, str]]) -> str:
    """``<kind title`` then the rows as ``label = text``, packed into lines of
    :data:`WIDTH` characters, and ``>``."""
    lines, line = [f"<{kind} {title}"], ""
    for label, text in rows:
        item = f"{label} = {text}"
        if line and len(line) + len(item) + 2 > WIDTH:
            lines.append(line + ",")
            line = ""
        line = f"{line}, {item}" if line else f"  {item}"
    if line:
        lines.append(line)
    return "\n".join(lines) + ">"


def html_view(kind: str, title: str, rows: Sequence[tuple[str, str]]) -> str:
    """A two-column HTML table of the rows under a bold caption, every text escaped."""
    body = "".join(f"<tr><th>{html.escape(label)}</th><td>{html.escape(text)}</td></tr>"
                   for label, text in rows)
    return (f"<table><caption><b>{html.escape(kind)}</b> {html.escape(title)}</caption>"
            f"{body}</table>")


class Summary:
    """``repr`` and ``_repr_html_`` from one :meth:`_summary` (a dataclass mixing this
    in says ``repr=False``, so that its generated repr does not replace this one)."""

    def _summary(self) -> tuple[str, list[tuple[str, str]]]:  # pragma: no cover
        raise NotImplementedError

    def __repr__(self) -> str:
        title, rows = self._summary()
        return text_view(type(self).__name__, title, rows)

    def _repr_html_(self) -> str:
        title, rows = self._summary()
        return html_view(type(self).__name__, title, rows)


def capped(rows: Iterable[tuple[str, str]], limit: int) -> list[tuple[str, str]]:
    """The first ``limit`` rows, and one row counting the rest."""
    rows = list(rows)
    if len(rows) <= limit:
        return rows
    return rows[:limit] + [("more", f"{len(rows) - limit} not shown (see to_dict())")]


def pandas():
    """The pandas module, or a one-line CannotRun naming how to install it (pandas is
    not a dependency of the package)."""
    try:
        import pandas as pd
    except ImportError:
        raise CannotRun("to_dataframe() needs pandas, which is not installed: "
                        "pip install pandas") from None
    return pd


__all__ = ["Summary", "number", "span", "text_view", "html_view", "capped", "pandas",
           "WIDTH"]
