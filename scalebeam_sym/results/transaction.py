"""All-or-nothing file output: the files of one command appear together or not at all.

:class:`OutputTransaction` stages every file of a command as a hidden temporary in its
target directory (so the final rename cannot cross file systems) and renames them into
place only in :meth:`~OutputTransaction.commit`.  Any failure before or during the commit
(an exception, an ``OSError``, SIGINT or SIGTERM) removes every temporary, every file
already renamed (a file it replaced is put back) and every directory the transaction
created.  Every ``OSError`` becomes one :class:`~scalebeam_sym.errors.OutputError` (exit
code 3) naming the path and the reason.

Signals: :func:`interrupt_handlers` installs handlers that turn SIGINT into
``KeyboardInterrupt`` and SIGTERM into :class:`~scalebeam_sym.errors.Interrupted`, except
inside the short critical sections of this module (creating a temporary, the renames of a
commit, a rollback), where the signal is held until the section ends, so a cleanup is
never cut short.  A signal held during a commit undoes the commit.

:func:`atomic_write` and :func:`atomic_write_many` are one-transaction shorthands.
"""
from __future__ import annotations

import contextlib
import errno
import os
import signal
import tempfile
import threading
from pathlib import Path
from typing import Iterable, Iterator, Mapping

from ..errors import Interrupted, OutputError

Data = bytes | str | Iterable[bytes | str]

#: bytes handed to one write call (large outputs are streamed, never held twice)
CHUNK = 1 << 20

# ----------------------------------------------------------------------------- signals
_held: list[int] = []
_depth = 0
_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _raise_for(signum: int) -> None:
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Interrupted(signum)


def _on_signal(signum, _frame) -> None:
    if _depth:
        _held.append(signum)  # raised when the critical section ends
        return
    _raise_for(signum)


@contextlib.contextmanager
def _critical() -> Iterator[None]:
    """Hold SIGINT/SIGTERM (when our handlers are installed) until the block ends."""
    global _depth
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        if not _depth and _held:
            signum = _held[0]
            _held.clear()
            _raise_for(signum)


def signals_held():
    """A block during which SIGINT/SIGTERM wait (when the command's handlers are
    installed) and are raised at its end: for work that must finish or be undone whole,
    such as creating a store in a temporary directory and renaming it."""
    return _critical()


def _signal_held() -> bool:
    return bool(_held)


@contextlib.contextmanager
def interrupt_handlers() -> Iterator[None]:
    """SIGINT → ``KeyboardInterrupt``, SIGTERM → ``Interrupted`` (exit 143) for the block,
    held inside this module's critical sections.  Does nothing outside the main thread
    (Python delivers signals only there) or when already installed."""
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGTERM) is _on_signal:
        yield
        return
    previous = {s: signal.getsignal(s) for s in _SIGNALS}
    for s in _SIGNALS:
        signal.signal(s, _on_signal)
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)


# ----------------------------------------------------------------------------- errors
def _reason(exc: OSError) -> str:
    if exc.errno == errno.EISDIR:
        return "a directory of that name is in the way"
    if exc.errno == errno.ENOTDIR:
        return "a path component is a file, not a directory"
    return exc.strerror or str(exc) or type(exc).__name__


def output_error(path: str | os.PathLike, exc: OSError, what: str = "cannot write") \
        -> OutputError:
    """The one-line :class:`OutputError` for an ``OSError`` while writing ``path``."""
    err = OutputError(f"{what} {os.fspath(path)}: {_reason(exc)}")
    err.errno = exc.errno
    return err


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _chunks(data: Data) -> Iterator[bytes]:
    if isinstance(data, (bytes, bytearray, memoryview, str)):
        data = (data,)
    for part in data:
        b = part.encode("utf-8") if isinstance(part, str) else bytes(part)
        for i in range(0, len(b), CHUNK):
            yield b[i:i + CHUNK]


def _write_all(fd: int, chunk: bytes) -> None:
    """Write one chunk completely (``os.write`` may write less than asked)."""
    view = memoryview(chunk)
    while view:
        view = view[os.write(fd, view):]


