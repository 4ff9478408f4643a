"""Run a scene: its load computes the Result (curves, energies, error estimates).

``run(scene)`` is the Python twin of ``scalebeam run``; ``scene`` is a :class:`Scene`, a
path, a dict or None (the built-in default).  Each called effect contributes its own
generated M̄ term (the registry's ``moment`` function, called by argument name); engaged
terms are multiplied by H(θ − θ0) with H(0) = 1, and an effect that is not called is
never evaluated.  What the load does with them is the load's own
(:mod:`scalebeam_sym.loads`): a ramp, a sine or a free vibration.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from ..evaluators.backends import backend_name
from ..loads.base import moment_parts, moment_term, part_name
from ..loads.sine import dissipation_history
from ..results.result import Result
from ..scene.scene import Scene, load_scene


def run(scene: Scene | str | Path | Mapping[str, Any] | None = None,
        backend: str = "auto", sensitivities: bool = False, progress: Any = None) -> Result:
    """Simulate a scene (ramp, sine or free vibration) and return its :class:`Result`;
    ``backend`` is "auto" (C when it can be had), "c" or "numpy", and the result names
    the one that ran.  ``sensitivities`` adds the exact derivatives of the energies in
    every input (scalebeam_sym.analysis.sensitivity): keys ``sensitivities``,
    ``elasticities``, ``sensitivity_errors``.  ``progress``, as a sweep's: None (silent),
    True for progress on stderr, or a factory ``(total, label, unit) ->
    scalebeam_sym.results.progress.Progress``; a load whose run can take long reports
    through it (a free vibration: the simulated periods done), the others are quick and
    say nothing.  The result is the same with or without it.

    >>> r = run("default", backend="numpy")
    >>> round(r.scalars["RED"], 6), r.scalars["converged"]   # RED is dimensionless
    (0.144371, True)
    """
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    v = scene.resolve()
    backend = backend_name(backend)
    if sensitivities:
        scene.loading.check_sensitivities(scene)
    if progress is True:
        from ..results.progress import make_progress as progress
    if progress and scene.loading.reports_progress:
        result = scene.loading.run(scene, v, backend, progress=progress)
    else:
        result = scene.loading.run(scene, v, backend)
    if sensitivities:
        from .sensitivity import sensitivities as exact

        s = exact(scene, backend)
        result.scalars.update(sensitivities=s.sensitivities, elasticities=s.elasticities,
                              sensitivity_errors=s.errors,
                              sensitivities_converged=s.converged)
        result.notes.extend(f"sensitivities: {n}" for n in s.notes)
    return result


__all__ = ["run", "moment_parts", "moment_term", "dissipation_history", "part_name"]
