"""Labelled sweep output: ``xarray.Dataset``, Zarr written chunk by chunk, NetCDF, npz,
CSV and JSON.

Every format carries the same labels: one dimension per varied key with its values as
the coordinate, one variable per scalar result, ``units`` on each, and the scene (its
own values as JSON), load and effects as dataset attributes.

Zarr (:class:`ZarrSink`) is written as chunks finish, one Zarr chunk per computed chunk
and variable, so memory stays bounded by the chunk size.  After a chunk's data is
written, a marker file ``<k>.json`` (the chunk's stats, written atomically) goes into the
directory ``<store>.done`` beside the store; a resumed sink trusts a chunk only if its
marker exists, so a chunk cut off by a kill is simply computed again.  The marker holds a
digest of every variable's chunk as written; a resume reads each marked chunk back and
computes again the chunks whose data no longer matches (a chunk file deleted, truncated
or overwritten), and refuses a store whose structure is broken (a variable or an axis
missing or changed) or that holds another sweep (scene, axes, backend, gradients,
variables), naming what differs.  The store itself
is created in a temporary directory and renamed into place, so it is never seen
half-initialised.  xarray and zarr come with the ``zarr`` extra.
"""
from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import CannotRun, InputError, OutputError
from ..results.transaction import atomic_write, output_error

FORMATS = ("zarr", "netcdf", "npz", "csv", "json")
SUFFIX = {"zarr": ".zarr", "netcdf": ".nc", "npz": ".npz", "csv": ".csv", "json": ".json"}
#: format version of the stored sweep description (resume refuses other versions)
STORE_VERSION = 2


