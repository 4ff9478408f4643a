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

    # A test's change is added at the end of a model file, into the tables the file has
    # built, never spliced in beside a line of the model as committed: a model change the
    # test runs beside (a third film after Carreau's entry, a new constant in _POSITIVE)
    # edits those very lines, and an anchor on them would no longer match once.

    def add_param(self, row: str, dims: str | None = None, sign: str | None = None) -> None:
        """A row of the parameter table (``row``: a ``Param(...)`` expression), its
        DIMENSIONS entry (``dims``, source text) and the sign set it joins (``sign``:
        "_POSITIVE" or "_NONNEGATIVE"); None leaves that piece out."""
        name = row.split('"')[1]
        text = f"PARAMS[{name!r}] = {textwrap.dedent(row).strip()}\n"
        if dims is not None:
            text += f"DIMENSIONS[{name!r}] = {dims}\n"
        if sign is not None:
            text += f"{sign}.add({name!r})\n"
        self.append(SYMBOLS_PY, text)

    def add_effect(self, entry: str) -> None:
        """An entry of the effects registry (``entry``: an ``Effect(...)`` or
        ``_film(...)`` expression, in effects.py's names)."""
        self.append(EFFECTS_PY, f"_added = {textwrap.dedent(entry).strip()}\n"
                                "EFFECTS[_added.name] = _added\n")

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


SYMBOLS_PY = "scalebeam_sym/symbols.py"
EFFECTS_PY = "scalebeam_sym/model/effects.py"
GROUPS_PY = "scalebeam_sym/model/groups.py"
SCENE_PY = "scalebeam_sym/scene/scene.py"

#: the pieces of the complete change, as source text; a test replaces one of them
COMPLETE = dict(
    meaning='"torsional stiffness of a scale base"', unit='"N m"', upper="1e3",
    default="2e-4", table='"scales"', dims="(1, 2, -2)", sign=True, row=True, group=True,
    groups='("K_pt",)', params='("k_pt", "E_B", "b", "H", "d", "theta0")',
    description='"torsional spring at the scale base, ½k_pt(θ−θ0)²/d"', required_keys="()",
    engaged="True")


def torsion_spring(where, **change) -> Overlay:
    """A copy of the model with a torsional spring at the scale base added, ½k_pt(θ − θ0)²
    per scale: a stored effect with a new constant k_pt and a group K_pt (``change``:
    pieces that differ from the complete change; ``engaged="False"`` makes it act on
    both sides of zero, as the spring of an always-attached scale would)."""
    c = {**COMPLETE, **change}
    ov = Overlay(where)
    if c["row"]:
        ov.add_param(f'''Param("k_pt", "k_pt", {c["meaning"]}, {c["unit"]}, 0.0, {c["upper"]},
                           lower_open=False, upper_open=False, default={c["default"]},
                           table={c["table"]})''',
                     dims=c["dims"], sign="_NONNEGATIVE" if c["sign"] else None)
        constant = "from ..symbols import k_pt"
    else:  # the constant made where it is used, with no row in the table
        constant = 'k_pt = sp.Symbol("k_pt", nonnegative=True)'
    ov.append("scalebeam_sym/model/energies.py", f'''
        def planted_torsion_energy() -> sp.Expr:
            """A torsional spring at each scale base, ½k_pt(θ − θ0)² per scale, per length."""
            {constant}

            return k_pt * (theta - theta0) ** 2 / (2 * d)
        ''')
    if c["group"]:
        ov.append(GROUPS_PY, '''
            from ..symbols import b, k_pt  # noqa: E402

            K_pt = sp.Symbol("K_pt", nonnegative=True)
            GROUPS["K_pt"] = Group(K_pt, 12 * k_pt * d / (E_B * b * H**3),
                                  "torsion prefactor k_pt d/(E_B I_B)", "1", k_pt)
            ''')
    ov.add_effect(f'''Effect("planted_torsion", energies.planted_torsion_energy, "stored", {c["engaged"]},
                         {c["params"]}, {c["groups"]}, ("scales",),
                         description={c["description"]}, required_keys={c["required_keys"]})''')
    return ov
