"""Every text grammar of the command line, read into the values the library takes.

``KEY=START:STOP:N[:log]`` or ``KEY=V1,V2,...`` (a sweep axis), ``KEY=LO:HI`` (design
variables; fit bounds, where either end may be empty), ``NAME=VALUE`` lists, ``Q=V``
(a design target), ``Q>=V`` / ``Q<=V`` (a constraint) and comma-separated names.  Numbers
are read with ``float()`` and never evaluated; each mistake is one
:class:`~scalebeam_sym.errors.InputError` line naming the flag, the text and what it
should look like, with ``key``, ``value`` and ``valid`` set.  Whether a key exists, may
vary or lies in its range is the library's to say: these parsers only read the text.
"""
from __future__ import annotations

import math
import re
from typing import Iterable

import numpy as np

from ..errors import InputError

#: the largest number of values of one sweep axis written as START:STOP:N
MAX_AXIS_POINTS = 10_000_000
VARY_FORM = "KEY=START:STOP:N[:log] or KEY=V1,V2,..."
_CONSTRAINT = re.compile(r"^\s*([A-Za-z_]\w*)\s*(>=|<=)\s*(\S+)\s*$")
_NAME = re.compile(r"^[A-Za-z_][\w.]*$")


def _assignment(text: str, option: str, form: str) -> tuple[str, str]:
    """``"NAME=REST"`` → (NAME, REST), both stripped; NAME a (dotted) identifier."""
    name, eq, rest = str(text).partition("=")
    name = name.strip()
    if not eq or not _NAME.match(name):
        raise InputError(f"{option} {text!r} is not {form}", key=option, value=text,
                         valid=form)
    return name, rest.strip()


def parse_number(text: str, what: str) -> float:
    """A finite float from user text (``what`` names it in the error)."""
    try:
        x = float(text)
    except ValueError:
        raise InputError(f"{what} = {text!r} is not a number", key=what, value=text,
                         valid="a finite number") from None
    if not math.isfinite(x):
        raise InputError(f"{what} = {text!r} is not a finite number", key=what, value=text,
                         valid="a finite number")
    return x


def parse_interval(text: str, name: str, option: str, open_ends: bool = False
                   ) -> tuple[float | None, float | None]:
    """``"LO:HI"`` → (LO, HI); with ``open_ends`` an empty side is None (the key's own
    limit), else both sides are required."""
    form = "KEY=LOWER:UPPER" + (" (either side may be empty)" if open_ends else "")
    lo, colon, hi = text.partition(":")
    if not colon or ":" in hi or (not open_ends and not (lo.strip() and hi.strip())):
        raise InputError(f"{option} {name}={text!r} is not {form}", key=name, value=text,
                         valid=form)
    return (parse_number(lo, f"{option} lower bound of {name}") if lo.strip() else None,
            parse_number(hi, f"{option} upper bound of {name}") if hi.strip() else None)


def parse_bounds(spec: str, option: str = "--vary") -> tuple[str, tuple[float, float]]:
    """``"eta=2:10"`` → ("eta", (2.0, 10.0)): one design variable and its bounds."""
    name, text = _assignment(spec, option, "KEY=LOWER:UPPER")
    return name, parse_interval(text, name, option)


def parse_assignments(texts: Iterable[str] | None, option: str) -> dict[str, str]:
    """``["m=0.2:3", "Lambda=0:1,l=..."]`` → {"m": "0.2:3", ...} (comma-separated or
    repeated; a name given twice is an error)."""
    out: dict[str, str] = {}
    for text in texts or ():
        for item in str(text).split(","):
            if not item.strip():
                continue
            name, value = _assignment(item.strip(), option, "NAME=VALUE")
            if name in out:
                raise InputError(f"{option}: {name!r} given twice", key=name)
            out[name] = value
    return out


def parse_fit_bounds(texts: Iterable[str] | None, option: str = "--bounds"
                     ) -> dict[str, tuple[float | None, float | None]]:
    """``--bounds m=0.2:3,Lambda=:1`` → {"m": (0.2, 3.0), "Lambda": (None, 1.0)}."""
    return {n: parse_interval(t, n, option, open_ends=True)
            for n, t in parse_assignments(texts, option).items()}


def parse_values(texts: Iterable[str] | None, option: str) -> dict[str, float]:
    """``--start m=0.5,Lambda=0.2`` → {"m": 0.5, "Lambda": 0.2}."""
    return {n: parse_number(t, f"{option} {n}")
            for n, t in parse_assignments(texts, option).items()}


