"""A scene's own law within the scene: its constants' names, a law that is 0, and which
backend a result says ran when the law's C build fails.

The laws here are cheap to derive (a constant viscosity times a law constant, or 0).
"""
from __future__ import annotations


import pytest

from scalebeam_sym.errors import UserError

pytestmark = pytest.mark.slow

NEWTONIAN = {"mu0": 1.0, "alpha_L": 0.01, "delta_L": 2e-4}


@pytest.fixture(scope="module")
def laws(law_cache):
    """The module's own law cache (conftest.law_cache); the session has loaded the
    built-in C library from the usual cache before, so it is not built again in it."""
    return law_cache


def _law(text, **params):
    return {"model": "custom", "viscosity": text, **params}


@pytest.mark.parametrize("name, taken", [
    ("n", "the model parameter n of [scales] (scale-base stiffness exponent)"),
    ("E_B", "the model parameter E_B of [beam]"),
    ("psi", "the model parameter psi (substrate curvature angle"),
    ("psi_end", "the scene key load.psi_end"),
    ("K_s", "the derived value K_s"),
    ("omega_n", "the derived value omega_n"),
    ("numpy", "the module numpy"),
])
def test_a_constant_named_like_a_model_quantity_is_refused(laws, name, taken):
    from scalebeam_sym.scene.scene import load_scene

    scene = {"scales": {"n": 1.75},
             "fluid": _law(f"mu0*(1 + {name}*gamma_dot)", **NEWTONIAN, **{name: 0.5})}
    with pytest.raises(UserError) as info:
        load_scene(scene)
    message = str(info.value)
    assert message.startswith(f"fluid.{name}: the law's constant {name!r} is ")
    assert taken in message and f"rename it in fluid.viscosity and in [fluid] (e.g. " \
        f"{name}_fluid)" in message and "\n" not in message
    assert info.value.exit_code == 2
    assert not (laws / "laws").exists() or not any((laws / "laws").iterdir())  # not derived


def test_the_scales_exponent_stays_the_scales_when_a_law_has_its_own(laws):
    from scalebeam_sym.scene.scene import load_scene

    scales = {"n": 1.75, "C_B": 0.66}
    own = load_scene({"scales": scales,
                      "fluid": _law("mu0*n_fl + 0*gamma_dot", **NEWTONIAN, n_fl=0.5)}).resolve()
    ref = load_scene({"scales": scales, "fluid": {"model": "newtonian", **NEWTONIAN}}).resolve()
    assert own["n"] == 1.75 and own["n_fl"] == 0.5
    assert own["K_s"] == ref["K_s"]


@pytest.mark.parametrize("state, key, value", [
    ({"structure": "moore", "t_b": 0.5}, "fluid.t_b", 0.5),
    ({"structure": "moore", "t_b": 0.0}, "fluid.structure", "moore"),
])
def test_a_law_of_the_scenes_own_refuses_structure_by_its_key(laws, state, key, value):
    """A scene's own law has memory (tests/loads/test_custom_memory.py) but no structure:
    its film with structure would be the film without it, so the switch is refused,
    never listed as ignored."""
    from scalebeam_sym.scene.scene import load_scene

    law = _law("mu0*n_fl + 0*gamma_dot", **NEWTONIAN, n_fl=0.5)
    with pytest.raises(UserError) as info:
        load_scene({"fluid": {**law, **state}})
    assert info.value.key == key and info.value.value == value
    assert "has no such state: structure is the built-in laws' only" in str(info.value)
    assert "\n" not in str(info.value)
    # the switch at 0 is the film itself
    assert load_scene({"fluid": {**law, "structure": "none"}}).resolve()["n_fl"] == 0.5


def test_a_law_that_is_zero_is_refused_at_rest_in_one_line(laws):
    from scalebeam_sym.scene.scene import load_scene

    # its M̄ is 0 and uses no film geometry: derived and built, then refused by the check
    with pytest.raises(UserError, match=r"^fluid\.viscosity: not positive and finite at "
                                        r"gamma_dot = 0 1/s \(value 0\)"):
        load_scene({"fluid": _law("0*gamma_dot")})


def test_a_law_whose_c_build_fails_is_reported_as_run_in_numpy(laws, monkeypatch):
    from scalebeam_sym.evaluators.c import load as cload
    from scalebeam_sym.evaluators.backends import get_backend
    from scalebeam_sym.evaluators.c.build import BuildError
    from scalebeam_sym.sweeps.driver import sweep
    from scalebeam_sym.analysis.run import run

    if get_backend("auto").name != "c":
        pytest.skip("no C backend here: nothing can run in C")
    real = cload.load_c

    def failing(library, reference):
        if library.stem.startswith("law_"):
            raise BuildError("C compile failed: forced by the test")
        return real(library, reference)

    monkeypatch.setattr(cload, "load_c", failing)
    scene = {"fluid": _law("mu0*c_fl + 0*gamma_dot", **NEWTONIAN, c_fl=1.5)}
    res = run(scene, backend="c")
    assert res.meta["backend"] == "c (law in numpy)"
    assert any("ran in NumPy, not C" in n and "forced by the test" in n for n in res.notes)
    assert run(scene, backend="numpy").meta["backend"] == "numpy"
    sw = sweep(scene, {"c_fl": [1.0, 2.0]}, backend="c", workers=1)
    assert sw.stats["backend"] == "c (law in numpy)"
    assert any("ran in NumPy, not C" in n for n in sw.notes)
    # a law whose C builds says plain "c"
    monkeypatch.setattr(cload, "load_c", real)
    ok = run({"fluid": _law("c_fl*mu0 + 0*gamma_dot", **NEWTONIAN, c_fl=1.5)}, backend="c")
    assert ok.meta["backend"] == "c" and not any("ran in NumPy" in n for n in ok.notes)
