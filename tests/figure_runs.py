"""Runs the figure tests draw, one of each kind per test module (fixtures imported by
tests/plot; a conftest.py there would shadow the top-level one's helpers)."""
from __future__ import annotations

import pytest

import scalebeam_sym as sb


@pytest.fixture(scope="module")
def sine():
    return sb.run("sine", backend="numpy")


@pytest.fixture(scope="module")
def ramp():
    return sb.run("default", backend="numpy", sensitivities=True)


@pytest.fixture(scope="module")
def free():
    return sb.run("free", backend="numpy")
