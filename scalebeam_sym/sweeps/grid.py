"""Sweeps: RED and the other scalar results of a scene over a grid of parameter values.

``vary`` maps a scene key to its 1-D values, one axis per key (``log`` names the axes the
figures draw on a log scale); the grid is their outer product.  The text form
``KEY=START:STOP:N[:log]`` is the command line's (:mod:`scalebeam_sym.cli.grammar`).
:func:`evaluate_points` evaluates a block of it at
once: the scene is resolved with arrays (ranges checked elementwise), and the energy
functions of :mod:`scalebeam_sym.numerics.energy` are vectorized over the points;
:func:`sweep` runs the grid as such blocks (:mod:`.sweep_driver`).  For a film linear in
its rate W_D = τ_f ψ̇ G (ramp) or τ_f Ω G_s (sine) with the geometry integral computed once
per distinct (η, θ0, ψ_end or A): sweeping α_L, δ_L, μ0, E_B, ψ̇ or Ω/Ω_n costs one
integral in total.  Varying a key no called effect uses is an error.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ..scene.scene import (BY_NAME, KEYS, NUMERIC_KEYS, Scene, SceneError, ignore_reason, load_scene,
                     suggest)
from .sizes import check_grid_size, check_store_size

#: the backend of a sweep when none is named: C when a compiler works, else NumPy
DEFAULT_BACKEND = "auto"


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


#: what ``vary`` takes, for the errors
VARY_VALID = "a mapping scene key -> 1-D values, e.g. {'psidot': np.geomspace(0.1, 10, 5)}"
#: where the command line's text form of an axis is read
VARY_TEXT_HINT = ("the text form KEY=START:STOP:N[:log] is read by "
                  "scalebeam_sym.cli.grammar.parse_grid")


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
        raise SceneError(f"vary: {name!r} cannot be varied{why}"
                         f"{suggest(name, allowed) if path is None else ''}; "
                         f"varyable keys: {', '.join(allowed)}", argument="vary", key=name,
                         valid=", ".join(allowed))
    return path


def _axis_values(name: str, values: Any) -> np.ndarray:
    """The 1-D float values of one axis; text (the command line's form) is refused."""
    if isinstance(values, (str, bytes)) or (
            isinstance(values, Sequence) and any(isinstance(v, str) for v in values)):
        raise SceneError(f"vary: {name} = {values!r} is text, not values: pass 1-D numbers",
                         argument="vary", key=name, value=values, valid=VARY_VALID,
                         hint=VARY_TEXT_HINT)
    try:
        a = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise SceneError(f"vary: {name} = {values!r} is not numbers: pass 1-D numbers",
                         argument="vary", key=name, value=values, valid=VARY_VALID) from None
    if a.ndim != 1:
        raise SceneError(f"vary: {name} has shape {a.shape}: pass 1-D values (one axis per "
                         "key)", argument="vary", key=name, value=values, valid=VARY_VALID)
    return a


def pointwise(scene: Scene) -> bool:
    """Whether the scene's points are computed one at a time in Python (its load says so:
    an ODE whose right-hand side holds the GIL): threads would not run them in parallel."""
    return scene.loading.pointwise


def min_chunk_points(scene: Scene) -> int:
    """The smallest chunk worth a thread of its own for this scene (chunks.MIN_CHUNK_POINTS
    for points of about a microsecond; the load may ask for fewer where each point costs
    tens of them)."""
    from .chunks import MIN_CHUNK_POINTS  # not at the top: every command imports this

    return scene.loading.min_chunk_points(scene, MIN_CHUNK_POINTS)


def scalar_results(scene: Scene, v: Mapping[str, Any], shape: tuple,
                   backend: str = "numpy") -> dict[str, Any]:
    """The scalar results of the scene at every point of resolved (array) values ``v``,
    as its load computes them: U_el always, the engagement when an effect engages, W_D,
    its parts (``W_D_<part>``), RED, β and their errors when one dissipates (sine: per
    quarter and per cycle, and the damping measures), plus ``_stats``."""
    return scene.loading.batch(scene, v, shape, backend)


def prepare(scene: Scene | str | Mapping | None, vary: Mapping[str, Any],
            log: Sequence[str] = ()) -> tuple[Scene, list[Axis]]:
    """The validated scene and the sweep's axes (the grid is their outer product).

    ``vary``: scene key (bare or dotted) → 1-D values; ``log``: the keys of ``vary`` whose
    axes are logarithmic (their values > 0; the figures draw them on a log scale).
    """
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    if not isinstance(vary, Mapping):
        raise SceneError(f"vary = {vary!r} is not a mapping: pass {VARY_VALID}",
                         argument="vary", value=vary, valid=VARY_VALID,
                         hint=VARY_TEXT_HINT if any(isinstance(v, str) for v in vary or ())
                         else None)
    if isinstance(log, str):
        log = (log,)
    unknown = [k for k in log if k not in vary]
    if unknown:
        raise SceneError(f"log: {unknown[0]!r} is not a key of vary: valid are "
                         f"{', '.join(map(str, vary)) or 'none'}", argument="log",
                         key=unknown[0], valid=", ".join(map(str, vary)))
    axes = [Axis(_key_path(k, scene), _axis_values(k, v), k in log) for k, v in vary.items()]
    if not axes:
        raise SceneError("vary: a sweep needs at least one axis", argument="vary",
                         value=vary, valid=VARY_VALID)
    empty = next((a for a in axes if a.values.size == 0), None)
    if empty is not None:
        raise SceneError(f"vary: {empty.name}: N = 0 values: valid range N >= 1",
                         argument="vary", key=empty.name, value=0, valid="N >= 1")
    nonpositive = next((a for a in axes if a.log and not np.all(a.values > 0)), None)
    if nonpositive is not None:
        raise SceneError(f"log: the axis {nonpositive.name} has values <= 0: a log axis "
                         "needs values > 0", argument="log", key=nonpositive.name,
                         valid="values > 0")
    names = [a.key for a in axes]
    if len(set(names)) != len(names):
        raise SceneError(f"vary: a key is given twice ({names})", argument="vary",
                         value=names)
    if {"scales.eta", "scales.l"} <= set(names):
        raise SceneError("vary: eta and l cannot both vary (l = eta d)", argument="vary",
                         value=names)
    return scene, axes


def check_in_memory(scene: Scene, axes: Sequence[Axis], gradients: int = 0) -> None:
    """Refuse, before any grid-sized array exists, a grid whose results would not fit in
    memory (a sweep streamed to Zarr holds one chunk at a time and is not limited)."""
    check_grid_size([len(a.values) for a in axes], parts=result_parts(scene, gradients))


def result_parts(scene: Scene, gradients: int = 0) -> int:
    """The count of a sweep's result groups beyond the load's own (each dissipated effect's
    parts, each gradient's quantities), as :mod:`.sizes` counts them."""
    return (sum(1 for i in scene.infos if i.dissipated)
            + gradients * len(scene.loading.quantities))


def check_on_disk(scene: Scene, axes: Sequence, store, gradients: int = 0) -> None:
    """Refuse, before the store is created, a Zarr store that would not fit on its disk."""
    check_store_size([len(a.values) for a in axes], store, parts=result_parts(scene, gradients))


def block_grids(axes: Sequence[Axis], block: Sequence[slice], copy: bool = True
                ) -> list[np.ndarray]:
    """The axis values of every point of ``block`` (one slice per axis), as grids (with
    ``copy=False`` read-only broadcast views of the axes)."""
    return np.meshgrid(*(a.values[s] for a, s in zip(axes, block)), indexing="ij",
                       copy=copy)


def resolve_block(scene: Scene, axes: Sequence[Axis], block: Sequence[slice]) -> dict:
    """The scene resolved on the block's points: checks every value, computes nothing.
    The grids are views of the axes: the check of a 400 x 400 grid took 1.7 ms with
    copies of them, 0.7 ms without."""
    return scene.resolve({a.key: g for a, g in
                          zip(axes, block_grids(axes, block, copy=False))})


def evaluate_points(scene: Scene, axes: Sequence[Axis], block: Sequence[slice],
                    backend: str = DEFAULT_BACKEND, gradients: Sequence[str] = ()
                    ) -> tuple[dict[str, np.ndarray], dict]:
    """(result arrays of the block's shape, stats) of the grid points in ``block``;
    with ``gradients`` (scene input names) also ∂q/∂p of the load's quantities
    (``d<q>_d<p>``, exact: scalebeam_sym.analysis.sensitivity.gradient_arrays).

    Every point's result depends on that point alone, so blocks can be evaluated in any
    order, anywhere, and put together into the same grid bit for bit.
    """
    grids = block_grids(axes, block)
    v = scene.resolve({a.key: g for a, g in zip(axes, grids)})
    shape = grids[0].shape
    results = scalar_results(scene, v, shape, backend)
    if gradients:
        from ..analysis.sensitivity import gradient_arrays

        grads = gradient_arrays(scene, v, shape, tuple(gradients), backend,
                                overrides=[a.key for a in axes])
        conv = grads.pop("_converged")
        results.update(grads)
        if "converged" in results:
            results["converged"] = np.asarray(results["converged"], bool) & conv
    stats: dict[str, Any] = {"points": int(np.prod(shape)), **results.pop("_stats")}
    results = {k: _block_array(x, shape) for k, x in results.items()}
    stats.update(block_counts(results))
    return results, stats


def sweep_units(scene: Scene, axes: Sequence[Axis], results: Sequence[str]
                ) -> dict[str, str]:
    """Units of the axes (their scene keys') and of the named results: the load's schema
    declares its columns', a derivative d<q>_d<p> of a normalized quantity is 1/(the unit
    of p)."""
    out = {a.name: (KEYS[a.key].unit if a.key in KEYS else "(law)") for a in axes}
    schema = scene.loading.schema
    for k in results:
        out[k] = schema.unit(k) or _derivative_unit(k) or "1"
    return out


def sweep_long_names(scene: Scene, axes: Sequence[Axis], results: Sequence[str]
                     ) -> dict[str, str]:
    """What each axis and result of a sweep holds, in words (a store's ``long_name``):
    the scene key's meaning, the schema's words for a result, and for a derivative
    d<q>_d<p> "d<q>/d<p>"."""
    out = {a.name: (KEYS[a.key].meaning or a.name if a.key in KEYS else a.name)
           for a in axes}
    schema = scene.loading.schema
    for k in results:
        q, p = _derivative_parts(k)
        out[k] = schema.long_name(k) or (f"derivative d{q}/d{p}" if q else k)
    return out


def _derivative_parts(name: str) -> tuple[str | None, str | None]:
    from ..analysis.sensitivity import gradient_input

    p = gradient_input(name)
    if not p or not name.startswith("d"):
        return None, None
    return name[1:len(name) - len(p) - 2], p


def _derivative_unit(name: str) -> str | None:
    from ..analysis.sensitivity import gradient_input

    p = gradient_input(name)
    path = BY_NAME.get(p) if p else None
    if path is None:
        return None
    unit = KEYS[path].unit
    if unit in ("", "1"):
        return "1"
    return f"1/({unit})" if "/" in unit else f"1/{unit}"


def _block_array(x, shape: tuple) -> np.ndarray:
    """A result as a contiguous array of the block's shape: as it is when it is one
    already and holds no larger buffer alive (the chunk's own fresh result), else a copy
    (a broadcast or strided value, or one row of a driver's several outputs)."""
    a = np.asarray(x)
    base = a.base
    while isinstance(getattr(base, "base", None), np.ndarray):
        base = base.base
    if a.shape == shape and a.flags.c_contiguous and (
            base is None or getattr(base, "nbytes", None) == a.nbytes):
        return a
    return np.broadcast_to(a, shape).copy()  # C order, its own buffer


def block_counts(results: Mapping[str, np.ndarray]) -> dict[str, int]:
    """Counts behind the sweep's notes, additive over blocks."""
    out = {}
    if "converged" in results:
        out["not_converged"] = int((~results["converged"]).sum())
    if "psi_engage" in results:
        out["never_engaged"] = int(np.isnan(results["psi_engage"]).sum())
    return out


def sweep_notes(stats: Mapping[str, Any], rtol: float) -> list[str]:
    """The notes of a whole sweep from its summed :func:`block_counts`."""
    notes = []
    if stats.get("not_converged"):
        notes.append(f"{stats['not_converged']} points did not meet rtol = {rtol:g}")
    if stats.get("never_engaged"):
        notes.append("psi_engage is null where the scales never engage (W_D = 0, RED = 0)")
    return notes


def gradient_inputs(gradients: bool | Sequence[str] | None, axes: Sequence[Axis]
                    ) -> tuple[str, ...]:
    """The inputs a sweep differentiates in: none, the axes' keys (True), or the names."""
    if not gradients:
        return ()
    if gradients is True:
        return tuple(a.name for a in axes)
    if isinstance(gradients, str):
        raise SceneError(f"gradients = {gradients!r} is text: pass True or a sequence of "
                         "scene input names, e.g. ('eta', 'l')", argument="gradients",
                         value=gradients, valid="True or a sequence of scene input names")
    names = tuple(gradients)
    if len(set(names)) != len(names):
        raise SceneError(f"gradients: a name is given twice ({', '.join(names)})",
                         argument="gradients", value=names)
    return names


def result_ranges(results: Mapping[str, np.ndarray]) -> dict[str, list]:
    """[min, max] of the finite values of each result (None if it has none)."""
    out = {}
    for k, a in results.items():
        a = np.asarray(a)
        if a.size == 0:
            out[k] = None
            continue
        lo, hi = float(a.min()), float(a.max())
        if not (np.isfinite(lo) and np.isfinite(hi)):  # only then filter (a copy)
            f = np.asarray(a, float)
            fin = f[np.isfinite(f)]
            lo, hi = (float(fin.min()), float(fin.max())) if fin.size else (None, None)
        out[k] = None if lo is None else [lo, hi]
    return out


def evaluate_chunk(scene: Scene, axes: Sequence[Axis], block, backend: str,
                    gradients: tuple[str, ...] = ()):
    """(results, summary) of one chunk: what a worker computes and ships back."""
    results, stats = evaluate_points(scene, axes, block, backend, gradients)
    return results, {"stats": stats, "ranges": result_ranges(results)}


def scene_values(scene: Scene) -> dict[str, Any]:
    """The scene as given (dotted key → value), for a result's attributes."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in scene.user.items()}


__all__ = ["Axis", "DEFAULT_BACKEND", "block_counts", "block_grids",
           "evaluate_points", "prepare", "resolve_block",
           "sweep_notes", "sweep_units", "varyable_keys", "scalar_results",
           "gradient_inputs", "pointwise", "min_chunk_points",
           "evaluate_chunk", "result_ranges", "scene_values"]
