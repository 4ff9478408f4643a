"""One place per idea: outside the model, no code names an effect or a fluid.

The names come from the registry (what the model declares), so an effect added to the
model is covered without editing this file.  The scene's table names ("scales",
"fluid") are the scene format's, shared with tokens by design, and stay allowed; the
benchmark and paper_check pick the paper's cases by name, as data, like the scenes.

What counts as naming, so that a name which is also an English word ("cross", a Cross
law) does not collide with prose ("cross-check", "never cross the jump"):

- code, by whole tokens: a string literal that is a name, and an identifier whose words
  (split at ``_`` and at camel case) contain a name's words in a row (``carreau_ratio``,
  ``KelvinVoigt``), never part of a word (``crossing`` is not ``cross``).  A function's
  local variable that is exactly a one-word name (``cross``, the switch crossings of a
  ring-down) is the word: nothing outside the function sees it, and whatever it holds
  came through a literal, an attribute, an argument or an import, which are checked;
- prose (comments and the text of every string): a compound name (``kelvin_voigt``) in
  any spelling and case ("Kelvin–Voigt", "kelvin voigt"); a one-word variant only where
  it is used as a name: capitalized as the proper noun it is ("a Carreau film", "the
  Cross law") or quoted ('cross', ``carreau``).  A lowercase word in running text is
  English.  (A sentence opening with "Cross-check" would be read as the name: reword it.)
"""
import ast
import io
import re
import tokenize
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


def _prose_pattern(names: set[str], variants: set[str] | None = None) -> re.Pattern:
    """Where prose uses a name (see the module docstring): the compound names in any
    spelling and case, "kelvin_voigt", "Kelvin-Voigt", "Kelvin–Voigt", "kelvin voigt";
    the one-word variants capitalized ("Carreau") or quoted ('carreau')."""
    variants = _variants() if variants is None else variants
    compounds = sorted(re.escape(n).replace("_", "[_\\-– ]") for n in names if "_" in n)
    single = sorted(v for v in variants if "_" not in v)
    alts = []
    if compounds:
        alts.append(rf"(?i:\b(?:{'|'.join(compounds)})\b)")
    if single:
        alts.append(rf"\b(?:{'|'.join(re.escape(v.capitalize()) for v in single)})\b")
        quoted = "|".join(re.escape(v) for v in single)
        alts.append(rf"(?i:(?:['\"`])(?:{quoted})(?:['\"`]))")
    return re.compile("|".join(alts) if alts else r"(?!x)x")


def literal_names(source: str, names: set[str]) -> list[tuple[int, str]]:
    """(line, name) of every string literal of ``source`` that is one of ``names``."""
    return [(node.lineno, node.value) for node in ast.walk(ast.parse(source))
            if isinstance(node, ast.Constant) and isinstance(node.value, str)
            and node.value in names]


def _words(identifier: str) -> list[str]:
    """An identifier's words: split at underscores and at camel case, lowercased."""
    spaced = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", identifier)
    return [w for w in spaced.lower().split("_") if w]


_SCOPES = (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)


def _function_locals(tree: ast.AST) -> set[int]:
    """The ids of the ast.Name nodes that are variables of a function (inside a def or a
    lambda, not declared global there): names no other module can use."""
    out = set()

    def visit(node, in_function: bool, globals_: frozenset):
        if isinstance(node, _SCOPES):
            declared = {n for sub in ast.walk(node) if isinstance(sub, ast.Global)
                        for n in sub.names}
            in_function, globals_ = True, globals_ | declared
        elif isinstance(node, ast.Name) and in_function and node.id not in globals_:
            out.add(id(node))
        for child in ast.iter_child_nodes(node):
            visit(child, in_function, globals_)

    visit(tree, False, frozenset())
    return out


def _identifiers(tree: ast.AST, skip: set[str] = frozenset()):
    """(line, identifier) of every name the code defines or uses, less a function's
    variables named exactly one of ``skip``."""
    local = _function_locals(tree) if skip else set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            if not (node.id in skip and id(node) in local):
                yield node.lineno, node.id
        elif isinstance(node, ast.Attribute):
            yield node.lineno, node.attr
        elif isinstance(node, ast.arg):
            yield node.lineno, node.arg
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            yield node.lineno, node.name
        elif isinstance(node, ast.keyword) and node.arg:
            yield node.value.lineno, node.arg
        elif isinstance(node, ast.alias):
            for part in (node.asname or node.name).split("."):
                yield getattr(node, "lineno", 0), part


def identifier_names(source: str, names: set[str]) -> list[tuple[int, str]]:
    """(line, identifier) of every identifier of ``source`` whose words contain the words
    of one of ``names`` in a row."""
    runs = [n.split("_") for n in names]
    found = []
    for line, ident in _identifiers(ast.parse(source), {n for n in names if "_" not in n}):
        w = _words(ident)
        if any(w[i:i + len(r)] == r for r in runs for i in range(len(w) - len(r) + 1)):
            found.append((line, ident))
    return sorted(set(found))


