"""Golden-directory compare/update: the committed generated/ against a fresh derive."""
from __future__ import annotations

import difflib
from pathlib import Path

from scalebeam_sym.results.transaction import atomic_write


def compare_or_update_directory(expected: dict[str, str], directory: Path,
                                update: bool) -> list[str]:
    """Compare ``expected`` (filename → text) with ``directory``; write it when ``update``.

    Returns one line per difference (missing, extra or changed file, with a diff summary).
    Files are written atomically so a failed derive leaves no half-written file.
    """
    directory = Path(directory)
    problems: list[str] = []
    present = {p.name for p in directory.iterdir() if p.is_file()} if directory.is_dir() else set()
    keep = {"__init__.py"}
    for name in sorted(present - set(expected) - keep):
        problems.append(f"extra file: {name}")
        if update:
            (directory / name).unlink()
    for name, text in sorted(expected.items()):
        path = directory / name
        old = path.read_text(encoding="utf-8") if path.is_file() else None
        if old == text:
            continue
        if old is None:
            problems.append(f"missing file: {name}")
        else:
            diff = list(difflib.unified_diff(old.splitlines(), text.splitlines(), lineterm="",
                                             n=0))
            changed = sum(1 for ln in diff if ln[:1] in "+-" and ln[:3] not in ("+++", "---"))
            first = next((ln for ln in diff[2:] if ln[:1] in "+-"), "")
            problems.append(f"changed file: {name} ({changed} lines differ; first: {first[:100]})")
        if update:
            atomic_write(path, text)
    return problems
