"""derive's one job: model → specs → lowered expressions → files for every backend."""
from __future__ import annotations

from pathlib import Path

from .backends import BACKENDS, get_backend, manifest
from .golden import compare_or_update_directory
from .lowering import lower_named
from .registry import model_manifest
from .spec import build_specs

#: the committed output directory (derive/ and generated/ are siblings in the checkout)
GENERATED_DIR = Path(__file__).resolve().parent.parent / "generated"

INIT = '''"""Generated evaluators of scalebeam-sym (see manifest.json); do not edit.

Import through scalebeam_sym.evaluators.backends.get_backend("numpy" | "c") for the same functions
from either backend, or use scalebeam_generated.numpy_backend directly.
"""
# The checkout's directory is named generated/; only the installed name is importable.
if __name__ != "scalebeam_generated":
    raise ImportError(f"import the generated evaluators as scalebeam_generated, not {__name__}")
'''


def render_all() -> dict[str, str]:
    """Every generated file's text, by file name."""
    specs = build_specs()
    lowered = [lower_named(s) for s in specs]
    files: dict[str, str] = {"__init__.py": INIT}
    for name in BACKENDS:
        files.update(get_backend(name).render(lowered))
    files.update(manifest(lowered, model_manifest(specs)))
    return files


def run(directory: Path = GENERATED_DIR, check: bool = False) -> list[str]:
    """Regenerate (or, with ``check``, only compare) ``directory``; returns differences."""
    return compare_or_update_directory(render_all(), directory, update=not check)
