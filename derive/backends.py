"""Code generators, one per backend (derive.backend_numpy, derive.backend_c), behind a
small factory, and the manifest that indexes what they emit.

Each backend has a config dataclass and a ``render(lowered) -> {filename: text}``.
Output is deterministic: canonical CSE order (derive.lowering), numbered temporaries,
functions in spec order, and a fixed preamble without dates or library versions.
"""
from __future__ import annotations

import json

from . import panel_rules
from .backend_c import CBackend, CConfig
from .backend_numpy import NumpyBackend, NumpyConfig
from .lowering import Lowered, lower


def manifest(lowered: list[Lowered], model: dict | None = None) -> dict[str, str]:
    """A JSON index of the generated functions (arguments, outputs, family, costs, derived
    symmetries), their C panel rules and drivers, and the model section (effects, groups,
    kinematics: derive.registry) that the runtime reads instead of the symbolic model."""
    return manifest_file(manifest_body(lowered, model))


def manifest_file(body: dict) -> dict[str, str]:
    """The manifest's file (name → text) of its ``body``."""
    return {"manifest.json": json.dumps(body, indent=1, ensure_ascii=False) + "\n"}


def manifest_body(lowered: list[Lowered], model: dict | None = None) -> dict:
    """The manifest's content (see :func:`manifest`), as data."""
    entries = [{"name": lw.spec.name, "family": lw.spec.family,
                "args": [a.name for a in lw.spec.args],
                "outputs": [n for n, _ in lw.outputs], "doc": lw.spec.doc,
                "ops": lw.ops, "transcendentals": lw.transcendentals,
                "odd_in": list(lw.spec.odd_in), "linear_in": list(lw.spec.linear_in)}
               for lw in lowered]
    specs = [lw.spec for lw in lowered]
    body = {"functions": entries, "panel_rules": panel_rules.manifest_entries(specs),
            "graded_drivers": panel_rules.driver_manifest_entries(specs)}
    if model is not None:
        body["model"] = model
    return body


BACKENDS = {"numpy": NumpyBackend, "c": CBackend}


def get_backend(name: str):
    """Factory: a backend generator by name ("numpy" or "c")."""
    try:
        return BACKENDS[name]()
    except KeyError:
        raise KeyError(f"unknown backend {name!r}; valid: {', '.join(BACKENDS)}") from None


__all__ = ["BACKENDS", "CBackend", "CConfig", "NumpyBackend", "NumpyConfig", "get_backend",
           "lower", "manifest", "manifest_body", "manifest_file"]
