"""derive: the committed generated/ is fresh, output is deterministic, --check reports."""
from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import pytest

from scalebeam_derive import pipeline
from scalebeam_derive.__main__ import main as derive_main

GENERATED = pipeline.GENERATED_DIR
ROOT = GENERATED.parent


#: the real renderer, taken before any test replaces it by the cached one (calling
#: pipeline.render_all inside _fresh would call _fresh again once patched)
_RENDER_ALL = pipeline.render_all


@lru_cache(maxsize=None)
def _fresh() -> dict[str, str]:
    return _RENDER_ALL()


def _digest(directory: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(directory.iterdir()) if p.is_file()}


@pytest.fixture
def cached_render(monkeypatch):
    """run() without re-deriving: the tests below are about comparing, not deriving."""
    monkeypatch.setattr(pipeline, "render_all", _fresh)


@pytest.mark.slow  # a whole derive (5 s); `python -m derive --check` is its twin in CI
def test_committed_generated_is_a_fresh_derive():
    fresh = _fresh()
    on_disk = {p.name for p in GENERATED.iterdir() if p.is_file()}
    assert on_disk == set(fresh), "generated/ has extra or missing files"
    stale = [name for name, text in fresh.items()
             if (GENERATED / name).read_text(encoding="utf-8") != text]
    assert not stale, f"generated/ is stale in {stale}: run `python -m derive`"


