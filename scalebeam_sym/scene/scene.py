"""Scenes: a TOML file (or dict) saying what to simulate, validated into a :class:`Scene`.

::

    effects = [<scene tokens of the registry>]  # the always-on effects need not be named
    rtol = 1e-10                                # tolerance of every integral
    [beam]   E_B, H, L_B, rho_B, E_sc, b, tau_B # Pa, m, m, kg/m^3, Pa, m, s
    [scales] d, l (or eta), L, D, theta0_deg, C_B, n
    [fluid]  model = <a variant of the token>, the keys its law requires
    [load]   kind = "ramp" | "sine" | "free"
             ramp: psidot, psi_end (default 0.9/eta)
             sine: omega_ratio (required), amplitude (default 0.9/eta), cycles (default 1)
             free: amplitude (mid-span psi at rest at t = 0, default 0.9/eta),
                   periods (default 20, in T_n = 2 pi/Omega_n), modes (default 1)
    [output] points (default 200), write = ["json", "csv", "png"]

Values are SI unless the key says otherwise (``theta0_deg``).  Defaults and valid ranges
of the physical keys come from :data:`scalebeam_sym.symbols.PARAMS`; the scene-only keys
are defined here.  Only the effects a scene names are composed (from
:mod:`scalebeam_sym.evaluators.registry`, the manifest's view of the model's effects registry; a
token with variants takes the one its table's ``model`` names, else its default), and
a key is *used* only if a called effect or the load needs it; the others are listed as
ignored.  Every mistake raises :class:`SceneError` (an
:class:`~scalebeam_sym.errors.InputError`) with one line naming the key, the value and the
valid range; misspelt keys get the nearest valid key (difflib).

Required keys (no paper default): ``load.kind`` when a ``[load]`` table is given,
``load.omega_ratio`` for a sine, and an effect's ``required_keys`` in the registry when
it is named.  ``output.points`` is the number of samples of the curves, ends included
(ramp: ψ from 0 to ψ_end, the published grid; sine: t from 0 to cycles·T).
``theta0_deg`` is in [0, 90]; a θ0 at or beyond θ(ψ_end) is valid (the scales never
engage: W_D = 0, RED = 0).  ``b`` cancels from every normalized quantity and is always
listed as ignored.

Python API: ``load_scene_file(path)``, ``load_scene_text(toml_text)``, and
``load_scene(path | builtin name | toml_text | dict | None) -> Scene``, which dispatches
(a str is TOML text only if it has a newline).  A file is read as UTF-8, at most
:data:`MAX_SCENE_BYTES` bytes; anything else (binary, Latin-1, a directory, a device) is
one line, exit 2.
``Scene.resolve(overrides)`` gives every used value and the derived groups (K_s, tau_f,
tau_c, mu_ratio, psi_lock, omega_n, ...), vectorized when overrides are arrays.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from functools import cached_property, reduce
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..evaluators import registry
from ..evaluators.model import BUILTIN, Model
from ..errors import InputError
from ..loads import DEFAULT_KIND, LOADS, Load
from ..loads.base import DEFAULT_END_FRACTION
from ..package_files import package_file
# the keys live in scene_keys; re-exported here, where scenes have always found them
from .keys import (_KEY_LIST, ASSUMPTION_TEXT, BY_NAME, GEOMETRY, KEYS,  # noqa: F401
                         LOAD_KINDS, NUMERIC_KEYS, TABLES, WRITE_KINDS, Key, _custom_key,
                         _custom_slot, _suggest, suggest)
from ..symbols import CHOICES, PARAMS


class SceneError(InputError):
    """An invalid scene: one line naming the key, the value and the valid range."""



def _fmt(v) -> str:
    return repr(v)


@dataclass(frozen=True)
class Scene:
    """A validated scene: what to simulate and where every value came from.

    ``user`` holds the keys the scene set (dotted paths); :meth:`resolve` gives all values
    the called effects and the load use, with defaults and derived quantities.  Units are
    SI throughout, as in a scene file, except ``theta0_deg`` in degrees (resolved into
    ``theta0`` in rad); each key's unit is in ``sb.keys()`` and :meth:`key`.

    >>> import scalebeam_sym as sb
    >>> s = sb.load_scene({"scales": {"eta": 4.0}})
    >>> s.user, s.load
    ({'scales.eta': 4.0}, 'ramp')
    >>> v = s.resolve()       # l = eta d in m, psi_lock in rad
    >>> round(v["l"], 6), round(v["psi_lock"], 6), s.key("scales.d").unit
    (0.02, 0.251998, 'm')
    """

    #: the scene's effect tokens, and the registry effects they compose
    effects: tuple[str, ...]
    model_effects: tuple[str, ...]
    #: token → chosen variant (``<token>.model``) for the tokens that have variants
    variants: Mapping[str, str]
    load: str
    user: Mapping[str, Any]
    used: Mapping[str, str]
    ignored: Mapping[str, str]
    name: str = "scene"
    notes: tuple[str, ...] = ()
    #: laws written in the scene: (token, text, parameter values, law function)
    custom: tuple = ()
    #: keys of those laws' parameters (dotted path → Key)
    extra_keys: Mapping[str, "Key"] = field(default_factory=dict)

    @cached_property
    def model(self) -> Model:
        """The model this scene runs on: the built-in one, with the scene's own laws as
        overlays (derived or loaded from the cache on first use, also in a process that
        unpickled the scene).  A value: nothing is registered in the process."""
        model = BUILTIN
        if self.custom:
            from ..evaluators.laws import ensure

            for token, text, values, _ in self.custom:
                model = model.with_overlay(ensure(token, text, values).overlay)
        return model

    @property
    def infos(self) -> list[registry.EffectInfo]:
        """The effects of the scene's composition, from its model."""
        reg = self.model.effects
        return [reg[e] for e in self.model_effects]

    def backend(self, name: str = "auto"):
        """The evaluators of backend ``name`` ("auto", "c", "numpy") for the scene's model:
        what the numerics take where they take a backend."""
        if not isinstance(name, str):
            return name
        return self.model.backend(name)

    def __getstate__(self):
        # the model holds loaded libraries: a process that unpickles the scene loads its
        # laws again from the verified cache
        state = dict(self.__dict__)
        state.pop("model", None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)

    def key(self, path: str) -> "Key":
        """The Key of a dotted path, the scene's own law's parameters included."""
        return KEYS[path] if path in KEYS else self.extra_keys[path]

    # ------------------------------------------------------------ construction
    @staticmethod
    def from_dict(raw: Mapping[str, Any], name: str = "scene") -> "Scene":
        """:func:`from_dict`: a scene from a dict shaped like its TOML (tables as dicts)."""
        return from_dict(raw, name)

    def replace(self, changes: Mapping[str, Any] | None = None, /, **keys: Any) -> "Scene":
        """A new scene, validated again, with keys changed: ``changes`` maps dotted paths
        (``"load.periods"``) or bare names (``"eta"``) to values, keyword arguments take
        bare names; None removes a key (its default applies again).  Values are SI, as in
        a scene file (``theta0_deg`` in degrees).

        >>> s = Scene.load("default").replace(eta=5.0, **{"load.psi_end": 0.1})
        >>> s.user["scales.eta"], s.user["load.psi_end"]
        (5.0, 0.1)
        """
        user = dict(self.user)
        for name, value in {**dict(changes or {}), **keys}.items():
            path = self._path(name)
            if value is None:
                user.pop(path, None)
            else:
                user[path] = value
        return from_dict(_nest(user), self.name)

    def _path(self, name: str) -> str:
        if name in KEYS or name in self.extra_keys:
            return name
        by_name = {**{p.partition(".")[2]: p for p in self.extra_keys}, **BY_NAME}
        if name in by_name:
            return by_name[name]
        raise SceneError(f"unknown key {name!r}{_suggest(name, list(by_name) + list(KEYS))}"
                         " (a dotted path such as 'load.periods' or a parameter's name)",
                         key=name)

    def keys(self) -> list[dict]:
        """The keys this scene uses, one dict each: the reference row of
        :func:`~scalebeam_sym.scene.keys_doc.key_rows` (``path``, ``unit``, ``range``,
        ``default``, ``meaning``, ...) plus ``value`` (the scene's, else the default) and
        ``set_by`` ("scene" or "default") and ``used_by`` (why the scene uses it).

        >>> [(r["path"], r["value"], r["unit"]) for r in Scene.load("default").keys()
        ...  if r["path"] == "fluid.mu0"]
        [('fluid.mu0', 1.0, 'Pa s')]
        """
        from .keys_doc import key_rows

        rows = {r["path"]: r for r in key_rows(keys={**KEYS, **self.extra_keys})}
        values = self.resolve()
        out = []
        for path, why in self.used.items():
            k, mine = self.key(path), path in self.user
            if k.kind == "float":
                # the value the model uses: a computed default (0.9/eta) included
                value = _jsonable(values.get(k.name, self.user.get(path, k.default)))
            else:
                value = self.user[path] if mine else k.default
                value = list(value) if isinstance(value, tuple) else value
            out.append({**rows[path], "value": value,
                        "set_by": "scene" if mine else "default", "used_by": why})
        return out

    @property
    def loading(self) -> Load:
        """The scene's load (ask it: its keys, its end, how it runs, sweeps and plots)."""
        return LOADS[self.load]

    @property
    def engages(self) -> bool:
        """Whether an effect acts only while the scales are engaged."""
        return any(i.engaged_only for i in self.infos)

    @property
    def dissipates(self) -> bool:
        """Whether an effect dissipates energy."""
        return any(i.dissipated for i in self.infos)

    def remembers(self, values: Mapping[str, Any]) -> bool:
        """Whether an effect has state at these values (a film with memory, λ_M > 0, or
        with structure, t_b > 0)."""
        return any(i.memory is not None and i.memory.active(values) for i in self.infos)

    def memory_keys(self, values: Mapping[str, Any]) -> list[tuple[str, float]]:
        """(scene key, largest value) of each switch that gives an effect state here."""
        out = []
        for i in self.infos:
            for s in (i.memory.switches if i.memory is not None else ()):
                value = float(np.max(np.asarray(values.get(s, 0.0), float)))
                if value != 0.0:
                    p = PARAMS[s]
                    out.append((f"{p.table}.{p.name}", value))
        return out

    def deborah(self, values: Mapping[str, Any], rate):
        """The Deborah number of the scene's state at a load's rate (1/s): its longest
        time (the effects' switches: λ_M, t_b) times the rate; 0 without state."""
        times = [np.asarray(values.get(s, 0.0), float) for i in self.infos
                 if i.memory is not None for s in i.memory.switches]
        time = reduce(np.maximum, times) if times else 0.0
        out = time * np.abs(np.asarray(rate, float))
        return float(out) if np.ndim(out) == 0 else out

    @property
    def rtol(self) -> float:
        return float(self.user.get("rtol", KEYS["rtol"].default))

    @property
    def points(self) -> int:
        return int(self.user.get("output.points", KEYS["output.points"].default))

    @property
    def cycles(self) -> int:
        return int(self.user.get("load.cycles", KEYS["load.cycles"].default))

    @property
    def write(self) -> tuple[str, ...]:
        return tuple(self.user.get("output.write", KEYS["output.write"].default))

    def defaults_applied(self) -> list[str]:
        """Used keys the scene did not set (their defaults were applied)."""
        return [p for p in self.used if p not in self.user and (
            self.key(p).default is not None or p in _COMPUTED_DEFAULTS)]

    def assumptions(self) -> list[str]:
        out = []
        for p in self.defaults_applied():
            name = self.key(p).name
            if name in ASSUMPTION_TEXT:
                out.append(ASSUMPTION_TEXT[name])
        if "beam.b" in self.ignored and "beam.b" not in self.user:
            out.append(ASSUMPTION_TEXT["b"])
        out += self.loading.end_assumption(self)
        if self.engages:
            out.append("engagement H(theta - theta0) with H(0) = 1 (the paper's theta >= "
                       "theta0); integrals start at psi_e, never across the jump")
        out += self.loading.assumptions(self)
        return out

    def resolve(self, overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """All values the model needs (SI, θ0 in rad), as floats or broadcast arrays.

        ``overrides`` (dotted or bare key → value or array) replace user values, e.g. the
        grid of a sweep; ranges are checked elementwise.  Derived: eta/l, theta0, psi_end or
        amplitude, psi_lock, K_s, tau_f, tau_c, mu_ratio, omega_n, omega, T_n, E_B_bar.
        """
        return _resolve(self, dict(overrides or {}))

    def describe_parameters(self, values: Mapping[str, Any]) -> dict[str, dict]:
        """``parameters`` of a result: used keys with value, unit and source."""
        out: dict[str, dict] = {}
        for p in self.used:
            k = self.key(p)
            if k.kind != "float":
                continue
            src = "user" if p in self.user else ("default" if (
                k.default is not None or p in _COMPUTED_DEFAULTS) else "derived")
            out[k.name] = {"value": _jsonable(values.get(k.name)), "unit": k.unit,
                           "source": src}
        for name, unit in derived_units().items():
            if name in values and name not in out:
                out[name] = {"value": _jsonable(values[name]), "unit": unit,
                             "source": "derived"}
        return out


#: keys whose default is computed from others (0.9/eta): the loads' ends
_COMPUTED_DEFAULTS = tuple(dict.fromkeys(ld.end_key for ld in LOADS.values()))

#: the units of the values a scene derives besides the groups (whose units the manifest
#: holds, from ``model/groups.py``: a new group is reported with no edit here)
DERIVED_UNITS = {"eta": "1", "l": "m", "theta0": "rad", "psi_end": "rad", "amplitude": "rad",
                 "psi_lock": "rad", "omega_n": "rad/s", "omega": "rad/s", "T_n": "s",
                 "E_B_bar": "1"}


def derived_units() -> dict[str, str]:
    """The unit of every value a scene derives: :data:`DERIVED_UNITS` and the groups."""
    return {**DERIVED_UNITS, **{name: g.unit for name, g in registry.groups().items()}}


class _OnTheClass:
    """``Scene.load(source)`` reads a scene; ``scene.load`` is its load kind (the
    instance's field, which a non-data descriptor leaves in front)."""

    def __get__(self, obj, cls=None):
        if obj is None:
            return load_scene
        raise AttributeError("load")  # not reached: the field is in the instance's dict


Scene.load = _OnTheClass()  # type: ignore[assignment]


def _nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    """A scene's dotted keys as the tables of its TOML."""
    raw: dict[str, Any] = {}
    for path, value in flat.items():
        table, dot, key = path.partition(".")
        if dot:
            raw.setdefault(table, {})[key] = value
        else:
            raw[path] = value
    return raw


def _unit(u: str) -> str:
    return "" if u == "1" else f" {u}"


def _jsonable(v):
    if v is None:
        return None
    a = np.asarray(v)
    if a.ndim == 0:
        x = float(a)
        return x if math.isfinite(x) else None
    return [(_jsonable(x)) for x in a.tolist()]


# ----------------------------------------------------------------------------- parsing
def _fits_float(value: int) -> bool:
    try:
        float(value)
    except OverflowError:
        return False
    return True


def _short_int(value: int) -> str:
    """A huge integer as users can read it in one line: its first digits and length."""
    digits = str(abs(value))
    sign = "-" if value < 0 else ""
    return f"{sign}{digits[:6]}...({len(digits)} digits)" if len(digits) > 20 else \
        f"{sign}{digits}"


def _belongs_in(name: str, where: str) -> str:
    """The hint for a known key written in the wrong table (or at the top level)."""
    path = BY_NAME.get(name)
    if path is None:
        return ""
    table = KEYS[path].table
    return (f"; {name!r} belongs in table [{table}] ({path!r}), not {where};" if table
            else f"; {name!r} is a top-level key, not {where};")


def _check_type(key: Key, value):
    p = key.path
    if key.kind in ("float", "int") and isinstance(value, int) and \
            not isinstance(value, bool) and not _fits_float(value):
        # TOML integers are unbounded; float() of one this large raises OverflowError
        raise SceneError(f"{p} = {_short_int(value)} is out of range (too large for a "
                         f"float): valid range {key.range_text()}{_unit(key.unit)}")
    if key.kind == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(f"{p} = {_fmt(value)} has the wrong type: expected a number in "
                             f"{key.range_text()}{_unit(key.unit)}")
        v = float(value)
        if not math.isfinite(v) or not key.contains(v):
            raise SceneError(f"{p} = {_fmt(value)} is out of range: valid range "
                             f"{key.range_text()}{_unit(key.unit)}")
        return v
    if key.kind == "int":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (
                isinstance(value, float) and not value.is_integer()):
            raise SceneError(f"{p} = {_fmt(value)} has the wrong type: expected an integer in "
                             f"{key.range_text()}")
        v = int(value)
        if not key.contains(v):
            raise SceneError(f"{p} = {_fmt(value)} is out of range: valid range "
                             f"{key.range_text()}")
        return v
    if key.kind == "range":
        # [lower, upper]: two numbers in the key's range, lower < upper
        if isinstance(value, str) or not isinstance(value, (list, tuple)) or len(value) != 2 \
                or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in value):
            raise SceneError(f"{p} = {_fmt(value)} has the wrong type: expected [lower, "
                             f"upper], two numbers in {key.range_text()}{_unit(key.unit)}")
        lo, hi = (float(x) for x in value)
        if not (math.isfinite(lo) and math.isfinite(hi) and key.contains(lo)
                and key.contains(hi) and lo < hi):
            raise SceneError(f"{p} = {_fmt(value)} is out of range: valid [lower, upper] "
                             f"with lower < upper, each in {key.range_text()}"
                             f"{_unit(key.unit)}")
        return (lo, hi)
    if key.kind == "text":
        if not isinstance(value, str) or not value.strip():
            raise SceneError(f"{p} = {_fmt(value)} has the wrong type: expected a non-empty "
                             "text expression")
        return value
    if key.kind == "str":
        if not isinstance(value, str):
            raise SceneError(f"{p} = {_fmt(value)} has the wrong type: expected a string, "
                             f"{key.range_text()}")
        if value not in key.choices:
            raise SceneError(f"{p} = {value!r} is not valid: expected {key.range_text()}"
                             f"{_suggest(value, key.choices)}")
        return value
    # strlist
    if isinstance(value, str) or not isinstance(value, (list, tuple)):
        raise SceneError(f"{p} = {_fmt(value)} has the wrong type: expected a list of "
                         f"strings, each {key.range_text()}")
    out = []
    for item in value:
        if not isinstance(item, str) or item not in key.choices:
            raise SceneError(f"{p} contains {item!r}, which is not valid: each entry must be "
                             f"{key.range_text()}"
                             f"{_suggest(str(item), key.choices)}")
        if item not in out:
            out.append(item)
    return tuple(out)


