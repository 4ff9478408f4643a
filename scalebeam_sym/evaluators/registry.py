"""The effects registry as the runtime sees it: read from the manifest, never from SymPy.

derive writes, beside the generated functions, what the model declares and what derive
has shown about every effect (``generated/manifest.json``, section ``model``).  Scenes,
the energies, simulate, sweeps, the reference and the paper check all take their effects,
parameters and generated function names from here, and call generated functions by
argument name (:func:`call`), never by position.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from types import MappingProxyType
from typing import Any, Mapping

from .backends import manifest, model_section
from ..errors import InputError


@dataclass(frozen=True)
class EffectInfo:
    """One effect as the manifest describes it (see model/effects.py for the meaning)."""

    name: str
    kind: str
    engaged_only: bool
    token: str
    variant: str | None
    default: bool
    requires: tuple[str, ...]
    required_keys: tuple[str, ...]
    params: tuple[str, ...]
    groups: tuple[str, ...]
    description: str
    moment: str
    moment_args: tuple[str, ...]
    energy: str | None
    odd_in: tuple[str, ...]
    linear_in: tuple[str, ...]
    branch: Mapping[str, str] | None
    viscosity_ratio: str | None
    always: bool = False
    #: one of several parts of its token, present only with the tokens it requires
    conditional: bool = False
    #: M̄ and ∂M̄/∂(each of moment_args) in one pass (outputs "Mbar", "d_<arg>")
    moment_gradient: str | None = None
    #: Ū and its derivatives, for a stored effect (outputs "U", "d_<arg>")
    energy_gradient: str | None = None
    #: M̄ in a sine load's phase, weighted; its arguments are
    #: phi, A, Omega, s_psi, s_rate, w_sin, w_cos and then the moment's others but ψ̇
    phase: str | None = None
    phase_args: tuple[str, ...] = ()
    #: the first harmonic's storage and loss integrands in one pass (outputs in that
    #: order); its arguments are phi, A, Omega, s_psi, s_rate and the phase form's others
    harmonic: str | None = None
    harmonic_args: tuple[str, ...] = ()
    #: its M̄ uses the scales' kinematics, defined for |ψ| < ψ_lock only (derived from
    #: the term: model.moment.bounded_by_lock); otherwise it is defined for every ψ
    bounded_by_lock: bool = False
    #: its state's forms, where it can have one (a film's memory, its structure):
    #: derive.state_spec
    memory: "StateChoice | None" = None
    #: why it lacks a form of state the built-in films have (a scene's own law), where
    #: its manifest says
    stateless_why: str | None = None

    @property
    def stored(self) -> bool:
        return self.kind == "stored"

    @property
    def dissipated(self) -> bool:
        return self.kind == "dissipated"

    @property
    def rate_dependent(self) -> bool:
        """Whether its M̄ term depends on the curvature rate ψ̇."""
        return "psidot" in self.moment_args

    @property
    def rate_separable(self) -> bool:
        """Whether ψ̇ enters its M̄ term as a plain factor or not at all: then its integral
        along a load path is one per geometry at every rate (times the rate if a factor)."""
        return "psidot" in self.linear_in or not self.rate_dependent

    @property
    def label(self) -> str:
        """The name of its part in results: its variant's token for a variant effect (the
        same part whichever variant a scene picks), else its own name."""
        return self.token if self.variant else self.name


@dataclass(frozen=True)
class MemoryInfo:
    """One form of an effect's state as the manifest describes it (model/memory.py):
    the generated function giving its state's rates and its terms, its variables, their
    values at rest, and the parameters (times) that are all nonzero where it is the
    effect's form."""

    function: str
    args: tuple[str, ...]
    state: tuple[str, ...]
    rates: tuple[str, ...]
    meanings: tuple[tuple[str, str], ...]
    initial: tuple[float, ...]
    switches: tuple[str, ...]
    form: str = ""
    #: the parameters its function takes (groups written out in theirs)
    params: tuple[str, ...] = ()
    #: the function's outputs for M̄, the stored energy and the dissipation rate
    moment: str = "Mbar"
    stored: str = "stored"
    dissipation: str = "dissipation"

    def time(self, values: Mapping[str, Any]) -> float:
        """The shortest of its times at one point (its switches' values, s)."""
        return min(float(values[s]) for s in self.switches)


