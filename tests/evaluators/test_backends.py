"""NumPy and C expose the same generated functions, broadcast alike, and C falls back."""
from __future__ import annotations

import inspect
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from samples import sample_values

from conftest import have_compiler, need_c
from scalebeam_sym.evaluators import registry
from scalebeam_sym.evaluators.backends import get_backend, manifest

MANIFEST = manifest()
EPS = np.finfo(np.float64).eps

#: one representative value per argument name (inside every valid domain)
VALUES = sample_values()


def test_manifest_matches_the_numpy_module():
    from scalebeam_generated import numpy_backend as mod

    assert [e["name"] for e in MANIFEST] == list(mod.__all__)
    for e in MANIFEST:
        params = list(inspect.signature(getattr(mod, e["name"])).parameters)
        assert params == e["args"], e["name"]


def test_both_backends_expose_every_manifest_function(backend):
    for e in MANIFEST:
        fn = getattr(backend, e["name"])
        out = fn(*(VALUES[a] for a in e["args"]))
        n_out = len(e["outputs"])
        if n_out == 1:
            assert np.ndim(out) == 0 and np.isfinite(out), e["name"]
        else:
            assert isinstance(out, tuple) and len(out) == n_out, e["name"]


def test_backends_agree():
    c = need_c()
    npb = get_backend("numpy")
    psi = np.linspace(-0.2, 0.2, 41)
    for e in MANIFEST:
        args = [psi if a == "psi" else VALUES[a] for a in e["args"]]
        a, b = getattr(npb, e["name"])(*args), getattr(c, e["name"])(*args)
        for x, y in zip(a if isinstance(a, tuple) else (a,), b if isinstance(b, tuple) else (b,)):
            # both are within 8 ulp·(1 + cond) of the exact value (test_generated_accuracy);
            # the condition number here is below 1e3
            np.testing.assert_allclose(x, y, rtol=16 * EPS * 1e3, atol=1e-300, err_msg=e["name"])


@pytest.mark.parametrize("name", ["theta", "kinematics", "Mbar_total_carreau", "group_K_s"])
def test_broadcasting_shapes(backend, name):
    e = next(x for x in MANIFEST if x["name"] == name)
    args = [VALUES[a] for a in e["args"]]
    # first argument a column, second a row, the rest scalars: result (3, 4)
    args[0] = np.full((3, 1), args[0]) * np.array([[0.5], [1.0], [1.5]])
    if len(args) > 1:
        args[1] = np.full((1, 4), args[1]) * np.array([1.0, 1.1, 1.2, 1.3])
    out = getattr(backend, name)(*args)
    outs = out if isinstance(out, tuple) else (out,)
    expected = (3, 4) if len(args) > 1 else (3, 1)
    for o in outs:
        assert np.shape(o) == expected
    # each element equals the scalar call
    scalar = getattr(backend, name)(*(np.asarray(a).ravel()[0] for a in args))
    for o, s in zip(outs, scalar if isinstance(scalar, tuple) else (scalar,)):
        assert o[0, 0] == s
    # lists and 0-d inputs broadcast too
    out2 = getattr(backend, name)(*([list(np.ravel(args[0]))] + [VALUES[a]
                                                                 for a in e["args"][1:]]))
    assert np.shape(out2 if not isinstance(out2, tuple) else out2[0]) == (3,)


def test_empty_input(backend):
    out = registry.call(backend, "theta", sample_values(), psi=np.array([]))
    assert out.shape == (0,)


def _run_without_compiler(tmp_path, fallback: bool, how: str = "path", name: str = "c"):
    cache = tmp_path / "cache"
    cache.mkdir()
    if how == "cc":
        # an explicit CC that does not exist is reported, not replaced by cc/gcc on PATH
        env = dict(os.environ, CC=str(tmp_path / "no-such-cc"), SCALEBEAM_CACHE=str(cache))
    else:
        empty_bin = tmp_path / "bin"
        empty_bin.mkdir()
        env = {k: v for k, v in os.environ.items() if k != "CC"}
        env.update(SCALEBEAM_CACHE=str(cache), PATH=str(empty_bin))
    code = ("import json, sys; from scalebeam_sym.evaluators.backends import get_backend; "
            f"be = get_backend({name!r}, fallback={fallback}); "
            "from scalebeam_sym.evaluators.registry import call; "
            "from scalebeam_sym.scene.scene import load_scene; "
            "print(json.dumps({'name': be.name, "
            "'theta': float(call(be, 'theta', load_scene().resolve(), psi=0.1))}))")
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=60)
    return proc, cache


@pytest.mark.parametrize("name", ["c", "auto"])
@pytest.mark.parametrize("how", ["path", "cc"])
def test_c_falls_back_to_numpy_with_a_notice(tmp_path, how, name):
    proc, cache = _run_without_compiler(tmp_path, fallback=True, how=how, name=name)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["name"] == "numpy"
    assert out["theta"] == float(registry.call(get_backend("numpy"), "theta",
                                               sample_values(), psi=0.1))
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "C backend unavailable" in lines[0] and "NumPy" in lines[0]
    assert not any(cache.rglob("*.so"))  # nothing half-built left in the cache


@pytest.mark.parametrize("how,message", [("path", "no C compiler found"),
                                         ("cc", "no-such-cc not found")])
def test_c_without_fallback_raises(tmp_path, how, message):
    proc, _ = _run_without_compiler(tmp_path, fallback=False, how=how)
    assert proc.returncode != 0
    assert message in proc.stderr


def test_auto_is_the_default_and_names_what_runs():
    from scalebeam_sym.evaluators.backends import backend_name

    assert get_backend() is get_backend("auto")
    assert get_backend("auto").name == backend_name() == ("c" if have_compiler() else "numpy")


def test_the_python_api_defaults_to_auto():
    """Every public entry point that takes a backend defaults to "auto", as the commands
    do: a user who never names one gets C where a compiler works."""
    import inspect

    from scalebeam_sym.studies.compare import compare
    from scalebeam_sym.studies.design import design
    from scalebeam_sym.analysis.fitting import fit
    from scalebeam_sym.sweeps.driver import sweep
    from scalebeam_sym.analysis.run import run

    for fn in (run, sweep, fit, design, compare):
        assert inspect.signature(fn).parameters["backend"].default == "auto", fn.__name__


def test_auto_without_fallback_still_falls_back(tmp_path):
    """fallback=False is for an explicit "c"; "auto" means "whichever works"."""
    proc, _ = _run_without_compiler(tmp_path, fallback=False, name="auto")
    assert proc.returncode == 0 and json.loads(proc.stdout)["name"] == "numpy"


def test_unknown_backend_name():
    with pytest.raises(ValueError, match="backend must be"):
        get_backend("fortran")
