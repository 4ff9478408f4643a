"""Build and cache C libraries, and never hand out a cache entry unverified.

Any C source with its header goes through here: the generated ``scalebeam.c``, or code
generated on demand.  One cache entry per (name, source, header, compiler command, flags,
host) lives in ``cache_dir()/<key>/``: the library ``lib<name>-<sha>.so`` (named by the
first hex digits of its own SHA-256, so that a rebuilt library never shares a file name,
and hence a dlopen handle, with a different one) and beside it ``build.json``, which
records the key, the source hash, the library's name, size and SHA-256, the compiler and
the flags.  A build compiles in a
temporary directory inside the entry, optionally runs a check on the result there, then
renames the library and only afterwards ``build.json`` into place, so a crash at any point
leaves either nothing or a complete entry.  :meth:`Entry.verified` checks the record, the
size and the hash before anything may load the library: a truncated, replaced or
half-written file is reported and discarded, never mapped (a truncated mapping ends the
process with SIGBUS).

A source in units (``/* sb-unit: <name> */`` lines, as derive writes the generated one:
one unit per effect, the kinematics, the groups, ...) is built unit by unit: each unit,
the prologue before the first mark followed by its own lines, is compiled to an object,
as many at once as this process has CPUs, and the objects are linked.  Objects are
cached apart (``cache_dir()/objects/<key>.o``, keyed by the unit's text, the header, the
compiler, the flags and the host) with a record of their size and SHA-256, checked on
the copy that is linked: a change to the model compiles only the units it touches.

The build has a time limit (``SCALEBEAM_CC_TIMEOUT`` seconds, default 120, for its
compiles and its link together), after which every compiler's whole process group is
killed.  ``CC`` may carry flags (``CC="gcc -O2"``); they come after the toolkit's own, so they win.

A build that fails (the compiler's error, the time limit, a library that fails its
checks) is remembered in the entry as ``failed.json``, so that later processes fall back
at once instead of paying for the compile again: :meth:`Entry.remembered_failure` hands
it out only when it verifies (its checksum, key, source hash, compiler and flags) and,
for a time limit, only while the limit is not larger now.  Other inputs are another entry,
hence a new build; ``SCALEBEAM_C_RETRY=1`` (:func:`retry_requested`) or
:meth:`Entry.forget_failure` builds again.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import shlex
import shutil
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Callable

from ...errors import InputError
from ...package_files import package_file

CFLAGS = ("-O3", "-fno-math-errno", "-fPIC", "-shared")
#: tried first: the host's vector width for the loops the generated source vectorizes (its
#: polynomial sin/cos and sqrt-hypot loops need packed 64-bit compares, absent from SSE2);
#: no -ffast-math anywhere, NaN/inf semantics are part of the evaluators' contract
NATIVE_FLAGS = ("-march=native",)
TIMEOUT_ENV = "SCALEBEAM_CC_TIMEOUT"
#: set to 1 to build again despite a remembered failure
RETRY_ENV = "SCALEBEAM_C_RETRY"
DEFAULT_TIMEOUT = 120.0
#: bumped when the layout of an entry changes: older entries are then never read
FORMAT = 2
RECORD = "build.json"
#: the record of a failed build, beside (instead of) the library
FAILURE = "failed.json"
#: the longest reason a failure record may hold (it is printed: one short line)
MAX_REASON = 400
#: a temporary build directory this old (seconds) belongs to a build that died
STALE_BUILD_AGE = 3600.0
_LIB_SUFFIX = ".so"
#: the line that starts a unit of a C source, ``/* sb-unit: <name> */`` (derive writes
#: them); the text before the first is every unit's prologue
UNIT_MARK = "/* sb-unit: "
#: where the units' objects are cached, apart from the libraries: ``<key>.o`` and its
#: record ``<key>.json`` (size and SHA-256, checked before an object is linked)
OBJECTS = "objects"


class BuildError(RuntimeError):
    """The C library cannot be built or does not pass its checks; ``retry`` says whether
    another flag set may still succeed (False for a missing or hanging compiler).

    ``remember``: whether the failure belongs to the build's inputs (worth recording, so
    that the next process does not compile again) rather than to the surroundings (no
    cache to write, a compiler that cannot be started).  ``timeout``: the limit a compile
    exceeded.  ``remembered``: "" if not recorded, "now" when this build recorded it,
    "earlier" when it was read from the record (no compile ran)."""

    def __init__(self, message: str, retry: bool = True, remember: bool = True,
                 timeout: float | None = None):
        super().__init__(message)
        self.retry = retry
        self.remember = remember
        self.timeout = timeout
        self.remembered = ""


def cache_dir() -> Path:
    """Where entries live: ``$SCALEBEAM_CACHE``, else ``$XDG_CACHE_HOME/scalebeam_sym``,
    else ``~/.cache/scalebeam_sym``."""
    if os.environ.get("SCALEBEAM_CACHE"):
        return Path(os.environ["SCALEBEAM_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME")
    return (Path(base) if base else Path.home() / ".cache") / "scalebeam_sym"


def compiler_command() -> list[str] | None:
    """The compiler as an argument list: ``$CC`` when set (and then only it; it may carry
    flags), else the first of cc, gcc and clang on PATH; None when there is none."""
    requested = os.environ.get("CC", "").strip()
    if requested:
        try:
            words = shlex.split(requested)
        except ValueError:
            return None
        # an explicit choice is honoured or reported, never silently replaced
        return words if words and shutil.which(words[0]) else None
    for cc in ("cc", "gcc", "clang"):
        if shutil.which(cc):
            return [cc]
    return None


def missing_compiler_reason() -> str:
    """Why :func:`compiler_command` found nothing, as users read it."""
    cc_env = os.environ.get("CC", "").strip()
    return f"CC={cc_env} not found" if cc_env else "no C compiler found (set CC)"


def build_timeout() -> float:
    """``$SCALEBEAM_CC_TIMEOUT`` in seconds (default 120); any other value than a finite
    number > 0 is an input error."""
    text = os.environ.get(TIMEOUT_ENV, "").strip()
    if not text:
        return DEFAULT_TIMEOUT
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{TIMEOUT_ENV} = {text!r} is out of range: valid range (0, inf) "
                         "seconds")
    return value


def retry_requested() -> bool:
    """Whether ``$SCALEBEAM_C_RETRY`` asks to build despite a remembered failure: 1 yes, 0
    or unset no; any other value is an input error."""
    text = os.environ.get(RETRY_ENV, "").strip()
    if text not in ("", "0", "1"):
        raise InputError(f"{RETRY_ENV} = {text!r} is out of range: valid are 0 and 1")
    return text == "1"


def retry_hint(exc: BuildError) -> str:
    """How to build again after a remembered failure, as a clause of a notice."""
    how = f"{RETRY_ENV}=1" + (f" or a larger {TIMEOUT_ENV}" if exc.timeout else "")
    if exc.remembered == "earlier":
        return f"remembered from an earlier build: {how} builds again"
    if exc.remembered == "now":
        return f"remembered: later runs use NumPy at once, {how} builds again"
    return ""


def host_id() -> str:
    """What -march=native depends on: a cached library built for one CPU is not reused on
    another (a shared home directory on a cluster)."""
    # os.uname, not the platform module: importing that costs a few ms on every start
    ident = [os.uname().machine if hasattr(os, "uname") else _platform().machine()]
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.startswith(("model name", "flags", "Features", "CPU part")):
                    ident.append(line.strip())
                if line.strip() == "":
                    break  # the first processor describes them all
    except OSError:
        ident.append(_platform().processor())
    return "\n".join(ident)


def _platform():
    import platform

    return platform


def sources() -> tuple[str, str]:
    """The generated C source and header (``scalebeam.c``, ``scalebeam.h``)."""
    return (package_file("scalebeam_generated", "scalebeam.c").read_text("utf-8"),
            package_file("scalebeam_generated", "scalebeam.h").read_text("utf-8"))


def _sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _sha256_text(*parts: str) -> str:
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()


def _checksum(body: dict) -> str:
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def _clean(text: str) -> str:
    """``text`` as one printable line of at most MAX_REASON characters: what a failure
    record may hold, since it ends up on a terminal."""
    return "".join(c if c.isprintable() else " " for c in text).strip()[:MAX_REASON]


def units(source: str) -> list[tuple[str, str]]:
    """(name, text) of each unit of ``source``: the prologue, then the unit's own lines.
    A source with fewer than two units is one, the whole text (named "")."""
    lines = source.split("\n")
    marks = [i for i, line in enumerate(lines) if line.startswith(UNIT_MARK)]
    if len(marks) < 2:
        return [("", source)]
    prologue = lines[:marks[0]]
    out = []
    for k, i in enumerate(marks):
        end = marks[k + 1] if k + 1 < len(marks) else len(lines)
        name = lines[i][len(UNIT_MARK):].split("*/")[0].strip()
        if not name.isidentifier() or any(name == n for n, _ in out):
            raise ValueError(f"unit mark {lines[i]!r}: a unit needs a new identifier")
        out.append((name, "\n".join(prologue + lines[i:end]) + "\n"))
    return out


def build_jobs() -> int:
    """Compilers run at once for the units of one build: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