def _fsync(fd: int) -> None:
    try:
        os.fsync(fd)
    except OSError as exc:
        if exc.errno not in (errno.EINVAL, errno.ENOTSUP):  # a file system without fsync
            raise


# ----------------------------------------------------------------------------- transaction
class OutputTransaction:
    """The files of one command, written all or nothing.

    ``with OutputTransaction(out_dir) as tx: tx.write("a.json", text); ...`` commits when
    the block ends normally and rolls back when it raises.  A target is taken as the
    caller spells it when it is absolute or already starts with ``directory``
    (``tx.write(out_dir / "a.json", ...)``), else in ``directory``; the directory (and
    missing parents) is created on :meth:`open`, which ``__enter__`` calls, so an
    unwritable target fails before any work is done.
    """

    def __init__(self, directory: str | os.PathLike | None = None):
        self.directory = Path(directory) if directory is not None else None
        self._staged: dict[Path, Path] = {}          # target → temporary
        self._created_dirs: list[Path] = []          # made by us, removed on rollback
        self._done: list[tuple[Path, Path | None]] = []  # renamed: (target, backup)
        self._closed = False
        self._committed = False
        self._signals = contextlib.ExitStack()

    # -- context manager
    def __enter__(self) -> "OutputTransaction":
        self._signals.enter_context(interrupt_handlers())
        try:
            self.open()
        except BaseException:
            self._signals.close()
            raise
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is None:
                self.commit()
            else:
                self.rollback()
        finally:
            self._signals.close()

    # -- staging
    def target(self, name: str | os.PathLike) -> Path:
        """The final path of ``name``: as given when absolute or already under
        ``directory`` as spelt there, else in ``directory``."""
        p = Path(name)
        if self.directory is None or p.is_absolute():
            return p
        # Callers name files as out_dir / "x.json", out_dir often relative to the working
        # directory: joining such a path onto the directory again would write into
        # out_dir/out_dir.  Lexical normalisation only: "./out/x" is under "out".
        inside = Path(os.path.normpath(self.directory)).parts
        parts = Path(os.path.normpath(p)).parts
        if not self.directory.is_absolute() and len(parts) > len(inside) and \
                parts[:len(inside)] == inside:
            return p
        return self.directory / p

    def open(self) -> None:
        """Create the directory if needed and check that a file can be created in it."""
        if self.directory is None:
            return
        self._make_dirs(self.directory)
        try:
            with _critical():
                fd, probe = tempfile.mkstemp(prefix=".scalebeam-probe.", dir=self.directory)
                os.close(fd)
                os.unlink(probe)
        except OSError as exc:
            self.rollback()
            raise output_error(self.directory, exc, "cannot write in directory") from None

    def _make_dirs(self, directory: Path) -> None:
        missing = []
        p = directory
        try:
            while not p.exists() and not p.is_symlink() and p != p.parent:
                missing.append(p)
                p = p.parent
            blocked = p.exists() and not p.is_dir()
        except OSError as exc:  # e.g. a parent we may not even look into
            self.rollback()
            raise output_error(p, exc, "cannot create directory") from None
        if blocked:
            self.rollback()
            raise OutputError(f"cannot write in directory {directory}: {p} is a file, not a "
                              "directory")
        for d in reversed(missing):
            try:
                with _critical():
                    d.mkdir()
                    self._created_dirs.append(d)
            except FileExistsError:
                if not d.is_dir():
                    self.rollback()
                    raise OutputError(f"cannot write in directory {directory}: {d} is a "
                                      "file, not a directory") from None
            except OSError as exc:
                self.rollback()
                raise output_error(d, exc, "cannot create directory") from None

    def write(self, name: str | os.PathLike, data: Data) -> Path:
        """Stage one file: ``data`` is bytes, str (UTF-8) or an iterable of those (streamed).
        Returns the final path.  Writing the same target twice replaces the staged copy."""
        if self._closed:
            raise RuntimeError("output transaction already committed or rolled back")
        path = self.target(name)
        self._make_dirs(path.parent)
        fd = None
        try:
            with _critical():  # a temporary exists only once it is registered for cleanup
                fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp",
                                           dir=path.parent)
                old = self._staged.pop(path, None)
                self._staged[path] = Path(tmp)
            if old is not None:
                old.unlink(missing_ok=True)
            os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would surprise for outputs
            for chunk in _chunks(data):
                _write_all(fd, chunk)
            _fsync(fd)
        except OSError as exc:
            self.rollback()
            raise output_error(path, exc) from None
        except BaseException:
            self.rollback()
            raise
        finally:
            if fd is not None:
                os.close(fd)
        return path

    def read(self, name: str | os.PathLike) -> bytes | None:
        """The staged content of ``name`` (None if nothing is staged under that name)."""
        tmp = self._staged.get(self.target(name))
        return tmp.read_bytes() if tmp is not None else None

    @property
    def targets(self) -> list[Path]:
        """The final paths staged so far, in order."""
        return list(self._staged)

    # -- commit and rollback
    def commit(self) -> list[Path]:
        """Rename every staged file into place; on any failure undo every rename."""
        if self._closed:
            return [t for t, _ in self._done]
        with _critical():
            try:
                for path in self._staged:  # refuse before the first rename, not half-way
                    if path.is_dir() and not path.is_symlink():
                        raise OutputError(f"cannot write {path}: a directory of that name "
                                          "is in the way")
                for path, tmp in self._staged.items():
                    backup = self._backup(path)
                    self._done.append((path, backup))  # before the rename: undo knows it
                    os.replace(tmp, path)
            except OutputError:
                self.rollback()
                raise
            except OSError as exc:
                failed = next((p for p, t in self._staged.items() if t.exists()), None)
                self.rollback()
                raise output_error(failed or exc.filename or "", exc) from None
            except BaseException:
                self.rollback()
                raise
            if _signal_held():
                # A signal arrived during the renames: the command did not complete.  The
                # held signal is raised when this section ends, after the undo.
                self.rollback()
                return []
            for _, backup in self._done:
                if backup is not None:
                    with contextlib.suppress(OSError):
                        backup.unlink()
            done = [t for t, _ in self._done]
            self._staged.clear()
            self._closed = self._committed = True
        return done

    def _backup(self, path: Path) -> Path | None:
        """A hard link to a file about to be replaced, so a rollback can put it back."""
        if not path.is_file():
            return None
        backup = path.parent / f".{path.name}.{os.getpid()}.{os.urandom(4).hex()}.bak"
        try:
            os.link(path, backup)
        except OSError:
            os.replace(path, backup)  # no hard links here: move it aside instead
        return backup

    def rollback(self) -> None:
        """Remove every temporary, undo every rename, remove the directories we made.
        A no-op after a successful commit."""
        if self._committed:
            return
        with _critical():
            for path, backup in reversed(self._done):
                with contextlib.suppress(OSError):
                    if backup is None:
                        path.unlink(missing_ok=True)
                    elif path.exists() and os.path.samefile(path, backup):
                        backup.unlink()  # the rename never happened: the original is there
                    else:
                        os.replace(backup, path)
            self._done.clear()
            for tmp in self._staged.values():
                with contextlib.suppress(OSError):
                    tmp.unlink(missing_ok=True)
            self._staged.clear()
            for d in reversed(self._created_dirs):
                with contextlib.suppress(OSError):
                    d.rmdir()  # only if empty: never removes what others put there
            self._created_dirs.clear()
            self._closed = True


def atomic_write(path: str | os.PathLike, data: Data) -> Path:
    """Write ``data`` (bytes, or str as UTF-8) to ``path`` atomically; returns the path."""
    with OutputTransaction() as tx:
        tx.write(path, data)
    return Path(path)


def atomic_write_many(files: Mapping[str | os.PathLike, Data]) -> list[Path]:
    """Write several files all or nothing (one :class:`OutputTransaction`)."""
    with OutputTransaction() as tx:
        for path, data in files.items():
            tx.write(path, data)
    return [Path(p) for p in files]


__all__ = ["OutputTransaction", "atomic_write", "atomic_write_many", "interrupt_handlers",
           "output_error", "CHUNK"]
