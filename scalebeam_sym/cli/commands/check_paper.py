"""scalebeam check-paper [--json] [--out DIR] [--quick] [--quiet]: verify the paper's printed
formulas, regenerate Figs. 2–7 beside the published data, and check the Results section's
claims.

Progress goes to stderr (scalebeam_sym.results.progress: a bar with rate, time left and the check
running on a terminal, a few plain lines otherwise, none with ``--quiet``); with
``--json`` stdout holds only the JSON list of entries.  Exit code 0 whenever the check
ran, whatever the verdicts; non-zero only when it could not run (e.g. the LaTeX parser's
runtime is missing).
"""
from __future__ import annotations

import json
import sys

from pathlib import Path

from paper_check.check import PARTS

from . import out_dir


#: the one-line help of the command (read without building its options)
HELP = "verify the paper's formulas, figures and claims"


def add_parser(sub, name):
    p = sub.add_parser(name, help=HELP)
    p.add_argument("--json", action="store_true",
                   help="print the list of entries {id, kind, where, verdict, detail, measured}")
    p.add_argument("--out", metavar="DIR", type=out_dir,
                   help="write report.md, report.html and each panel's PNG and CSV into DIR")
    p.add_argument("--quick", action="store_true", help="reduced grids and fewer points")
    p.add_argument("--only", choices=PARTS, action="append",
                   help="run only this part (repeatable)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def run(args) -> int:
    from paper_check.check import check_paper

    res = check_paper(args.only, quick=args.quick, out=args.out, quiet=args.quiet)
    if res.out is not None:
        print(f"report written to {Path(res.out) / 'report.md'} (and report.html)",
              file=sys.stderr)
    ents = res.entries
    if args.json:
        print(json.dumps(ents, indent=1, allow_nan=False))
    else:
        width = max((len(e["id"]) for e in ents), default=4)
        for e in ents:
            print(f"{e['kind']:9s} {e['id']:{width}s} {e['verdict']:14s} {e['detail'][:160]}")
    return 0