@lru_cache(maxsize=16)
def content_digest(stem: str, source: str, header: str) -> str:
    """SHA-256 of a library's text: remembered, because every load asks for it (the
    entry's key, its record, this process's table of loaded libraries) and the
    generated source is half a megabyte."""
    return _sha256_text(stem, source, header)


@dataclass(frozen=True)
class Entry:
    """One cache entry: where it lives and what its record must say."""

    directory: Path
    key: str
    source_sha256: str
    cc: tuple[str, ...]
    flags: tuple[str, ...]
    #: the library's stem: the source is ``<stem>.c`` and includes ``"<stem>.h"``
    stem: str
    source: str = field(repr=False)
    header: str = field(repr=False)

    @property
    def _prefix(self) -> str:
        return f"lib{self.stem}-"

    @property
    def record_path(self) -> Path:
        return self.directory / RECORD

    @property
    def failure_path(self) -> Path:
        return self.directory / FAILURE

    def _failure_body(self, reason: str, retry: bool, timeout: float | None) -> dict:
        return {"format": FORMAT, "key": self.key, "source_sha256": self.source_sha256,
                "cc": list(self.cc), "flags": list(self.flags), "reason": reason,
                "retry": retry, "timeout": timeout}

    def remember_failure(self, exc: BuildError) -> None:
        """Record ``exc`` as this entry's failed build (atomically; a cache that cannot
        be written records nothing, and the next process simply tries again)."""
        reason = _clean(str(exc))
        if not exc.remember or not reason:
            return
        body = self._failure_body(reason, bool(exc.retry), exc.timeout)
        text = json.dumps({**body, "checksum": _checksum(body)}, indent=1) + "\n"
        tmp = self.directory / f".{FAILURE}.{os.getpid()}.tmp"
        try:
            tmp.write_text(text, "utf-8")
            os.replace(tmp, self.failure_path)
        except OSError:
            with contextlib.suppress(OSError):
                tmp.unlink()
            return
        exc.remembered = "now"

    def remembered_failure(self, timeout: float) -> BuildError | None:
        """The recorded failure of this entry's build, or None: none recorded, a record
        that does not verify (it is never trusted as it stands: corrupt or edited, it is
        ignored), or a time limit exceeded that is smaller than ``timeout``."""
        try:
            rec = json.loads(self.failure_path.read_text("utf-8"))
            if not isinstance(rec, dict):
                return None
            body = {k: rec.get(k) for k in self._failure_body("", True, None)}
            reason, retry, limit = body["reason"], body["retry"], body["timeout"]
            if rec.get("checksum") != _checksum(body) or set(rec) != {*body, "checksum"} \
                    or body != self._failure_body(reason, retry, limit) \
                    or not isinstance(reason, str) or not reason or _clean(reason) != reason \
                    or not isinstance(retry, bool):
                return None
            if limit is not None:
                if isinstance(limit, bool) or not isinstance(limit, (int, float)) or \
                        not (math.isfinite(limit) and limit > 0):
                    return None
                if timeout > limit:
                    return None  # a longer limit may be enough
        except (OSError, UnicodeDecodeError, ValueError, TypeError, RecursionError):
            return None
        exc = BuildError(reason, retry=retry, timeout=limit)
        exc.remembered = "earlier"
        return exc

    def forget_failure(self) -> None:
        """Remove the record of a failed build (the next request builds again)."""
        with contextlib.suppress(OSError):
            self.failure_path.unlink()

    def verified(self) -> tuple[Path | None, str]:
        """(library, "") when the entry is complete and intact; (None, "") when there is
        none; (None, reason) when there is one that must not be loaded."""
        try:
            text = self.record_path.read_text("utf-8")
        except (FileNotFoundError, NotADirectoryError):
            stray = self.directory.is_dir() and any(
                self.directory.glob(f"{self._prefix}*{_LIB_SUFFIX}"))
            return None, ("a library without its build record" if stray else "")
        except (OSError, UnicodeDecodeError) as exc:
            return None, f"unreadable build record ({exc})"
        try:
            rec = json.loads(text)
            if not isinstance(rec, dict):
                raise TypeError
            name, size, sha = rec["library"], int(rec["size"]), str(rec["sha256"])
            if not isinstance(name, str):
                raise TypeError
        except (ValueError, KeyError, TypeError):
            return None, "a malformed build record"
        if rec.get("format") != FORMAT or rec.get("key") != self.key \
                or rec.get("source_sha256") != self.source_sha256:
            return None, "a build record for another source or build"
        if name != f"{self._prefix}{sha[:16]}{_LIB_SUFFIX}" or Path(name).name != name:
            return None, "a build record naming another file"
        lib = self.directory / name
        try:
            actual_size = lib.stat().st_size
            if actual_size != size:
                return None, f"size {actual_size} bytes, recorded {size}"
            if _sha256_file(lib) != sha:
                return None, "its SHA-256 differs from the recorded one"
        except OSError as exc:
            return None, f"unreadable library ({exc.strerror or exc})"
        return lib, ""

    def discard(self) -> None:
        """Remove the record and every library of this entry (a process that has one
        mapped keeps its copy: unlinking does not unmap)."""
        for path in [self.record_path, *self.directory.glob(f"{self._prefix}*{_LIB_SUFFIX}")]:
            try:
                path.unlink()
            except FileNotFoundError:
                pass
            except OSError as exc:
                raise BuildError(f"cannot discard {path}: {exc.strerror or exc}") from None

    def _remove_stale_builds(self, timeout: float) -> None:
        """Remove the temporary directories of builds that died (a process killed by a
        signal it could not handle): older than any live build could be."""
        limit = time.time() - max(2 * timeout, STALE_BUILD_AGE)
        for d in self.directory.glob(".build-*"):
            try:
                if d.stat().st_mtime < limit:
                    shutil.rmtree(d, ignore_errors=True)
            except OSError:
                pass

    def build(self, timeout: float, check: Callable[[Path], None] | None = None,
              started: Callable[[], None] | None = None) -> Path:
        """Compile into a temporary directory of the entry, run ``check`` on the library
        there (it raises BuildError to reject it), then rename library and record into
        place; returns the library's path.  ``started`` is called just before the
        compiler runs."""
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            self._remove_stale_builds(timeout)
            import tempfile  # only a build needs it (as subprocess): not every start-up

            tmp_dir = tempfile.mkdtemp(prefix=".build-", dir=self.directory)
        except OSError as exc:
            raise BuildError(f"cannot write the C cache {self.directory}: "
                             f"{exc.strerror or exc}", retry=False, remember=False) from None
        tmp = Path(tmp_dir)
        try:
            (tmp / f"{self.stem}.h").write_text(self.header, "utf-8")
            # relative names and cwd: the library's bytes do not depend on the temp path
            # the words of $CC after the compiler come last, so that they take precedence
            built = tmp / f"lib{self.stem}{_LIB_SUFFIX}"
            parts = units(self.source)
            deadline = time.monotonic() + timeout
            if len(parts) == 1:
                (tmp / f"{self.stem}.c").write_text(self.source, "utf-8")
                inputs = [f"{self.stem}.c"]
                if started is not None:
                    started()
            else:
                # one object per unit, compiled in parallel and cached apart: a change
                # compiles only the units it touches, then one link
                inputs = self._objects(parts, tmp, deadline, timeout, started)
            cmd = [self.cc[0], *self.flags, *self.cc[1:], "-o", built.name, *inputs, "-lm"]
            _compile(cmd, tmp, timeout, deadline)
            if not built.is_file() or built.stat().st_size == 0:
                raise BuildError(f"{self.cc[0]} reported success but wrote no library")
            if check is not None:
                check(built)
            sha = _sha256_file(built)
            name = f"{self._prefix}{sha[:16]}{_LIB_SUFFIX}"
            record = {"format": FORMAT, "key": self.key, "source_sha256": self.source_sha256,
                      "library": name, "size": built.stat().st_size, "sha256": sha,
                      "cc": list(self.cc), "flags": list(self.flags)}
            (tmp / RECORD).write_text(json.dumps(record, indent=1) + "\n", "utf-8")
            os.replace(built, self.directory / name)
            os.replace(tmp / RECORD, self.record_path)  # last: it makes the entry valid
            self.forget_failure()
            return self.directory / name
        except OSError as exc:
            raise BuildError(f"cannot write the C cache {self.directory}: "
                             f"{exc.strerror or exc}", retry=False, remember=False) from None
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def _object_key(self, text: str) -> str:
        return _sha256_text(f"object {FORMAT}", text, self.header, self.stem, *self.cc,
                            _host(self.flags), *self.flags)[:20]

    def _objects(self, parts: list[tuple[str, str]], tmp: Path, deadline: float,
                 timeout: float, started: Callable[[], None] | None) -> list[str]:
        """The units' objects in ``tmp`` (names to link): each verified from the object
        cache, or compiled (those missing, at once up to :func:`build_jobs`) and cached."""
        store = self.directory.parent / OBJECTS
        flags = [f for f in self.flags if f != "-shared"]
        names, todo = [], []
        for name, text in parts:
            key = self._object_key(text)
            obj = f"{name}.o"
            names.append(obj)
            if _copy_verified_object(store, key, tmp / obj):
                continue
            (tmp / f"{name}.c").write_text(text, "utf-8")
            todo.append((key, obj, [self.cc[0], *flags, *self.cc[1:], "-c", "-o", obj,
                                    f"{name}.c"]))
        if started is not None:
            started()
        _compile_many([cmd for _, _, cmd in todo], tmp, deadline, timeout)
        for key, obj, _ in todo:
            if not (tmp / obj).is_file() or (tmp / obj).stat().st_size == 0:
                raise BuildError(f"{self.cc[0]} reported success but wrote no object {obj}")
            _store_object(store, key, tmp / obj)
        return names


