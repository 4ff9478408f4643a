"""Reading a user's input file (a scene, a data CSV) in bounded time and memory.

A path may name a regular file, a pipe or a device.  It is opened without blocking (a
FIFO without a writer must not hang), at most ``limit + 1`` bytes are read (``/dev/zero``
must not fill the memory), and a pipe or device that gives nothing is refused rather than
read as an empty file.
"""
from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Callable

from .errors import InputError


def read_bounded(path: str | Path, limit: int, what: str, error: type[InputError] = InputError,
                 too_large: str = "", missing: Callable[[], InputError] | None = None
                 ) -> bytes:
    """The bytes of ``path``, at most ``limit``; one-line ``error`` naming ``what`` (e.g.
    ``"scene file 'a.toml'"``) for a missing or unreadable path, a directory, more than
    ``limit`` bytes (with ``too_large`` appended), or a pipe or device that gives nothing;
    ``missing()`` gives the error for a path that does not exist, if given."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise (missing() if missing else error(f"{what} not found")) from None
    except OSError as exc:
        raise error(f"cannot read {what}: {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise error(f"{what} is a directory")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(limit + 1 - size, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise error(f"cannot read {what}: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if size > limit:
        raise error(f"{what} is larger than {limit} bytes{too_large}")
    if not size and not stat.S_ISREG(st.st_mode):
        raise error(f"{what} is not a regular file and gave nothing to read (a pipe "
                    "without a writer?)")
    return b"".join(chunks)


__all__ = ["read_bounded"]