def prose_names(source: str, pattern: re.Pattern) -> list[tuple[int, str]]:
    """(line, text) of every comment and line of string text of ``source`` where
    ``pattern`` finds a name."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            for i, text in enumerate(node.value.splitlines()):
                if pattern.search(text):
                    found.append((node.lineno + i, text.strip()))
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT and pattern.search(tok.string):
            found.append((tok.start[0], tok.string.strip()))
    return sorted(set(found))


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
    # identifiers by whole words, in any of their spellings
    src = (f"{variant}_ratio = 1\nclass {compound.title().replace('_', '')}Law:\n    pass\n"
           f"def g({compound}_k, x):\n    return x.{variant}\n")
    assert identifier_names(src, names) == [
        (1, f"{variant}_ratio"), (2, f"{compound.title().replace('_', '')}Law"),
        (4, f"{compound}_k"), (5, variant)]
    # prose in comments, docstrings and messages, compounds in every spelling
    src = (f'"""The {variant.capitalize()} law."""\n# a {compound.replace("_", "–")} term\n'
           f'msg = "set model = {variant!r}"\n')
    assert [line for line, _ in prose_names(src, prose)] == [1, 2, 3]


def test_a_name_that_is_an_english_word_is_matched_as_a_name_only():
    """A Cross law (variant "cross") beside the word: prose and identifiers that use
    the word pass, the name used as one fails."""
    names, variants = _names() | {"cross"}, _variants() | {"cross"}
    prose = _prose_pattern(names, variants)
    english = ('"""Two ways to cross-check: never cross the jump."""\n'
               "# cross-key checks; the crossings of psi_e, crossed downward\n"
               "def crossing_times(crossings, across):\n"
               "    n_crossings = len(crossings)  # cross-check\n"
               '    return n_crossings, "the arc crosses zero"\n')
    assert literal_names(english, names) == []
    assert identifier_names(english, names) == []
    assert prose_names(english, prose) == []
    # the name used as a name: a literal, an identifier, the proper noun, a quoted key
    assert literal_names('if law == "cross":\n    pass\n', names) == [(1, "cross")]
    assert identifier_names("def cross_viscosity(x):\n    return x\n", names) == [
        (1, "cross_viscosity")]
    # a function's variable spelled as the word is the word (the ring-down's switch
    # crossings); the same word as a module's name, a parameter, an attribute, a keyword,
    # an import or a global a function assigns is a name others can use
    assert identifier_names("def f(ts):\n    cross = []\n    cross.append(ts)\n"
                            "    g = lambda: cross\n    return cross, g\n", names) == []
    assert identifier_names("cross = 1\n", names) == [(1, "cross")]
    assert identifier_names("def f(cross):\n    return cross\n", names) == [(1, "cross")]
    assert identifier_names("def f(x):\n    return x.cross, g(cross=1)\n", names) == [
        (2, "cross")]
    assert identifier_names("def f():\n    from m import cross\n", names) == [
        (2, "cross")]
    assert identifier_names("def f():\n    global cross\n    cross = 1\n", names) == [
        (3, "cross")]
    assert identifier_names("def f():\n    cross_mu = 1\n", names) == [(2, "cross_mu")]
    assert prose_names("# the Cross law\n", prose) == [(1, "# the Cross law")]
    assert prose_names("x = 1  # set model = 'cross'\n", prose) == [
        (1, "# set model = 'cross'")]
    # and the library's own prose, which uses the word, stays clean
    found = [f"{p.relative_to(ROOT)}:{line}: {text}" for p in CHECKED + DERIVE
             for line, text in prose_names(p.read_text(encoding="utf-8"), prose)]
    assert not found, "\n".join(found)
    assert any(re.search(r"\bcross\b", p.read_text(encoding="utf-8"))
               for p in CHECKED + DERIVE)  # the collision is really there


def test_no_code_outside_the_model_names_an_effect_or_a_fluid():
    names = _names()
    found = [f"{p.relative_to(ROOT)}:{line}: {name!r}" for p in CHECKED + DERIVE
             for line, name in literal_names(p.read_text(encoding="utf-8"), names)]
    assert not found, "named outside the model (read the registry instead):\n" + "\n".join(
        found)


def test_no_identifier_outside_the_model_names_an_effect_or_a_fluid():
    names = _names()
    found = [f"{p.relative_to(ROOT)}:{line}: {ident}" for p in CHECKED + DERIVE
             for line, ident in identifier_names(p.read_text(encoding="utf-8"), names)]
    assert not found, "named outside the model (read the registry instead):\n" + "\n".join(
        found)


def test_no_docstring_or_comment_outside_the_model_names_a_fluid():
    prose = _prose_pattern(_names())
    found = [f"{p.relative_to(ROOT)}:{line}: {text}" for p in CHECKED + DERIVE
             for line, text in prose_names(p.read_text(encoding="utf-8"), prose)]
    assert not found, "named outside the model:\n" + "\n".join(found)
