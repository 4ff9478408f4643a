"""A new scene's template (scalebeam_sym.scene.template) and the rows of the scene keys
(scalebeam_sym.scene.keys_doc.key_rows): every key once, and a template that runs as it is
for every load kind."""
from __future__ import annotations

import re
import tomllib

import numpy as np
import pytest

from scalebeam_sym.analysis.run import run
from scalebeam_sym.errors import InputError
from scalebeam_sym.loads import KINDS, LOADS
from scalebeam_sym.scene.keys import KEYS, TABLES
from scalebeam_sym.scene.keys_doc import key_rows, keys_text
from scalebeam_sym.scene.scene import load_scene
from scalebeam_sym.scene.template import scene_template


def test_the_rows_list_every_key_once_with_its_unit():
    rows = key_rows()
    assert [r["path"] for r in rows] == sorted(KEYS, key=[r["path"] for r in rows].index)
    assert sorted(r["path"] for r in rows) == sorted(KEYS)
    for r in rows:
        assert r["unit"] == KEYS[r["path"]].unit and r["meaning"] == KEYS[r["path"]].meaning


def test_one_table_and_an_unknown_one():
    for table in TABLES:
        assert {r["path"] for r in key_rows(table)} == {
            p for p, k in KEYS.items() if k.table == table}
    assert {r["path"] for r in key_rows("")} == {p for p, k in KEYS.items() if not k.table}
    with pytest.raises(InputError) as e:
        key_rows("nope")
    assert e.value.key == "table" and e.value.value == "nope"
    assert all(t in e.value.valid for t in TABLES) and "\n" not in str(e.value)


def test_the_text_table_is_aligned_one_key_a_line():
    lines = keys_text().splitlines()
    assert len(lines) == len(KEYS) + 1
    col = lines[0].index("unit")
    assert all(line[col - 2:col] == "  " for line in lines)


@pytest.mark.parametrize("kind", [pytest.param(cls.kind, marks=[pytest.mark.slow]
                                                if cls.pointwise else []) for cls in KINDS])
def test_the_template_runs_unchanged_for_every_load_kind(kind):
    text = scene_template(kind)
    raw = tomllib.loads(text)
    assert raw["load"]["kind"] == kind
    # set: the kind and the required keys; everything else is a comment
    assert set(raw["load"]) == {"kind", *(k.partition(".")[2] for k in LOADS[kind].required)}
    assert all(not raw.get(t) for t in TABLES if t != "load")
    scene = load_scene(text)
    assert scene.load == kind
    res = run(scene, backend="numpy")
    assert res.scalars["converged"]


@pytest.mark.parametrize("kind", [cls.kind for cls in KINDS])
def test_the_template_comments_every_key_it_lists_with_unit_and_range(kind):
    text = re.sub(r"\n#   ", " ", scene_template(kind))  # a meaning's lines joined
    for t in TABLES:
        assert f"\n[{t}]\n" in text
    others = {k.path for ld in LOADS.values() if ld.kind != kind for k in ld.keys} - {
        k.path for k in LOADS[kind].keys}
    for path, k in KEYS.items():
        if path in others:
            assert f"# {k.name} = " not in text.split("[load]")[1]
            continue
        assert f"\n# {k.name} = " in text or f"\n{k.name} = " in text, path
        assert f"(unit {k.unit}; valid {key_rows()[list(KEYS).index(path)]['range']})" in text


def test_an_unknown_load_is_refused_naming_the_kinds():
    with pytest.raises(InputError) as e:
        scene_template("nope")
    assert all(k in e.value.valid for k in LOADS) and "\n" not in str(e.value)


def test_every_required_key_has_an_example_in_range():
    for load in LOADS.values():
        for k in load.required:
            # a number, or each end of a [lower, upper] range
            assert bool(np.all(KEYS[k].contains(np.asarray(load.example[k], float)))), \
                (load.kind, k)