@dataclass(frozen=True)
class StateChoice:
    """The forms an effect's state can take, each chosen where exactly its switches are
    nonzero (λ_M: memory, t_b: structure, both: both); none nonzero, the effect has no
    state."""

    forms: tuple[MemoryInfo, ...]

    @property
    def switches(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(s for f in self.forms for s in f.switches))

    def mask(self, values: Mapping[str, Any], shape: tuple = ()):
        """Where (over a batch of ``shape``) the effect has state: a switch nonzero."""
        import numpy as np

        out = np.zeros(shape, bool)
        for s in self.switches:
            out = out | (np.broadcast_to(np.asarray(values.get(s, 0.0), float), shape) != 0)
        return out

    def active(self, values: Mapping[str, Any]) -> bool:
        """Whether the effect has state at a point of these values."""
        import numpy as np

        return any(bool(np.any(np.asarray(values.get(s, 0.0), float) != 0.0))
                   for s in self.switches)

    def at(self, point: Mapping[str, Any]) -> MemoryInfo | None:
        """The form of the state at one point's values (None: no state there)."""
        on = {s for s in self.switches if float(point.get(s, 0.0)) != 0.0}
        return next((f for f in self.forms if set(f.switches) == on), None)


def _memory_info(rows) -> StateChoice | None:
    if not rows:
        return None
    forms = []
    for row in rows:
        terms = row.get("terms", {})
        forms.append(MemoryInfo(
            row["function"], tuple(row["args"]), tuple(row["state"]), tuple(row["rates"]),
            tuple(tuple(m) for m in row["meanings"]),
            tuple(float(x) for x in row["initial"]), tuple(row["switches"]),
            row.get("form", ""), tuple(row.get("params", ())), terms.get("moment", "Mbar"),
            terms.get("stored", "stored"), terms.get("dissipation", "dissipation")))
    return StateChoice(tuple(forms))


@dataclass(frozen=True)
class GroupInfo:
    name: str
    function: str
    unit: str
    meaning: str
    params: tuple[str, ...]
    #: the group's value and its derivative in each parameter (``d_<param>``)
    gradient: str | None = None


def _tuple(row: dict, key: str) -> tuple:
    return tuple(row.get(key) or ())


@lru_cache(maxsize=None)
def _builtin_effects() -> MappingProxyType:
    return MappingProxyType({row["name"]: _row_info(row)
                             for row in model_section().get("effects", [])})


def builtin_effects() -> Mapping[str, EffectInfo]:
    """Every effect of the built-in model by name, in registry order (read-only: a
    scene's own law lives in its model's overlay, scalebeam_sym.evaluators.model)."""
    return _builtin_effects()


#: the built-in model's effects (the name the numerics and scenes have always used)
effects = builtin_effects


def effects_of(be=None) -> Mapping[str, EffectInfo]:
    """The effects of ``be``'s model (a model's evaluators), else the built-in ones."""
    model = getattr(be, "model", None) if be is not None else None
    return model.effects if model is not None else builtin_effects()


def infos_of(names, be=None) -> list[EffectInfo]:
    """The effects ``names`` of ``be``'s model, in that order (KeyError names the valid)."""
    reg = effects_of(be)
    missing = [e for e in names if e not in reg]
    if missing:
        raise KeyError(f"unknown effects {missing}; the registry has {list(reg)}")
    return [reg[e] for e in names]


