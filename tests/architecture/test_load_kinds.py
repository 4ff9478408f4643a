"""Loads are classes: nothing outside ``scalebeam_sym/loads/`` compares a load's name, and
a new load kind is one module plus its registration.

The scanner reads the load kinds from the registration (``loads.LOADS``), walks the AST
of the library, the paper check and derive, and flags comparisons with a kind, ``in``
tests against literal kinds, subscripts by a literal kind and dict literals keyed by
kinds.  It is checked on planted code first.  The toy load (a ramp up and back down) is
added in a copy of the package, with no other file edited, and then runs, sweeps and
reports from Python and from the CLI.
"""
from __future__ import annotations

import ast
import json
from pathlib import Path

import pytest

from scalebeam_sym.loads import LOADS

from model_overlay import Overlay

ROOT = Path(__file__).resolve().parents[2]
KINDS = set(LOADS)
SCANNED = ("scalebeam_sym", "paper_check", "derive")


def _is_kind(node: ast.AST) -> bool:
    return isinstance(node, ast.Constant) and node.value in KINDS


def kind_uses(source: str) -> list[int]:
    """Lines where code compares, tests membership, indexes or keys by a literal kind."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Compare):
            parts = [node.left, *node.comparators]
            for op, right in zip(node.ops, node.comparators):
                if isinstance(op, (ast.Eq, ast.NotEq, ast.Is, ast.IsNot)) and (
                        any(_is_kind(p) for p in parts)):
                    lines.append(node.lineno)
                elif isinstance(op, (ast.In, ast.NotIn)) and (
                        isinstance(right, (ast.Tuple, ast.List, ast.Set)) and
                        any(_is_kind(e) for e in right.elts)):
                    lines.append(node.lineno)
        elif isinstance(node, ast.Subscript) and _is_kind(node.slice):
            lines.append(node.lineno)
        elif isinstance(node, ast.Dict) and any(k is not None and _is_kind(k)
                                                for k in node.keys):
            lines.append(node.lineno)
    return sorted(set(lines))


def test_the_scanner_finds_planted_comparisons():
    planted = ("if scene.load == 'sine':\n    pass\n"
               "x = kind != 'ramp'\n"
               "y = load in ('free', 'other')\n"
               "z = TABLE['ramp']\n"
               "w = {'sine': 1}\n"
               "ok = load.kind\n"
               "ok2 = f(kind='ramp')\n"
               "ok3 = 'a ramp or sine load'\n")
    assert kind_uses(planted) == [1, 3, 4, 5, 6]


def test_no_load_kind_is_compared_outside_loads():
    found = []
    for top in SCANNED:
        for path in sorted((ROOT / top).rglob("*.py")):
            rel = path.relative_to(ROOT)
            if rel.parts[:2] == ("scalebeam_sym", "loads"):
                continue
            found += [f"{rel}:{n}" for n in kind_uses(path.read_text("utf-8"))]
    assert found == []


def test_every_load_declares_what_the_layers_ask():
    for kind, load in LOADS.items():
        assert load.kind == kind
        assert load.end_key.startswith("load.") and load.end_name
        assert all(k.table == "load" for k in load.keys)
        assert load.figure and load.files


TOY = '''
"""A toy load for the test: a ramp up to psi_top and back down at the same rate."""
from __future__ import annotations

from typing import Any, ClassVar, Mapping

import numpy as np

from ..numerics import energy as en
from ..results.schema import BOTH, Quantity, Schema
from ..symbols import Key
from .base import Load, assemble, moment_parts

#: its named results: the run's scalars and the sweep's columns in declaration order
SCHEMA = Schema((
    Quantity("U_el", meaning="elastic energy stored at psi_top"),
    Quantity("W_D", meaning="energy dissipated up and down", error=BOTH),
))


class UpDownLoad(Load):
    kind: ClassVar[str] = "updown"
    meaning: ClassVar[str] = "up to psi_top at psidot and back down"
    keys: ClassVar[tuple[Key, ...]] = (
        Key("load", "psi_top", "float", unit="rad", lower=0.0,
            meaning="turning curvature (default 0.9/eta)"),)
    rate_key: ClassVar[str] = "load.psidot"
    end_key: ClassVar[str] = "load.psi_top"
    figure: ClassVar[str] = "moment_vs_psi"
    schema: ClassVar[Schema] = SCHEMA

    def peak_rate(self, vals, natural_frequency):
        return np.abs(np.asarray(vals.get("psidot", 1.0), float))

    def _energies(self, scene, v, backend):
        # each stroke dissipates the same for a film odd in the rate
        return en.ramp(scene.model_effects, {**v, "psidot": v.get("psidot", 1.0)},
                       v["psi_top"], rtol=scene.rtol, backend=backend)

    def _values(self, e, num):
        out = SCHEMA.values().set("U_el", num(e.U_el))
        out.set("W_D", 2 * num(e.W_D), error=2 * num(e.W_D_error))
        return out.judge(converged=num(e.converged))

    def run(self, scene, v, backend):
        e = self._energies(scene, v, backend)
        rate = v.get("psidot", 1.0)
        up = np.linspace(0.0, v["psi_top"], scene.points)
        psi = np.concatenate([up, up[::-1]])
        pdot = np.concatenate([np.full(up.size, rate), np.full(up.size, -rate)])
        curves = {"psi": psi, **moment_parts(scene, psi, pdot, {**v, "psidot": pdot},
                                             backend)}
        scalars = SCHEMA.nested(self._values(e, float).judge(error_estimate=0.0))
        scalars["converged"] = bool(scalars["converged"])
        load = {"kind": self.kind, "psi_top": v["psi_top"], "psidot": rate}
        return assemble(scene, v, load, curves, scalars, [], backend)

    def batch(self, scene, v, shape, backend):
        e = self._energies(scene, v, backend)
        out = self._values(e, np.asarray)
        out.set("U_el", np.broadcast_to(out.value["U_el"], shape))
        return {**SCHEMA.flat(out), "_stats": dict(e.stats)}
'''


@pytest.fixture(scope="module")
def toy(tmp_path_factory):
    ov = Overlay(tmp_path_factory.mktemp("toy_load"))
    (ov.root / "scalebeam_sym" / "loads" / "updown.py").write_text(TOY, "utf-8")
    ov.replace("scalebeam_sym/loads/__init__.py", "from .sine import SineLoad\n",
               "from .sine import SineLoad\nfrom .updown import UpDownLoad\n")
    ov.replace("scalebeam_sym/loads/__init__.py",
               "(RampLoad, SineLoad, FreeLoad, ForcedLoad)",
               "(RampLoad, SineLoad, FreeLoad, ForcedLoad, UpDownLoad)")
    (ov.root / "toy.toml").write_text('[load]\nkind = "updown"\npsidot = 2.0\n'
                                      'psi_top = 0.15\n', "utf-8")
    return ov


def test_a_new_load_runs_sweeps_and_reports_with_no_other_edit(toy):
    out = toy.run_json('''
        import json
        import numpy as np
        from scalebeam_sym.analysis.run import run
        from scalebeam_sym.scene.scene import load_scene
        from scalebeam_sym.sweeps.driver import sweep

        toy = load_scene("toy.toml")
        ramp = load_scene({"load": {"kind": "ramp", "psidot": 2.0, "psi_end": 0.15}})
        r, q = run(toy, backend="numpy"), run(ramp, backend="numpy")
        s = sweep(toy, {"psidot": [1.0, 2.0]}, backend="numpy", workers=1)
        print(json.dumps({"W": r.scalars["W_D"], "W_ramp": q.scalars["W_D"],
                          "U": r.scalars["U_el"], "U_ramp": q.scalars["U_el"],
                          "sweep_W": np.asarray(s.results["W_D"]).tolist(),
                          "columns": list(s.results), "units": s.units,
                          "kind": r.to_dict()["load"]["kind"],
                          "used": sorted(toy.used), "samples": len(r.curves["psi"])}))
        ''')
    assert out["kind"] == "updown"
    assert out["W"] == 2 * out["W_ramp"] and out["U"] == out["U_ramp"]
    assert out["sweep_W"][1] == out["W"]
    # the sweep's columns and their units come from the toy's own schema
    assert out["columns"] == ["U_el", "W_D", "W_D_error", "converged"]
    assert out["units"] == {"psidot": "rad/s", "U_el": "1", "W_D": "1", "W_D_error": "1",
                            "converged": "1"}
    # W_D of a Newtonian film is linear in the rate: half the rate, half the work
    assert out["sweep_W"][0] == pytest.approx(out["W"] / 2, rel=1e-9)
    assert "load.psi_top" in out["used"] and "load.psidot" in out["used"]
    assert out["samples"] == 400  # up and down, 200 points each


@pytest.mark.slow
def test_a_new_load_goes_through_the_cli(toy):
    proc = toy._run("-m", "scalebeam_sym", "run", "toy.toml", "--json", "--backend",
                    "numpy")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert json.loads(proc.stdout)["load"]["kind"] == "updown"
    proc = toy._run("-m", "scalebeam_sym", "run", "toy.toml", "--backend", "numpy",
                    "--out", "res")  # relative to the copy, where the command runs
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert {p.name for p in (toy.root / "res").iterdir()} >= {"toy.json", "toy.csv",
                                                              "toy.png"}
    proc = toy._run("-m", "scalebeam_sym", "sweep", "toy.toml", "--vary",
                    "psidot=1:2:3", "--json", "--backend", "numpy")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert len(json.loads(proc.stdout)["results"]["W_D"]) == 3
    (toy.root / "bad.toml").write_text('[load]\nkind = "updwn"\n', "utf-8")
    bad = toy._run("-m", "scalebeam_sym", "run", "bad.toml", "--backend", "numpy")
    assert bad.returncode == 2 and "'updown'" in bad.stderr, bad.stderr
