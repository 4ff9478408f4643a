"""Fixtures shared by several test files."""
from __future__ import annotations

import os
import shutil

import pytest

from scalebeam_sym.backends import get_backend


def _have_compiler() -> bool:
    return any(cc and shutil.which(cc) for cc in (os.environ.get("CC"), "cc", "gcc", "clang"))


@pytest.fixture(scope="session", params=["numpy", "c"])
def backend(request):
    """Each generated backend.  C is built without fallback: where a compiler exists, a
    failing compile is a test failure, not a silent switch to NumPy."""
    if request.param == "c" and not _have_compiler():
        pytest.skip("no C compiler on PATH (CC, cc, gcc, clang): C backend not testable here")
    return get_backend(request.param, fallback=False)
