"""The keys a scene may set: the parameter table's rows with a scene table, the registry's
variant and custom-law keys, and the scene-only keys (load, output, tolerance).

A new parameter (a ``symbols.PARAMS`` row with ``table=``) or a new effect variant becomes
a key here without editing this file.
"""
from __future__ import annotations

import difflib
import math
from typing import Any, Mapping

import numpy as np

from ..evaluators import registry
from ..loads import DEFAULT_KIND, LOADS
from ..symbols import CHOICES, PARAM_TABLES, PARAMS, Key


def _from_param(table: str, name: str, **override) -> Key:
    p = PARAMS[name]
    kw = dict(unit=p.unit, lower=p.lower, upper=p.upper, lower_open=p.lower_open,
              upper_open=p.upper_open, default=p.default, source=p.source, meaning=p.meaning)
    kw.update(override)
    return Key(table, name, "float", **kw)


LOAD_KINDS = tuple(LOADS)
WRITE_KINDS = ("json", "csv", "png")
TABLES = (*PARAM_TABLES, "load", "output")

#: the order keys are listed in messages (parameters not named here follow)
_ORDER = ("E_B", "H", "L_B", "rho_B", "E_sc", "b", "d", "l", "eta", "L", "D", "theta0", "C_B",
          "n", "mu0", "mu_inf", "Lambda", "m", "alpha_L", "delta_L", "psidot")
#: per-parameter changes of the scene key from the table's entry: the key a scene uses
#: (θ0 in degrees), a bound or a default the table cannot hold
_OVERRIDES: dict[str, dict] = {
    "eta": dict(default=None),
    "m": dict(default=None),
    "psidot": dict(lower=0.0, lower_open=True, meaning="constant curvature rate of the ramp"),
}
#: the parameter each geometry key sets; the scene's η or l with d (l = η d)
GEOMETRY = ("scales.d", "scales.l", "scales.eta")


def _param_keys() -> list[Key]:
    names = [n for n in _ORDER if n in PARAMS] + sorted(
        n for n, p in PARAMS.items() if p.table and n not in _ORDER)
    keys = []
    for name in names:
        p = PARAMS[name]
        if p.table is None:
            continue
        if name == "theta0":
            keys.append(Key(p.table, "theta0_deg", "float", unit="deg", lower=0.0, upper=90.0,
                            lower_open=False, upper_open=False, default=0.0,
                            meaning="initial scale inclination θ0 in degrees"))
            continue
        keys.append(_from_param(p.table, name, **_OVERRIDES.get(name, {})))
    return keys


def _variant_keys() -> list[Key]:
    """``<token>.model`` for every token with variants (the fluid's rheology), and the
    key of a law written in the scene where the token takes one (``fluid.viscosity``)."""
    out = []
    slots = registry.custom_slots()
    for token in registry.tokens():
        vs = registry.variants(token)
        if vs:
            table, _, name = registry.variant_key(token).partition(".")
            choices = tuple(vs) + ((slots[token]["variant"],) if token in slots else ())
            out.append(Key(table, name, "str", choices=choices,
                           default=registry.default_variant(token), source="scene",
                           meaning=f"which {token} law: " + "; ".join(
                               f"{v}: {e.description}" for v, e in vs.items())))
        if token in slots:
            out.append(Key(token, slots[token]["key"], "text", source="scene",
                           meaning=slots[token]["meaning"]))
    return out


def _custom_slot(token: str, raw_table) -> dict | None:
    """The custom-law slot of ``token`` if the scene selects it (``<token>.model``)."""
    slot = registry.custom_slots().get(token)
    if slot is None or not isinstance(raw_table, Mapping):
        return None
    return slot if raw_table.get(registry.variant_key(token).partition(".")[2]) == \
        slot["variant"] else None


def _custom_key(table: str, name: str) -> Key:
    """A parameter of a law written in the scene: any finite number (its sign is part of
    the law: a law derived with a positive parameter refuses other values)."""
    return Key(table, name, "float", unit="(law)", source="scene",
               meaning="parameter of the scene's own law")


def _load_keys() -> list[Key]:
    """Every load's own keys, once each (loads may share one, as the amplitude)."""
    out: dict[str, Key] = {}
    for load in LOADS.values():
        for k in load.keys:
            if out.setdefault(k.path, k) != k:
                raise ValueError(f"load {load.kind!r} redefines key {k.path!r}")
    return list(out.values())


def _key_list() -> list[Key]:
    tokens = tuple(registry.tokens())
    head = [Key("", "effects", "strlist", choices=tokens, default=registry.default_tokens(),
                meaning="effects the model is composed of"),
            Key("", "rtol", "float", lower=1e-14, upper=1e-2, lower_open=False,
                upper_open=False, default=1e-10, source="scene",
                meaning="relative tolerance of every integral")]
    params = _param_keys()
    variant = _variant_keys() + [
        Key(c.table, c.name, "str", choices=(c.off, c.on), default=c.off, source="scene",
            meaning=c.meaning) for c in CHOICES]
    by_table = {t: [k for k in variant if k.table == t] + [k for k in params if k.table == t]
                for t in TABLES}
    load = [
        Key("load", "kind", "str", choices=LOAD_KINDS, default=DEFAULT_KIND, source="scene",
            meaning="imposed curvature history: " + "; ".join(
                f"{k}: {ld.meaning}" for k, ld in LOADS.items())),
        *by_table["load"],
        *_load_keys(),
    ]
    output = [
        Key("output", "points", "int", lower=2, upper=10_000_000, lower_open=False,
            upper_open=False, default=200, source="scene", meaning="samples of the curves"),
        Key("output", "write", "strlist", choices=WRITE_KINDS, default=WRITE_KINDS,
            source="scene", meaning="files a run writes to its output directory"),
    ]
    return head + [k for t in PARAM_TABLES for k in by_table[t]] + load + output


_KEY_LIST = _key_list()
KEYS: dict[str, Key] = {k.path: k for k in _KEY_LIST}
#: bare key name → dotted path (names are unique across tables)
BY_NAME: dict[str, str] = {k.name: k.path for k in _KEY_LIST}

#: keys that may vary in a sweep (numbers that enter the physics or the load)
NUMERIC_KEYS = tuple(k.path for k in _KEY_LIST if k.kind == "float" and k.name != "rtol")

ASSUMPTION_TEXT = {
    "H": "H = 5 mm (beam height) is not printed in the paper: value of the authors' "
         "published scripts",
    "b": "b (beam width) cancels from every normalized quantity; the scripts' 7 mm is listed "
         "but never used",
    "rho_B": "rho_B = 854e3 kg/m^3 is the authors' scripts' 854e-9 read in their mm-MPa-s "
             "units: dimensionally implausible for a soft substrate (a consistent reading is "
             "854 kg/m^3, which would give Omega_n about 31.6x larger); kept because it "
             "reproduces the published T_n = 2.86319 s",
}


def suggest(word: str, candidates) -> str:
    """"; did you mean 'x'?" for the nearest of ``candidates`` (or "")."""
    return _suggest(word, candidates)


def _suggest(word: str, candidates) -> str:
    match = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.5)
    if not match:
        match = difflib.get_close_matches(word.lower(), [c.lower() for c in candidates], n=1,
                                          cutoff=0.5)
        if match:
            match = [c for c in candidates if c.lower() == match[0]]
    return f"; did you mean {match[0]!r}?" if match else ""


__all__ = ["Key", "KEYS", "BY_NAME", "NUMERIC_KEYS", "TABLES", "LOAD_KINDS", "WRITE_KINDS",
           "GEOMETRY", "ASSUMPTION_TEXT", "suggest"]
