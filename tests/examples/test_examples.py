"""The scripts in examples/ run as a user runs them (``python examples/x.py OUTDIR`` from
another directory), write their PNG where they are told, and print the number they
found, which is checked against the library computing it here (consistency only: what
the paper's values should be is tests/paper/'s and tests/analysis/test_fit.py's)."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import scalebeam_sym as sb

#: each example is a fresh interpreter (imports, C library loaded): a few seconds apiece
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
TIMEOUT = 300  # s; each takes a few seconds once the C evaluators are compiled


def run_example(name: str, tmp_path: Path) -> tuple[str, Path]:
    """Run ``examples/<name>.py`` with cwd a fresh directory and the output in another;
    return its stdout and the output directory."""
    cwd, out = tmp_path / "cwd", tmp_path / "out"
    cwd.mkdir()
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(EXAMPLES / f"{name}.py"), str(out)], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=TIMEOUT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    png = out / f"{name}.png"
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(png) in proc.stdout
    assert not any(cwd.iterdir()), "an example wrote into its working directory"
    return proc.stdout, out


def numbers(stdout: str, tag: str) -> dict[str, float]:
    """The ``tag: key=value ...`` line an example prints, as floats."""
    line = next(ln for ln in stdout.splitlines() if ln.startswith(f"{tag}:"))
    return {k: float(v) for k, v in re.findall(r"(\w+)=(\S+)", line)}


def test_examples_are_scripts_not_a_package():
    assert not (EXAMPLES / "__init__.py").exists()
    packages = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))["tool"][
        "setuptools"]["packages"]
    assert not [p for p in packages if p.split(".")[0] == "examples"]
    assert {p.name for p in EXAMPLES.glob("*.py")} == {
        "fig7_map.py", "damping_comparison.py", "fit_fig3a.py", "film_memory.py"}


def test_fig7_map(tmp_path):
    stdout, _ = run_example("fig7_map", tmp_path)
    got = numbers(stdout, "peak")
    panel = tomllib.loads((ROOT / "paper_check/scenes/fig7d.toml").read_text("utf-8"))
    raw = panel["scene"]
    raw = {**raw, "scales": {**raw.get("scales", {}), "theta0_deg": got["theta0_deg"]},
           "load": {**raw["load"], "omega_ratio": got["omega_ratio"]}}
    want = float(sb.run(raw).RED_quarter)
    assert abs(got["RED_quarter"] - want) <= 1e-9 * abs(want)


def test_damping_comparison(tmp_path):
    stdout, _ = run_example("damping_comparison", tmp_path)
    got = numbers(stdout, "matched")["tau_B"]
    want = sb.compare().by_label("Kelvin-Voigt substrate").overrides["tau_B"]
    assert abs(got - want) <= 1e-9 * want


def test_fit_fig3a(tmp_path):
    stdout, _ = run_example("fit_fig3a", tmp_path)
    got = numbers(stdout, "estimates")
    r = sb.fit("ramp_carreau", str(ROOT / "paper_check/published_data/fig3a_m125.csv"),
               ["m", "Lambda"], start={"m": 0.5, "Lambda": 0.2})
    assert abs(got["m"] - r.estimates["m"]) <= 1e-6
    assert abs(got["Lambda"] - r.estimates["Lambda"]) <= 1e-6


def test_film_memory(tmp_path):
    stdout, _ = run_example("film_memory", tmp_path)
    got = numbers(stdout, "peak")
    r = sb.run({"fluid": {"lambda_M": 0.5},
                "load": {"kind": "sine", "omega_ratio": got["omega_ratio"]}})
    assert abs(got["loss_factor"] - r.scalars["loss_factor"]) <= 1e-9 * got["loss_factor"]
