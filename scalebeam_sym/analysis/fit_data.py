"""Measured data as the user gives them: read, checked, one-line errors.

A data file is CSV with a header row naming its columns; which columns depends on what
the scene's load compares (its ``fit_data``):

- ``moment`` (a ramp's M̄(ψ) curves, a sine's loops): ``psi`` (rad) and ``Mbar`` (the
  normalized moment) always, ``psidot`` (rad/s, one value per row: several rates in one
  file; either sign for a load whose rate changes sign, such as a loop) optionally;
- ``peaks`` (a ring-down): ``t`` (s) and ``psi_mid`` (rad, the mid-span curvature at an
  extremum, with its sign), one row per peak in time order;
- ``cycle`` (a sine's loops where the film has state): ``t`` (s, the time in the
  periodic cycle from ψ = 0 rising; later times are taken modulo the period), ``omega``
  (rad/s, the frequency of the row's sine: several loops in one file) and ``Mbar``;

and ``sigma`` (the standard deviation of each measured value, same unit) optionally.
Every value must be a finite number; nothing in the file is evaluated.
"""
from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import InputError
from ..symbols import PARAMS


@dataclass(frozen=True)
class DataSpec:
    """The columns of one kind of fit data: ``value`` is the measured one (the one
    ``sigma`` is the standard deviation of)."""

    required: tuple[str, ...]
    optional: tuple[str, ...]
    value: str

    @property
    def columns(self) -> tuple[str, ...]:
        return self.required + self.optional


#: the data of each kind of fit (a load's ``fit_data``)
SPECS = {"moment": DataSpec(("psi", "Mbar"), ("psidot", "sigma"), "Mbar"),
         "peaks": DataSpec(("t", "psi_mid"), ("sigma",), "psi_mid"),
         "cycle": DataSpec(("t", "omega", "Mbar"), ("sigma",), "Mbar")}
#: every column a data file may have
COLUMNS = tuple(dict.fromkeys(c for spec in SPECS.values() for c in spec.columns))
REQUIRED = SPECS["moment"].required
#: a data file larger than this is not a measured curve (and is refused before reading)
MAX_DATA_BYTES = 64 << 20


def check_data(data: Mapping[str, Any], where: str = "data", kind: str = "moment",
               signed_rate: bool = False) -> dict[str, np.ndarray]:
    """The columns of ``data`` (a dict of arrays, a DataFrame) for a fit of ``kind``
    (:data:`SPECS`) as float arrays of one length, every value finite; ``moment`` data
    have ``psi`` >= 0 and ``psidot`` in (0, 1e6] rad/s (the parameter's band) unless
    ``signed_rate`` (a loop: any sign, |psidot| <= 1e6 rad/s), ``peaks`` data times
    ``t`` >= 0 s in increasing order, and ``sigma`` at least eps·max|value|; an
    InputError naming the column and row otherwise."""
    spec = SPECS[kind]
    cols = list(data)
    unknown = [k for k in cols if k not in spec.columns]
    if unknown:
        raise InputError(f"{where}: unknown column {unknown[0]!r}: valid columns for this "
                         f"scene's load are {', '.join(spec.columns)}")
    missing = [k for k in spec.required if k not in cols or data[k] is None]
    if missing:
        raise InputError(f"{where}: missing column {missing[0]!r} (required: "
                         f"{', '.join(spec.required)}; optional: {', '.join(spec.optional)})")
    out: dict[str, np.ndarray] = {}
    for k in spec.columns:
        if k not in cols or data[k] is None:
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
    if out[spec.required[0]].size == 0:
        raise InputError(f"{where}: no data rows")
    _positive(out, "sigma", where, "sigma > 0")
    _positive(out, "omega", where, "omega > 0 rad/s")
    if "psidot" in out:
        top = PARAMS["psidot"].upper
        if not signed_rate:
            _positive(out, "psidot", where, f"(0, {top:g}] rad/s")
        fast = np.flatnonzero(np.abs(out["psidot"]) > top)
        if fast.size:
            rng = f"[-{top:g}, {top:g}]" if signed_rate else f"(0, {top:g}]"
            raise InputError(f"{where}: psidot = {float(out['psidot'][fast[0]])!r} at data row "
                             f"{fast[0] + 1} is out of range: valid range {rng} rad/s")
    if "sigma" in out:
        # a standard deviation below the rounding of the data's own float64 numbers
        # claims a precision they do not carry (and its weights 1/sigma overflow)
        floor = np.finfo(float).eps * max(float(np.max(np.abs(out[spec.value]))),
                                          np.finfo(float).tiny)
        small = np.flatnonzero(out["sigma"] < floor)
        if small.size:
            raise InputError(f"{where}: sigma = {float(out['sigma'][small[0]])!r} at data row "
                             f"{small[0] + 1} is out of range: valid range >= "
                             f"eps*max|{spec.value}| = {floor:.3g} (below the data's own "
                             "float64 rounding)")
    if "psi" in out and not signed_rate:
        neg = np.flatnonzero(out["psi"] < 0)
        if neg.size:
            raise InputError(f"{where}: psi = {float(out['psi'][neg[0]])!r} at data row {neg[0] + 1} is out "
                             "of range: valid range [0, psi_lock) rad")
    if "t" in out:
        neg = np.flatnonzero(out["t"] < 0)
        if neg.size:
            raise InputError(f"{where}: t = {float(out['t'][neg[0]])!r} at data row {neg[0] + 1} is out "
                             "of range: valid range t >= 0 s (from the release, or the "
                             "cycle's start)")
        back = np.flatnonzero(np.diff(out["t"]) <= 0) if kind == "peaks" else []
        if len(back):
            i = back[0] + 2
            raise InputError(f"{where}: t = {float(out['t'][i - 1])!r} at data row {i} is not after "
                             f"the row before (t = {float(out['t'][i - 2])!r}): peaks in "
                             "increasing time")
    return out


