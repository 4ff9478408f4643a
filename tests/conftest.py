"""Fixtures shared by several test files."""
from __future__ import annotations

import pytest

from scalebeam_sym.evaluators.backends import _compiler, get_backend


def have_compiler() -> bool:
    """The loader's own compiler lookup: tests skip C exactly when the loader would."""
    return _compiler() is not None


@pytest.fixture(scope="session", params=["numpy", "c"])
def backend(request):
    """Each generated backend.  C is built without fallback: where a compiler exists, a
    failing compile is a test failure, not a silent switch to NumPy."""
    if request.param == "c" and not have_compiler():
        pytest.skip("no C compiler on PATH (CC, cc, gcc, clang): C backend not testable here")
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
