"""Layers import downward, one package per layer, and no two modules import each other.

The graph is read from the AST of every library file, with relative and function-level
imports counted the same as those at the top of a module.  Each subpackage of the library
is a layer with a rank (:data:`LAYERS`); a module may import its own layer and the layers
below it, never one above.  Module-level cycles are refused everywhere, within a layer too.
"""
import ast
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LIB = ROOT / "scalebeam_sym"
#: the project's other top-level packages, as the library imports them
OTHERS = {"derive": "derive", "scalebeam_derive": "derive", "paper_check": "paper_check",
          "scalebeam_generated": "generated", "generated": "generated"}

#: the layers from the bottom up; a unit of a row may import the rows at or below its own
LAYERS = [
    {"errors", "symbols", "package_files", "input_files"},
    {"model"},
    {"generated", "derive", "evaluators"},
    {"numerics"},
    {"results"},
    {"loads"},
    {"scene"},
    {"analysis"},
    {"sweeps"},
    {"studies"},
    {"plot"},
    {"benchmark", "paper_check"},
    {"cli"},
    {"__init__", "__main__"},
]
RANK = {u: k for k, units in enumerate(LAYERS) for u in units}


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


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
    """module → the library modules and other project packages it imports (the files are
    under ``root``/scalebeam_sym); a name resolves to the longest module it names."""
    files = list(files)
    modules = {_module_name(p, root) for p in files}
    graph: dict[str, set[str]] = defaultdict(set)
    for path in files:
        src = _module_name(path, root)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            for name in _imported(path, node, root):
                top = name.split(".")[0]
                if top in OTHERS:
                    graph[src].add(OTHERS[top])
                    continue
                if top != "scalebeam_sym":
                    continue
                while name and name not in modules:
                    name = name.rpartition(".")[0]
                # a package's own modules importing the package itself are not an edge
                if name and name != src and not src.startswith(name + "."):
                    graph[src].add(name)
    return graph


def unit(module: str) -> str:
    """The layer unit of a module: its subpackage of the library, or the top module's name,
    or the other project package it is."""
    parts = module.split(".")
    if parts[0] != "scalebeam_sym":
        return parts[0]
    return parts[1] if len(parts) > 1 else "__init__"


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def upward(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    """Imports of a module from a layer above its own."""
    return sorted((m, d) for m, deps in graph.items() for d in deps
                  if RANK[unit(d)] > RANK[unit(m)])


GRAPH = import_graph(sorted(LIB.rglob("*.py")))


def importers(target: str) -> set[str]:
    """The units importing the unit ``target`` (other than itself)."""
    return {unit(m) for m, deps in GRAPH.items() for d in deps
            if unit(d) == target and unit(m) != target}


def test_the_graph_sees_relative_and_function_level_imports(tmp_path):
    pkg = tmp_path / "scalebeam_sym" / "numerics"
    pkg.mkdir(parents=True)
    (tmp_path / "scalebeam_sym" / "scene").mkdir()
    (tmp_path / "scalebeam_sym" / "scene" / "scene.py").write_text("")
    (pkg / "x.py").write_text("from ..scene.scene import Scene\n"
                              "def f():\n    from ..cli import app\n"
                              "    import paper_check.claims\n")
    (tmp_path / "scalebeam_sym" / "cli").mkdir()
    (tmp_path / "scalebeam_sym" / "cli" / "app.py").write_text("")
    files = sorted((tmp_path / "scalebeam_sym").rglob("*.py"))
    graph = import_graph(files, tmp_path)
    assert graph["scalebeam_sym.numerics.x"] == {
        "scalebeam_sym.scene.scene", "scalebeam_sym.cli.app", "paper_check"}
    assert upward(graph) == [("scalebeam_sym.numerics.x", "paper_check"),
                             ("scalebeam_sym.numerics.x", "scalebeam_sym.cli.app"),
                             ("scalebeam_sym.numerics.x", "scalebeam_sym.scene.scene")]
    assert len(GRAPH) > 60 and "scalebeam_sym.numerics.energy" in GRAPH  # the real tree


def test_the_cycle_finder_finds_a_planted_cycle():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(g) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_every_library_unit_has_a_layer():
    assert {unit(m) for m in GRAPH} | {unit(d) for ds in GRAPH.values() for d in ds} <= set(RANK)


def test_no_two_modules_import_each_other():
    assert cycles(GRAPH) == []


def test_no_module_imports_a_layer_above_its_own():
    assert upward(GRAPH) == []


def test_the_model_stands_on_errors_and_symbols_alone():
    deps = {unit(d) for m, ds in GRAPH.items() if unit(m) == "model" for d in ds}
    assert deps <= {"errors", "symbols", "model"}, deps


def test_only_the_references_a_user_law_and_the_bench_cases_import_the_model():
    # the 50-digit references, a user's law derived on demand, the benchmark's cases,
    # the command line's fit ties (their text is read by the laws' safe parser) and the
    # explanation of a user's law (what the model's law forms find in it); the numerics
    # read the registry and the manifest instead
    users = {m for m, ds in GRAPH.items() for d in ds
             if unit(d) == "model" and unit(m) != "model"}
    assert {m for m in users if unit(m) != "benchmark"} <= {
        "scalebeam_sym.evaluators.reference", "scalebeam_sym.evaluators.laws",
        "scalebeam_sym.cli.grammar", "scalebeam_sym.analysis.law_view"}, users


def test_the_cli_and_the_tools_are_imported_from_above_only():
    assert importers("cli") == {"__main__"}
    for tool in ("benchmark", "paper_check"):
        assert importers(tool) <= {"cli"}, (tool, importers(tool))


def test_derive_is_reached_only_for_a_user_law_and_the_commands():
    users = {m for m, ds in GRAPH.items() if "derive" in ds}
    assert {unit(m) for m in users} <= {"evaluators", "cli"}, users
    assert {m for m in users if unit(m) == "evaluators"} <= {"scalebeam_sym.evaluators.laws"}


def test_numerics_never_imports_scenes_sweeps_results_figures_or_the_cli():
    deps = {unit(d) for m, ds in GRAPH.items() if unit(m) == "numerics" for d in ds}
    assert not deps & {"scene", "loads", "sweeps", "results", "plot", "cli", "analysis"}, deps


def test_the_architecture_doc_lists_every_module_and_no_other():
    import re

    doc = (ROOT / "docs" / "architecture.md").read_text("utf-8")
    listed = set(re.findall(r"^\| `(scalebeam_sym/[\w/]+\.py)` \|", doc, re.M))
    actual = {p.relative_to(ROOT).as_posix() for p in LIB.rglob("*.py")}
    assert listed == actual, (sorted(actual - listed), sorted(listed - actual))