def _flatten(raw: Mapping[str, Any]) -> dict[str, Any]:
    if not isinstance(raw, Mapping):
        raise SceneError(f"a scene must be a table of keys, got {type(raw).__name__}")
    flat: dict[str, Any] = {}
    top_keys = [k.name for k in _KEY_LIST if not k.table]
    for name, value in raw.items():
        if name in TABLES:
            if not isinstance(value, Mapping):
                raise SceneError(f"{name} = {_fmt(value)} has the wrong type: expected a "
                                 f"table [{name}]")
            valid = [k.name for k in _KEY_LIST if k.table == name]
            slot = _custom_slot(name, value)
            for key, v in value.items():
                path = f"{name}.{key}"
                if path not in KEYS and slot is not None and key.isidentifier() and \
                        not key.startswith("_"):
                    flat[path] = v  # a parameter of the scene's own law
                    continue
                if path not in KEYS:
                    hint = _belongs_in(key, f"in [{name}]") or _suggest(key, valid)
                    if not hint:
                        hint = _suggest(path, list(KEYS))
                    raise SceneError(f"unknown key {path!r} (value {_fmt(v)}){hint} "
                                     f"valid keys in [{name}]: {', '.join(valid)}")
                flat[path] = v
        elif name in top_keys:
            flat[name] = value
        else:
            hint = _belongs_in(name, "at the top level") or _suggest(name,
                                                                     list(TABLES) + top_keys)
            raise SceneError(f"unknown key {name!r}{hint} valid top-level keys: "
                             f"{', '.join(top_keys + [f'[{t}]' for t in TABLES])}")
    return flat


