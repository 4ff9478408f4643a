"""The model is a value: a scene's own law is an overlay of its scene's model, nothing is
registered in the process, and runs with different laws on several threads at once give
exactly their sequential results."""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from scalebeam_sym.analysis.run import run
from scalebeam_sym.evaluators import registry
from scalebeam_sym.evaluators.backends import get_backend
from scalebeam_sym.evaluators.model import BUILTIN, Model
from scalebeam_sym.scene.scene import load_scene

NEWTONIAN = {"mu0": 1e-3, "alpha_L": 0.1, "delta_L": 2e-4}
#: three laws a rheologist might try, each a different model
LAWS = {"linear": "mu0*(1 + c_fl*gamma_dot)",
        "power": "mu0*(1 + gamma_dot)**(c_fl - 1)",
        "bounded": "mu0*(1 + c_fl*gamma_dot/(1 + gamma_dot))"}


def _scene(text: str, c: float):
    return load_scene({"fluid": {"model": "custom", "viscosity": text, "c_fl": c,
                                 **NEWTONIAN},
                       "load": {"kind": "ramp", "psidot": 3.0}})


@pytest.fixture(scope="module")
def scenes(law_cache):
    return [_scene(text, c) for text in LAWS.values() for c in (0.5, 2.0)]


def _key(result) -> tuple:
    s = result.scalars
    return (s["W_D"], s["U_el"], s["RED"], tuple(np.asarray(result.curves["Mbar"]).tolist()))


@pytest.mark.slow  # the laws are derived and compiled first
def test_a_scenes_law_is_an_overlay_of_its_own_model(scenes):
    law_effects = {e for sc in scenes for e in sc.model_effects} - set(registry.effects())
    assert law_effects, "the laws' effects are not built-in effects"
    for sc in scenes:
        assert isinstance(sc.model, Model) and sc.model is not BUILTIN
        (mine,) = [e for e in sc.model_effects if e in law_effects]
        assert mine in sc.model.effects
        # nothing of the law reached the built-in model or the shared backends
        assert mine not in registry.builtin_effects()
        fn = sc.infos[-1].moment
        assert not hasattr(get_backend("numpy"), fn)
        assert hasattr(sc.backend("numpy"), fn)
    # each scene's model holds its own law only
    names = [set(sc.model.effects) - set(registry.builtin_effects()) for sc in scenes]
    assert all(len(n) == 1 for n in names)
    # a law's effect is named by its cache key: the text and the signs of its constants
    # (both values of c_fl are positive), so one effect per law text
    assert len(set().union(*names)) == len(LAWS)


@pytest.mark.slow  # the laws are derived and compiled first
def test_two_models_in_one_process_are_independent(scenes):
    a, b = scenes[0], scenes[-1]
    ra, rb = run(a, backend="numpy"), run(b, backend="numpy")
    assert ra.scalars["W_D"] != rb.scalars["W_D"]
    # the built-in scene is untouched by either
    plain = load_scene({"fluid": NEWTONIAN, "load": {"kind": "ramp", "psidot": 3.0}})
    assert plain.model is BUILTIN
    before = run(plain, backend="numpy").scalars["W_D"]
    run(a, backend="numpy")
    assert run(plain, backend="numpy").scalars["W_D"] == before


@pytest.mark.slow  # the laws are derived and compiled first
@pytest.mark.parametrize("backend", ["numpy", "auto"])
def test_threads_with_different_laws_give_their_sequential_results(scenes, backend):
    sequential = [_key(run(sc, backend=backend)) for sc in scenes]
    work = scenes * 3  # every law several times, interleaved across the threads
    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = list(pool.map(lambda sc: _key(run(sc, backend=backend)), work))
    assert threaded == sequential * 3


def test_the_registry_cannot_be_changed_at_run_time():
    with pytest.raises(TypeError):
        registry.builtin_effects()["x"] = None  # a read-only mapping
    assert not hasattr(registry, "register")