@lru_cache(maxsize=None)
def groups() -> dict[str, GroupInfo]:
    return {r["name"]: GroupInfo(r["name"], r["function"], r["unit"], r["meaning"],
                                 tuple(r["params"]), r.get("gradient"))
            for r in model_section().get("groups", [])}


def kinematics() -> dict:
    """{"args": [...], "theta_at_zero": "...", "theta_at_zero_is_zero": bool}."""
    return dict(model_section().get("kinematics", {"args": ["psi", "eta"]}))


def kinematic_params() -> tuple[str, ...]:
    """The kinematics' parameters (its arguments after ψ)."""
    return tuple(a for a in kinematics()["args"] if a != "psi")


def tokens() -> dict[str, list[EffectInfo]]:
    """Scene token → its effects (one, or the variants of the token), in registry order."""
    out: dict[str, list[EffectInfo]] = {}
    for e in effects().values():
        out.setdefault(e.token, []).append(e)
    return out


def default_tokens() -> tuple[str, ...]:
    """The tokens a scene without an ``effects`` key is composed of."""
    return tuple(t for t, effs in tokens().items() if any(e.default for e in effs))


def always_tokens() -> tuple[str, ...]:
    """The tokens every model includes, listed or not."""
    return tuple(t for t, effs in tokens().items() if any(e.always for e in effs))


def variant_key(token: str) -> str:
    """The scene key that selects a variant of ``token``."""
    return f"{token}.model"


def variants(token: str) -> dict[str, EffectInfo]:
    return {e.variant: e for e in tokens().get(token, []) if e.variant}


#: a variant name that means "the token's default variant" (the paper-signature wrappers)
DEFAULT_VARIANT = "default"


def default_variant(token: str) -> str | None:
    vs = variants(token)
    for v, e in vs.items():
        if e.default:
            return v
    return next(iter(vs), None)


def effect_for(token: str, variant: str | None = None,
               present: tuple[str, ...] | None = None) -> list[EffectInfo]:
    """The effects a scene means by ``token``: its variant ``<token>.model`` = ``variant``
    for a token with variants (one effect), else every part of the token, a
    ``conditional`` part only when the tokens it requires are ``present`` (all of them
    when ``present`` is None)."""
    effs = tokens().get(token)
    if not effs:
        raise InputError(f"unknown effect {token!r}: valid {', '.join(tokens())}")
    vs = variants(token)
    if not vs:
        return [e for e in effs if not e.conditional or present is None
                or all(r in present for r in e.requires)]
    v = variant or default_variant(token)
    if v not in vs:
        raise InputError(f"{variant_key(token)} = {v!r} is not valid: expected one of "
                         f"{', '.join(repr(x) for x in vs)}")
    return [vs[v]]


@lru_cache(maxsize=None)
def _functions() -> MappingProxyType:
    return MappingProxyType({e["name"]: e for e in manifest()})


def builtin_function(name: str) -> dict:
    """The manifest entry of a generated function of the built-in model."""
    try:
        return _functions()[name]
    except KeyError:
        raise KeyError(f"no generated function {name!r} (run `python -m derive`)") from None


def function(name: str, be=None) -> dict:
    """The manifest entry of a generated function: of ``be``'s model when ``be`` is a
    model's evaluators (a scene's own law included), else of the built-in model."""
    entry = getattr(be, "entry", None) if be is not None else None
    return entry(name) if entry is not None else builtin_function(name)


def args_of(name: str, be=None) -> tuple[str, ...]:
    return tuple(function(name, be)["args"])


def call_outputs(be, name: str, values: Mapping[str, Any], **given: Any) -> dict[str, Any]:
    """:func:`call` of a function with several outputs, as {output name: value}."""
    return dict(zip(function(name, be)["outputs"], call(be, name, values, **given)))


def call_args(name: str, values: Mapping[str, Any], **given: Any) -> list:
    """The arguments of the built-in generated function ``name`` in its order, taken by
    name from ``given`` first, then ``values`` (:func:`args_for` for a model's own)."""
    return _ordered(name, args_of(name), values, given)


