"""One place per idea: outside the model, no code names an effect or a fluid.

The names come from the registry (what the model declares), so an effect added to the
model is covered without editing this file.  The scene's table names ("scales",
"fluid") are the scene format's, shared with tokens by design, and stay allowed; the
benchmark and paper_check pick the paper's cases by name, as data, like the scenes.
"""
import ast
import re
from pathlib import Path

from scalebeam_sym.evaluators import registry
from scalebeam_sym.scene.keys import TABLES

ROOT = Path(__file__).resolve().parents[2]
#: where the rule holds: the library outside its model and its benchmark, and derive
CHECKED = [p for p in sorted((ROOT / "scalebeam_sym").rglob("*.py"))
           if not {"model", "benchmark"} & set(p.relative_to(ROOT / "scalebeam_sym").parts)]
DERIVE = sorted((ROOT / "derive").rglob("*.py"))


def _built_in() -> list[dict]:
    """The model's own effects, as the committed manifest lists them (not the laws that
    other tests of this session registered)."""
    return registry.model_section()["effects"]


def _variants() -> set[str]:
    return {row["variant"] for row in _built_in() if row["variant"]}


def _names() -> set[str]:
    """Every effect, token and fluid variant name of the model, less the scene's table
    names."""
    rows = _built_in()
    names = {row["name"] for row in rows} | {row["token"] for row in rows} | _variants()
    return names - set(TABLES)


def _prose_pattern(names: set[str]) -> re.Pattern:
    """The names that are not plain words (a variant, a compound name) in any spelling:
    "kelvin_voigt", "Kelvin-Voigt", "kelvin voigt"; "Carreau"."""
    words = {n for n in names if "_" in n} | _variants()
    alt = "|".join(sorted(re.escape(w).replace("_", "[_\\- ]") for w in words))
    return re.compile(rf"\b({alt})\b", re.IGNORECASE)


def literal_names(source: str, names: set[str]) -> list[tuple[int, str]]:
    """(line, name) of every string literal of ``source`` that is one of ``names``."""
    return [(node.lineno, node.value) for node in ast.walk(ast.parse(source))
            if isinstance(node, ast.Constant) and isinstance(node.value, str)
            and node.value in names]


def test_the_checks_see_what_they_look_for():
    names = _names()
    variant = sorted(_variants())[0]
    compound = next(n for n in names if "_" in n)
    src = f"def f(fluid):\n    if fluid == {variant!r}:\n        return {compound!r}\n"
    assert literal_names(src, names) == [(2, variant), (3, compound)]
    prose = _prose_pattern(names)
    assert prose.search(f"# a {variant.capitalize()} film")
    assert prose.search(f"a {compound.replace('_', '-').title()} term")
    assert not prose.search("the scales and the fluid table; a beam bending")
    assert len(CHECKED) > 40 and DERIVE  # the trees are where this test looks


def test_no_code_outside_the_model_names_an_effect_or_a_fluid():
    names = _names()
    found = [f"{p.relative_to(ROOT)}:{line}: {name!r}" for p in CHECKED + DERIVE
             for line, name in literal_names(p.read_text(encoding="utf-8"), names)]
    assert not found, "named outside the model (read the registry instead):\n" + "\n".join(
        found)


def test_no_docstring_or_comment_outside_the_model_names_a_fluid():
    prose = _prose_pattern(_names())
    found = [f"{p.relative_to(ROOT)}:{i}: {line.strip()}" for p in CHECKED + DERIVE
             for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
             if prose.search(line)]
    assert not found, "named outside the model:\n" + "\n".join(found)
