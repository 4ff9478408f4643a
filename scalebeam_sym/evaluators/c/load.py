"""The one way a C library gets loaded: verified from the cache, or built, checked, cached.

:func:`load_c` takes a :class:`~scalebeam_sym.evaluators.c.bind.CLibrary` (the generated
``scalebeam.c``, or code generated on demand) and a NumPy namespace with the same
evaluators, the reference of its self-test:

1. a cached entry is loaded only when its build record, size and SHA-256 agree
   (:meth:`cbuild.Entry.verified`), and kept only when it binds every symbol and passes
   the known-answer self-test (:mod:`scalebeam_sym.evaluators.c.selftest`) in this process;
2. anything else is discarded, with one notice, and rebuilt once (with -march=native,
   then with the portable flags if the compiler rejects it or its result fails); a new
   library is probed in a child process before it enters the cache, so one that crashes
   when called is never cached;
3. if that fails too, :class:`~scalebeam_sym.evaluators.c.build.BuildError` says why, and the failure
   is remembered: within a process a library is built at most once, and across processes
   the cache records it (:meth:`cbuild.Entry.remember_failure`), so the next one raises
   the same reason at once, without compiling, until the build's inputs change,
   ``SCALEBEAM_C_RETRY=1`` is set or :func:`forget_failures` is called.

A build announces itself with one line on stderr (a cache hit says nothing).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Callable

from . import build as cbuild
from .selftest import failure, probe
from .bind import CLibrary, bind_library
from .build import CFLAGS, NATIVE_FLAGS, BuildError

#: this process's libraries (by content) and build failures: never built twice
_LOADED: dict[str, SimpleNamespace | BuildError] = {}


def notice(text: str) -> None:
    """One line on stderr, as every notice of the toolkit."""
    print(f"scalebeam: {text}", file=sys.stderr)


def _content_key(library: CLibrary) -> str:
    return cbuild.content_digest(library.stem, library.source, library.header)


def load_c(library: CLibrary, reference: SimpleNamespace) -> SimpleNamespace:
    """The bound, verified and self-tested C namespace of ``library`` (``.name == "c"``);
    raises BuildError (the same one again on later calls in this process)."""
    key = _content_key(library)
    known = _LOADED.get(key)
    if isinstance(known, BuildError):
        raise known
    if known is not None:
        return known
    try:
        ns = _load(library, reference)
    except BuildError as exc:
        _LOADED[key] = exc
        raise
    except OSError as exc:  # the cache's location itself is unusable
        _LOADED[key] = BuildError(f"C cache unusable: {exc.strerror or exc}", retry=False)
        raise _LOADED[key] from None
    _LOADED[key] = ns
    return ns


def forget() -> None:
    """Forget this process's loaded libraries and failures (the next request checks the
    cache and, if need be, builds again; a failure recorded there stays)."""
    _LOADED.clear()


def forget_failures(library: CLibrary) -> None:
    """Remove the cache's records of failed builds of ``library`` (every flag set, with
    the current compiler) and this process's memory of them: the next request builds."""
    key = _content_key(library)
    if isinstance(_LOADED.get(key), BuildError):
        del _LOADED[key]
    try:
        entries = _entries(library)
    except BuildError:
        return  # no compiler: a missing compiler is never recorded
    for entry in entries:
        entry.forget_failure()


def _what(library: CLibrary) -> str:
    return "the C backend" if library.stem == "scalebeam" else f"the C library {library.stem}"


def _entries(library: CLibrary, extra_flags: tuple[str, ...] = (),
             native: bool = True) -> list[cbuild.Entry]:
    cc = cbuild.compiler_command()
    if cc is None:
        raise BuildError(cbuild.missing_compiler_reason(), retry=False)
    flag_sets = ([NATIVE_FLAGS] if native else []) + [()]
    return [cbuild.entry(cc, CFLAGS + tuple(f) + tuple(extra_flags), library.source,
                         library.header, library.stem) for f in flag_sets]


