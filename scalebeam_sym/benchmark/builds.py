"""What the generated C library costs to build: every unit at once, and after a change
to its largest unit (that unit compiled, the rest from the object cache, one link).

Both build into a cache of their own (the user's cache gains nothing), with the flags a
run tries first.
"""
from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path

from ..evaluators.backends import builtin_library
from ..evaluators.c import build as cbuild


def c_build_costs() -> dict[str, float]:
    """Seconds of the whole build and of the build after one unit changed (empty when
    there is no compiler)."""
    cc = cbuild.compiler_command()
    if cc is None:
        return {}
    lib = builtin_library()
    flags = cbuild.CFLAGS + cbuild.NATIVE_FLAGS
    n = len(cbuild.units(lib.source))
    timeout = cbuild.build_timeout()
    out = {}
    with tempfile.TemporaryDirectory(prefix="scalebeam-bench-build-") as tmp:
        def build(source: str) -> None:
            # the entry, and beside it the objects, in the temporary cache
            e = cbuild.entry(cc, flags, source, lib.header, lib.stem)
            replace(e, directory=Path(tmp) / e.key).build(timeout)

        t = time.perf_counter()
        build(lib.source)
        out[f"c_build_seconds[whole library: {n} units, {cbuild.build_jobs()} at once]"] = \
            time.perf_counter() - t
        name, changed = _largest_unit_changed(lib.source)
        t = time.perf_counter()
        build(changed)
        out[f"c_build_seconds[one unit changed ({name}, the largest): it and the link]"] = \
            time.perf_counter() - t
    return out


def _largest_unit_changed(source: str) -> tuple[str, str]:
    """(name, source) with a comment added at the start of the largest unit: its text
    changes, no other's."""
    name = max(cbuild.units(source), key=lambda u: len(u[1]))[0]
    mark = f"{cbuild.UNIT_MARK}{name} */"
    return name, source.replace(mark, mark + "\n/* changed */", 1)


__all__ = ["c_build_costs"]