def args_for(be, name: str, values: Mapping[str, Any], **given: Any) -> list:
    """:func:`call_args` of the function ``name`` of ``be``'s model."""
    return _ordered(name, args_of(name, be), values, given)


def _ordered(name: str, names, values: Mapping[str, Any], given: Mapping[str, Any]) -> list:
    args = []
    for a in names:
        if a in given:
            args.append(given[a])
        elif a in values:
            args.append(values[a])
        else:
            raise KeyError(f"{name} needs {a!r}, which was not given")
    return args


def call(be, name: str, values: Mapping[str, Any], **given: Any):
    """Evaluate the generated function ``name`` of backend ``be`` with its arguments taken
    by name from ``given`` first, then ``values``."""
    return getattr(be, name)(*args_for(be, name, values, **given))


def custom_slots() -> dict[str, dict]:
    """token → {"key", "variant", "variable", "unit", "meaning"}: where a scene may write its
    own law (``<token>.model = <variant>`` with the law in ``<token>.<key>``)."""
    return dict(model_section().get("custom", {}))


def row_info(row: dict) -> EffectInfo:
    """An effect of a manifest's model section (a generated law's too)."""
    return _row_info(row)


def _row_info(row: dict) -> EffectInfo:
    return EffectInfo(
        row["name"], row["kind"], bool(row["engaged_only"]), row["token"], row["variant"],
        bool(row["default"]), _tuple(row, "requires"), _tuple(row, "required_keys"),
        _tuple(row, "params"), _tuple(row, "groups"), row.get("description", ""),
        row["moment"], _tuple(row, "moment_args"), row.get("energy"),
        _tuple(row, "odd_in"), _tuple(row, "linear_in"), row.get("branch"),
        row.get("viscosity_ratio"), bool(row.get("always", False)),
        bool(row.get("conditional", False)), row.get("moment_gradient"),
        row.get("energy_gradient"), row.get("phase"), _tuple(row, "phase_args"),
        row.get("harmonic"), _tuple(row, "harmonic_args"),
        bool(row.get("bounded_by_lock", False)), _memory_info(row.get("states")),
        row.get("stateless_why"))


def composition_function(effects) -> str | None:
    """The fused M̄ evaluator of exactly these effects (``Mbar_<composition>``), if derive
    emits one (model/effects.py COMPOSITIONS)."""
    want = set(effects)
    for name, members in model_section().get("compositions", {}).items():
        if set(members) == want:
            return f"Mbar_{name}"
    return None


def bind(be, name: str, values: Mapping[str, Any], free: tuple[str, ...] = ("psi",)):
    """The generated function ``name`` of ``be`` as a function of the ``free`` arguments
    (positional, in that order), every other argument taken by name from ``values`` once:
    a call costs what the generated function costs."""
    args = args_of(name, be)
    missing = [a for a in args if a not in free and a not in values]
    if missing:
        raise KeyError(f"{name} needs {missing}, which were not given")
    fn = getattr(be, name)
    slots = [free.index(a) if a in free else None for a in args]
    fixed = [None if k is not None else values[a] for a, k in zip(args, slots)]

    def bound(*x):
        return fn(*(x[k] if k is not None else v for k, v in zip(slots, fixed)))
    bound.__name__ = name
    return bound


def clear_caches() -> None:
    """Forget what was read (after the manifest changed, e.g. in tests)."""
    for f in (_builtin_effects, groups, _functions):
        f.cache_clear()


__all__ = ["EffectInfo", "GroupInfo", "effects", "groups", "kinematics", "kinematic_params",
           "tokens", "default_tokens", "variants", "variant_key", "default_variant",
           "effect_for", "function", "args_of", "call_args", "call",
           "call_outputs", "composition_function", "clear_caches",
           "custom_slots", "bind", "builtin_effects", "builtin_function", "args_for",
           "row_info", "effects_of", "infos_of"]
