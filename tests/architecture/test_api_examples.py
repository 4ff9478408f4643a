"""The examples in the docstrings of the public API run and print what they show
(doctest), and the main entry points have one."""
from __future__ import annotations

import doctest

import pytest

import scalebeam_sym as sb

#: names whose docstring must hold an example that runs here
WITH_EXAMPLES = ["run", "sweep", "load_scene", "keys", "scene_template", "psi_lock",
                 "get_backend"]


@pytest.mark.parametrize("name", WITH_EXAMPLES)
def test_the_docstring_example_runs(name):
    obj = getattr(sb, name)
    finder = doctest.DocTestFinder(recurse=False)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = finder.find(obj, name, globs={name.split(".")[-1]: obj, obj.__name__: obj})
    assert tests and tests[0].examples, f"{name} has no example"
    for t in tests:
        runner.run(t)
    result = runner.summarize(verbose=False)
    assert result.attempted > 0 and result.failed == 0, name


@pytest.mark.parametrize("name", [n for n in sb.__all__ if callable(getattr(sb, n))])
def test_every_public_callable_says_what_it_does(name):
    doc = (getattr(sb, name).__doc__ or "").strip()
    assert len(doc) > 40, f"{name} has no docstring worth the name"
