"""Sizes checked before work: a sweep whose grid would not fit in memory, or whose Zarr
store would not fit on its disk, is refused at once.

The estimate is deliberately coarse and on the safe side: every grid point holds up to
:data:`RESULTS_PER_POINT` float64 results plus one value per axis, and the evaluation
and the JSON/CSV rendering hold :data:`WORK_FACTOR` times that at their peak (the
resolved parameter arrays, the quadrature's per-point work arrays, Python floats of the
JSON document).  It is compared with the memory the system says is available.
"""
from __future__ import annotations

import contextlib
import math
import os
from pathlib import Path
from typing import Sequence

from ..errors import InputError

#: the most scalar results a sweep returns per point besides the per-effect parts (a sine
#: load with a film: RED, W and the damping measures with their errors); each dissipated
#: effect adds its parts and their errors
RESULTS_PER_POINT = 28
#: peak working memory as a multiple of the result arrays: a 10^6-point ramp sweep of the
#: default scene with --json and --out peaked at about 8x (630 MB over the interpreter's
#: 73 MB); doubled, since a sweep that integrates a rate law at every point, or a sine
#: sweep, holds more work arrays per point
WORK_FACTOR = 16


def grid_bytes(shape: Sequence[int], parts: int = 1) -> float:
    """Estimated peak bytes of a sweep over a grid of ``shape`` whose model has ``parts``
    dissipated effects (a float: may be huge)."""
    return store_bytes(shape, parts) * WORK_FACTOR


def available_memory() -> float | None:
    """Bytes of memory available to this process now (None if the system does not say):
    the smaller of the kernel's MemAvailable and the cgroup's remaining limit."""
    found: list[float] = []
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                found.append(float(line.split()[1]) * 1024)
    except (OSError, ValueError, IndexError):
        pass
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        used = Path("/sys/fs/cgroup/memory.current").read_text().strip()
        if limit != "max":
            found.append(float(limit) - float(used))
    except (OSError, ValueError):
        pass
    if not found:
        try:
            found.append(float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")))
        except (ValueError, OSError, AttributeError):
            return None
    return max(min(found), 0.0)


#: what to do about a grid too large for the memory (the CLI prints its own flags instead)
ZARR_HINT = ("write it chunk by chunk to a Zarr store (run_sweep(..., sink=ZarrSink(...))), "
             "or use fewer points per axis")


def _grid_text(shape: Sequence[int]) -> str:
    """``grid 100 x 200 = 2e+04 points``."""
    points = math.prod(int(n) for n in shape)
    return f"grid {' x '.join(str(int(n)) for n in shape)} = {points:.3g} points"


def _gib(x: float) -> str:
    return f"{x / 2**30:.3g} GiB"


def check_grid_size(shape: Sequence[int], available: float | None = None,
                    parts: int = 1) -> None:
    """Raise :class:`InputError` (one line, exit 2) when a grid of ``shape`` would not fit
    in ``available`` bytes (default: :func:`available_memory`)."""
    need = grid_bytes(shape, parts)
    have = available_memory() if available is None else available
    if have is None or need <= have:
        return
    raise InputError(f"vary: {_grid_text(shape)} needs about {_gib(need)} of memory, but "
                     f"{_gib(have)} is available", argument="vary", value=tuple(int(n) for n in shape),
                     valid=f"grids that fit in {_gib(have)}", hint=ZARR_HINT)


def store_bytes(shape: Sequence[int], parts: int = 1) -> float:
    """Estimated bytes of a Zarr store of a sweep over ``shape``: its result arrays as
    float64, uncompressed (Zstd saves little on float64 results that vary in every digit)."""
    points = math.prod(int(n) for n in shape)
    return float(points) * (RESULTS_PER_POINT + 3 * parts + len(shape)) * 8.0


def _tree_bytes(path: Path) -> float:
    """Bytes of the files under ``path`` (an existing store being resumed)."""
    total, stack = 0.0, [path]
    while stack:
        try:
            with os.scandir(stack.pop()) as it:
                for e in it:
                    if e.is_dir(follow_symlinks=False):
                        stack.append(e.path)
                    elif e.is_file(follow_symlinks=False):
                        total += e.stat(follow_symlinks=False).st_size
        except OSError:
            continue
    return total


def free_disk(path: str | os.PathLike) -> float | None:
    """Bytes free for this user on the file system that ``path`` (or its nearest existing
    parent) is on; None if the system does not say."""
    import shutil

    p = Path(os.path.abspath(path))
    while True:
        try:
            return float(shutil.disk_usage(p).free)
        except OSError:  # missing, or a name the system refuses: its parent's disk
            if p == p.parent:
                return None
            p = p.parent


def check_store_size(shape: Sequence[int], store: str | os.PathLike, parts: int = 1,
                     available: float | None = None) -> None:
    """Raise :class:`InputError` (one line, exit 2) when a Zarr store of a sweep over
    ``shape`` would not fit on the disk of ``store`` (``available`` bytes, default: what
    the file system has free, plus what a store being resumed holds already)."""
    need = store_bytes(shape, parts)
    have = available
    if have is None:
        have = free_disk(store)
        if have is None:
            return
        with contextlib.suppress(OSError):  # a path the system refuses holds nothing
            if os.path.isdir(store):
                have += _tree_bytes(Path(store))
    if need <= have:
        return
    raise InputError(f"vary: {_grid_text(shape)} needs about {_gib(need)} of disk for its "
                     f"store, but "
                     f"{_gib(have)} is free there", argument="vary",
                     value=tuple(int(n) for n in shape),
                     valid=f"stores that fit in {_gib(have)}", hint="use fewer points per axis, or a store on a larger disk")


__all__ = ["ZARR_HINT", "grid_bytes", "available_memory", "check_grid_size", "RESULTS_PER_POINT",
           "WORK_FACTOR", "store_bytes", "free_disk", "check_store_size"]