def _param_path(name: str, user, extra=()) -> tuple[str, ...]:
    """The scene keys that set parameter ``name`` (the geometry: d with η or l; a
    parameter of the scene's own law: its key in ``extra``)."""
    for p in extra:
        if p.partition(".")[2] == name:
            return (p,)
    if name in ("eta", "l", "d"):
        return ("scales.d", "scales.eta") if "scales.eta" in user else ("scales.d",
                                                                         "scales.l")
    if name == "theta0":
        return ("scales.theta0_deg",)
    p = PARAMS.get(name)
    if p is None or p.table is None or f"{p.table}.{name}" not in KEYS:
        return ()
    return (f"{p.table}.{name}",)


def _used_keys(infos, load, user, extra=()) -> dict[str, str]:
    """Dotted key → why it is used, for this composition and load (from the registry)."""
    used: dict[str, str] = {"effects": "model composition", "rtol": "integrals",
                            "load.kind": "load", "output.points": "curves",
                            "output.write": "output files"}
    geometry = _param_path("eta", user)
    engaged = any(i.engaged_only for i in infos)
    for info in infos:
        why = info.token + (f" ({info.variant})" if info.variant else "")
        if info.variant:
            used.setdefault(registry.variant_key(info.token), why)
        if info.engaged_only:
            for name in registry.kinematic_params():
                for p in _param_path(name, user):
                    used.setdefault(p, why)
        for name in info.params:
            for p in _param_path(name, user, extra):
                used.setdefault(p, why)
    loading = LOADS[load]
    used.update(loading.used_keys(infos, user))
    if loading.needs_natural_frequency:
        for name in registry.args_of("omega_n"):
            for p in _param_path(name, user):
                used.setdefault(p, "load (natural frequency Omega_n)")
    if loading.end_key not in user and not engaged:
        for p in geometry:
            used.setdefault(p, f"default {loading.end_name} = 0.9/eta")
    if "beam.E_B" in used:
        used["beam.E_sc"] = "reported ratio E_B_bar = E_B/E_sc"
    for c in CHOICES:  # a part chosen by its key: its parameters, its forms' others
        if user.get(c.path, c.off) != c.on:
            continue
        used.setdefault(c.path, f"chooses {', '.join(c.params)}")
        for info in infos:
            forms = info.memory.forms if info.memory is not None else ()
            for name in {p for f in forms if c.params[0] in f.switches for p in f.params}:
                for p in _param_path(name, user, extra):
                    used.setdefault(p, f"{info.token} ({c.name} = {c.on})")
    return used


