"""Sweeps: RED and the other scalar results of a scene over a grid of parameter values.

``--vary KEY=START:STOP:N[:log]`` (or a dict key → 1-D array) defines one axis per key;
the grid is their outer product.  The whole grid is evaluated at once: the scene is
resolved with arrays (ranges checked elementwise), and the energy functions of
:mod:`scalebeam_sym.numerics.energy` are vectorized over the points.  For a Newtonian
fluid W_D = τ_f ψ̇ G (ramp) or τ_f Ω G_s (sine) with the geometry integral computed once
per distinct (η, θ0, ψ_end or A): sweeping α_L, δ_L, μ0, E_B, ψ̇ or Ω/Ω_n costs one
integral in total.  Varying a key no called effect uses is an error.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterator, Mapping, Sequence

import numpy as np

from ..backends import backend_name
from ..result import csv_chunks, jsonable
from ..scene import (BY_NAME, KEYS, NUMERIC_KEYS, Scene, SceneError, ignore_reason, load_scene,
                     suggest)
from . import energy as en
from .sizes import check_grid_size


@dataclass(frozen=True)
class Axis:
    """One sweep axis: a dotted scene key and its values."""

    key: str
    values: np.ndarray
    log: bool = False

    @property
    def name(self) -> str:
        return self.key.partition(".")[2] or self.key


def varyable_keys(scene: Scene) -> list[str]:
    """Bare names of the keys this scene lets a sweep vary (the parameters of a law
    written in the scene included)."""
    out = []
    for p in NUMERIC_KEYS:
        if p == "beam.E_sc":
            continue  # only sets the reported ratio E_B/E_sc
        if p in scene.used or (p in ("scales.eta", "scales.l") and
                               ("scales.l" in scene.used or "scales.eta" in scene.used)):
            out.append(KEYS[p].name)
    out += [p.partition(".")[2] for p in scene.extra_keys if p in scene.used]
    return out


def _key_path(name: str, scene: Scene) -> str:
    extra = {p.partition(".")[2]: p for p in scene.extra_keys}
    path = name if (name in KEYS or name in scene.extra_keys) else (
        BY_NAME.get(name) or extra.get(name))
    allowed = varyable_keys(scene)
    if path is None or scene.key(path).name not in allowed:
        why = ""
        if path is not None and path in scene.ignored:
            why = f" ({scene.ignored[path]})"
        elif path is not None:
            why = f" ({ignore_reason(path, scene.infos, scene.load)})"
        raise SceneError(f"--vary {name!r} cannot be varied{why}"
                         f"{suggest(name, allowed) if path is None else ''}; "
                         f"varyable keys: {', '.join(allowed)}")
    return path


def parse_vary(spec: str, scene: Scene) -> Axis:
    """Parse ``KEY=START:STOP:N[:log]`` (or ``KEY=V1,V2,...``) into an :class:`Axis`."""
    if "=" not in spec:
        raise SceneError(f"--vary {spec!r} is not KEY=START:STOP:N[:log]")
    name, _, rng = spec.partition("=")
    path = _key_path(name.strip(), scene)
    parts = rng.split(":")
    try:
        if len(parts) == 1:
            values = np.array([float(x) for x in rng.split(",")])
            return Axis(path, values)
        if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] not in ("log", "lin")):
            raise ValueError
        start, stop, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise SceneError(f"--vary {spec!r} is not KEY=START:STOP:N[:log] (N an integer >= 1)"
                         ) from None
    if n < 1 or n > 10_000_000:
        raise SceneError(f"--vary {spec!r}: N = {n} is out of range: valid range [1, 1e7]")
    log = len(parts) == 4 and parts[3] == "log"
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise SceneError(f"--vary {spec!r}: START and STOP must be finite")
    if log:
        if start <= 0 or stop <= 0:
            raise SceneError(f"--vary {spec!r}: a log axis needs START > 0 and STOP > 0")
        values = np.geomspace(start, stop, n)
    else:
        values = np.linspace(start, stop, n)
    return Axis(path, values, log)


@dataclass
class SweepResult:
    """Axes (ordered, key → 1-D values) and result arrays of shape (len(ax1), len(ax2), ...)."""

    scene: str
    load: str
    effects: list[str]
    axes: dict[str, np.ndarray]
    results: dict[str, np.ndarray]
    stats: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    #: axis names spaced logarithmically (for plots)
    log_axes: tuple[str, ...] = ()

    @property
    def main_quantity(self) -> str:
        for k in ("RED", "RED_quarter", "U_el"):
            if k in self.results:
                return k
        return next(iter(self.results))

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.axes.values())

    def to_dict(self) -> dict[str, Any]:
        return jsonable({"scene": self.scene, "load": self.load, "effects": self.effects,
                         "axes": {k: v for k, v in self.axes.items()},
                         "shape": list(self.shape), "results": self.results,
                         "stats": self.stats, "notes": self.notes})

    def to_csv(self) -> str:
        """One row per grid point: the axis values, then every result."""
        return "".join(self.csv_chunks())

    def csv_chunks(self) -> Iterator[str]:
        """:meth:`to_csv` in pieces, for streaming a large grid to a file."""
        grids = np.meshgrid(*self.axes.values(), indexing="ij")
        return csv_chunks(list(self.axes) + list(self.results),
                          [*grids, *self.results.values()])


def scalar_results(scene: Scene, v: Mapping[str, Any], shape: tuple,
                   backend: str = "numpy") -> dict[str, Any]:
    """The scalar results of the scene at every point of resolved (array) values ``v``:
    U_el always, the engagement when an effect engages, W_D, its parts (``W_D_<part>``),
    RED, β and their errors when one dissipates (sine: per quarter and per cycle)."""
    bc = lambda x: np.broadcast_to(np.asarray(x, float), shape)  # noqa: E731
    results: dict[str, Any] = {}
    labels = {i.name: i.label for i in scene.infos}
    if scene.load == "ramp":
        e = en.ramp(scene.model_effects, {**v, "psidot": v.get("psidot", 1.0)},
                    v["psi_end"], rtol=scene.rtol, backend=backend)
        results["U_el"] = bc(e.U_el)
        if scene.engages:
            results["psi_engage"] = e.psi_engage
        if scene.dissipates:
            results.update(RED=e.RED, W_D=e.W_D, beta=e.beta, RED_error=e.RED_error,
                           W_D_error=e.W_D_error, converged=e.converged)
            results.update({f"W_D_{labels[k]}": w for k, w in e.W_parts.items()})
    else:
        results["omega_n"] = bc(v["omega_n"])
        e = en.sine(scene.model_effects, v, v["amplitude"], v["omega"], rtol=scene.rtol,
                    backend=backend)
        results["U_el"] = bc(e.U_peak)
        if scene.engages:
            results["psi_engage"] = e.psi_engage
        if scene.dissipates:
            results.update(RED_quarter=e.RED_quarter, RED_cycle=e.RED_cycle,
                           W_quarter=e.W_quarter, W_cycle=e.W_cycle,
                           RED_quarter_error=e.RED_quarter_error,
                           RED_cycle_error=e.RED_cycle_error, converged=e.converged)
            results.update({f"W_cycle_{labels[k]}": w for k, w in e.W_parts.items()})
    results["_stats"] = dict(e.stats)
    return results


def _flagged_note(results: Mapping[str, np.ndarray], rtol: float) -> str:
    """How many points are flagged and the largest relative error estimate among them
    (which includes what rounding alone costs, large within ~1e-6 of locking)."""
    flagged = ~results["converged"]
    note = f"{int(flagged.sum())} points did not meet rtol = {rtol:g} (converged = false)"
    pairs = [("W_D", "W_D_error"), ("RED_quarter", "RED_quarter_error")]
    for value, error in pairs:
        if value in results and error in results:
            with np.errstate(divide="ignore", invalid="ignore"):
                rel = np.abs(results[error][flagged]) / np.abs(results[value][flagged])
            worst = np.nanmax(rel) if np.any(np.isfinite(rel)) else math.nan
            note += f"; largest relative error estimate of {value} there: {worst:.3g}"
            break
    return note


def sweep(scene: Scene | str | Mapping | None, vary: Sequence[str] | Mapping[str, Any],
          backend: str = "auto") -> SweepResult:
    """Evaluate the scene's scalar results over the grid given by ``vary``; ``stats``
    names the backend that ran ("auto": C when it can be had)."""
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    if isinstance(vary, Mapping):
        axes = [Axis(_key_path(k, scene), np.atleast_1d(np.asarray(v, float)))
                for k, v in vary.items()]
    else:
        axes = [parse_vary(s, scene) for s in vary]
    if not axes:
        raise SceneError("a sweep needs at least one --vary KEY=START:STOP:N[:log]")
    names = [a.key for a in axes]
    if len(set(names)) != len(names):
        raise SceneError(f"--vary: a key is given twice ({names})")
    if {"scales.eta", "scales.l"} <= set(names):
        raise SceneError("--vary: eta and l cannot both vary (l = eta d)")
    # before any grid-sized array exists
    check_grid_size([len(a.values) for a in axes],
                    parts=sum(1 for i in scene.infos if i.dissipated))
    grids = np.meshgrid(*(a.values for a in axes), indexing="ij")
    v = scene.resolve({a.key: g for a, g in zip(axes, grids)})
    backend = backend_name(backend)  # after the input checks: a first build takes seconds
    shape = grids[0].shape
    results = scalar_results(scene, v, shape, backend)
    stats: dict[str, Any] = {"points": int(np.prod(shape)), "backend": backend,
                             **results.pop("_stats")}
    results = {k: np.broadcast_to(np.asarray(x), shape).copy() for k, x in results.items()}
    notes = []
    if "converged" in results and not results["converged"].all():
        notes.append(_flagged_note(results, scene.rtol))
    if "psi_engage" in results and np.isnan(results["psi_engage"]).any():
        notes.append("psi_engage is null where the scales never engage (W_D = 0, RED = 0)")
    return SweepResult(scene.name, scene.load, list(scene.effects),
                       {a.name: a.values for a in axes}, results, stats, notes,
                       tuple(a.name for a in axes if a.log))


__all__ = ["Axis", "SweepResult", "parse_vary", "sweep", "varyable_keys", "scalar_results"]
