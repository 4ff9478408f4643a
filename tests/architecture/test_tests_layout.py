"""The tests mirror the layout: every test module lives in a folder named for the layer it
proves, or in one of the cross-cutting folders, so the layout does not drift.

A layer folder is named for a subpackage of the library (``tests/sweeps/`` for
``scalebeam_sym/sweeps/``), read from the source tree, so a new layer is allowed without
editing this file.  Derive's tests are in ``generation/`` and the paper check's in
``paper/``: a test folder never takes the name of a top-level package (it would shadow
it for imports).  The shared helpers (conftest, model_overlay, samples) stay in
``tests/`` itself, beside no test module.  Basenames are unique across folders (the test
folders are not packages, so pytest imports each module by its basename).
"""
import tomllib
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TESTS = ROOT / "tests"
LIB = ROOT / "scalebeam_sym"
#: folders for what is not a subpackage of the library
OTHER_FOLDERS = {
    "generation": "derive (python -m derive) and the committed generated/",
    "paper": "the paper check and the published data",
    "faults": "fault injection across the layers (test_faults_*)",
    "architecture": "rules over the whole source: layers, one place per idea, load kinds, this",
    "examples": "the scripts in examples/, run as a user runs them",
}


def layer_folders(lib: Path = LIB) -> set[str]:
    """The library's subpackages: each is a layer with its own test folder."""
    return {p.parent.name for p in lib.glob("*/__init__.py")}


def top_level_packages(root: Path = ROOT) -> set[str]:
    """Names importable at the top: the installed packages and the checkout's folders."""
    names = {p.parent.name for p in root.glob("*/__init__.py")}
    pyproject = root / "pyproject.toml"
    if pyproject.is_file():
        setup = tomllib.loads(pyproject.read_text("utf-8")).get("tool", {}).get("setuptools", {})
        names |= {name.split(".")[0] for name in setup.get("packages", [])}
    return names


def is_test_module(path: Path) -> bool:
    """pytest's default python_files: test_*.py and *_test.py."""
    return path.suffix == ".py" and (path.name.startswith("test_") or path.stem.endswith("_test"))


def misplaced(tests: Path, allowed: set[str], forbidden: set[str] = frozenset()) -> list[str]:
    """Every breach of the layout under ``tests``, one line each (empty when it holds)."""
    problems, seen = [], defaultdict(list)
    for path in sorted(tests.rglob("*.py")):
        rel = path.relative_to(tests)
        if "__pycache__" in rel.parts or not is_test_module(path):
            continue
        seen[path.name].append(rel.as_posix())
        if len(rel.parts) == 1:
            problems.append(f"{rel.as_posix()}: a test module directly in tests/, not in a folder")
        elif len(rel.parts) > 2:
            problems.append(f"{rel.as_posix()}: nested below its folder")
        elif rel.parts[0] not in allowed:
            problems.append(f"{rel.as_posix()}: {rel.parts[0]!r} is neither a layer nor a "
                            f"cross-cutting folder")
    for folder in sorted(p.name for p in tests.iterdir() if p.is_dir()):
        if folder in forbidden:
            problems.append(f"{folder}/: named like a top-level package")
    for name, where in sorted(seen.items()):
        if len(where) > 1:
            problems.append(f"{name}: the same basename in {', '.join(where)}")
    return problems


def test_other_folders_do_not_shadow_a_layer_or_a_package():
    assert not set(OTHER_FOLDERS) & layer_folders()
    assert not set(OTHER_FOLDERS) & top_level_packages()
    assert {"model", "sweeps", "cli"} <= layer_folders()
    assert {"scalebeam_sym", "derive", "paper_check"} <= top_level_packages()


def test_every_test_module_is_in_a_folder_named_for_its_layer():
    allowed = layer_folders() | set(OTHER_FOLDERS)
    assert misplaced(TESTS, allowed, top_level_packages()) == []


def test_the_scanner_catches_a_planted_module(tmp_path):
    allowed = {"model", "sweeps", "faults"}
    for rel in ("conftest.py", "samples.py", "model/test_a.py", "sweeps/test_b.py",
                "faults/helper.py"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("")
    assert misplaced(tmp_path, allowed) == []

    for rel in ("test_x.py", "misc/test_c.py", "sweeps/deep/test_d.py", "faults/test_a.py",
                "derive/test_e.py", "misc/chunk_test.py"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("")
    found = misplaced(tmp_path, allowed | {"derive"}, forbidden={"derive"})
    assert found == [
        "misc/chunk_test.py: 'misc' is neither a layer nor a cross-cutting folder",
        "misc/test_c.py: 'misc' is neither a layer nor a cross-cutting folder",
        "sweeps/deep/test_d.py: nested below its folder",
        "test_x.py: a test module directly in tests/, not in a folder",
        "derive/: named like a top-level package",
        "test_a.py: the same basename in faults/test_a.py, model/test_a.py",
    ]


def imports_of_test_modules(tests: Path) -> list[str]:
    """Test modules that import another test module: such an import resolves only when
    pytest happens to have put the other's folder on the path (the whole suite), so the
    folder alone, or one file, fails to collect.  Shared pieces live in helper modules."""
    import ast

    found = []
    for path in sorted(tests.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) and
                     not node.level else [])
            found += [f"{path.relative_to(tests).as_posix()}: imports {n}" for n in names
                      if n.split(".")[-1].startswith("test_")]
    return found


def test_no_test_module_imports_another():
    assert imports_of_test_modules(TESTS) == []


def test_the_import_scan_catches_a_planted_import(tmp_path):
    (tmp_path / "cli").mkdir()
    (tmp_path / "cli" / "test_a.py").write_text("from test_bench import TINY\nimport os\n")
    (tmp_path / "cli" / "test_b.py").write_text("from bench_config import TINY\n")
    assert imports_of_test_modules(tmp_path) == ["cli/test_a.py: imports test_bench"]


def _defined_twice(path: Path) -> list[str]:
    """Top-level functions and classes a module defines more than once (the later one
    silently replaces the earlier, and its callers call the wrong one)."""
    import ast
    from collections import Counter

    tree = ast.parse(path.read_text("utf-8"))
    names = Counter(n.name for n in tree.body
                    if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)))
    return sorted(n for n, c in names.items() if c > 1)


def test_no_module_defines_a_name_twice():
    roots = [TESTS, LIB, ROOT / "derive", ROOT / "paper_check", ROOT / "examples"]
    twice = {str(p.relative_to(ROOT)): names for r in roots for p in sorted(r.rglob("*.py"))
             if (names := _defined_twice(p))}
    assert twice == {}


def test_a_name_defined_twice_is_found(tmp_path):
    module = tmp_path / "m.py"
    module.write_text("def f():\n    return 1\n\n\ndef g():\n    pass\n\n\ndef f():\n    return 2\n")
    assert _defined_twice(module) == ["f"]