def ignore_reason(path: str, infos, load) -> str:
    """Why a key is not used by these effects and this load."""
    return _ignore_reason(path, infos, load)


def _ignore_reason(path: str, infos, load) -> str:
    table, _, name = path.partition(".")
    if path == "beam.b":
        return "b cancels from every normalized quantity"
    if path == "beam.E_sc":
        return "rigid scales: E_sc enters no called effect"
    owners = [i for i in registry.effects().values()
              if any(path in _param_path(n, {}) + _param_path(n, {"scales.eta": 1})
                     for n in i.params) or
              (i.variant and path == registry.variant_key(i.token))]
    called = {i.name for i in infos}
    if owners and not any(o.name in called for o in owners):
        tokens = sorted({o.token for o in owners})
        active = [i for i in infos if i.token in tokens]
        if active:
            return f"not used by the {active[0].variant or active[0].name} law"
        return f"no {' or '.join(tokens)} effect called"
    if table == "load":
        return f"not used by a {load} load" + (
            " without a rate-dependent effect" if name == "psidot" else "")
    return f"not used by effects {[i.token for i in infos]} with a {load} load"


def _law_values(token: str, slot: dict, user) -> dict[str, float]:
    """The numbers given in the token's table: the names a scene's law may use."""
    from ..evaluators.laws import law_parameters

    given = {p.partition(".")[2]: v for p, v in user.items()
             if p.partition(".")[0] == token and isinstance(v, float)}
    return law_parameters(user[f"{token}.{slot['key']}"], given)


