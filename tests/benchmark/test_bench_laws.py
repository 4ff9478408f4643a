"""The bench's law costs: three whole runs measured in fresh processes on a cache of their
own, which leaves the user's cache as it was (no law entry added, none removed)."""
import pytest

from scalebeam_sym.benchmark.laws import law_costs
from scalebeam_sym.evaluators.c.build import cache_dir

pytestmark = pytest.mark.slow  # a law derived and compiled: seconds


def _entries():
    laws = cache_dir() / "laws"
    return sorted(p.name for p in laws.iterdir()) if laws.is_dir() else []


def test_law_costs_are_three_runs_and_the_users_cache_is_untouched():
    before, top = _entries(), sorted(p.name for p in cache_dir().iterdir()) \
        if cache_dir().is_dir() else []
    costs = law_costs(repeats=1)
    assert set(costs) == {"law_run_seconds[first: derived and compiled]",
                          "law_run_seconds[cached]", "law_run_seconds[built-in carreau]"}
    assert all(v > 0 for v in costs.values())
    assert _entries() == before
    assert (sorted(p.name for p in cache_dir().iterdir()) if cache_dir().is_dir() else []) == top
