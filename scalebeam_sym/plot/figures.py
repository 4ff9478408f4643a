"""``sb.figure(result)``: the matplotlib Figure that the command line writes for a
result, to show in a notebook, restyle or save in another format.

One table (:data:`FIGURES`) maps a result's class name to its figures, by the name the
command line gives the file (``None``: the main one, ``<scene>.png``,
``<scene>_sweep.png``, ``<scene>_fit.png``...; ``"loop"``, ``"loop_dissipated"``,
``"tornado"``, ``"history"``, ``"backbone"`` for a run's others, ``"damping"`` for a
sweep's).  The figure is laid out as the file is, so ``fig.savefig(f, format="png",
dpi=120)`` writes the command's PNG bytes (:func:`~scalebeam_sym.plot.formats.
figure_bytes` its PDF and SVG).  A result's own methods never draw: the plot layer sits
above the results.
"""
from __future__ import annotations

from .base import run_figure, sweep_figure
from .damping import (compare_figure, compare_series, damping_sweep_figure,
                      dissipated_loop_figure, has_dissipated_loop, loop_figure)
from .fit import fit_figure
from .forced import response_curves_figure, response_figure
from .sensitivity import tornado_figure
from .vibration import backbone_figure, history_figure

#: a run's main figure by the set of files its load writes (``Load.files``)
RUN_MAIN = {"run": run_figure, "vibration": history_figure}
#: a run's main figure by the name its load gives (``Load.figure``), where the plot layer
#: draws it beside the run figures of ``base``
BY_FIGURE = {"response_curve": response_figure}


def run_names(result, scene=None) -> tuple:
    """The figures a run has, as the command line writes them (plot/files.py);
    ``scene``: the run's scene, whose effect infos say which loop parts dissipate."""
    from ..loads import get

    if get(result.kind).files == "vibration":
        return (None, "history", "backbone")
    loop = ("loop",) if "loop" in result.tables else ()
    if loop and has_dissipated_loop(result, scene):
        loop += ("loop_dissipated",)
    return (None,) + loop + (("tornado",) if "elasticities" in result.scalars else ())


def _run_main(result, ax, **_):
    from ..loads import get

    load = get(result.kind)
    if load.figure in BY_FIGURE:
        return BY_FIGURE[load.figure](result, ax)
    return RUN_MAIN[load.files](result, ax)


def _design(result, ax, scene=None, backend="auto"):
    if scene is None:
        raise TypeError("figure(design) needs scene=: the design's scene, for its landscape")
    from ..studies.design import landscape

    from .design import design_figure

    return design_figure(result, landscape(result, scene, backend=backend), ax)


def _sweep(result, ax, **_):
    if not result.results:
        raise ValueError("the sweep holds no arrays (it went to a store): open the store")
    fig = sweep_figure(result, ax=ax)
    if fig is None:
        raise ValueError(f"a sweep of {len(result.axes)} axes has no figure (one or two "
                         "axes have a line or a map)")
    return fig


def _damping(result, ax, **_):
    fig = damping_sweep_figure(result, ax)
    if fig is None:
        raise ValueError("this sweep has no damping figure (a cyclic load's loss factor "
                         "over one axis has)")
    return fig


#: class name of a result → {figure name: builder(result, ax, scene=, backend=)}
FIGURES = {
    "Result": {None: _run_main, "history": _run_main,
               "loop": lambda r, ax, **_: loop_figure(r, ax),
               "loop_dissipated": lambda r, ax, scene=None, **_: dissipated_loop_figure(
                   r, ax, scene=scene),
               "tornado": lambda r, ax, **_: tornado_figure(r.scalars["elasticities"],
                                                            r.scene, ax),
               "backbone": lambda r, ax, **_: backbone_figure(r, ax)},
    "SweepResult": {None: _sweep, "damping": _damping},
    "FitResult": {None: lambda r, ax, **_: fit_figure(r, ax)},
    "DesignResult": {None: _design},
    "Comparison": {None: lambda c, ax, **_: compare_figure(compare_series(c), ax)},
    "Sensitivities": {None: lambda s, ax, **_: tornado_figure(s.elasticities, s.scene, ax)},
}
#: which of a result's figures it has, where that depends on the result
AVAILABLE = {"Result": run_names}


def _curves(results, ax, which):
    """The response curves of several forced runs on one figure."""
    from ..loads import get

    if which is not None or not results or not all(
            type(r).__name__ == "Result" and get(r.kind).figure in BY_FIGURE
            for r in results):
        raise TypeError("figure() of a list takes runs of a load with a response curve "
                        "(several forcing levels on one figure), and no which=")
    fig = response_curves_figure(results, ax)
    if ax is None:
        fig.tight_layout()
    return fig


def figure(result, ax=None, *, which: str | None = None, scene=None, backend: str = "auto"):
    """The matplotlib Figure the command line writes as PNG for ``result`` (a run, a
    sweep held in memory, a fit, a design, a comparison or sensitivities); for a list of
    forced runs (several forcing levels), their response curves on one figure.

    ``ax``: draw into this matplotlib Axes instead (and return its figure), for a
    one-panel figure only; a figure of several panels refuses it with a ValueError.
    ``which``: another figure of the result, by the name its file ends with ("loop",
    "loop_dissipated", "tornado", "history", "backbone" of a run; "damping" of a sweep).
    ``scene`` (and ``backend``): a design's scene, whose landscape its figure draws; a
    run's scene, whose effect infos say which parts of its loop dissipate (default: the
    run's own record, its dissipated work per effect)."""
    if isinstance(result, (list, tuple)):
        return _curves(result, ax, which)
    kind = type(result).__name__
    if kind not in FIGURES:
        raise TypeError(f"figure() takes the result of run, sweep, fit, design, compare or "
                        f"sensitivities, not {kind}")
    if kind in AVAILABLE and scene is not None:
        from ..scene.scene import Scene, load_scene

        scene = scene if isinstance(scene, Scene) else load_scene(scene)
    names = AVAILABLE[kind](result, scene) if kind in AVAILABLE else tuple(FIGURES[kind])
    if which not in names:
        have = ", ".join(repr(n) for n in names)
        raise ValueError(f"figure(which={which!r}): this {kind} has the figures {have}")
    fig = FIGURES[kind][which](result, ax, scene=scene, backend=backend)
    if ax is None:
        fig.tight_layout()  # as the file is laid out (formats.figure_bytes)
    return fig


__all__ = ["figure", "FIGURES", "RUN_MAIN", "BY_FIGURE", "run_names"]