def parse_ties(texts: Iterable[str] | None, free: Iterable[str], option: str = "--tie"
               ) -> dict:
    """``--tie "Lambda=2*m"`` (repeatable) → {"Lambda": 2*m} as SymPy expressions in the
    free names, parsed by the scene laws' safe parser (nothing is evaluated)."""
    from ..model.custom_law import VARIABLE, parse_viscosity

    names = {n: 0.0 for n in free}  # real symbols: no sign is assumed
    out = {}
    for text in texts or ():
        name, expr = _assignment(text, option, "NAME=EXPRESSION in the free names")
        if name in out:
            raise InputError(f"{option} {name} is given twice", key=name, value=text)
        law = parse_viscosity(expr, names, key=f"{option} {name}")
        if any(s.name == VARIABLE for s in law.expr.free_symbols):
            raise InputError(f"{option} {name}: {VARIABLE!r} is not a free parameter: free "
                             f"are {', '.join(names)}", key=name, value=expr)
        out[name] = law.expr
    return out


def parse_names(text: str) -> list[str]:
    """``"m, Lambda"`` → ["m", "Lambda"] (empty items dropped)."""
    return [n.strip() for n in str(text).split(",") if n.strip()]


def parse_vary(spec: str, option: str = "--vary") -> tuple[str, np.ndarray, bool]:
    """``"KEY=START:STOP:N[:log]"`` or ``"KEY=V1,V2,..."`` → (KEY, values, log)."""
    name, rng = _assignment(spec, option, VARY_FORM)
    bad = dict(key=name, value=spec, valid=VARY_FORM)
    parts = rng.split(":")
    if len(parts) == 1:
        return name, np.array([parse_number(x, f"{option} {name}")
                               for x in rng.split(",")]), False
    try:
        # an axis is linear unless it says log: one spelling per meaning
        if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] != "log"):
            raise ValueError
        start, stop, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise InputError(f"{option} {spec!r} is not KEY=START:STOP:N[:log] (N an integer "
                         ">= 1; linear spacing unless :log)", **bad) from None
    if not 1 <= n <= MAX_AXIS_POINTS:
        raise InputError(f"{option} {spec!r}: N = {n} is out of range: valid range "
                         f"[1, {MAX_AXIS_POINTS:.0e}]", key=name, value=n,
                         valid=f"[1, {MAX_AXIS_POINTS:.0e}]")
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise InputError(f"{option} {spec!r}: START and STOP must be finite", **bad)
    log = len(parts) == 4 and parts[3] == "log"
    if log and (start <= 0 or stop <= 0):
        raise InputError(f"{option} {spec!r}: a log axis needs START > 0 and STOP > 0",
                         key=name, value=spec, valid="START > 0 and STOP > 0")
    values = np.geomspace(start, stop, n) if log else np.linspace(start, stop, n)
    return name, values, log


def parse_grid(specs: Iterable[str], option: str = "--vary"
               ) -> tuple[dict[str, np.ndarray], tuple[str, ...]]:
    """Repeated ``--vary`` texts → (vary, log): the mapping key → values that
    :func:`scalebeam_sym.sweeps.driver.sweep` takes and the keys of its log axes."""
    vary: dict[str, np.ndarray] = {}
    log = []
    for spec in specs:
        name, values, is_log = parse_vary(spec, option)
        if name in vary:
            raise InputError(f"{option} {name} is given twice", key=name)
        vary[name] = values
        if is_log:
            log.append(name)
    return vary, tuple(log)


def parse_design_vary(specs: Iterable[str], option: str = "--vary"
                      ) -> dict[str, tuple[float, float]]:
    """Repeated ``--vary KEY=LOWER:UPPER`` → the mapping design() takes."""
    vary: dict[str, tuple[float, float]] = {}
    for spec in specs:
        name, bounds = parse_bounds(spec, option)
        if name in vary:
            raise InputError(f"{option} {name} is given twice", key=name)
        vary[name] = bounds
    return vary


def parse_target(spec: str, option: str = "--target") -> tuple[str, float]:
    """``"RED=0.3"`` → ("RED", 0.3)."""
    name, value = _assignment(spec, option, "QUANTITY=VALUE")
    if not value:
        raise InputError(f"{option} {spec!r} is not QUANTITY=VALUE", key=name, value=spec,
                         valid="QUANTITY=VALUE")
    return name, parse_number(value, f"{option} {name}")


def parse_constraint(spec: str, option: str = "--constraint") -> tuple[str, str, float]:
    """``"U_el>=0.05"`` → ("U_el", ">=", 0.05), the tuple design() takes."""
    m = _CONSTRAINT.match(str(spec))
    if not m:
        raise InputError(f"{option} {spec!r} is not QUANTITY>=VALUE or QUANTITY<=VALUE",
                         key=option, value=spec, valid="QUANTITY>=VALUE or QUANTITY<=VALUE")
    return m.group(1), m.group(2), parse_number(m.group(3), f"{option} {m.group(1)}")


__all__ = ["MAX_AXIS_POINTS", "parse_number", "parse_interval", "parse_bounds",
           "parse_assignments", "parse_fit_bounds", "parse_values", "parse_names",
           "parse_vary", "parse_grid", "parse_design_vary", "parse_target",
           "parse_constraint"]
