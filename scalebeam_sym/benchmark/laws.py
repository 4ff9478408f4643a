"""What a scene's own viscosity law costs: its first run (derived and compiled), a later
run (loaded from the verified cache) and the built-in Carreau law's run beside them, each
`scalebeam run` in a fresh process.

The runs use a cache of their own, a copy of the built-in entries without any law, so the
first run pays for its law alone and the user's cache gains nothing.
"""
from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from ..evaluators.c.build import cache_dir
from .measure import cli_once

#: a Herschel–Bulkley–Papanastasiou law, as a rheologist writes it
LAW = ('viscosity = "tau_y*(1 - exp(-M_fl*gamma_dot))/gamma_dot + '
       'K_fl*gamma_dot**(n_fl - 1)"\ntau_y = 2.0\nM_fl = 100.0\nK_fl = 0.5\nn_fl = 0.5\n')
SCENES = {
    "custom": '[fluid]\nmodel = "custom"\n' + LAW,
    "carreau": '[fluid]\nmodel = "carreau"\nm = 0.5\n',
}


def _run(scene: Path, cache: Path) -> float:
    return cli_once(["run", str(scene), "--json"], env={"SCALEBEAM_CACHE": str(cache)})


def law_costs(repeats: int = 3) -> dict[str, float]:
    """Seconds of a scene law's first run, of its best later run of ``repeats``, and of
    the built-in Carreau law's best run, each a whole `scalebeam run` of a ramp."""
    with tempfile.TemporaryDirectory(prefix="scalebeam-bench-law-") as tmp:
        cache = Path(tmp) / "cache"
        source = cache_dir()
        if source.is_dir():
            # the built-in C library as the user has it (no law entry, so the law's
            # derivation and build are the first run's own)
            shutil.copytree(source, cache, ignore=shutil.ignore_patterns("laws", "*.tmp*"))
        else:
            cache.mkdir()
        paths = {}
        for name, text in SCENES.items():
            paths[name] = Path(tmp) / f"{name}.toml"
            paths[name].write_text(text, "utf-8")
        _run(paths["carreau"], cache)  # the built-in library built or loaded, bytecode
        first = _run(paths["custom"], cache)
        later = min(_run(paths["custom"], cache) for _ in range(repeats))
        builtin = min(_run(paths["carreau"], cache) for _ in range(repeats))
    return {"law_run_seconds[first: derived and compiled]": first,
            "law_run_seconds[cached]": later,
            "law_run_seconds[built-in carreau]": builtin}


__all__ = ["LAW", "SCENES", "law_costs"]