def need(module: str, extra: str = "zarr"):
    """Import an optional dependency, or stop with one line naming the extra."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise CannotRun(f"this needs {module}, which is not installed: "
                        f"pip install 'scalebeam-sym[{extra}]'") from None


def header(scene_name: str, load: str, effects: Sequence[str], scene_values: Mapping,
           rtol: float | None = None) -> dict[str, str | float]:
    """Dataset attributes shared by every format (strings and numbers only: NetCDF)."""
    out: dict[str, Any] = {"title": f"scalebeam sweep of scene {scene_name}",
                           "scene_name": scene_name, "load": load,
                           "effects": ",".join(effects),
                           "scene": json.dumps(dict(scene_values), sort_keys=True)}
    if rtol is not None:
        out["rtol"] = float(rtol)
    return out


def _axis_attrs(name: str, unit: str, log: bool) -> dict[str, str]:
    from ..scene.scene import BY_NAME, KEYS

    path = BY_NAME.get(name, name)
    meaning = KEYS[path].meaning if path in KEYS else ""
    out = {"units": unit, "scene_key": path, "spacing": "log" if log else "as given"}
    if meaning:
        out["long_name"] = meaning
    return out


def to_xarray(res) -> Any:
    """The :class:`~scalebeam_sym.sweeps.result.SweepResult` as an ``xarray.Dataset``."""
    xr = need("xarray")
    dims = tuple(res.axes)
    coords = {k: (k, np.asarray(v), _axis_attrs(k, res.units.get(k, "1"), k in res.log_axes))
              for k, v in res.axes.items()}
    data = {k: (dims, np.asarray(v), {"units": res.units.get(k, "1"),
                                      "long_name": res.long_names.get(k, k)})
            for k, v in res.results.items()}
    rtol = res.scene_values.get("rtol")
    return xr.Dataset(data, coords=coords,
                      attrs=header(res.scene, res.load, res.effects, res.scene_values, rtol))


def open_dataset(path: str | os.PathLike) -> Any:
    """A sweep written by :func:`write` or :class:`ZarrSink`, as an ``xarray.Dataset``
    (a Zarr store without the description a resumed sink reads, so that it is identical
    to the in-memory result's :func:`to_xarray`)."""
    xr = need("xarray")
    path = Path(path)
    if path.suffix == ".zarr":
        need("zarr")
        ds = xr.open_zarr(path, consolidated=False)
        ds.attrs.pop("sweep", None)
        return ds
    if path.suffix == ".nc":
        return xr.open_dataset(path, engine="scipy")
    raise InputError(f"{str(path)!r} is not a .zarr or .nc sweep")


def out_path(out_dir: Path, scene_name: str, fmt: str) -> Path:
    return Path(out_dir) / f"{scene_name}_sweep{SUFFIX[fmt]}"


def write(res, path: Path, fmt: str) -> Path:
    """Write an in-memory sweep result in ``fmt`` (not zarr: see ZarrSink), atomically."""
    if fmt == "json":
        return atomic_write(path, json.dumps(res.to_dict(), allow_nan=False) + "\n")
    if fmt == "csv":
        return atomic_write(path, res.to_csv())
    if fmt == "npz":
        buf = io.BytesIO()
        arrays = {f"axis_{k}": np.asarray(v) for k, v in res.axes.items()}
        arrays.update({k: np.asarray(v) for k, v in res.results.items()})
        meta = {"axes": list(res.axes), "results": list(res.results), "units": res.units,
                **header(res.scene, res.load, res.effects, res.scene_values)}
        arrays["meta_json"] = np.array(json.dumps(meta))
        # uncompressed: zlib costs 18× the write for a 30% smaller file of doubles (the
        # 200×200 map: 79 ms against 4.5 ms, 1.8 MB against 2.6 MB); Zarr compresses
        np.savez(buf, **arrays)
        return atomic_write(path, buf.getvalue())
    if fmt == "netcdf":
        # scipy's netCDF-3 writer: scipy is a base dependency already (h5netcdf would
        # bring h5py and HDF5); bool variables are stored as int8 with dtype=bool
        return atomic_write(path, to_xarray(res).to_netcdf(None, engine="scipy"))
    raise InputError(f"format = {fmt!r} is not a format: valid are {', '.join(FORMATS)}",
                     argument="format", key="format", value=fmt, valid=", ".join(FORMATS))


def _describe(scene, axes, backend: str, chunk_shape, variables: Mapping[str, Any],
              gradients: Sequence[str] = ()) -> dict:
    from .grid import scene_values

    return {"version": STORE_VERSION, "scene_name": scene.name, "scene": scene_values(scene),
            "load": scene.load, "effects": list(scene.effects), "backend": backend,
            "gradients": list(gradients),
            "axes": [{"name": a.name, "key": a.key, "values": [float(x) for x in a.values]}
                     for a in axes],
            "chunk_shape": [int(c) for c in chunk_shape],
            "variables": {k: np.dtype(v).str for k, v in variables.items()}}


def stored_chunk_shape(path: Path) -> tuple[int, ...] | None:
    """The chunk shape of an existing sweep store (None if there is none)."""
    d = _read_description(path)
    return None if d is None else tuple(d["chunk_shape"])


def _read_description(path: Path) -> dict | None:
    meta = Path(path) / "zarr.json"
    if not meta.is_file():
        return None
    try:
        return json.loads(json.loads(meta.read_text("utf-8"))["attributes"]["sweep"])
    except (KeyError, ValueError, TypeError):
        raise InputError(f"{str(path)!r} is not a scalebeam sweep store") from None


class ZarrSink:
    """A sweep written chunk by chunk into ``path`` (a ``.zarr`` directory).

    ``resume`` continues a store of the same sweep (same scene, axes, backend and
    variables), skipping the chunks with a marker; without it an existing store is an
    error, never silently replaced.
    """

    def __init__(self, path: str | os.PathLike, scene, axes, backend: str,
                 resume: bool = False, gradients: Sequence[str] = ()):
        self.zarr = need("zarr")
        self.path = Path(path)
        self.done_dir = self.path.with_name(self.path.name + ".done")
        self.scene, self.axes, self.backend, self.resume = scene, axes, backend, resume
        self.gradients = tuple(gradients)
        self._arrays: dict[str, Any] = {}
        self._summaries: dict[int, dict] = {}
        #: marked chunks whose data no longer matched their digest (computed again)
        self.damaged: list[int] = []

    def _description(self, chunk_shape, variables) -> dict:
        return _describe(self.scene, self.axes, self.backend, chunk_shape, variables,
                         self.gradients)

    def stored_chunk_shape(self) -> tuple[int, ...] | None:
        """The chunk shape of the store being resumed (None for a new store)."""
        return stored_chunk_shape(self.path) if self.resume else None

    def _start(self, plan) -> set[int]:
        self.plan = plan
        have = _read_description(self.path)
        if have is not None and not self.resume:
            raise InputError(f"{str(self.path)!r} exists", value=str(self.path),
                             hint="resume=True finishes that sweep, or remove it")
        if have is None:
            if self.path.exists():
                raise InputError(f"{str(self.path)!r} exists and is not a sweep store")
            if self.resume:
                raise InputError(f"resume: there is no sweep store at {str(self.path)!r} to "
                                 "finish", argument="resume", value=str(self.path),
                                 hint="sweep without resume to start it")
            shutil.rmtree(self.done_dir, ignore_errors=True)  # markers of a removed store
            return set()
        self.variables = {k: np.dtype(v) for k, v in have.get("variables", {}).items()}
        self._check(have, self._description(plan.chunk_shape, self.variables))
        group = self._open_checked(plan, have)
        for f in sorted(self.done_dir.glob("*.json")):
            try:
                k = int(f.stem)
                marker = json.loads(f.read_text("utf-8"))
                digest = marker.pop("digest")
            except (ValueError, OSError, KeyError, AttributeError, TypeError):
                continue  # an unreadable marker: the chunk is computed again
            if not 0 <= k < len(plan):
                continue
            if not isinstance(digest, dict) or set(digest) != set(self.variables) or \
                    self._digests(k, {n: _read(group[n], plan.block(k)) for n in digest}
                                  ) != digest:
                self.damaged.append(k)  # its data changed since it was marked
                continue
            self._summaries[k] = marker
        return set(self._summaries)

    def _open_checked(self, plan, have: dict):
        """The store's group, its axes and variables checked against its description."""
        try:
            group = self.zarr.open_group(str(self.path), mode="r", use_consolidated=False)
            for a in have["axes"]:
                if not np.array_equal(group[a["name"]][...], np.asarray(a["values"])):
                    raise ValueError(f"axis {a['name']} changed")
            for k, dt in self.variables.items():
                arr = group[k]
                if tuple(arr.shape) != plan.shape or arr.dtype != dt:
                    raise ValueError(f"variable {k} changed")
        except Exception as exc:  # noqa: BLE001: zarr raises many kinds for a damaged store
            what = exc.args[0] if isinstance(exc, ValueError) and exc.args else \
                f"{type(exc).__name__}"
            raise InputError(f"resume: {str(self.path)!r} is damaged ({what}): it cannot be "
                             "finished", argument="resume", value=str(self.path),
                             hint="remove it and sweep again") from None
        return group

    def _digests(self, k: int, results: Mapping[str, Any]) -> dict[str, str] | None:
        """The digest of each variable's chunk ``k`` as stored (its dtype, C order);
        None when a chunk cannot be read back."""
        out = {}
        for name, a in results.items():
            if a is None:
                return None
            dt = self.variables[name] if name in self.variables else np.asarray(a).dtype
            data = np.ascontiguousarray(np.broadcast_to(np.asarray(a, dt),
                                                        _block_shape(self.plan.block(k))))
            out[name] = hashlib.blake2b(data.tobytes(), digest_size=16).hexdigest()
        return out

    def _check(self, have: dict, want: dict) -> None:
        diff = [k for k in want if want[k] != have.get(k)]
        if diff:
            raise InputError(f"resume: {str(self.path)!r} holds another sweep (its "
                             f"{diff[0]} differs)", argument="resume", key=diff[0],
                             value=str(self.path),
                             hint="remove it or write to another directory")

    def _prepare(self, variables) -> None:
        self.variables = {k: np.dtype(v) for k, v in variables.items()}
        want = self._description(self.plan.chunk_shape, variables)
        have = _read_description(self.path)
        if have is None:
            self._create(self.plan, variables, want)
        else:
            self._check(have, want)
        group = self.zarr.open_group(str(self.path), mode="r+", use_consolidated=False)
        self._arrays = {k: group[k] for k in variables}
        self.done_dir.mkdir(parents=True, exist_ok=True)

    def _create(self, plan, variables, description) -> None:
        from ..results.transaction import OutputTransaction, signals_held

        # a signal waits until the store is in place or gone; the transaction makes the
        # missing directories and takes them back if the creation fails
        with signals_held(), OutputTransaction(self.path.parent):
            self._create_in_place(plan, variables, description)

    def _create_in_place(self, plan, variables, description) -> None:
        from .grid import sweep_long_names, sweep_units

        tmp = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", dir=self.path.parent))
        try:
            group = self.zarr.open_group(str(tmp), mode="w")
            dims = tuple(a.name for a in self.axes)
            units = sweep_units(self.scene, self.axes, list(variables))
            names = sweep_long_names(self.scene, self.axes, list(variables))
            for a in self.axes:
                arr = group.create_array(a.name, shape=(len(a.values),),
                                         chunks=(len(a.values),), dtype="f8",
                                         dimension_names=(a.name,))
                arr[:] = a.values
                arr.attrs.update(_axis_attrs(a.name, units[a.name], a.log))
            for k, dt in variables.items():
                dt = np.dtype(dt)
                fill = False if dt == bool else (np.nan if dt.kind == "f" else 0)
                arr = group.create_array(k, shape=plan.shape, chunks=plan.chunk_shape,
                                         dtype=dt, fill_value=fill, dimension_names=dims)
                arr.attrs.update(units=units[k], long_name=names[k])
            attrs = header(self.scene.name, self.scene.load, self.scene.effects,
                           description["scene"], self.scene.user.get("rtol"))
            attrs["sweep"] = json.dumps(description)
            group.attrs.update(attrs)
            os.rename(tmp, self.path)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    def _put(self, k, block, results, summary) -> None:
        for name, a in results.items():
            self._arrays[name][block] = a
        # only now, with every variable of the chunk written, is the chunk trusted; the
        # digest lets a resume tell a chunk changed since
        atomic_write(self.done_dir / f"{k}.json",
                     json.dumps({**summary, "digest": self._digests(k, results)}))
        self._summaries[k] = summary

    def finish(self) -> None:
        """Every chunk is in: consolidate the store's metadata, so that a reader opens it
        in one read (zarr 3 keeps it inside ``zarr.json``, where a reader that does not
        know it ignores it; zarr warns that the v3 specification does not name it yet,
        which says nothing to a user of the store)."""
        import warnings

        with _writing(self.path), warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Consolidated metadata is currently")
            self.zarr.consolidate_metadata(str(self.path))

    def notes(self) -> list[str]:
        """What a resume found (chunks computed again because their data had changed)."""
        if not self.damaged:
            return []
        return [f"resume: {len(self.damaged)} chunk(s) of the store no longer matched their "
                f"digest (changed or damaged since written) and were computed again: "
                f"{', '.join(map(str, sorted(self.damaged)[:10]))}"]

    def summaries(self) -> list[dict]:
        return [self._summaries[k] for k in sorted(self._summaries)]

    # the sink's steps: a failure of the file system (a name too long, a component that
    # is a file, a full disk) is one OutputError naming the store, never a traceback
    def start(self, plan) -> set[int]:
        with _writing(self.path):
            return self._start(plan)

    def prepare(self, variables) -> None:
        with _writing(self.path):
            self._prepare(variables)

    def put(self, k, block, results, summary) -> None:
        with _writing(self.path):
            self._put(k, block, results, summary)


@contextlib.contextmanager
def _writing(path: Path):
    try:
        yield
    except OutputError:
        raise  # already one line naming its own path
    except OSError as exc:
        raise output_error(path, exc) from None


def _read(arr, block):
    """A chunk read back, or None when its data cannot be decoded (truncated, garbage)."""
    try:
        return arr[block]
    except Exception:  # noqa: BLE001: a codec's error for damaged bytes
        return None


def _block_shape(block) -> tuple[int, ...]:
    return tuple(s.stop - s.start for s in block)


__all__ = ["FORMATS", "ZarrSink", "to_xarray", "open_dataset", "write", "out_path", "need",
           "header", "stored_chunk_shape"]