def _positive(out: dict, key: str, where: str, rng: str) -> None:
    if key in out:
        bad = np.flatnonzero(out[key] <= 0)
        if bad.size:
            raise InputError(f"{where}: {key} = {float(out[key][bad[0]])!r} at data row {bad[0] + 1} is "
                             f"out of range: valid range {rng}")


def read_data(path: str | Path, kind: str = "moment", signed_rate: bool = False
              ) -> dict[str, np.ndarray]:
    """The checked columns of a data CSV file (see the module docstring) for a fit of
    ``kind``, as :func:`check_data` checks them."""
    from ..input_files import read_bounded

    where = str(path)
    data = read_bounded(path, MAX_DATA_BYTES, f"data file {where!r}")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"{where}: not UTF-8 text") from None
    if "\x00" in text:
        raise InputError(f"{where}: binary (it contains NUL bytes), not CSV text")
    return parse_csv(text, where, kind, signed_rate)


def parse_csv(text: str, where: str = "data", kind: str = "moment",
              signed_rate: bool = False) -> dict[str, np.ndarray]:
    """The checked columns of CSV ``text`` with a header row."""
    reader = csv.reader(io.StringIO(text))
    try:
        rows = [r for r in reader if any(c.strip() for c in r)]
    except csv.Error as exc:  # a field over csv's limit (128 kB), a NUL, a stray quote
        raise InputError(f"{where}: line {reader.line_num} is not CSV: {exc}") from None
    if not rows:
        spec = SPECS[kind]
        raise InputError(f"{where}: empty file (expected a header row "
                         f"{','.join(spec.required)}[,{'][,'.join(spec.optional)}] and "
                         "data rows)")
    header = [c.strip() for c in rows[0]]
    if len(set(header)) != len(header):
        raise InputError(f"{where}: a column is named twice in the header {header}")
    cols: dict[str, list[float]] = {h: [] for h in header}
    valid = SPECS[kind].columns
    if any(h not in valid for h in header):
        bad = next(h for h in header if h not in valid)
        hint = " (the first row must be a header)" if _is_number(bad) else ""
        raise InputError(f"{where}: unknown column {bad!r}{hint}: valid columns for this "
                         f"scene's load are {', '.join(valid)}")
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
    return check_data(cols, where, kind, signed_rate)


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


__all__ = ["COLUMNS", "SPECS", "DataSpec", "check_data", "read_data", "parse_csv"]
