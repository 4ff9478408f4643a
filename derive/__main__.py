"""python -m derive [--check | --lint] [--out DIR]: regenerate generated/ from the model."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    ap.add_argument("--check", action="store_true",
                    help="do not write; exit 1 if generated/ differs from a fresh derive")
    ap.add_argument("--lint", action="store_true",
                    help="derive nothing; list what each effect and parameter still lacks "
                         "(group, default, dimensions, range, sign, meaning, sample) and "
                         "exit 1 if anything does")
    ap.add_argument("--out", type=Path, default=None,
                    help="output directory (default: the checkout's generated/)")
    args = ap.parse_args(argv)
    if args.lint:
        if args.check:
            ap.error("--lint and --check are separate runs")
        from .lint import main as lint_main

        return lint_main()
    from .pipeline import GENERATED_DIR, run
    from .spec import ModelError

    out = args.out or GENERATED_DIR
    try:
        problems = run(out, check=args.check)
    except ModelError as exc:
        print(f"derive: error: {exc}", file=sys.stderr)
        return 2
    if args.check:
        if problems:
            print(f"derive --check: {out.name}/ is stale ({len(problems)} files differ):")
            for p in problems:
                print("  " + p)
            print("run `python -m derive` and commit the result")
            return 1
        print(f"derive --check: {out.name}/ is fresh")
        return 0
    print(f"derive: wrote {out.name}/ ({len(problems)} files changed)")
    for p in problems:
        print("  " + p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
