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
from pathlib import Path
from types import ModuleType, SimpleNamespace
from typing import Mapping

import numpy as np

from . import backends, registry
from .cbuild import BuildError
from .errors import InputError

#: changes whenever the files generated for a law would change
GENERATOR = "custom-law/3"
_FILES = ("numpy_law.py", "law.c", "law.h", "manifest.json")

#: this process's laws by key: (effect info, law function name)
_LOADED: dict[str, tuple[registry.EffectInfo, str]] = {}
#: this process's laws whose C build failed, by effect name: why (their terms run in NumPy
#: on the C backend)
_IN_NUMPY: dict[str, str] = {}
#: the backend a result reports when it ran on C but a scene's law ran in NumPy
C_LAW_IN_NUMPY = "c (law in numpy)"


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


class CustomLawNameError(InputError):
    """A law's constant is named like a model quantity of another table (one line, exit 2)."""


#: names the generated NumPy module uses for the modules it calls
_MODULE_NAMES = ("numpy", "scipy", "math", "functools")


def _taken(token: str, name: str) -> str | None:
    """What ``name`` already is in the model, if a law of ``token`` may not redefine it.

    The model's names are one namespace (a bare name sets, sweeps and reports one value,
    see scene_keys.BY_NAME), so a law may use the parameters of its own table (μ0, δ_L of
    [fluid]) but not name a constant like another table's parameter, a key of another
    table or a derived value: its value would silently replace that one.
    """
    from .scene import DERIVED_UNITS
    from .scene_keys import BY_NAME, KEYS
    from .symbols import PARAMS

    if f"{token}.{name}" in KEYS:
        return None
    if name in PARAMS:
        p = PARAMS[name]
        where = f" of [{p.table}]" if p.table else ""
        return f"the model parameter {name}{where} ({p.meaning})"
    if name in BY_NAME:
        return f"the scene key {BY_NAME[name]}"
    if name in DERIVED_UNITS or name in registry.groups():
        return f"the derived value {name} the model computes"
    if name in _MODULE_NAMES:
        return f"the name of the module {name} the generated code calls"
    return None


def check_names(token: str, text: str, values: Mapping[str, float]) -> None:
    """Refuse a law's constant that is named like a model quantity (see :func:`_taken`)."""
    slot = registry.custom_slots()[token]
    for name in sorted(law_parameters(text, values)):
        taken = _taken(token, name)
        if taken is not None:
            raise CustomLawNameError(
                f"{token}.{name}: the law's constant {name!r} is {taken}; a law may not "
                f"redefine it: rename it in {token}.{slot['key']} and in [{token}] "
                f"(e.g. {name}_{token})")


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
    from .model.custom_effects import CUSTOM_SLOTS, custom_effect
    from .model.custom_law import parse_viscosity

    from .model.effects import EFFECTS

    slot = CUSTOM_SLOTS[token]
    law = parse_viscosity(text, values, key=f"{token}.{slot.key}")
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


def _attach(files: dict[str, Path], key: str) -> tuple[registry.EffectInfo, str]:
    """Register the entry's effect and put its functions on both backends."""
    doc = json.loads(files["manifest.json"].read_text("utf-8"))
    mod = _module(files["numpy_law.py"], key)
    names = [e["name"] for e in doc["functions"]]
    numpy_ns = SimpleNamespace(**{n: getattr(mod, n) for n in names})
    numpy_ns.name = "numpy"
    for n in names:
        setattr(backends.get_backend("numpy"), n, getattr(mod, n))
    c = backends.get_backend("auto")
    failed = None
    if c.name == "c":
        from .cbind import CLibrary
        from .cload import load_c, notice

        lib = CLibrary(f"law_{key}", files["law.c"].read_text("utf-8"),
                       files["law.h"].read_text("utf-8"), tuple(doc["functions"]),
                       tuple(doc.get("panel_rules", ())), tuple(doc.get("graded_drivers", ())))
        try:
            cns = load_c(lib, numpy_ns)
            for n in names:
                setattr(c, n, getattr(cns, n))
        except BuildError as exc:
            failed = str(exc)
            notice(f"C build of the custom law failed ({exc}); its terms run in NumPy")
            for n in names:
                setattr(c, n, getattr(mod, n))
    (info,) = registry.register(doc)
    if failed is not None:
        _IN_NUMPY[info.name] = failed
    law_fn = next(iter(doc["model"]["laws"].values()))["function"]
    return info, law_fn


def ensure(token: str, text: str, values: Mapping[str, float]) -> tuple[registry.EffectInfo,
                                                                        str]:
    """(effect, name of the generated law function) of a scene's law, derived and compiled
    once per law (then loaded from the verified cache)."""
    check_names(token, text, values)
    key = law_key(token, text, values)
    if key in _LOADED:
        return _LOADED[key]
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
    _LOADED[key] = _attach(files, key)
    return _LOADED[key]


def backend_ran(backend: str, effects) -> str:
    """What ran for ``effects`` on ``backend`` ("numpy" or "c"): :data:`C_LAW_IN_NUMPY`
    when a scene's law among them runs in NumPy because its C build failed."""
    if backend == "c" and any(e in _IN_NUMPY for e in effects):
        return C_LAW_IN_NUMPY
    return backend


def backend_notes(backend: str, effects) -> list[str]:
    """A result's notes on the laws among ``effects`` that ran in NumPy on C."""
    if backend != "c":
        return []
    return [f"the scene's law {e} ran in NumPy, not C: its C build failed ({_IN_NUMPY[e]})"
            for e in effects if e in _IN_NUMPY]


def check_rates(law_function: str, values: Mapping[str, object], rate_max, key: str,
                points: int = 400) -> None:
    """Refuse a law that is not positive and finite at the shear rates in [0, rate_max]
    (sampled at 0 and log-spaced from 1e-9·rate_max), naming the first failing rate;
    ``values`` and ``rate_max`` may be arrays over the points of a sweep."""
    rate_max = np.asarray(rate_max, float)
    grid = np.concatenate(([0.0], np.geomspace(1e-9, 1.0, points)))
    rates = rate_max[..., None] * grid
    fn = registry.function(law_function)
    rate_arg = fn["args"][0]
    vals = {k: np.asarray(v, float)[..., None] for k, v in values.items()
            if k in fn["args"]}
    be = backends.get_backend("numpy")
    with np.errstate(all="ignore"):
        mu = np.asarray(registry.call(be, law_function, vals, **{rate_arg: rates}), float)
    mu, rates = np.broadcast_arrays(mu, rates)
    good = np.isfinite(mu) & (mu > 0)
    if not good.all():
        i = np.unravel_index(int(np.argmin(good)), good.shape)
        reach = float(np.max(np.broadcast_to(rate_max[..., None], rates.shape)[i]))
        raise InputError(f"{key}: not positive and finite at {rate_arg} = {rates[i]:.6g} "
                         f"1/s (value {mu[i]:.6g}); the scene reaches {reach:.6g} 1/s")


__all__ = ["ensure", "law_key", "law_parameters", "check_rates", "check_names", "backend_ran",
           "backend_notes", "C_LAW_IN_NUMPY", "GENERATOR", "CustomLawCacheError",
           "CustomLawNameError"]
