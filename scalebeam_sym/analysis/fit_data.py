"""Measured M̄(ψ) curves as the user gives them: read, checked, one-line errors.

A data file is CSV with a header row naming its columns: ``psi`` (rad) and ``Mbar``
(the normalized moment) always, ``psidot`` (rad/s, one value per row: several rates in
one file) and ``sigma`` (the standard deviation of each ``Mbar``, same unit) optionally.
Every value must be a finite number; nothing in the file is evaluated.
"""
from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import InputError
from ..symbols import PARAMS

COLUMNS = ("psi", "Mbar", "psidot", "sigma")
REQUIRED = ("psi", "Mbar")
#: a data file larger than this is not a measured curve (and is refused before reading)
MAX_DATA_BYTES = 64 << 20


def check_data(data: Mapping[str, Any], where: str = "data") -> dict[str, np.ndarray]:
    """The columns of ``data`` as float arrays of one length, every value finite,
    ``psi`` >= 0, ``psidot`` in (0, 1e6] rad/s (the parameter's band) and ``sigma`` at
    least eps·max|Mbar|; an InputError naming the column otherwise."""
    unknown = [k for k in data if k not in COLUMNS]
    if unknown:
        raise InputError(f"{where}: unknown column {unknown[0]!r}: valid columns are "
                         f"{', '.join(COLUMNS)}")
    missing = [k for k in REQUIRED if k not in data or data[k] is None]
    if missing:
        raise InputError(f"{where}: missing column {missing[0]!r} (required: "
                         f"{', '.join(REQUIRED)}; optional: psidot, sigma)")
    out: dict[str, np.ndarray] = {}
    for k in COLUMNS:
        if k not in data or data[k] is None:
            continue
        try:
            a = np.asarray(data[k], dtype=float).ravel()
        except (TypeError, ValueError):
            raise InputError(f"{where}: column {k!r} is not numeric") from None
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise InputError(f"{where}: {k} = {float(a[bad[0]])!r} at data row {bad[0] + 1} is not a "
                             "finite number")
        out[k] = a
    n = {k: a.size for k, a in out.items()}
    if len(set(n.values())) != 1:
        raise InputError(f"{where}: columns of different lengths {n}")
    if out["psi"].size == 0:
        raise InputError(f"{where}: no data rows")
    _positive(out, "sigma", where, "sigma > 0")
    _positive(out, "psidot", where, "psidot > 0 rad/s")
    if "psidot" in out:
        top = PARAMS["psidot"].upper
        fast = np.flatnonzero(out["psidot"] > top)
        if fast.size:
            raise InputError(f"{where}: psidot = {float(out['psidot'][fast[0]])!r} at data row "
                             f"{fast[0] + 1} is out of range: valid range (0, {top:g}] rad/s")
    if "sigma" in out:
        # a standard deviation below the rounding of the data's own float64 numbers
        # claims a precision they do not carry (and its weights 1/sigma overflow)
        floor = np.finfo(float).eps * max(float(np.max(np.abs(out["Mbar"]))),
                                          np.finfo(float).tiny)
        small = np.flatnonzero(out["sigma"] < floor)
        if small.size:
            raise InputError(f"{where}: sigma = {float(out['sigma'][small[0]])!r} at data row "
                             f"{small[0] + 1} is out of range: valid range >= eps*max|Mbar| "
                             f"= {floor:.3g} (below the data's own float64 rounding)")
    neg = np.flatnonzero(out["psi"] < 0)
    if neg.size:
        raise InputError(f"{where}: psi = {float(out['psi'][neg[0]])!r} at data row {neg[0] + 1} is out "
                         "of range: valid range [0, psi_lock) rad")
    return out


def _positive(out: dict, key: str, where: str, rng: str) -> None:
    if key in out:
        bad = np.flatnonzero(out[key] <= 0)
        if bad.size:
            raise InputError(f"{where}: {key} = {float(out[key][bad[0]])!r} at data row {bad[0] + 1} is "
                             f"out of range: valid range {rng}")


def read_data(path: str | Path) -> dict[str, np.ndarray]:
    """The checked columns of a data CSV file (see the module docstring)."""
    from ..input_files import read_bounded

    where = str(path)
    data = read_bounded(path, MAX_DATA_BYTES, f"data file {where!r}")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"{where}: not UTF-8 text") from None
    if "\x00" in text:
        raise InputError(f"{where}: binary (it contains NUL bytes), not CSV text")
    return parse_csv(text, where)


def parse_csv(text: str, where: str = "data") -> dict[str, np.ndarray]:
    """The checked columns of CSV ``text`` with a header row."""
    reader = csv.reader(io.StringIO(text))
    try:
        rows = [r for r in reader if any(c.strip() for c in r)]
    except csv.Error as exc:  # a field over csv's limit (128 kB), a NUL, a stray quote
        raise InputError(f"{where}: line {reader.line_num} is not CSV: {exc}") from None
    if not rows:
        raise InputError(f"{where}: empty file (expected a header row psi,Mbar[,psidot]"
                         "[,sigma] and data rows)")
    header = [c.strip() for c in rows[0]]
    if len(set(header)) != len(header):
        raise InputError(f"{where}: a column is named twice in the header {header}")
    cols: dict[str, list[float]] = {h: [] for h in header}
    if any(h not in COLUMNS for h in header):
        bad = next(h for h in header if h not in COLUMNS)
        hint = " (the first row must be a header)" if _is_number(bad) else ""
        raise InputError(f"{where}: unknown column {bad!r}{hint}: valid columns are "
                         f"{', '.join(COLUMNS)}")
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise InputError(f"{where}: line {i} has {len(row)} fields, the header "
                             f"{len(header)}")
        for h, cell in zip(header, row):
            try:
                cols[h].append(float(cell))
            except ValueError:
                raise InputError(f"{where}: line {i}: {h} = {cell.strip()!r} is not a "
                                 "number") from None
    return check_data(cols, where)


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


__all__ = ["COLUMNS", "check_data", "read_data", "parse_csv"]