def _load(library: CLibrary, reference: SimpleNamespace) -> SimpleNamespace:
    timeout = cbuild.build_timeout()
    retry = cbuild.retry_requested()
    entries = _entries(library)
    announced = False
    for entry in entries:  # whatever is cached, native or portable, and intact
        lib, reason = entry.verified()
        if lib is not None:
            try:
                return _checked(lib, library, reference)
            except BuildError as exc:
                reason = str(exc)
        if reason:
            entry.discard()
            notice(f"discarded the cached C library in {entry.directory} ({reason}); "
                   "rebuilding it")
            announced = True  # that notice says a build follows
    return _build(entries, library, reference, timeout, retry, announced, load=True)


def _build(entries: list[cbuild.Entry], library: CLibrary, reference: SimpleNamespace,
           timeout: float, retry: bool, announced: bool, load: bool):
    """Build the first entry that builds (its namespace with ``load``; else its path, or
    that of an intact cached library met on the way), skipping those whose failure is
    recorded unless ``retry``; record each new failure.  One notice when the first
    compile starts."""
    failed: BuildError | None = None

    def started() -> None:
        nonlocal announced
        if not announced:
            announced = True
            notice(f"compiling {_what(library)}, once (cached in {cbuild.cache_dir()})")

    for entry in entries:
        if not load:
            lib, reason = entry.verified()
            if lib is not None:
                return lib
            if reason:
                entry.discard()
        known = None if retry else entry.remembered_failure(timeout)
        if known is not None:
            if not known.retry:
                raise known
            failed = failed or known
            continue
        try:
            lib = entry.build(timeout, check=_child_check(library, reference, timeout),
                              started=started)
            if not load:
                return lib
            try:
                return _checked(lib, library, reference)
            except BuildError:
                entry.discard()
                raise
        except BuildError as exc:
            entry.remember_failure(exc)
            if not exc.retry:
                raise
            failed = failed or exc  # the first flag set's reason is the informative one
    assert failed is not None
    raise failed


def build_library(library: CLibrary, reference: SimpleNamespace,
                  extra_flags: tuple[str, ...] = (), native: bool = True) -> Path:
    """The path of a verified cached build of ``library`` (building it if need be) without
    loading it here; raises BuildError."""
    timeout = cbuild.build_timeout()
    retry = cbuild.retry_requested()
    return _build(_entries(library, extra_flags, native), library, reference, timeout, retry,
                  False, load=False)


def _checked(path: Path, library: CLibrary, reference: SimpleNamespace) -> SimpleNamespace:
    """The library at ``path`` loaded, bound and through the self-test in this process."""
    try:
        ns = bind_library(path, library)
    except (OSError, AttributeError) as exc:
        raise BuildError(f"{path.name} does not load: {exc}") from None
    msg = failure(probe(ns, library.spec()), reference, library.spec())
    if msg is not None:
        raise BuildError(f"self-test failed: {msg}")
    return ns


def _child_check(library: CLibrary, reference: SimpleNamespace,
                 timeout: float) -> Callable[[Path], None]:
    """A check for Entry.build: probe the new library in a child process, compare here."""
    spec = library.spec()

    def check(path: Path) -> None:
        import subprocess  # only a build checks in a child: not every start-up

        code = (f"import sys; sys.path[:0] = {sys.path!r}; "
                "from scalebeam_sym.evaluators.c.selftest import main; sys.exit(main(sys.argv[1:]))")
        try:
            proc = subprocess.run([sys.executable, "-c", code, str(path)],
                                  input=json.dumps(spec), capture_output=True, text=True,
                                  errors="replace", timeout=timeout)
        except subprocess.TimeoutExpired:
            raise BuildError("the built library hangs in its self-test") from None
        except OSError as exc:
            raise BuildError(f"cannot run the self-test: {exc.strerror or exc}",
                             remember=False) from None
        if proc.returncode < 0:
            raise BuildError(f"the built library crashes in its self-test (signal "
                             f"{-proc.returncode})")
        if proc.returncode != 0:
            why = (proc.stderr.strip().splitlines() or ["no message"])[-1][:200]
            raise BuildError(f"the built library does not load: {why}")
        try:
            got = json.loads(proc.stdout)
        except ValueError:
            raise BuildError("the built library's self-test wrote no result") from None
        msg = failure(got, reference, spec)
        if msg is not None:
            raise BuildError(f"self-test failed: {msg}")

    return check


__all__ = ["BuildError", "build_library", "forget", "forget_failures", "load_c", "notice"]
