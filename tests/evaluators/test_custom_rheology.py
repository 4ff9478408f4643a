"""A rheology written in the scene: derived, generated and compiled on demand, cached.

The law's own functions go through the same pipeline as a built-in effect's, and its
film is composed of them and the built-in lever; written as the Carreau law, it must give
the built-in Carreau results (M̄ to 1e-13, integrals within their error estimates), on
both backends, for ramp, sine and sweep scenes.  A second process with the same law loads the verified cache entry and
never imports SymPy.  Hostile or unphysical laws are one-line errors with exit code 2.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

pytestmark = pytest.mark.slow

CARREAU_TEXT = "mu_inf + (mu0 - mu_inf)*(1 + (Lambda*gamma_dot)**2)**((m - 1)/2)"
FILM = {"mu0": 1.0, "mu_inf": 0.01, "Lambda": 0.05, "m": 1.25}
YIELD_TEXT = "mu_inf + tau_y*Lambda/(1 + Lambda*gamma_dot)"


def _custom(text=CARREAU_TEXT, **extra):
    return {"model": "custom", "viscosity": text, **FILM, **extra}


@pytest.mark.parametrize("load", [{}, {"load": {"kind": "sine", "omega_ratio": 2.0}}])
def test_custom_carreau_equals_the_builtin_law(law_cache, backend, load):
    from scalebeam_sym.analysis.run import run

    mine = run({"fluid": _custom(), **load}, backend=backend.name)
    ref = run({"fluid": {"model": "carreau", **FILM}, **load}, backend=backend.name)
    assert mine.meta["backend"] == backend.name
    assert mine.meta["model_effects"][-1].startswith("fluid_custom_")
    # a sine load's first harmonic goes through the law's own fused form (Mharmonic)
    keys = ["U_el", "W_D", "RED"] if not load else ["W_quarter", "W_cycle", "RED_quarter",
                                                   "M_storage", "M_loss", "tan_delta"]
    for k in keys:
        # a scene's law is integrated on meshes of its own (it reports no branch points):
        # two quadratures of one integral, apart by less than their error estimates
        bound = mine.scalars["errors"].get(k, 0.0) + ref.scalars["errors"].get(k, 0.0)
        assert abs(mine.scalars[k] - ref.scalars[k]) <= max(bound, 1e-13 * abs(ref.scalars[k])), k
    # M̄ point by point (no quadrature): the same function to rounding
    np.testing.assert_allclose(mine.curves["Mbar"], ref.curves["Mbar"], rtol=1e-13, atol=0)
    assert mine.scalars["converged"]


def test_custom_law_sweep_and_vary_by_parameter_name(law_cache):
    from scalebeam_sym.sweeps.driver import sweep

    base = {"fluid": _custom(YIELD_TEXT, tau_y=2.0)}
    res = sweep(base, {"tau_y": np.linspace(1, 10, 5), "delta_L": np.geomspace(1e-4, 1e-3, 3)},
                backend="c")
    assert res.results["RED"].shape == (5, 3) and res.results["converged"].all()
    # each point equals its own single run (the law's parameter reaches the evaluators)
    from scalebeam_sym.analysis.run import run

    one = run({"fluid": {**base["fluid"], "tau_y": 10.0, "delta_L": 1e-3}}, backend="c")
    assert res.results["W_D"][-1, -1] == pytest.approx(one.scalars["W_D"], rel=1e-13)
    assert np.all(np.diff(res.results["W_D"], axis=0) > 0)  # more yield stress, more work
    # the custom Carreau law swept like the built-in one
    film = {"delta_L": np.geomspace(2e-5, 2e-3, 4)}
    a = sweep({"fluid": _custom()}, film, backend="c")
    b = sweep({"fluid": {"model": "carreau", **FILM}}, film, backend="c")
    np.testing.assert_allclose(a.results["RED"], b.results["RED"], rtol=1e-13)


def _cli(args, env, code=None):
    cmd = [sys.executable, "-m", "scalebeam_sym", *args] if code is None else \
        [sys.executable, "-c", code]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)


def test_a_cached_law_loads_without_sympy_and_a_tampered_entry_is_rebuilt(law_cache):
    env = {**os.environ, "SCALEBEAM_CACHE": str(law_cache)}
    code = textwrap.dedent(f'''
        import json, sys
        from scalebeam_sym.analysis.run import run
        r = run({{"fluid": {_custom()!r}}})
        print(json.dumps({{"W_D": r.scalars["W_D"], "sympy": "sympy" in sys.modules}}))
        ''')
    first = _cli(None, env, code)
    assert first.returncode == 0, first.stderr
    again = _cli(None, env, code)
    a, b = (json.loads(p.stdout.splitlines()[-1]) for p in (first, again))
    assert b["sympy"] is False and a["W_D"] == b["W_D"]
    # change one generated file of the entry: it does not verify, and is derived again
    entries = [p for p in (law_cache / "laws").glob("*/numpy_law.py")
               if "gamma_dot)**2" in (p.parent / "manifest.json").read_text()]
    assert len(entries) == 1
    for path in entries:
        path.write_text(path.read_text() + "\nraise SystemExit('tampered code ran')\n")
    third = _cli(None, env, code)
    assert third.returncode == 0, third.stderr
    c = json.loads(third.stdout.splitlines()[-1])
    assert c["W_D"] == a["W_D"] and c["sympy"] is True  # re-derived, not loaded
    assert all("tampered" not in p.read_text() for p in entries)


BAD_LAWS = [
    ("mu0.real", "attribute"),
    ("mu0[0]", "subscript"),
    ("(lambda x: x)(mu0)", "lambda"),
    ("'1'", "string"),
    ("__import__('os').system('true')", "__import__"),
    ("[mu0 for mu0 in (1,)]", "comprehension"),
    ("gamma_dot**10**10**10", "exponent"),
    ("mu0 + nope", "'nope'"),
]


@pytest.mark.parametrize("text,what", BAD_LAWS, ids=[w for _, w in BAD_LAWS])
def test_hostile_laws_are_one_line_errors(tmp_path, text, what):
    scene = tmp_path / "law.toml"
    scene.write_text(textwrap.dedent(f'''
        [fluid]
        model = "custom"
        viscosity = {json.dumps(text)}
        mu0 = 1.0
        '''))
    env = {**os.environ, "SCALEBEAM_CACHE": str(tmp_path / "cache")}
    proc = _cli(["run", str(scene), "--json"], env)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "fluid.viscosity" in lines[0] and what in lines[0], lines
    assert not proc.stdout and not (tmp_path / "cache" / "laws").exists()


def test_a_law_that_is_not_positive_where_the_load_reaches_is_refused(law_cache):
    from scalebeam_sym.errors import UserError
    from scalebeam_sym.scene.scene import load_scene

    # μ = μ0 − Λ γ̇ turns negative at γ̇ = μ0/Λ = 20 1/s; this ramp reaches far more
    with pytest.raises(UserError, match=r"fluid.viscosity: not positive and finite at "
                                        r"gamma_dot = .* 1/s"):
        load_scene({"fluid": {"model": "custom", "viscosity": "mu0 - Lambda*gamma_dot",
                              "mu0": 1.0, "Lambda": 0.05}})
    # a parameter the law does not use is a mistake, named
    with pytest.raises(UserError, match="does not use 'tau_z'"):
        load_scene({"fluid": _custom(tau_z=1.0)})
    with pytest.raises(UserError, match="missing required key 'fluid.viscosity'"):
        load_scene({"fluid": {"model": "custom", "mu0": 1.0}})