def _custom_info(token: str, slot: dict, user):
    """The scene's own law (derived and compiled on first use): its effect and its law
    function's name."""
    from ..evaluators.laws import ensure

    key = f"{token}.{slot['key']}"
    if key not in user:
        raise SceneError(f"missing required key {key!r} for {registry.variant_key(token)} = "
                         f"{slot['variant']!r}: the {slot['meaning']}")
    given = {p.partition(".")[2]: v for p, v in user.items()
             if p.partition(".")[0] == token and isinstance(v, float)}
    from .law_names import check_names

    check_names(token, user[key], given, DERIVED_UNITS)  # before anything is derived
    law = ensure(token, user[key], given)
    return law.info, law.function


def _check_choices(user: Mapping[str, Any]) -> None:
    """A chosen part's parameters only where it is chosen, its first one given there."""
    for c in CHOICES:
        chosen = user.get(c.path, c.off) == c.on
        for p in c.params:
            path = f"{c.table}.{p}"
            if path in user and not chosen:
                raise SceneError(f"{path} is a parameter of {c.path} = {c.on!r}, which this "
                                 f"scene does not choose ({c.path} = "
                                 f"{user.get(c.path, c.off)!r})", key=path,
                                 value=user[path], valid=f"{c.path} = {c.on!r}")
        first = f"{c.table}.{c.params[0]}"
        if chosen and first not in user:
            key = KEYS[first]
            raise SceneError(f"missing required key {first!r} for {c.path} = {c.on!r}: "
                             f"{key.meaning}, a number in {key.range_text()}", key=first,
                             valid=key.range_text())


def _check_stateless(infos, user: Mapping[str, Any]) -> None:
    """A switch of a state (λ_M, a choice of structure) set for an effect that has no
    such state (a scene's own law: memory where the law is finite at rest, never
    structure): refused, never the film without it."""
    switches = {s for i in registry.builtin_effects().values() if i.memory is not None
                for s in i.memory.switches}
    for info in infos:
        has = set(info.memory.switches) if info.memory is not None else set()
        if has >= switches:
            continue
        why = f"the {info.description} has no {'such ' if has else ''}state" + (
            f": {info.stateless_why}" if info.stateless_why else " yet")
        for s in sorted(switches - has):
            path = f"{PARAMS[s].table}.{PARAMS[s].name}"
            value = user.get(path, 0.0)
            if PARAMS[s].table == info.token and isinstance(value, float) and value != 0.0:
                raise SceneError(f"{path} = {value!r}: {why}", key=path, value=value,
                                 valid="0", hint=f"set {path} = 0, or a built-in "
                                 f"{registry.variant_key(info.token)}")
        for c in CHOICES:
            if c.table == info.token and user.get(c.path, c.off) == c.on \
                    and not has & set(c.params):
                raise SceneError(f"{c.path} = {c.on!r}: {why}", key=c.path, value=c.on,
                                 valid=repr(c.off))


