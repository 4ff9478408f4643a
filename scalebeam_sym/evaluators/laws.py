"""A law written in a scene, derived on demand and cached: ``[fluid] model = "custom"``.

The first time a law is seen, its text is parsed safely (model/custom_law.py: ``ast`` and
a whitelist, never eval), turned into a registry effect (model/custom_effects.py) and put
through derive (derive/custom.py): NumPy and C evaluators, C panel kernels and drivers, a
manifest with the derived facts.  The files go to ``<cache>/laws/<key>/`` with a record of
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
GENERATOR = "custom-law/3"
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


def _generate(token: str, text: str, values: Mapping[str, float], key: str) -> dict[str, str]:
    """Parse and derive (imports SymPy): the files of the law's effect."""
    from ..model.custom_effects import CUSTOM_SLOTS, custom_effect
    from ..model.custom_law import check_viscosity, parse_viscosity

    from ..model.effects import EFFECTS

    slot = CUSTOM_SLOTS[token]
    law = parse_viscosity(text, values, key=f"{token}.{slot.key}")
    # every scene's film is checked at rest (check_rates samples 0): a law that fails
    # there is refused now, in milliseconds, not after the derivation and the C build
    check_viscosity(law, values, 0.0, key=f"{token}.{slot.key}")
    from .c.load import notice

    # a derivation takes seconds (SymPy): said once, as a C build is, after the checks
    # that refuse a law in milliseconds
    notice(f"deriving the scene's {token} law, once (cached in {_directory(key).parent})")
    name = f"{token}_custom_{key[:10]}"
    try:
        from scalebeam_derive.custom import render_custom
    except ImportError:  # running from a checkout without the installed name
        from derive.custom import render_custom
    try:
        # registered for the derivation only: the model's own registry (what `python -m
        # derive` emits) never holds a scene's law
        custom_effect(token, law, name)
        return render_custom(name, token, law, f"law_{key}")
    finally:
        EFFECTS.pop(name, None)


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
    if backends.get_backend("auto").name == "c":
        from .c.bind import CLibrary
        from .c.load import load_c, notice

        lib = CLibrary(f"law_{key}", files["law.c"].read_text("utf-8"),
                       files["law.h"].read_text("utf-8"), tuple(doc["functions"]),
                       tuple(doc.get("panel_rules", ())), tuple(doc.get("graded_drivers", ())))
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


def check_rates(law_function: str, values: Mapping[str, object], rate_max, key: str,
                points: int = 400, be=None) -> None:
    """Refuse a law that is not positive and finite at the shear rates in [0, rate_max]
    (sampled at 0 and log-spaced from 1e-9·rate_max), naming the first failing rate;
    ``values`` and ``rate_max`` may be arrays over the points of a sweep."""
    rate_max = np.asarray(rate_max, float)
    grid = np.concatenate(([0.0], np.geomspace(1e-9, 1.0, points)))
    rates = rate_max[..., None] * grid
    be = be if be is not None else backends.get_backend("numpy")
    fn = registry.function(law_function, be)
    rate_arg = fn["args"][0]
    vals = {k: np.asarray(v, float)[..., None] for k, v in values.items()
            if k in fn["args"]}
    with np.errstate(all="ignore"):
        mu = np.asarray(registry.call(be, law_function, vals, **{rate_arg: rates}), float)
    mu, rates = np.broadcast_arrays(mu, rates)
    good = np.isfinite(mu) & (mu > 0)
    if not good.all():
        i = np.unravel_index(int(np.argmin(good)), good.shape)
        reach = float(np.max(np.broadcast_to(rate_max[..., None], rates.shape)[i]))
        raise InputError(f"{key}: not positive and finite at {rate_arg} = {rates[i]:.6g} "
                         f"1/s (value {mu[i]:.6g}); the scene reaches {reach:.6g} 1/s")


__all__ = ["Law", "ensure", "law_key", "law_parameters", "check_rates", "GENERATOR",
           "CustomLawCacheError"]
