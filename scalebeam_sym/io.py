"""Atomic file output: a file is either completely written or not there at all.

:func:`atomic_write` writes one file (temp file in the same directory + ``os.replace``);
:func:`atomic_write_many` first writes every temp file and only then renames them, so an
error while producing any of them leaves none behind.  Use these for every file the
toolkit writes.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Mapping


def _temp_for(path: Path, data: bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would be surprising for outputs
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return Path(tmp)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _as_bytes(data: bytes | str) -> bytes:
    return data.encode("utf-8") if isinstance(data, str) else bytes(data)


def atomic_write(path: str | os.PathLike, data: bytes | str) -> Path:
    """Write ``data`` (bytes, or str as UTF-8) to ``path`` atomically; returns the path."""
    path = Path(path)
    tmp = _temp_for(path, _as_bytes(data))
    try:
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def atomic_write_many(files: Mapping[str | os.PathLike, bytes | str]) -> list[Path]:
    """Write several files all-or-nothing as far as the file system allows.

    Every temp file is written first (an error removes them all and leaves the targets
    untouched); then each is renamed into place.
    """
    temps: list[tuple[Path, Path]] = []
    try:
        for path, data in files.items():
            path = Path(path)
            temps.append((_temp_for(path, _as_bytes(data)), path))
    except BaseException:
        for tmp, _ in temps:
            tmp.unlink(missing_ok=True)
        raise
    done = []
    for tmp, path in temps:
        os.replace(tmp, path)
        done.append(path)
    return done


__all__ = ["atomic_write", "atomic_write_many"]
