"""A new scene as TOML text: every table, every key commented out at its default with its
unit, valid range and meaning, and the keys its load requires set, so the file runs as
it is written.

``scene_template(load)`` reads the keys through :func:`~.keys_doc.key_rows` (the rows
docs/scenes.md is made of) and asks the load (:mod:`scalebeam_sym.loads`) for its keys,
what it requires and a valid value of each: a new load kind or key appears here without
editing this file.  It returns text and writes nothing.
"""
from __future__ import annotations

import json
import math
import textwrap
from string import Template

from ..errors import InputError
from ..loads import DEFAULT_KIND, LOADS
from .keys_doc import key_rows, tables

#: the head of the file
_HEAD = Template("""\
$title
#
# Every key a scene may set is listed below, commented out at its default: uncomment a
# line and change its value to set it.  The load's kind, and any key it requires, are
# set (to a valid value).  Values are SI unless the unit says otherwise; a range in [ ]
# includes its end, in ( ) excludes it; a default of (none) means the key is derived,
# optional, or required only by an effect or law that uses it.  The reference:
# docs/scenes.md.""")

#: one key: its meaning, unit and range, then the line that sets it
_KEY = Template("""\
$about
$prefix$name = $value""")

_WIDTH = 88


def _toml(value) -> str:
    """``value`` as a TOML value (numbers, strings, lists of strings)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return json.dumps(str(value), ensure_ascii=False)


def _key(row: dict, setting: dict) -> str:
    about = f"{row['meaning']} (unit {row['unit']}; valid {row['range']})"
    lines = textwrap.wrap(about, _WIDTH, initial_indent="# ", subsequent_indent="#   ")
    if row["path"] in setting:
        prefix, value = "", _toml(setting[row["path"]])
    else:
        prefix = "# "
        value = "(none)" if row["default"] is None else _toml(row["default"])
    return _KEY.substitute(about="\n".join(lines), prefix=prefix, name=row["key"],
                           value=value)


def scene_template(load: str | None = None) -> str:
    """The TOML text of a new scene with a ``load`` load (default: the default kind): it
    runs unchanged.  An unknown kind is an :class:`~scalebeam_sym.errors.InputError`
    naming the valid ones.  Each key is commented with its unit (values are SI unless
    the unit says otherwise, e.g. ``theta0_deg`` in deg).

    >>> 'kind = "sine"' in scene_template("sine")
    True
    >>> "# substrate Young's modulus (unit Pa;" in scene_template()
    True
    """
    kind = DEFAULT_KIND if load is None else load
    if kind not in LOADS:
        valid = ", ".join(LOADS)
        raise InputError(f"load = {kind!r} is not a load kind: valid {valid}",
                         argument="load", key="load.kind", value=kind, valid=valid)
    chosen = LOADS[kind]
    setting = {"load.kind": kind, **{k: chosen.example[k] for k in chosen.required}}
    # the other loads' own keys would be ignored by this one: they are left out
    others = {k.path for ld in LOADS.values() if ld is not chosen for k in ld.keys}
    own = {k.path for k in chosen.keys}
    title = textwrap.wrap(f"A scene of scalebeam-sym with a {kind} load: {chosen.meaning}.",
                          _WIDTH, initial_indent="# ", subsequent_indent="# ")
    parts = [_HEAD.substitute(title="\n".join(title))]
    for table in tables():
        rows = [r for r in key_rows(table) if r["path"] not in others - own]
        block = "\n\n".join(_key(r, setting) for r in rows)
        parts.append(block if not table else f"[{table}]\n{block}")
    return "\n\n".join(parts) + "\n"


__all__ = ["scene_template"]
