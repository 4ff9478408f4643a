"""The files of a run or a sweep, rendered in memory, and :func:`save`, which writes them
as one all-or-nothing transaction (the files ``scalebeam run`` and ``scalebeam sweep``
write to their output directory).

A run writes what its scene's ``output.write`` lists: ``<scene>.json``, ``<scene>.csv``
(the curves, and one ``<scene>_<table>.csv`` per table such as the sine's loop) and, for
"png", its figures: ``<scene>.png`` (and ``<scene>_loop.png``,
``<scene>_loop_dissipated.png``, ``<scene>_tornado.png`` where they exist); a free
vibration writes its own set (:mod:`.vibration`).  A sweep in memory writes
``<scene>_sweep.json``, ``<scene>_sweep.csv`` and, where the grid has a map to draw, the
figures of RED and of the damping measures; a fit ``<scene>_fit.json`` and its figure; a
design ``<scene>_design.json`` and its figure (its landscape, which needs the design's
scene).

Every figure is written in ``figure_format`` ("png", "pdf" or "svg", the file's
extension) at ``dpi`` (:mod:`.formats`): "png" in ``output.write`` means the figures,
whatever their format.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable

from ..results.result import Result, csv_text
from ..results.transaction import OutputTransaction
from .formats import DEFAULT_DPI, DEFAULT_FORMAT, check_figure_options, figure_bytes, \
    figure_name

#: what a run writes when nothing says otherwise (the default of ``output.write``)
ALL = ("json", "csv", "png")


def _run_figures(result: Result, scene=None) -> dict[str, object]:
    """A run's figures by the end of their file name ("": ``<scene>``), as builders: the
    ones :func:`~scalebeam_sym.plot.figures.figure` has (one table of a run's figures)."""
    from .figures import FIGURES, run_names

    table = FIGURES["Result"]
    return {("" if name is None else f"_{name}"):
            (lambda name=name: table[name](result, None, scene=scene))
            for name in run_names(result, scene)}


def run_files(result: Result, write: Iterable[str], out_dir: Path, *,
              figure_format: str = DEFAULT_FORMAT, dpi: float = DEFAULT_DPI,
              scene=None) -> dict[Path, bytes | str]:
    """The files of a run (``write``: some of "json", "csv", "png"; "png": the figures,
    in ``figure_format`` at ``dpi``), in memory.  ``scene``: the run's scene, whose effect
    infos say which parts of a loop dissipate (default: the run's record of it)."""
    from ..loads import get

    figure_format, dpi = check_figure_options(figure_format, dpi)
    write = tuple(write)
    if get(result.kind).files == "vibration":
        from .vibration import output_files

        return output_files(result, write, out_dir, figure_format=figure_format, dpi=dpi)
    files: dict[Path, bytes | str] = {}
    stem = result.scene
    if "json" in write:
        files[out_dir / f"{stem}.json"] = result.to_json(indent=1) + "\n"
    if "csv" in write:
        files[out_dir / f"{stem}.csv"] = result.to_csv()
        for name, cols in result.tables.items():
            files[out_dir / f"{stem}_{name}.csv"] = csv_text(list(cols), list(cols.values()))
    if "png" in write:
        for end, build in _run_figures(result, scene).items():
            files[out_dir / figure_name(stem + end, figure_format)] = figure_bytes(
                build(), figure_format, dpi)
    return files


def sweep_files(res, out_dir: Path, doc: str | None = None, *,
                figure_format: str = DEFAULT_FORMAT, dpi: float = DEFAULT_DPI):
    """The files of a sweep held in memory (a :class:`~scalebeam_sym.sweeps.result.
    SweepResult`): JSON, CSV (streamed, never one string) and the figures it has, in
    ``figure_format`` at ``dpi``.  ``doc``: its JSON text when the caller has it
    already."""
    import json

    from .base import sweep_figure
    from .damping import damping_sweep_figure

    figure_format, dpi = check_figure_options(figure_format, dpi)
    if not res.results and res.stats.get("points"):
        raise ValueError("the sweep holds no arrays (it went to a store): open the store")
    doc = doc if doc is not None else json.dumps(res.to_dict(), allow_nan=False)
    files = {out_dir / f"{res.scene}_sweep.json": doc + "\n",
             out_dir / f"{res.scene}_sweep.csv": res.csv_chunks()}
    for name, build in (("sweep", sweep_figure), ("damping", damping_sweep_figure)):
        fig = build(res)
        if fig is not None:
            files[out_dir / figure_name(f"{res.scene}_{name}", figure_format)] = \
                figure_bytes(fig, figure_format, dpi)
    return files


def fit_files(result, out_dir: Path, *, figure_format: str = DEFAULT_FORMAT,
              dpi: float = DEFAULT_DPI) -> dict[Path, bytes | str]:
    """The files of a fit (its JSON and the figure of data, curve and residuals)."""
    import json

    from .fit import fit_figure

    figure_format, dpi = check_figure_options(figure_format, dpi)
    text = json.dumps(result.to_dict(), indent=1, allow_nan=False) + "\n"
    return {out_dir / f"{result.scene}_fit.json": text,
            out_dir / figure_name(f"{result.scene}_fit", figure_format):
                figure_bytes(fit_figure(result), figure_format, dpi)}


def design_files(result, out_dir: Path, scene, backend: str = "auto",
                 doc: str | None = None, *, figure_format: str = DEFAULT_FORMAT,
                 dpi: float = DEFAULT_DPI) -> dict[Path, bytes | str]:
    """The files of a design: its JSON and the landscape around the optimum (computed
    here, on ``scene``: the design's own), in ``figure_format`` at ``dpi``."""
    import json

    from ..studies.design import landscape
    from .design import design_figure

    figure_format, dpi = check_figure_options(figure_format, dpi)
    doc = doc if doc is not None else json.dumps(result.to_dict(), allow_nan=False)
    fig = design_figure(result, landscape(result, scene, backend=backend))
    return {out_dir / f"{result.scene}_design.json": doc + "\n",
            out_dir / figure_name(f"{result.scene}_design", figure_format):
                figure_bytes(fig, figure_format, dpi)}


def save(result, out_dir: str | os.PathLike, write: Iterable[str] | None = None, *,
         scene=None, backend: str = "auto", figure_format: str = DEFAULT_FORMAT,
         dpi: float = DEFAULT_DPI) -> list[Path]:
    """Write the files the command line writes for ``result`` to ``out_dir``, all or
    none, and return their paths: a run's :class:`Result` (``write``: some of "json",
    "csv", "png", default all; "png" means the figures), a sweep's result held in
    memory, a fit's, or a design's (``scene``: the design's scene, for its landscape;
    ``backend`` computes it; for a run, its scene's effect infos say which loop parts
    dissipate).  ``figure_format``: "png" (default), "pdf" or "svg"; ``dpi``: dots per
    inch in [50, 1200] (default 120).  A bad option is an
    :class:`~scalebeam_sym.errors.InputError` before anything is written; a failure to
    write is one :class:`~scalebeam_sym.errors.OutputError` and leaves nothing behind."""
    out = Path(out_dir)
    kind = type(result).__name__
    if kind not in FILES:
        raise TypeError(f"save() takes the result of run, sweep, fit or design, not {kind}")
    if kind == "DesignResult" and scene is None:
        raise TypeError("save(design) needs scene=: the design's scene, for its landscape")
    figure_format, dpi = check_figure_options(figure_format, dpi)
    if kind == "Result" and scene is not None:
        from ..scene.scene import Scene, load_scene

        scene = scene if isinstance(scene, Scene) else load_scene(scene)
    with OutputTransaction(out) as tx:
        files = FILES[kind](result, out, ALL if write is None else tuple(write), scene,
                            backend, dict(figure_format=figure_format, dpi=dpi))
        return [tx.write(path, data) for path, data in files.items()]


#: the files of each result type, by its class name:
#: (result, dir, write, scene, backend, figure options)
FILES = {
    "Result": lambda r, out, write, scene, backend, fig: run_files(r, write, out, scene=scene,
                                                                   **fig),
    "SweepResult": lambda r, out, write, scene, backend, fig: sweep_files(r, out, **fig),
    "FitResult": lambda r, out, write, scene, backend, fig: fit_files(r, out, **fig),
    "DesignResult": lambda r, out, write, scene, backend, fig: design_files(
        r, out, scene, backend, **fig),
}

__all__ = ["run_files", "sweep_files", "fit_files", "design_files", "save", "ALL", "FILES"]
