"""The files of a run or a sweep, rendered in memory, and :func:`save`, which writes them
as one all-or-nothing transaction (the files ``scalebeam run`` and ``scalebeam sweep``
write to their output directory).

A run writes what its scene's ``output.write`` lists: ``<scene>.json``, ``<scene>.csv``
(the curves, and one ``<scene>_<table>.csv`` per table such as the sine's loop),
``<scene>.png`` (and ``<scene>_loop.png``, ``<scene>_tornado.png`` where they exist); a
free vibration writes its own set (:mod:`.vibration`).  A sweep in memory writes
``<scene>_sweep.json``, ``<scene>_sweep.csv`` and, where the grid has a map to draw, the
PNG of RED and of the damping measures; a fit ``<scene>_fit.json`` and ``.png``; a design
``<scene>_design.json`` and ``.png`` (its landscape, which needs the design's scene).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable

from ..results.result import Result, csv_text
from ..results.transaction import OutputTransaction

#: what a run writes when nothing says otherwise (the default of ``output.write``)
ALL = ("json", "csv", "png")


def run_files(result: Result, write: Iterable[str], out_dir: Path) -> dict[Path, bytes | str]:
    """The files of a run (``write``: some of "json", "csv", "png"), in memory."""
    from ..loads import get

    write = tuple(write)
    if get(result.kind).files == "vibration":
        from .vibration import output_files

        return output_files(result, write, out_dir)
    files: dict[Path, bytes | str] = {}
    stem = result.scene
    if "json" in write:
        files[out_dir / f"{stem}.json"] = result.to_json(indent=1) + "\n"
    if "csv" in write:
        files[out_dir / f"{stem}.csv"] = result.to_csv()
        for name, cols in result.tables.items():
            files[out_dir / f"{stem}_{name}.csv"] = csv_text(list(cols), list(cols.values()))
    if "png" in write:
        from .base import render_png

        files[out_dir / f"{stem}.png"] = render_png(result)
        if "loop" in result.tables:
            from .damping import render_loop_png

            files[out_dir / f"{stem}_loop.png"] = render_loop_png(result)
    if "elasticities" in result.scalars:
        from .sensitivity import render_tornado_png

        files[out_dir / f"{stem}_tornado.png"] = render_tornado_png(result)
    return files


def sweep_files(res, out_dir: Path, doc: str | None = None):
    """The files of a sweep held in memory (a :class:`~scalebeam_sym.sweeps.result.
    SweepResult`): JSON, CSV (streamed, never one string) and the PNG maps it has.
    ``doc``: its JSON text when the caller has it already."""
    import json

    from .base import render_sweep_png
    from .damping import render_damping_sweep_png

    if not res.results and res.stats.get("points"):
        raise ValueError("the sweep holds no arrays (it went to a store): open the store")
    doc = doc if doc is not None else json.dumps(res.to_dict(), allow_nan=False)
    files = {out_dir / f"{res.scene}_sweep.json": doc + "\n",
             out_dir / f"{res.scene}_sweep.csv": res.csv_chunks()}
    for name, render in (("sweep", render_sweep_png), ("damping", render_damping_sweep_png)):
        png = render(res)
        if png is not None:
            files[out_dir / f"{res.scene}_{name}.png"] = png
    return files


def fit_files(result, out_dir: Path) -> dict[Path, bytes | str]:
    """The files of a fit (its JSON and the figure of data, curve and residuals)."""
    import json

    from .fit import render_fit_png

    text = json.dumps(result.to_dict(), indent=1, allow_nan=False) + "\n"
    return {out_dir / f"{result.scene}_fit.json": text,
            out_dir / f"{result.scene}_fit.png": render_fit_png(result)}


def design_files(result, out_dir: Path, scene, backend: str = "auto",
                 doc: str | None = None) -> dict[Path, bytes | str]:
    """The files of a design: its JSON and the landscape around the optimum (computed
    here, on ``scene``: the design's own)."""
    import json

    from ..studies.design import landscape
    from .design import render_design_png

    doc = doc if doc is not None else json.dumps(result.to_dict(), allow_nan=False)
    return {out_dir / f"{result.scene}_design.json": doc + "\n",
            out_dir / f"{result.scene}_design.png":
                render_design_png(result, landscape(result, scene, backend=backend))}


def save(result, out_dir: str | os.PathLike, write: Iterable[str] | None = None, *,
         scene=None, backend: str = "auto") -> list[Path]:
    """Write the files the command line writes for ``result`` to ``out_dir``, all or
    none, and return their paths: a run's :class:`Result` (``write``: some of "json",
    "csv", "png", default all), a sweep's result held in memory, a fit's, or a design's
    (``scene``: the design's scene, for its landscape; ``backend`` computes it).  A
    failure to write is one :class:`~scalebeam_sym.errors.OutputError` and leaves
    nothing behind."""
    out = Path(out_dir)
    kind = type(result).__name__
    if kind not in FILES:
        raise TypeError(f"save() takes the result of run, sweep, fit or design, not {kind}")
    if kind == "DesignResult" and scene is None:
        raise TypeError("save(design) needs scene=: the design's scene, for its landscape")
    with OutputTransaction(out) as tx:
        files = FILES[kind](result, out, ALL if write is None else tuple(write), scene,
                            backend)
        return [tx.write(path, data) for path, data in files.items()]


#: the files of each result type, by its class name: (result, dir, write, scene, backend)
FILES = {
    "Result": lambda r, out, write, scene, backend: run_files(r, write, out),
    "SweepResult": lambda r, out, write, scene, backend: sweep_files(r, out),
    "FitResult": lambda r, out, write, scene, backend: fit_files(r, out),
    "DesignResult": lambda r, out, write, scene, backend: design_files(r, out, scene, backend),
}

__all__ = ["run_files", "sweep_files", "fit_files", "design_files", "save", "ALL", "FILES"]