def from_dict(raw: Mapping[str, Any], name: str = "scene") -> Scene:
    """Validate a scene given as a dict (the parsed TOML)."""
    flat = _flatten(raw)
    user: dict[str, Any] = {}
    extra = {p: _custom_key(*p.split(".", 1)) for p in flat if p not in KEYS}
    for path, value in flat.items():
        user[path] = _check_type(KEYS[path] if path in KEYS else extra[path], value)
    notes: list[str] = []
    tokens = list(registry.tokens())
    if "effects" in user and not user["effects"]:
        raise SceneError(f"effects = [] is not valid: expected a list containing "
                         f"{' and '.join(repr(t) for t in registry.always_tokens())} and "
                         f"optionally {', '.join(repr(t) for t in tokens)}")
    effects = list(user.get("effects", registry.default_tokens()))
    for t in registry.always_tokens():
        if t not in effects:
            effects.insert(0, t)
            notes.append(f"{t!r} added to effects: it is part of every model")
    effects = [t for t in tokens if t in effects]
    variants = {t: user.get(registry.variant_key(t), registry.default_variant(t))
                for t in effects if registry.variants(t)}
    slots = registry.custom_slots()
    for t, slot in slots.items():  # a law written for a token whose model is another
        law_key, model_key = f"{t}.{slot['key']}", registry.variant_key(t)
        if law_key in user and user.get(model_key) != slot["variant"]:
            raise SceneError(f"{law_key} is a law of your own, used only with {model_key} = "
                             f"{slot['variant']!r} (this scene's is "
                             f"{user.get(model_key, registry.default_variant(t))!r})",
                             key=law_key, valid=f"{model_key} = {slot['variant']!r}")
    _check_choices(user)
    custom: list[tuple] = []
    infos = []
    for t in effects:
        slot = slots.get(t)
        if slot is not None and variants.get(t) == slot["variant"]:
            info, law_fn = _custom_info(t, slot, user)
            custom.append((t, user[f"{t}.{slot['key']}"], _law_values(t, slot, user), law_fn))
            infos.append(info)
        else:
            infos += registry.effect_for(t, variants.get(t), tuple(effects))
    unused = [p for p in extra if p.partition(".")[2] not in
              {n for c in custom for n in c[2]}]
    if unused:
        raise SceneError(f"unknown key {unused[0]!r}: the scene's law does not use "
                         f"{unused[0].partition('.')[2]!r}")
    for info in infos:  # the registry's own composition rules
        missing = [r for r in info.requires if r not in effects]
        if missing:
            raise SceneError(f"effects = {list(flat.get('effects', effects))!r} makes no "
                             f"sense: {info.token!r} needs "
                             f"{' and '.join(repr(m) for m in missing)}")
    load_keys = [p for p in flat if p.startswith("load.")]
    if load_keys and "load.kind" not in user:
        raise SceneError("missing required key 'load.kind' (a [load] table must say "
                         f"kind = {' or '.join(repr(k) for k in LOADS)})")
    load = user.get("load.kind", DEFAULT_KIND)
    for k in LOADS[load].required:
        if k not in user:
            raise SceneError(f"missing required key {k!r} for a {load} load: "
                             f"{KEYS[k].meaning}, a number in {KEYS[k].range_text()}")
    for info in infos:
        for k in info.required_keys:
            if k not in user:
                key = KEYS[k]
                raise SceneError(f"missing required key {k!r} for the {info.variant or info.name}"
                                 f" effect ({info.description}): {PARAMS[key.name].meaning}, "
                                 f"a number in {key.range_text()}")
    if "scales.eta" in user and "scales.l" in user:
        d = user.get("scales.d", KEYS["scales.d"].default)
        if not math.isclose(user["scales.l"] / d, user["scales.eta"], rel_tol=1e-12):
            raise SceneError(f"scales.eta = {user['scales.eta']!r} is inconsistent with "
                             f"scales.l / scales.d = {user['scales.l']!r} / {d!r} = "
                             f"{user['scales.l'] / d!r}: give one of eta and l")
    _check_stateless(infos, user)
    used = _used_keys(infos, load, user, extra)
    for c in custom:
        used[f"{c[0]}.{slots[c[0]]['key']}"] = f"{c[0]} (custom law)"
    ignored = {p: _ignore_reason(p, infos, load) for p in user if p not in used}
    if "beam.b" not in ignored and "beam.b" not in used:
        ignored["beam.b"] = _ignore_reason("beam.b", infos, load)
    scene = Scene(tuple(effects), tuple(i.name for i in infos), variants, load, user, used,
                  ignored, name, tuple(notes), tuple(custom), extra)
    _resolve(scene, {})  # cross-key checks (eta > 1, psi_end < psi_lock, ...) now
    return scene


def default_scene_path() -> Path:
    return package_file("scalebeam_sym", "scenes", "default.toml")


#: a scene is a few hundred bytes; reading stops here, so a device or a huge file is refused
#: at once instead of being read (``/dev/zero`` would never end)
MAX_SCENE_BYTES = 1 << 20


def _builtin_dir() -> Path:
    return package_file("scalebeam_sym", "scenes")


def _not_found(text: str) -> SceneError:
    builtins = sorted(p.stem for p in _builtin_dir().glob("*.toml"))
    hint = ("; a path is never read as TOML text (load_scene_text takes text)"
            if "=" in text else "")
    return SceneError(f"scene file {text!r} not found (built-in scenes: "
                      f"{', '.join(builtins)}){hint}")


def _read_scene_bytes(path: Path) -> bytes:
    """At most :data:`MAX_SCENE_BYTES` of ``path``; one-line :class:`SceneError` for a
    directory, an unreadable file, a file (or device) larger than a scene can be, or a
    pipe that gives nothing."""
    from ..input_files import read_bounded

    return read_bounded(path, MAX_SCENE_BYTES, f"scene file {str(path)!r}", SceneError,
                        too_large=": not a scene (a scene is a short TOML text)",
                        missing=lambda: _not_found(str(path)))


def _decode_scene(data: bytes, where: str) -> str:
    if b"\x00" in data:
        raise SceneError(f"scene {where} is binary (it contains NUL bytes), not TOML text")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SceneError(f"scene {where} is not UTF-8 text: byte 0x{data[exc.start]:02x} at "
                         f"offset {exc.start} (save it as UTF-8)") from None


