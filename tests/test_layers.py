"""Layers import downward: the model at the bottom, the numerics on the registry, the
tools (commands, benchmark, paper check) and the CLI on top.  Imports inside functions
count the same as those at the top of a module."""
import ast
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LIB = ROOT / "scalebeam_sym"
#: the project's other top-level packages, as the library would import them
OTHERS = {"derive", "scalebeam_derive", "paper_check", "generated"}


def _unit(path: Path, root: Path) -> str:
    """The library's unit a file belongs to: its subpackage, or its module's name."""
    rel = path.relative_to(root / "scalebeam_sym").parts
    return rel[0] if len(rel) > 1 else rel[0][:-3]


def _imported(path: Path, node: ast.AST, root: Path) -> list[str]:
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if not isinstance(node, ast.ImportFrom):
        return []
    if node.level:  # relative: from the file's package, one level up per extra dot
        package = list(path.relative_to(root).parts[:-1])
        base = package[:len(package) - (node.level - 1)]
        module = ".".join(base + ([node.module] if node.module else []))
    else:
        module = node.module or ""
    return [module] + [f"{module}.{a.name}" for a in node.names]


def import_graph(files, root: Path = ROOT) -> dict[str, set[str]]:
    """unit → the library units and other project packages it imports (the files are
    under ``root``/scalebeam_sym)."""
    graph: dict[str, set[str]] = defaultdict(set)
    for path in files:
        src = _unit(path, root)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            for name in _imported(path, node, root):
                parts = name.split(".")
                if parts[0] == "scalebeam_sym" and len(parts) > 1 and parts[1] != src:
                    graph[src].add(parts[1])
                elif parts[0] in OTHERS:
                    graph[src].add(parts[0])
    return graph


GRAPH = import_graph(sorted(LIB.rglob("*.py")))


def importers(unit: str) -> set[str]:
    return {src for src, dst in GRAPH.items() if unit in dst}


def test_the_graph_sees_relative_and_function_level_imports(tmp_path):
    pkg = tmp_path / "scalebeam_sym" / "numerics"
    pkg.mkdir(parents=True)
    (pkg / "x.py").write_text("from ..scene import Scene\n"
                              "def f():\n    from ..commands import sweep\n"
                              "    import paper_check.claims\n")
    assert import_graph([pkg / "x.py"], tmp_path) == {
        "numerics": {"scene", "commands", "paper_check"}}
    assert len(GRAPH) > 30 and "numerics" in GRAPH  # the real tree was read


def test_the_model_stands_on_errors_and_symbols_alone():
    assert GRAPH["model"] <= {"errors", "symbols"}, GRAPH["model"]


def test_only_the_references_a_user_law_and_the_bench_cases_import_the_model():
    # the 50-digit references, a user's law derived on demand, and the benchmark's cases;
    # the numerics read the registry and the manifest instead
    assert importers("model") <= {"reference", "custom_laws", "benchmark"}, importers("model")


def test_the_cli_and_the_tools_are_imported_from_above_only():
    assert importers("cli") == {"__main__"}
    assert importers("commands") <= {"cli"}
    for tool in ("benchmark", "paper_check"):
        assert importers(tool) <= {"commands"}, (tool, importers(tool))


def test_derive_is_reached_only_for_a_user_law_and_the_commands():
    for name in ("derive", "scalebeam_derive"):
        assert importers(name) <= {"custom_laws", "commands"}, (name, importers(name))


TOOLS = {"__main__", "cli", "commands", "benchmark", "paper_check"}
#: figures and printed reports: used by the tools, never by the computing below them
PRESENTATION = {"plots", "plots_damping", "plots_design", "plots_fit", "plots_sensitivity",
                "vibration_output"}


def test_the_computing_never_reaches_up_to_the_tools_or_the_figures():
    for unit, deps in GRAPH.items():
        if unit in TOOLS:
            continue
        assert not deps & TOOLS, (unit, deps & TOOLS)
        if unit not in PRESENTATION:
            assert not deps & PRESENTATION, (unit, deps & PRESENTATION)
