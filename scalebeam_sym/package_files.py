"""Files shipped inside this project's installed packages (scenes, the generated sources).

The packages are installed as directories (the C build compiles the generated source in
place, so a zipped install could not work anyway), which makes a file's path its module's
directory joined with its name; importlib.resources would give the same path and cost
every start-up its import (tempfile, zipfile, typing).
"""
from __future__ import annotations

import importlib
from pathlib import Path


def package_file(package: str, *parts: str) -> Path:
    """The path of ``parts`` inside the installed package ``package``."""
    return Path(importlib.import_module(package).__file__).parent.joinpath(*parts)


__all__ = ["package_file"]
