"""A law written in a scene, derived on demand and cached: ``[fluid] model = "custom"``.

The first time a law is seen, its text is parsed safely (model/custom_law.py: ``ast`` and
a whitelist, never eval) and its own functions are derived (derive/custom.py): μ, τ,
τ's derivatives, its singular rates.  Its film's functions are composed of those and the
built-in lever (M̄ = K·τ(γ̇), model/film_lever.py), with C panel kernels and drivers and a
manifest with the derived facts; the law's C library calls the built-in library's lever
through pointers it is handed when bound.  The files go to ``<cache>/laws/<key>/`` with a record of
their SHA-256; the key hashes the law's syntax tree, the signs of its parameters (they set
the symbols' assumptions), the built-in manifest (the model it extends) and the generator
version.  Later runs with the same law verify the record and load the files without SymPy;
anything that does not verify is discarded and rebuilt.  The C library goes through the
same verified build and self-test as the built-in one (cload).
"""
from __future__ import annotations

import ast
import hashlib
import importlib.util
import json
import os
import shutil
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType, SimpleNamespace
from typing import Mapping

import numpy as np

from . import backends, registry
from .c.build import BuildError, retry_hint
from .model import Overlay
from ..errors import InputError

#: changes whenever the files generated for a law would change
GENERATOR = "custom-law/7"
_EPS = float(np.finfo(float).eps)
_FILES = ("numpy_law.py", "law.c", "law.h", "manifest.json")

#: this process's laws by key, as model overlays (a cache keyed by its inputs: the key
#: hashes the law, its parameters' signs and the built-in model)
_LOADED: dict[str, "Law"] = {}
_LOCK = threading.Lock()


@dataclass(frozen=True)
class Law:
    """A scene's own law, derived and loaded: its model overlay, its effect and the name of
    its generated law function."""

    overlay: Overlay
    info: registry.EffectInfo
    function: str


class CustomLawCacheError(InputError):
    """A law's cache entry cannot be written (one line, exit 2)."""


def _names(text: str) -> set[str]:
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return set()
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}


def law_key(token: str, text: str, values: Mapping[str, float]) -> str:
    """The cache key of a law (see the module docstring); no SymPy needed."""
    try:
        dump = ast.dump(ast.parse(text.strip(), mode="eval"))
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        dump = "unparsable:" + text
    used = _names(text)
    signs = sorted((n, bool(float(v) > 0)) for n, v in values.items() if n in used)
    base = hashlib.sha256(json.dumps(backends.manifest(), sort_keys=True).encode()).hexdigest()
    blob = json.dumps([GENERATOR, token, dump, signs, base])
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def law_parameters(text: str, values: Mapping[str, float]) -> dict[str, float]:
    """The given values the law's text names (the law's parameters)."""
    used = _names(text)
    return {k: v for k, v in values.items() if k in used}


def _directory(key: str) -> Path:
    return backends.cache_dir() / "laws" / key


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _verified(directory: Path) -> dict[str, Path] | None:
    """The entry's files, if its record lists every file with the hash it has now."""
    try:
        record = json.loads((directory / "record.json").read_text("utf-8"))
        files = {name: directory / name for name in _FILES}
        if not isinstance(record, dict) or any(
                record.get(name) != _sha(path) for name, path in files.items()):
            return None
        return files
    except (OSError, ValueError):
        return None


def _write(directory: Path, files: dict[str, str]) -> None:
    """All files and their record into a temporary directory, renamed into place whole."""
    directory.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".tmp-", dir=directory.parent))
    try:
        record = {}
        for name in _FILES:
            (tmp / name).write_text(files[name], "utf-8")
            record[name] = _sha(tmp / name)
        (tmp / "record.json").write_text(json.dumps(record, indent=1), "utf-8")
        if directory.exists():
            shutil.rmtree(directory, ignore_errors=True)
        try:
            os.rename(tmp, directory)
        except OSError:
            if _verified(directory) is None:  # not a concurrent writer's good entry
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _levers() -> dict:
    """The built-in manifest's lever functions (a law's film is composed of them) by name,
    and its model's ``film_lever`` section as ``"model"``."""
    info = backends.model_section()["film_lever"]
    names = {info[k] for k in ("value", "gradient", "phase", "harmonic", "rate")}
    out = {e["name"]: e for e in backends.manifest() if e["name"] in names}
    out["model"] = info
    return out


