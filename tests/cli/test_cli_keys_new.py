"""scalebeam keys and scalebeam new: each is one call of the library (the output equals
sb.keys / keys_text and sb.scene_template), a refused input is one line with exit 2, an
unwritable file exit 3, and a failed write leaves nothing behind."""
from __future__ import annotations

import json

import pytest

import scalebeam_sym as sb
from scalebeam_sym.analysis.run import run
from scalebeam_sym.cli.app import main
from scalebeam_sym.loads import KINDS
from scalebeam_sym.results import transaction
from scalebeam_sym.scene.keys import KEYS, TABLES
from scalebeam_sym.scene.keys_doc import keys_text
from scalebeam_sym.scene.scene import load_scene

KIND_NAMES = [cls.kind for cls in KINDS]
#: the same, a load whose points are ring-downs (costly) in the slow run only
KIND_PARAMS = [pytest.param(cls.kind, marks=[pytest.mark.slow] if cls.pointwise else [])
               for cls in KINDS]


def _run(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def _one_line(err: str) -> str:
    assert err.startswith("scalebeam: error: ") and err.count("\n") == 1, err
    return err


# ----------------------------------------------------------------------- keys
def test_keys_lists_every_key_once_with_its_unit(capsys):
    rc, out, err = _run(capsys, ["keys"])
    assert rc == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].split()[:2] == ["key", "unit"]
    paths = [line.split()[0] for line in lines[1:]]
    assert sorted(paths) == sorted(KEYS)
    for line in lines[1:]:
        path, unit = line.split()[:2]
        assert KEYS[path].unit.startswith(unit), line  # "Pa s" is two words


def test_keys_json_round_trip_equals_the_library(capsys):
    rc, out, _ = _run(capsys, ["keys", "--json"])
    assert rc == 0
    rows = json.loads(out)
    assert rows == json.loads(json.dumps(sb.keys()))
    assert [r["path"] for r in rows] == [r["path"] for r in sb.keys()]
    assert {r["path"] for r in rows} == set(KEYS)


@pytest.mark.parametrize("table", [*TABLES, ""])
def test_keys_of_one_table_equal_the_library(capsys, table):
    rc, out, _ = _run(capsys, ["keys", table])
    assert rc == 0 and out == keys_text(table) + "\n"
    rc, out, _ = _run(capsys, ["keys", table, "--json"])
    assert json.loads(out) == sb.keys(table) and {r["table"] for r in sb.keys(table)} == {table}


def test_keys_text_equals_the_library(capsys):
    assert _run(capsys, ["keys"])[1] == keys_text() + "\n"


def test_an_unknown_table_is_one_line_exit_2_naming_the_tables(capsys):
    rc, out, err = _run(capsys, ["keys", "nope"])
    assert rc == 2 and out == ""
    line = _one_line(err)
    assert "'nope'" in line and all(t in line for t in TABLES)


# ----------------------------------------------------------------------- new
@pytest.mark.parametrize("kind", KIND_PARAMS)
def test_new_writes_a_scene_that_runs_for_every_load(kind, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    rc, out, err = _run(capsys, ["new", "beam", "--load", kind])
    assert rc == 0 and err == "" and out == "beam.toml\n"
    text = (tmp_path / "beam.toml").read_text("utf-8")
    assert text == sb.scene_template(load=kind)  # the command is one call of the library
    scene = load_scene(tmp_path / "beam.toml")
    assert scene.load == kind
    assert run(scene, backend="numpy").scalars["converged"]


def test_new_takes_a_toml_path_and_defaults_to_the_default_load(tmp_path, capsys):
    target = tmp_path / "sub" / "my.toml"
    rc, out, _ = _run(capsys, ["new", str(target)])
    assert rc == 0 and out == f"{target}\n"
    assert target.read_text("utf-8") == sb.scene_template()


def test_new_refuses_to_overwrite_without_force(tmp_path, capsys):
    target = tmp_path / "beam.toml"
    target.write_text("mine", "utf-8")
    rc, out, err = _run(capsys, ["new", str(tmp_path / "beam")])
    assert rc == 2 and out == ""
    assert "exists" in _one_line(err) and "--force" in err
    assert target.read_text("utf-8") == "mine"
    rc, _, err = _run(capsys, ["new", str(target), "--load", KIND_NAMES[-1], "--force"])
    assert rc == 0 and err == ""
    assert target.read_text("utf-8") == sb.scene_template(KIND_NAMES[-1])


def test_a_failed_write_leaves_no_file(tmp_path, monkeypatch, capsys):
    """The disk fills half-way through the file: exit 3, no partial file, no temporary,
    and a file --force was replacing is kept as it was."""
    real = transaction._write_all

    def half_then_full(fd, chunk):
        real(fd, chunk[:len(chunk) // 2])
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(transaction, "_write_all", half_then_full)
    target = tmp_path / "beam.toml"
    rc, out, err = _run(capsys, ["new", str(target)])
    assert rc == 3 and out == "" and "No space left" in _one_line(err)
    assert list(tmp_path.iterdir()) == []
    target.write_text("mine", "utf-8")
    rc, _, err = _run(capsys, ["new", str(target), "--force"])
    assert rc == 3 and _one_line(err)
    assert target.read_text("utf-8") == "mine"
    assert [p.name for p in tmp_path.iterdir()] == ["beam.toml"]


def test_an_unwritable_directory_is_exit_3(tmp_path, capsys):
    (tmp_path / "file").write_text("", "utf-8")
    rc, out, err = _run(capsys, ["new", str(tmp_path / "file" / "beam")])
    assert rc == 3 and out == ""
    assert "file" in _one_line(err)
    assert (tmp_path / "file").read_text("utf-8") == ""


def test_an_unknown_load_is_refused_by_the_parser(capsys):
    rc, _, err = _run(capsys, ["new", "beam", "--load", "nope"])
    assert rc == 2 and "nope" in _one_line(err)