#: the deepest nesting of arrays and inline tables, and the most parts of a dotted key,
#: a scene may have: a scene needs two or three; the TOML parser takes quadratic time in a
#: dotted key's parts (45 s for 50 000) and recurses once per level of nesting
MAX_NESTING, MAX_KEY_PARTS = 32, 16


def _check_shape(text: str, name: str) -> None:
    """Refuse, in one linear pass before parsing, a text nested or dotted past what any
    scene needs (the parser would take minutes or exhaust the stack)."""
    depth = top = 0
    quote = None
    parts = 1
    for ch in text:
        if quote:
            if ch == quote:
                quote = None
            elif ch == "\n":
                quote = None  # an unclosed string: the parser says so
            continue
        if ch in "\"'":
            quote = ch
        elif ch == ".":  # a key's (or a table header's) parts; a number has one dot
            parts += 1
            if parts > MAX_KEY_PARTS:
                break
        elif ch in "=,\n":
            parts = 1
        elif ch in "[{":
            depth += 1
            top = max(top, depth)
        elif ch in "]}":
            depth -= 1
        if top > MAX_NESTING:
            break
    if top > MAX_NESTING:
        raise SceneError(f"scene {name!r} nests arrays or tables more than {MAX_NESTING} "
                         "deep: not a scene")
    if parts > MAX_KEY_PARTS:
        raise SceneError(f"scene {name!r} has a dotted key of more than {MAX_KEY_PARTS} "
                         "parts: not a scene")


def load_scene_text(text: str, name: str = "scene") -> Scene:
    """A validated :class:`Scene` from TOML text."""
    if not isinstance(text, str):
        raise SceneError(f"scene text must be a str, got {type(text).__name__}")
    if "\x00" in text:
        raise SceneError(f"scene {name!r} is binary (it contains NUL bytes), not TOML text")
    _check_shape(text, name)
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"scene {name!r} is not valid TOML: {exc}") from None
    return from_dict(raw, name=name)


def load_scene_file(path: str | Path) -> Scene:
    """A validated :class:`Scene` from a TOML file: read as UTF-8, at most
    :data:`MAX_SCENE_BYTES`; named by the file's stem."""
    path = Path(path)
    text = _decode_scene(_read_scene_bytes(path), repr(str(path)))
    return load_scene_text(text, name=path.stem)


def load_scene(source: str | Path | Mapping[str, Any] | None = None) -> Scene:
    """A validated :class:`Scene` from a file path, a built-in scene name, TOML text, a
    dict, or None (the built-in default scene).

    A :class:`~pathlib.Path`, or a ``str`` without a newline, is a file path or a built-in
    name (never TOML text: a missing ``runs/eta=5.toml`` is "not found"); a ``str`` with a
    newline is TOML text.  :func:`load_scene_file` and :func:`load_scene_text` take one
    kind each.  Values are in the keys' SI units (``theta0_deg`` in degrees), as in a
    scene file; ``omega_ratio`` (Ω/Ω_n) is dimensionless.

    >>> s = load_scene({"load": {"kind": "sine", "omega_ratio": 0.5}})
    >>> s.load, s.user["load.omega_ratio"]
    ('sine', 0.5)
    """
    if source is None:
        return load_scene_file(default_scene_path())
    if isinstance(source, Scene):
        return source
    if isinstance(source, Mapping):
        return from_dict(source)
    if isinstance(source, str) and "\n" in source:
        return load_scene_text(source)
    if not isinstance(source, (str, Path)):
        raise SceneError(f"a scene is a file path, TOML text or a table, got "
                         f"{type(source).__name__}")
    path = Path(source)
    if path.exists() or path.is_symlink():
        return load_scene_file(path)
    builtin = _builtin_dir() / (path.stem + ".toml")
    if path.name in (path.stem, path.stem + ".toml") and path.parent == Path(".") and \
            builtin.is_file():
        return load_scene_file(builtin)
    raise _not_found(str(source))


# ----------------------------------------------------------------------------- resolve
def _value(scene: Scene, overrides: dict, path: str):
    name = scene.key(path).name
    if path in overrides:
        return overrides[path]
    if name in overrides:
        return overrides[name]
    if path in scene.user:
        return scene.user[path]
    return scene.key(path).default


def _check_array(path: str, value, key: Key | None = None, lower=None, upper=None,
                 what: str = "") -> None:
    key = key or KEYS[path]
    v = np.asarray(value, float)
    ok = key.contains(v) if lower is None else np.isfinite(v)
    if lower is not None:
        ok &= v > lower
    if upper is not None:
        ok &= v < upper
    if not np.all(ok):
        idx = np.flatnonzero(~np.broadcast_to(ok, np.broadcast(ok, v).shape))[0]
        bad = float(np.broadcast_to(v, np.broadcast(ok, v).shape).ravel()[idx])
        rng = what or f"{key.range_text()}{_unit(key.unit)}"
        raise SceneError(f"{path} = {bad!r} is out of range: valid range {rng}")