def _generate(token: str, text: str, values: Mapping[str, float], key: str) -> dict[str, str]:
    """Parse and derive (imports SymPy): the files of the law's effect."""
    from ..model.custom_slots import CUSTOM_SLOTS
    from ..model.custom_law import check_viscosity, parse_viscosity

    slot = CUSTOM_SLOTS[token]
    law = parse_viscosity(text, values, key=f"{token}.{slot.key}")
    # every scene's film is checked at rest (check_rates samples 0): a law that fails
    # there is refused now, in milliseconds, not after the derivation and the C build
    check_viscosity(law, values, 0.0, key=f"{token}.{slot.key}")
    from .c.load import notice

    # a derivation takes a moment (SymPy): said once, as a C build is, after the checks
    # that refuse a law in milliseconds
    notice(f"deriving the scene's {token} law, once (cached in {_directory(key).parent})")
    name = f"{token}_custom_{key[:10]}"
    try:
        from scalebeam_derive.custom import render_custom
    except ImportError:  # running from a checkout without the installed name
        from derive.custom import render_custom
    return render_custom(name, token, law, f"law_{key}", _levers())


def _module(path: Path, key: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"scalebeam_law_{key}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _attach(files: dict[str, Path], key: str) -> Law:
    """The entry's effect and functions as a model overlay: its NumPy module, and its C
    library when a C backend can be had and the law's build verifies."""
    doc = json.loads(files["manifest.json"].read_text("utf-8"))
    mod = _module(files["numpy_law.py"], key)
    names = [e["name"] for e in doc["functions"]]
    numpy_fns = {n: getattr(mod, n) for n in names}
    c_fns, failure = None, None
    base = backends.get_backend("auto")
    if base.name == "c":
        from .c.bind import CLibrary
        from .c.load import load_c, notice

        # the law's film calls the built-in library's lever through pointers handed over
        # when the law's library is bound (here and in its self-test's process)
        lib = CLibrary(f"law_{key}", files["law.c"].read_text("utf-8"),
                       files["law.h"].read_text("utf-8"), tuple(doc["functions"]),
                       tuple(doc.get("panel_rules", ())), tuple(doc.get("graded_drivers", ())),
                       links=tuple(doc["model"]["links"]["functions"]), link_path=base.path,
                       link_setter=doc["model"]["links"]["setter"])
        numpy_ns = SimpleNamespace(**numpy_fns, name="numpy")
        try:
            cns = load_c(lib, numpy_ns)
            c_fns = {n: getattr(cns, n) for n in names}
        except BuildError as exc:
            failure = str(exc)
            hint = retry_hint(exc)
            notice(f"C build of the custom law failed ({exc}{'; ' + hint if hint else ''}); "
                   "its terms run in NumPy")
    infos = [registry.row_info(row) for row in doc.get("model", {}).get("effects", [])]
    (info,) = infos
    overlay = Overlay(key, {e["name"]: e for e in doc["functions"]}, {info.name: info},
                      numpy_fns, c_fns, failure)
    law_fn = next(iter(doc["model"]["laws"].values()))["function"]
    return Law(overlay, info, law_fn)


def ensure(token: str, text: str, values: Mapping[str, float]) -> Law:
    """A scene's law (its model overlay, effect and law function), derived and compiled
    once per law (then loaded from the verified cache), once per process."""
    key = law_key(token, text, values)
    with _LOCK:  # one derivation per law when threads meet the same new law
        if key not in _LOADED:
            _LOADED[key] = _load(token, text, values, key)
        return _LOADED[key]


def _load(token: str, text: str, values: Mapping[str, float], key: str) -> Law:
    directory = _directory(key)
    files = _verified(directory)
    if files is None:
        generated = _generate(token, text, values, key)
        try:
            _write(directory, generated)
        except OSError as exc:
            raise CustomLawCacheError(f"cannot write the custom law's cache entry "
                                      f"{directory}: {exc.strerror or exc}") from None
        files = _verified(directory)
        if files is None:
            raise CustomLawCacheError(f"the custom law's cache entry {directory} does not "
                                      "verify right after writing it")
    return _attach(files, key)


#: relative offsets from a rate where SymPy says the law is singular: a pole's position
#: computed in floating point may miss the exact point by a few ulps
_NEAR = (0.0, -4 * _EPS, 4 * _EPS, -1e-6, 1e-6)
#: a stress that grows more than this from 1e-6 to 4 ulps of a singular rate diverges
#: there (a pole of order p grows by (1e-6/4e-16)^p, 2.5e9 for p = 1, 5e4 for p = 1/2;
#: a smooth stress changes by a factor near 1)
_GROWTH = 100.0


def _valid(rate_max) -> str:
    return (f"valid: mu > 0 and tau = mu*gamma_dot finite for 0 <= gamma_dot <= "
            f"{rate_max:.6g} 1/s")


def check_rates(law_function: str, values: Mapping[str, object], rate_max, key: str,
                points: int = 400, be=None) -> None:
    """Refuse a law whose stress τ = μ·γ̇ is not finite, or whose viscosity is not
    positive, at a shear rate in [0, rate_max], naming the first failing rate and what
    fails; ``values`` and ``rate_max`` may be arrays over the points of a sweep.

    The rates: 0 (where μ may be +inf, a power law's, as long as τ is finite), a log grid
    from 1e-9·rate_max, and every rate in range where SymPy found a denominator or a
    logarithm's argument of the law vanishing (``singular_<law>``), with points a few
    ulps and 1e-6 beside it, so a pole narrower than the grid is not missed."""
    rate_max = np.asarray(rate_max, float)
    grid = np.concatenate(([0.0], np.geomspace(1e-9, 1.0, points)))
    rates = rate_max[..., None] * grid
    be = be if be is not None else backends.get_backend("numpy")
    stem = law_function[len("law_"):]
    fn = registry.function(law_function, be)
    rate_arg = fn["args"][0]

    def values_for(name):
        args = registry.function(name, be)["args"]
        return {k: np.asarray(v, float)[..., None] for k, v in values.items() if k in args}

    def call(name, at):
        with np.errstate(all="ignore"):
            out = registry.call(be, name, values_for(name), **{rate_arg: at})
        return out

    singular = _singular_rates(f"singular_{stem}", be, call, rates)
    if singular is not None:
        near = singular[..., None] * (1.0 + np.asarray(_NEAR))
        rates = np.concatenate([np.broadcast_to(rates, np.broadcast_shapes(
            rates.shape[:-1], near.shape[:-2]) + rates.shape[-1:]),
            near.reshape(near.shape[:-2] + (-1,))], axis=-1)
        rates = np.where(np.isfinite(rates) & (rates >= 0)
                         & (rates <= rate_max[..., None] * (1 + 1e-6)), rates, 0.0)
    mu = np.asarray(call(law_function, rates), float)
    tau = np.asarray(call(f"stress_{stem}", rates), float)
    mu, tau, rates = np.broadcast_arrays(mu, tau, rates)
    reach = np.broadcast_to(rate_max[..., None], rates.shape)
    at_rest = rates == 0
    bad_tau = ~np.isfinite(tau)
    bad_mu = ~((mu > 0) & (np.isfinite(mu) | (at_rest & (mu == np.inf))))
    if singular is not None:
        bad_tau = bad_tau | _diverging(tau, singular.shape[-1])
    bad = bad_tau | bad_mu
    if bad.any():
        # the smallest failing rate of the first failing point
        first = np.unravel_index(int(np.argmax(bad.reshape(-1, bad.shape[-1]).any(-1))),
                                 bad.shape[:-1])
        row = bad[first]
        k = int(np.argmin(np.where(row, rates[first], np.inf)))
        i = first + (k,)
        at = f"{rate_arg} = {rates[i]:.6g} 1/s"
        if not mu[i] > 0:
            what = f"not positive and finite at {at} (value {mu[i]:.6g})"
        elif bad_tau[i]:
            what = (f"the stress mu*{rate_arg} is not finite at {at} (mu = {mu[i]:.6g}, "
                    f"tau = {tau[i]:.6g})")
        else:
            what = f"the viscosity diverges at {at} (value {mu[i]:.6g})"
        raise InputError(f"{key}: {what}; the scene reaches {float(reach[i]):.6g} 1/s "
                         f"({_valid(float(reach[i]))})")


def _singular_rates(name: str, be, call, rates):
    """The law's singular rates (SymPy's, evaluated at the parameters), shape (..., k),
    or None when the law has none."""
    try:
        entry = registry.function(name, be)
    except KeyError:
        return None
    out = call(name, rates[..., :1])
    out = out if isinstance(out, tuple) else (out,)
    vals = [np.asarray(o, float) for o in out]
    shape = np.broadcast_shapes(rates[..., :1].shape, *(v.shape for v in vals))
    assert len(vals) == len(entry["outputs"])
    return np.concatenate([np.broadcast_to(v, shape) for v in vals], axis=-1)


def _diverging(tau, k: int):
    """True at the singular rates (the last 5·k columns) where the stress grows more than
    _GROWTH from 1e-6 to 4 ulps beside the rate."""
    n = len(_NEAR)
    near = np.abs(tau[..., -n * k:]).reshape(tau.shape[:-1] + (k, n))
    with np.errstate(all="ignore"):
        growth = np.maximum(near[..., 1], near[..., 2]) / np.maximum(
            np.minimum(near[..., 3], near[..., 4]), np.finfo(float).tiny)
    out = np.zeros(tau.shape, bool)
    # flagged at the rate and 4 ulps beside it (the smallest is then the one named)
    flag = np.repeat((growth > _GROWTH)[..., None], n, axis=-1)
    flag[..., 3:] = False
    out[..., -n * k:] = flag.reshape(flag.shape[:-2] + (-1,))
    return out


__all__ = ["Law", "ensure", "law_key", "law_parameters", "check_rates", "GENERATOR",
           "CustomLawCacheError"]
