"""A temporary copy of the package in which a test changes the model and derives it.

The copy holds scalebeam_sym, derive and the generated package (as scalebeam_generated);
its processes put it first on PYTHONPATH, so they import the changed model and its freshly
generated evaluators, with a C cache of their own.  Nothing of the checkout is touched.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


class Overlay:
    """A changed copy of the model: edit it, derive it, run code against it."""

    def __init__(self, where: Path):
        self.root = Path(where)
        for name in ("scalebeam_sym", "derive"):
            shutil.copytree(ROOT / name, self.root / name,
                            ignore=shutil.ignore_patterns("__pycache__"))
        shutil.copytree(ROOT / "generated", self.root / "scalebeam_generated",
                        ignore=shutil.ignore_patterns("__pycache__"))
        self.env = {**os.environ, "PYTHONPATH": str(self.root),
                    "SCALEBEAM_CACHE": str(self.root / "cache"), "PYTHONHASHSEED": "0"}

    def replace(self, relpath: str, old: str, new: str) -> None:
        """Replace one occurrence of ``old`` (which must be there) in a model file."""
        path = self.root / relpath
        text = path.read_text("utf-8")
        assert text.count(old) == 1, f"{old!r} must occur once in {relpath}"
        path.write_text(text.replace(old, new), "utf-8")

    def append(self, relpath: str, text: str) -> None:
        path = self.root / relpath
        path.write_text(path.read_text("utf-8") + "\n" + textwrap.dedent(text), "utf-8")

    def _run(self, *args: str, timeout: float = 600) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, *args], cwd=self.root, env=self.env,
                              capture_output=True, text=True, timeout=timeout)

    def derive(self, check: bool = False) -> subprocess.CompletedProcess:
        """``python -m derive`` into the copy's generated package."""
        out = str(self.root / "scalebeam_generated")
        return self._run("-m", "derive", "--out", out, *(["--check"] if check else []))

    def lint(self) -> subprocess.CompletedProcess:
        """``python -m derive --lint`` on the changed model (nothing is derived)."""
        return self._run("-m", "derive", "--lint", timeout=120)

    def run_json(self, code: str) -> dict:
        """Run ``code`` (which prints one JSON document) against the changed model."""
        proc = self._run("-c", textwrap.dedent(code))
        assert proc.returncode == 0, proc.stderr[-3000:]
        return json.loads(proc.stdout.strip().splitlines()[-1])

    def manifest(self) -> dict:
        return json.loads((self.root / "scalebeam_generated" / "manifest.json").read_text())