def _resolve(scene: Scene, overrides: dict) -> dict[str, Any]:
    from ..evaluators.backends import get_backend
    from ..numerics.roots import psi_lock

    be = scene.backend("numpy")
    extra_by_name = {p.partition(".")[2]: p for p in scene.extra_keys}
    for k in list(overrides):
        path = k if (k in KEYS or k in scene.extra_keys) else (BY_NAME.get(k)
                                                              or extra_by_name.get(k))
        if path is None or scene.key(path).kind != "float":
            raise SceneError(f"cannot set {k!r}: not a numeric scene key"
                             f"{_suggest(k, [KEYS[p].name for p in NUMERIC_KEYS])}")
        if path in overrides and k != path:
            raise SceneError(f"{k!r} given twice")
        _check_array(path, overrides[k], scene.key(path))
        overrides[path] = overrides.pop(k)
    vals: dict[str, Any] = {}
    used = scene.used
    for path in used:
        if scene.key(path).kind == "float" and path not in ("scales.l", "scales.eta"):
            vals[scene.key(path).name] = _value(scene, overrides, path)
    # geometry: l = eta d (eta given or varied) or eta = l/d
    d = _value(scene, overrides, "scales.d")
    eta_set = "scales.eta" in overrides or ("scales.eta" in scene.user and
                                            "scales.l" not in overrides)
    if eta_set:
        eta = np.asarray(_value(scene, overrides, "scales.eta"), float)
        l_ = eta * d
    else:
        l_ = np.asarray(_value(scene, overrides, "scales.l"), float)
        eta = l_ / d
        if not np.all(KEYS["scales.eta"].contains(eta)):
            i = int(np.argmax(~np.broadcast_to(KEYS["scales.eta"].contains(eta), eta.shape)))
            lb, db = np.broadcast_arrays(l_, d)
            raise SceneError(f"scales.l = {float(lb.ravel()[i])!r} gives eta = l/d = "
                             f"{float(eta.ravel()[i])!r}: valid range l/d > 1 (the scales "
                             f"must overlap; d = {float(db.ravel()[i]):g} m)")
    geometric = any(p in used for p in ("scales.d", "scales.l", "scales.eta"))
    if geometric:
        vals["eta"], vals["l"], vals["d"] = _num(eta), _num(l_), _num(d)
    if "scales.theta0_deg" in used:
        vals["theta0"] = _num(np.radians(vals["theta0_deg"]))
    kin = {n: vals[n] for n in registry.kinematic_params() if n in vals}
    pl = psi_lock(kin) if geometric else None
    if geometric:
        vals["psi_lock"] = _num(pl)
    loading = scene.loading
    end_key = loading.end_key
    end_name = KEYS[end_key].name
    if end_key in overrides or end_key in scene.user:
        end = np.asarray(_value(scene, overrides, end_key), float)
    else:
        end = DEFAULT_END_FRACTION / eta
    if scene.engages:
        _check_array(end_key, np.broadcast_to(end, np.broadcast(end, pl).shape), lower=0.0,
                     upper=None)
        if np.any(end >= pl):
            bad = np.broadcast_arrays(end, pl)
            i = int(np.argmax(bad[0] >= bad[1]))
            raise SceneError(f"{end_key} = {float(bad[0].ravel()[i])!r} is out of range: valid "
                             f"range (0, psi_lock) = (0, {bad[1].ravel()[i]:.12g}) rad for "
                             f"eta = {np.broadcast_to(eta, bad[0].shape).ravel()[i]:g}")
    else:
        _check_array(end_key, end, lower=0.0)
    vals[end_name] = _num(end)
    groups = registry.groups()
    for info in scene.infos:
        for g in info.groups:
            if g not in vals:
                vals[g] = _num(registry.call(be, groups[g].function, vals))
    for token, _, _, law_fn in scene.custom:
        _check_reached_rates(scene, token, law_fn, vals, be)
    if not loading.with_state:
        for key, value in scene.memory_keys(vals):
            # the load would run the viscous film instead: refused, never a silent answer
            raise InputError(f"{key} = {value:g}: a {scene.load} load has no effects with "
                             "state yet", key=key, value=value, valid="0",
                             hint=f"set {key} = 0, or run a "
                             f"{' or '.join(k for k, c in LOADS.items() if c.with_state)} load")
    loading.derive_values(vals, lambda x: registry.call(be, "omega_n", x))
    if "E_B" in vals and "E_sc" in vals:
        vals["E_B_bar"] = _num(np.asarray(vals["E_B"]) / np.asarray(vals["E_sc"]))
    return vals


def _check_reached_rates(scene: Scene, token: str, law_fn: str, vals: dict, be) -> None:
    """A scene's own law must be positive and finite at every shear rate the load reaches:
    up to l·max|ψ̇|·max r̄'/h (h = δ_L d), r̄' sampled over the path."""
    from ..evaluators.laws import check_rates

    slot = registry.custom_slots()[token]
    if not all(k in vals for k in ("l", "d", "delta_L", *registry.kinematic_params())):
        # the derived terms use no film geometry (a law that is 0 cancels it): no rate is
        # reached, and the law is checked at rest
        check_rates(law_fn, vals, 0.0, f"{token}.{slot['key']}", be=be)
        return
    end = np.asarray(vals[scene.loading.end_name], float)
    s = np.linspace(0.0, 1.0, 65)
    kin = {n: np.asarray(vals[n], float)[..., None] for n in registry.kinematic_params()}
    drb = np.abs(np.asarray(registry.call(be, "drbar_dpsi", kin, psi=end[..., None] * s)))
    rate = scene.loading.peak_rate(vals, lambda x: registry.call(be, "omega_n", x))
    gmax = (np.asarray(vals["l"]) * rate * drb.max(axis=-1) /
            (np.asarray(vals["delta_L"]) * np.asarray(vals["d"])))
    slot = registry.custom_slots()[token]
    check_rates(law_fn, vals, gmax, f"{token}.{slot['key']}", be=be)


def _num(x):
    a = np.asarray(x, float)
    return float(a) if a.ndim == 0 else a


__all__ = ["Scene", "SceneError", "Key", "KEYS", "BY_NAME", "NUMERIC_KEYS", "load_scene",
           "load_scene_file", "load_scene_text", "MAX_SCENE_BYTES", "from_dict",
           "default_scene_path", "LOAD_KINDS", "DERIVED_UNITS", "derived_units",
           "DEFAULT_END_FRACTION"]