@pytest.mark.slow
def test_output_is_identical_across_hash_seeds():
    code = ("import hashlib, json; from scalebeam_derive.pipeline import render_all; "
            "print(json.dumps({k: hashlib.sha256(v.encode()).hexdigest() "
            "for k, v in sorted(render_all().items())}))")
    procs = []
    for seed in ("0", "4242"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        procs.append(subprocess.Popen([sys.executable, "-c", code], env=env, cwd=ROOT,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    outs = []
    for p in procs:
        out, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
        outs.append(json.loads(out))
    mine = {k: hashlib.sha256(v.encode()).hexdigest() for k, v in _fresh().items()}
    assert outs[0] == outs[1] == mine


@pytest.mark.slow  # renders the whole model once (its cache is empty in the fast subset)
def test_check_reports_a_tampered_copy(tmp_path, capsys, cached_render):
    copy = tmp_path / "generated"
    shutil.copytree(GENERATED, copy)
    real_before = _digest(GENERATED)
    assert derive_main(["--check", "--out", str(copy)]) == 0
    assert "fresh" in capsys.readouterr().out

    src = copy / "numpy_backend.py"
    src.write_text(src.read_text(encoding="utf-8").replace("def theta(", "def theta_(", 1),
                   encoding="utf-8")
    (copy / "scalebeam.h").unlink()
    (copy / "stray.txt").write_text("x")
    tampered = _digest(copy)
    assert derive_main(["--check", "--out", str(copy)]) == 1
    out = capsys.readouterr().out
    assert "stale (3 files differ)" in out
    assert "changed file: numpy_backend.py (2 lines differ; first: -def theta_(" in out
    assert "missing file: scalebeam.h" in out and "extra file: stray.txt" in out
    # --check writes nothing, and the real generated/ was never touched
    assert _digest(copy) == tampered
    assert _digest(GENERATED) == real_before

    # the CLI subcommand is the same check
    from scalebeam_sym.cli.app import main as cli_main

    assert cli_main(["derive", "--check", "--out", str(copy)]) == 1
    assert "stale" in capsys.readouterr().out
    # and without --check it repairs the copy, atomically, to the committed files
    assert derive_main(["--out", str(copy)]) == 0
    assert _digest(copy) == real_before
    assert not list(copy.glob(".*"))  # no temporary files left behind


@pytest.mark.slow
def test_check_command_line_exit_code(tmp_path):
    copy = tmp_path / "generated"
    shutil.copytree(GENERATED, copy)
    (copy / "manifest.json").write_text("{}\n")
    proc = subprocess.run([sys.executable, "-m", "scalebeam_derive", "--check", "--out",
                           str(copy)], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 1
    assert "changed file: manifest.json" in proc.stdout
    assert proc.stderr == ""


@pytest.mark.slow
def test_headers_hold_no_timestamps_versions_or_paths():
    import sympy

    stamp = re.compile(r"\d{4}-\d{2}-\d{2}|\d{1,2}:\d{2}:\d{2}|version|generated on|"
                       r"/home/|/root/|/tmp/|/work/", re.IGNORECASE)
    for name, text in _fresh().items():
        head = "\n".join(text.splitlines()[:12])
        assert not stamp.search(head), (name, stamp.search(head).group())
        assert sympy.__version__ not in text, name
        assert str(ROOT) not in text, name


def test_numpy_source_has_no_unparenthesized_square_divisor():
    # a/(x*x) printed as a/x*x (= a) would be silently wrong: guard the printer's x**2
    bad = re.compile(r"/([A-Za-z_]\w*)\*\1\b")
    text = _fresh()["numpy_backend.py"]
    assert not bad.search(text), bad.search(text).group()


def test_each_effect_has_its_own_functions():
    from scalebeam_sym.model.effects import EFFECTS

    names = {e["name"]: e["family"] for e in json.loads(_fresh()["manifest.json"])["functions"]}
    for effect, eff in EFFECTS.items():
        assert names.get(f"Mbar_{effect}") == effect
        if eff.kind == "stored":
            assert names.get(f"U_{effect}") == effect


def test_generated_is_importable_only_under_its_installed_name(tmp_path):
    for cwd in (ROOT, tmp_path):  # the checkout root has generated/ on sys.path
        bare = subprocess.run([sys.executable, "-c", "import generated"], cwd=cwd,
                              capture_output=True, text=True, timeout=60)
        assert bare.returncode != 0
        assert "ImportError" in bare.stderr or "ModuleNotFoundError" in bare.stderr
        code = "import scalebeam_generated.numpy_backend as m; print(m.theta(0.1, 5))"
        ok = subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True,
                            text=True, timeout=60)
        assert ok.returncode == 0, ok.stderr
        from scalebeam_sym.evaluators.reference import reference

        assert float(ok.stdout) == pytest.approx(float(reference("theta", 0.1, 5.0)), rel=1e-15)


@pytest.mark.parametrize("eta_value", ["1.25", "2", "7.5", "400"])
def test_stable_rbar_derivatives_are_the_plain_ones(eta_value):
    # rewrites.hypot_gradient changes the floating-point form only: 40-digit agreement on
    # both sides of its η switch
    import mpmath
    import sympy as sp

    from scalebeam_derive.spec import D2RBAR, DRBAR
    from scalebeam_sym.model import kinematics as kin
    from scalebeam_sym.symbols import eta, psi

    pairs = [(sp.lambdify((psi, eta), s_, "mpmath"), sp.lambdify((psi, eta), p_, "mpmath"))
             for s_, p_ in ((DRBAR, kin.drbar_dpsi), (D2RBAR, kin.d2rbar_dpsi2))]
    with mpmath.workdps(40):
        e = mpmath.mpf(eta_value)
        for frac in ("0", "0.001", "-0.3", "0.9"):
            x = mpmath.mpf(frac) / e
            for stable, plain in pairs:
                assert mpmath.almosteq(stable(x, e), plain(x, e), rel_eps=mpmath.mpf(10) ** -35,
                                       abs_eps=mpmath.mpf(10) ** -35)


def test_derive_refuses_a_function_using_symbols_beyond_its_arguments():
    """A spec whose expression uses a symbol it does not take is refused by name (a
    generated function would fail only at run time: a NameError, a C compile error)."""
    from derive.spec import FunctionSpec, ModelError, _checked
    from scalebeam_sym.symbols import eta, psi

    bad = FunctionSpec("theta_like", (psi,), (("theta_like", psi * eta),), "test", "test")
    with pytest.raises(ModelError, match=r"theta_like\(psi\): its expression uses eta"):
        _checked(bad)
    assert _checked(FunctionSpec("ok", (psi, eta), (("ok", psi * eta),), "t", "t")).name == "ok"


def test_a_printer_failure_names_the_function():
    import sympy as sp

    from derive.backends import NumpyBackend
    from derive.pipeline import lower_named
    from derive.spec import FunctionSpec, ModelError
    from scalebeam_sym.symbols import psi

    z = sp.Symbol("z")  # complex: conjugate(z) has no NumPy form in our printer
    spec = FunctionSpec("needs_conjugate", (psi, z), (("needs_conjugate", sp.conjugate(z) * psi),),
                        "test", "test")
    with pytest.raises(ModelError, match="needs_conjugate: cannot print it in NumPy"):
        NumpyBackend().render([lower_named(spec)])


def test_theta_at_rest_is_derived_not_assumed():
    import json

    from scalebeam_sym.evaluators.backends import model_section

    kin = model_section()["kinematics"]
    assert kin["theta_at_zero"] == "0" and kin["theta_at_zero_is_zero"] is True
    assert json.loads(json.dumps(kin))["args"][0] == "psi"
