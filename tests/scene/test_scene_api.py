"""The scene as a Python value: Scene.load, Scene.from_dict, scene.replace, scene.keys."""
from __future__ import annotations

import pickle

import pytest

import scalebeam_sym as sb
from scalebeam_sym.scene.scene import SceneError


def test_load_and_from_dict_are_the_readers():
    s = sb.Scene.load("sine")
    assert isinstance(s, sb.Scene) and s.load == "sine"
    d = sb.Scene.from_dict({"load": {"kind": "sine", "omega_ratio": 0.5}}, name="mine")
    assert (d.name, d.load, d.user["load.omega_ratio"]) == ("mine", "sine", 0.5)
    # the instance's field is its load kind, also after a round trip through pickle
    assert pickle.loads(pickle.dumps(d)).load == "sine"


def test_replace_changes_keys_and_validates_again():
    s = sb.Scene.load("default")
    t = s.replace(eta=5.0, **{"load.psi_end": 0.1})
    assert t.user["scales.eta"] == 5.0 and t.user["load.psi_end"] == 0.1
    assert "scales.eta" not in s.user  # a new value: the old scene is unchanged
    assert t.resolve()["eta"] == 5.0 and t.name == s.name
    # None removes a key: its default applies again
    assert "load.psi_end" not in t.replace({"load.psi_end": None}).user
    with pytest.raises(SceneError, match="'etaa'; did you mean 'eta'"):
        s.replace(etaa=1.0)
    with pytest.raises(SceneError, match="eta"):
        s.replace(eta=-1.0)  # out of its range: validated like a scene file
    assert s.replace({"effects": ["bending"]}).effects == ("bending",)


def test_keys_lists_what_the_scene_uses_with_value_unit_and_source():
    s = sb.Scene.load("default").replace(eta=5.0)
    rows = {r["path"]: r for r in s.keys()}
    assert set(rows) == set(s.used)
    eta = rows["scales.eta"]
    assert (eta["value"], eta["unit"], eta["set_by"]) == (5.0, "1", "scene")
    mu = rows["fluid.mu0"]
    assert (mu["value"], mu["unit"], mu["set_by"]) == (1.0, "Pa s", "default")
    # a computed default is the value the model uses (0.9/eta)
    assert rows["load.psi_end"]["value"] == pytest.approx(0.9 / 5.0)
    assert all({"range", "meaning", "used_by"} <= set(r) for r in rows.values())


@pytest.mark.parametrize("method", ["replace", "keys"])
def test_the_methods_examples_run(method):
    import doctest

    finder = doctest.DocTestFinder(recurse=False)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    tests = finder.find(getattr(sb.Scene, method), method, globs={"Scene": sb.Scene})
    assert tests and tests[0].examples
    for t in tests:
        runner.run(t)
    assert runner.summarize(verbose=False).failed == 0