def _object_record(store: Path, key: str) -> dict | None:
    try:
        rec = json.loads((store / f"{key}.json").read_text("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError):
        return None
    if not isinstance(rec, dict) or rec.get("format") != FORMAT or rec.get("key") != key:
        return None
    return rec


def _copy_verified_object(store: Path, key: str, target: Path) -> bool:
    """Copy the cached object ``key`` to ``target`` if the copy has the size and SHA-256
    its record gives (anything else is never linked: the unit is compiled again)."""
    rec = _object_record(store, key)
    if rec is None:
        return False
    try:
        shutil.copyfile(store / f"{key}.o", target)
        if target.stat().st_size == rec.get("size") and _sha256_file(target) == rec.get("sha256"):
            return True
        target.unlink()
    except OSError:
        with contextlib.suppress(OSError):
            target.unlink()
    return False


def _store_object(store: Path, key: str, built: Path) -> None:
    """Copy a new object into the object cache, its record last (a crash leaves an
    object without a record, which is never used); a cache that cannot be written keeps
    nothing (the build goes on with its own copy)."""
    try:
        store.mkdir(parents=True, exist_ok=True)
        tmp = store / f".{key}.{os.getpid()}.tmp"
        shutil.copyfile(built, tmp)
        os.replace(tmp, store / f"{key}.o")
        record = {"format": FORMAT, "key": key, "size": built.stat().st_size,
                  "sha256": _sha256_file(built)}
        tmp_rec = store / f".{key}.{os.getpid()}.json.tmp"
        tmp_rec.write_text(json.dumps(record) + "\n", "utf-8")
        os.replace(tmp_rec, store / f"{key}.json")
    except OSError:
        return


def _host(flags) -> str:
    """What a build with ``flags`` depends on of the host: its CPU where the flags tune
    for it, else nothing."""
    return host_id() if any(f.startswith(("-march=", "-mcpu=")) for f in flags) else ""


def entry(cc: list[str], flags: tuple[str, ...], source: str, header: str,
          stem: str = "scalebeam") -> Entry:
    """The cache entry of ``source`` (``<stem>.c``, including ``"<stem>.h"``, the text
    ``header``) built by ``cc`` with ``flags`` on this host."""
    if not stem.isidentifier():
        raise ValueError(f"library stem must be an identifier, got {stem!r}")
    content = content_digest(stem, source, header)
    key = _sha256_text(f"format {FORMAT}", content, *cc, _host(flags), *flags)[:16]
    return Entry(cache_dir() / key, key, content, tuple(cc),
                 tuple(flags), stem, source, header)


def _compile(cmd: list[str], cwd: Path, timeout: float, deadline: float | None = None) -> None:
    """Run one compile (see :func:`_compile_many`): ``deadline``, when the build's limit
    ends (its earlier compiles counted), else ``timeout`` from now."""
    _compile_many([cmd], cwd, time.monotonic() + timeout if deadline is None else deadline,
                  timeout)


def _failed(err: str, returncode: int) -> BuildError:
    """The failure of a compile: its first line naming an error (else its first line)."""
    lines = [ln for ln in err.splitlines() if "error" in ln] or err.splitlines() or [""]
    why = lines[0].strip()[:200] or f"exit status {returncode}"
    return BuildError(f"C compile failed: {why}")


def _compile_many(cmds: list[list[str]], cwd: Path, deadline: float, timeout: float) -> None:
    """Run the compiles, up to :func:`build_jobs` at once, each in its own process group;
    the first failure, the time limit (``deadline``) or an interrupt kills every group
    still running, so no cc1 or linker outlives the build."""
    import subprocess

    jobs = build_jobs()
    pending = list(cmds)
    running: list[tuple[subprocess.Popen, list[str]]] = []
    try:
        while pending or running:
            while pending and len(running) < jobs:
                cmd = pending.pop(0)
                try:
                    # TMPDIR: the compiler's own temporaries (cc*.s, cc*.o) go into the
                    # build's directory, removed whatever happens, also when it is killed
                    proc = subprocess.Popen(cmd, cwd=cwd, stdin=subprocess.DEVNULL,
                                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                            text=True, errors="replace",
                                            start_new_session=True,
                                            env={**os.environ, "TMPDIR": str(cwd)})
                except OSError as exc:
                    raise BuildError(f"cannot run {cmd[0]}: {exc.strerror or exc}",
                                     retry=False, remember=False) from None
                running.append((proc, cmd))
            proc, cmd = running[0]
            left = deadline - time.monotonic()
            if left <= 0:
                raise BuildError(f"{cmd[0]} did not finish within {timeout:g} s "
                                 f"({TIMEOUT_ENV})", retry=False, timeout=timeout)
            # the oldest first: its stderr is read to the end while it runs (no pipe fills)
            try:
                _, err = proc.communicate(timeout=min(left, 0.05) if len(running) > 1 else left)
            except subprocess.TimeoutExpired:
                running.append(running.pop(0))  # the next one's turn to be waited on
                continue
            running.pop(0)
            if proc.returncode != 0:
                raise _failed(err, proc.returncode)
    except BaseException:
        for proc, _ in running:
            _kill_group(proc)
        raise


def _kill_group(proc) -> None:
    import signal
    import subprocess

    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    try:
        proc.communicate(timeout=10)  # the pipes close once every member of the group is gone
    except subprocess.TimeoutExpired:
        pass  # a member that left the group still holds them; it is not ours to wait for


__all__ = ["BuildError", "CFLAGS", "NATIVE_FLAGS", "TIMEOUT_ENV", "RETRY_ENV",
           "DEFAULT_TIMEOUT", "Entry", "build_timeout", "cache_dir", "compiler_command", "entry",
           "host_id", "missing_compiler_reason", "retry_hint", "retry_requested", "sources",
           "units", "build_jobs", "UNIT_MARK", "OBJECTS"]
