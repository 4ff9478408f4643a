"""docs/scenes.md is generated from the scene keys (scalebeam_sym.scene.keys_doc) and must
equal what the code generates now, as derive's check holds generated/."""
import dataclasses
import sys
from pathlib import Path

from scalebeam_sym.scene import keys_doc
from scalebeam_sym.scene.keys import KEYS

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenes.md"


def test_docs_scenes_md_is_fresh():
    problem = keys_doc.stale(DOC)
    assert problem is None, problem


def test_every_key_has_its_row():
    text = keys_doc.keys_markdown()
    for k in KEYS.values():
        row = next(line for line in text.splitlines() if line.startswith(f"| `{k.name}` |"))
        assert k.unit in row and k.meaning.replace("|", "\\|") in row, row


def test_a_planted_change_is_caught(tmp_path):
    doc = tmp_path / "scenes.md"
    assert keys_doc.main([str(doc)]) == 0
    assert keys_doc.stale(doc) is None
    # the file edited by hand: a default changed
    text = doc.read_text("utf-8")
    planted = text.replace("| 340000 |", "| 340001 |", 1)
    assert planted != text
    doc.write_text(planted, "utf-8")
    assert "differs from the scene keys" in keys_doc.stale(doc)
    # the code changed: a key's default and a new key both change the page
    e_b = KEYS["beam.E_B"]
    changed = dict(KEYS, **{"beam.E_B": dataclasses.replace(e_b, default=1.0)})
    assert keys_doc.keys_markdown(changed) != keys_doc.keys_markdown()
    extra = dict(KEYS, **{"beam.extra": dataclasses.replace(e_b, name="extra")})
    assert "| `extra` |" in keys_doc.keys_markdown(extra)
    # a missing file is not fresh
    assert "is missing" in keys_doc.stale(tmp_path / "none.md")


def test_the_generator_imports_no_sympy():
    import subprocess

    code = ("import sys; from scalebeam_sym.scene.keys_doc import keys_markdown; "
            "keys_markdown(); print('sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
