"""Where --out DIR puts a command's files: exactly DIR/<name>, for a relative DIR (taken in
the working directory), an absolute one and one under ``~``, run from another directory;
every path a command prints exists.  An empty DIR is refused (exit 2, one line).

Each command runs in-process, on NumPy where it has --backend, with the smallest inputs
that still write every file of its --out.
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from scalebeam_sym.evaluators.c import build as cbuild
from scalebeam_sym.benchmark import runner
from scalebeam_sym.cli.app import main

from bench_config import TINY

pytestmark = pytest.mark.slow

#: psi, Mbar: a few points of a ramp, enough for a one-parameter fit
FIT_DATA = "psi,Mbar\n0.02,0.004\n0.06,0.03\n0.1,0.09\n0.14,0.2\n"

#: command → (argv before --out, the files it writes into DIR)
COMMANDS = {
    "run": (["run", "dry", "--backend", "numpy"], ["dry.json", "dry.csv", "dry.png"]),
    "sweep": (["sweep", "dry", "--vary", "eta=3:5:3", "--backend", "numpy", "--quiet"],
              ["dry_sweep.json", "dry_sweep.csv", "dry_sweep.png"]),
    "sweep-npz": (["sweep", "dry", "--vary", "eta=3:5:3", "--backend", "numpy", "--quiet",
                   "--format", "npz"], ["dry_sweep.npz"]),
    "sweep-netcdf": (["sweep", "dry", "--vary", "eta=3:5:3", "--backend", "numpy",
                      "--quiet", "--format", "netcdf"], ["dry_sweep.nc"]),
    "sweep-zarr": (["sweep", "dry", "--vary", "eta=3:5:3", "--backend", "numpy", "--quiet",
                    "--format", "zarr"], ["dry_sweep.zarr", "dry_sweep.zarr.done"]),
    "fit": (["fit", "ramp_carreau", "{data}", "--free", "m", "--backend", "numpy"],
            ["ramp_carreau_fit.json", "ramp_carreau_fit.png"]),
    "design": (["design", "--maximize", "RED", "--vary", "theta0_deg=0:55", "--starts", "1",
                "--backend", "numpy"], ["default_design.json", "default_design.png"]),
    "compare": (["compare", "--backend", "numpy"], ["compare.png", "compare.json",
                                                    "compare.csv"]),
    "check-paper": (["check-paper", "--quick", "--only", "claims", "--quiet"],
                    ["report.md", "report.html"]),
    "bench": (["bench", "--quick", "--sections", "derivatives", "--no-plot"],
              ["bench.json", "bench.md", "performance.md"]),
}

#: what a command prints about a file it wrote (stdout or stderr)
PRINTED = (re.compile(r"wrote (.+)$"), re.compile(r"^report written to (.+) \(and report"))


@pytest.fixture
def places(tmp_path, monkeypatch):
    """A working directory and a home directory of their own; the C cache stays the one
    in use (a home of its own would otherwise mean a compile)."""
    monkeypatch.setenv("SCALEBEAM_CACHE", str(cbuild.cache_dir()))
    cwd, home = tmp_path / "cwd", tmp_path / "home"
    cwd.mkdir()
    home.mkdir()
    monkeypatch.chdir(cwd)
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.setattr(runner.Config, "make", staticmethod(lambda quick: TINY))
    return tmp_path, cwd, home


def _out_arg(kind: str, root: Path) -> tuple[str, Path]:
    """The --out argument of a kind of path, and the directory it must mean."""
    cwd, home = root / "cwd", root / "home"
    return {"relative": ("results", cwd / "results"),
            "relative-nested": ("./a/../b/results", cwd / "b" / "results"),
            "absolute": (str(root / "elsewhere" / "results"), root / "elsewhere" / "results"),
            "home": ("~/results", home / "results")}[kind]


def _printed_paths(text: str) -> list[str]:
    found = []
    for line in text.splitlines():
        for pattern in PRINTED:
            m = pattern.search(line.strip())
            if m:
                found.append(m.group(1))
    return found


@pytest.mark.parametrize("kind", ["relative", "relative-nested", "absolute", "home"])
@pytest.mark.parametrize("command", list(COMMANDS))
def test_files_land_exactly_in_dir_and_printed_paths_exist(command, kind, places, capsys):
    if command == "sweep-zarr":
        pytest.importorskip("zarr")
    if command == "sweep-netcdf":
        pytest.importorskip("xarray")
    root, cwd, _ = places
    data = root / "data.csv"
    data.write_text(FIT_DATA)
    argv, names = COMMANDS[command]
    arg, want = _out_arg(kind, root)
    argv = [a.replace("{data}", str(data)) for a in argv]
    assert main([*argv, "--out", arg]) == 0
    cap = capsys.readouterr()
    assert sorted(p.name for p in want.iterdir()) == sorted(names)
    # nothing of the command anywhere else: not in DIR/DIR, not in the working directory
    stray = sorted(p for p in root.rglob("*") if p.name in names and p.parent != want)
    assert stray == []
    assert not (want / "results").exists()
    printed = _printed_paths(cap.out + "\n" + cap.err)
    if command in ("run", "fit", "sweep-zarr", "check-paper", "bench"):
        assert printed, (cap.out, cap.err)
    for p in printed:
        assert Path(p).exists(), p  # as the user reads it, from the working directory
        assert Path(p).resolve().parent == want.resolve(), p


@pytest.mark.parametrize("command", list(COMMANDS))
def test_empty_out_is_exit_2_naming_out_and_what_is_valid(command, places, capsys):
    root, cwd, _ = places
    argv = [a.replace("{data}", str(root / "data.csv")) for a in COMMANDS[command][0]]
    assert main([*argv, "--out", ""]) == 2
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert cap.out == "" and len(lines) == 1, cap.err
    assert lines[0].startswith("scalebeam: error: argument --out: ''")
    assert "valid is the path of a directory" in lines[0]
    assert list(cwd.iterdir()) == []
