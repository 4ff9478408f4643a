"""The README and docs/ as a user meets them: the README is a short entry that starts with
the two commands of a fresh machine, every relative link leads to a file, and every
example runs.

Examples: a ```python block is executed (the blocks of one file in order, in one
namespace, in a temporary working directory); a ```sh or ```console block runs each of
its lines that starts with ``scalebeam `` through the command's ``main`` (split with
shlex, continuation lines joined), which must return 0; a ```toml block whose info string
names a file (```toml ring.toml) is written to that file first, for the commands that
read it.  A block whose info string says ``no-run`` is not run (kept rare: a cluster, a
ten-million-point grid, the whole paper check).  The working directory holds a link to
the checkout's ``paper_check/``, so examples read the published data as from the root.
"""
from __future__ import annotations

import os
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))
PAGES = [README, *DOCS]
#: the first lines of the README, byte for byte: the title and the two commands of a
#: fresh machine (CI installs the second command's extras and runs its pytest)
HEAD = """# scalebeam-sym

```sh
python3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/scalebeam run
python3 -m venv .venv && .venv/bin/pip install -e '.[test,latex]' && .venv/bin/python -m pytest
```
"""
MAX_README_LINES = 300

FENCE = re.compile(r"^(?P<indent> *)```(?P<info>[^`\n]*)\n(?P<body>.*?)^(?P=indent)```\s*$",
                   re.M | re.S)


def blocks(text: str) -> list[tuple[str, str, int]]:
    """(info string, body with the fence's indent removed, line) of every fenced block."""
    out = []
    for m in FENCE.finditer(text):
        indent = len(m["indent"])
        body = "".join(line[indent:] if line[:indent].strip() == "" else line
                       for line in m["body"].splitlines(keepends=True))
        out.append((m["info"].strip(), body, text.count("\n", 0, m.start()) + 1))
    return out


def commands(body: str) -> list[str]:
    """The ``scalebeam ...`` lines of a shell block, continuation lines joined."""
    joined = re.sub(r"\s*\\\n\s*", " ", body)
    out = []
    for line in joined.splitlines():
        line = line.strip()
        if line.startswith("$ "):
            line = line[2:]
        if line.startswith("scalebeam "):
            out.append(line)
    return out


def argv_of(line: str) -> tuple[list[str], str | None]:
    """The arguments of one command line, and the file its stdout is redirected to."""
    words = shlex.split(line, comments=True)
    target = None
    if ">" in words:
        k = words.index(">")
        target, words = words[k + 1], words[:k]
    return words[1:], target


def relative_links(text: str) -> list[str]:
    """Targets of the Markdown links and images that are not URLs or in-page anchors."""
    text = FENCE.sub("", text)
    text = re.sub(r"`[^`\n]*`", "", text)
    found = re.findall(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)", text)
    return [t for t in found if not re.match(r"[a-z]+:", t) and not t.startswith("#")]


def test_the_readme_is_short_and_starts_with_the_two_commands():
    text = README.read_text("utf-8")
    assert text.startswith(HEAD)
    assert len(text.splitlines()) <= MAX_README_LINES, len(text.splitlines())
    # CI installs what the second command installs and runs the tests it runs
    ci = (ROOT / ".ci" / "run").read_text("utf-8")
    second = HEAD.splitlines()[4]
    assert "pip install -e '.[test,latex]'" in second
    assert "pip install -q -e '.[test,latex]'" in ci and "python -m pytest" in ci


def test_the_readme_holds_no_benchmark_tables():
    text = README.read_text("utf-8")
    assert "µs" not in text and "time per point" not in text


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_relative_link_leads_to_a_file(page):
    text = page.read_text("utf-8")
    missing = []
    for target in relative_links(text):
        path = target.split("#", 1)[0]
        if path and not (page.parent / path).exists():
            missing.append(target)
    assert missing == [], f"{page.name}: {missing}"


def test_the_scanners_catch_planted_cases():
    text = ("see [a](docs/a.md#x), ![f](f.png), [w](https://x.org), [in](#here)\n"
            "`[code](no.md)`\n```sh no-run\nscalebeam run x \\\n  --json > o.json\n```\n"
            "- item\n\n  ```python\n  print(1)\n  ```\n")
    assert relative_links(text) == ["docs/a.md#x", "f.png"]
    bs = blocks(text)
    assert [(i, b) for i, b, _ in bs] == [("sh no-run", "scalebeam run x \\\n  --json > o.json\n"),
                                          ("python", "print(1)\n")]
    assert commands(bs[0][1]) == ["scalebeam run x --json > o.json"]
    assert argv_of(commands(bs[0][1])[0]) == (["run", "x", "--json"], "o.json")


def run_examples(page: Path, workdir: Path, capsys) -> int:
    """Run every example of ``page`` in ``workdir``; the number of blocks run."""
    from scalebeam_sym.cli.app import main

    namespace: dict = {"__name__": "__main__"}
    ran = 0
    for info, body, line in blocks(page.read_text("utf-8")):
        words = info.split()
        lang = words[0] if words else ""
        where = f"{page.name}:{line}"
        if "no-run" in words:
            continue
        if lang == "toml" and len(words) > 1:
            (workdir / words[1]).write_text(body, "utf-8")
        elif lang == "python":
            exec(compile(body, where, "exec"), namespace)
            ran += 1
        elif lang in ("sh", "console"):
            for cmd in commands(body):
                if page == README and line < 10:
                    break          # the two install commands of a fresh machine
                argv, target = argv_of(cmd)
                rc = main(argv)
                out = capsys.readouterr()
                assert rc == 0, f"{where}: {cmd!r} exited {rc}: {out.err[-400:]}"
                if target:
                    (workdir / target).write_text(out.out, "utf-8")
                ran += 1
    return ran


@pytest.mark.slow
@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_example_runs(page, tmp_path, monkeypatch, capsys):
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    (tmp_path / "paper_check").symlink_to(ROOT / "paper_check", target_is_directory=True)
    try:
        run_examples(page, tmp_path, capsys)
    finally:
        import matplotlib.pyplot as plt

        plt.close("all")
