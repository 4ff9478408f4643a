"""Fixtures shared by several test files.

The C backend is built (or loaded from the cache) once, when collection is done and
before the first test, not inside whichever test needs it first.  A test that needs C
calls :func:`need_c` (the ``backend`` fixture does): it is skipped only when there is no
compiler at all, and when the build failed it fails with that build's one reason; the
build is not tried again for each test.
"""
from __future__ import annotations

import contextlib

import pytest

from scalebeam_sym.evaluators.backends import BuildError, _compiler, get_backend
from scalebeam_sym.evaluators.c.build import retry_hint

#: why C tests are skipped; said only when the loader finds no compiler
NO_COMPILER = "no C compiler on PATH (CC, cc, gcc, clang): C backend not testable here"

#: this session's C backend, or the BuildError of its one build
_C_SESSION: list = []


def have_compiler() -> bool:
    """The loader's own compiler lookup: tests skip C exactly when the loader would."""
    return _compiler() is not None


def c_session():
    """The session's C backend (a namespace) or why it could not be had (a BuildError),
    built or loaded on the first call only."""
    if not _C_SESSION:
        try:
            _C_SESSION.append(get_backend("c", fallback=False))
        except BuildError as exc:
            _C_SESSION.append(exc)
    return _C_SESSION[0]


def _why(exc: BuildError) -> str:
    hint = retry_hint(exc)
    return f"{exc}; {hint}" if hint else str(exc)


def need_c():
    """The C backend, for a test that needs it: skipped without a compiler; a failed
    build fails the test with the build's reason, as a line, not a traceback."""
    if not have_compiler():
        pytest.skip(NO_COMPILER)
    got = c_session()
    if isinstance(got, BuildError):
        pytest.fail(f"the C backend did not build (once for the session): {_why(got)}",
                    pytrace=False)
    return got


def pytest_collection_finish(session):
    if not session.items or session.config.option.collectonly or not have_compiler():
        return
    capture = session.config.pluginmanager.getplugin("capturemanager")
    reporter = session.config.pluginmanager.getplugin("terminalreporter")
    # uncaptured: a compile of several minutes says so on the terminal
    with capture.global_and_fixture_disabled() if capture else contextlib.nullcontext():
        got = c_session()
    if isinstance(got, BuildError) and reporter is not None:
        reporter.write_line("the C backend did not build; the tests that need it fail: "
                            f"{_why(got)}", red=True)


@pytest.fixture(scope="session", params=["numpy", "c"])
def backend(request):
    """Each generated backend.  C is built without fallback: where a compiler exists, a
    failing compile is a test failure, not a silent switch to NumPy."""
    if request.param == "c":
        return need_c()
    return get_backend(request.param, fallback=False)


@pytest.fixture(scope="module")
def law_cache(tmp_path_factory):
    """One law cache per test module (each law is derived and compiled once)."""
    import os

    path = tmp_path_factory.mktemp("laws")
    old = os.environ.get("SCALEBEAM_CACHE")
    os.environ["SCALEBEAM_CACHE"] = str(path)
    yield path
    if old is None:
        os.environ.pop("SCALEBEAM_CACHE", None)
    else:
        os.environ["SCALEBEAM_CACHE"] = old
