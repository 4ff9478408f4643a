"""scalebeam new SCENE [--load KIND] [--force]: write SCENE.toml, a commented scene that
runs as it is (:func:`scalebeam_sym.scene.template.scene_template`), all or nothing."""
from __future__ import annotations

from pathlib import Path

from ...errors import InputError
from ...loads import DEFAULT_KIND, LOADS

#: the one-line help of the command (read without building its options)
HELP = "write a commented scene file with every key at its default"


def add_parser(sub, name):
    p = sub.add_parser(name, help=HELP)
    p.add_argument("scene", help="the scene's name (SCENE.toml is written) or a path "
                                 "ending in .toml")
    p.add_argument("--load", choices=tuple(LOADS), default=DEFAULT_KIND,
                   help=f"the load kind (default {DEFAULT_KIND})")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    return p


def target(scene: str) -> Path:
    """The file ``scalebeam new SCENE`` writes: SCENE itself if it ends in .toml, else
    SCENE.toml (``~`` expanded)."""
    path = Path(scene).expanduser()
    return path if path.suffix == ".toml" else path.with_name(path.name + ".toml")


def run(args) -> int:
    from ...results.transaction import atomic_write
    from ...scene.template import scene_template

    if not args.scene:
        raise InputError("'' is empty: valid is a scene name or a path ending in .toml")
    path = target(args.scene)
    if path.exists() and not args.force:
        raise InputError(f"{path} exists: not overwritten; --force overwrites it",
                         key="scene", value=str(path))
    text = scene_template(args.load)
    atomic_write(path, text)
    print(path)
    return 0
