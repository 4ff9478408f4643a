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

import contextlib
import json
import sys
from pathlib import Path

from . import out_dir
from ...errors import CannotRun as CheckCannotRun
from ...results.transaction import OutputTransaction
from ...results.progress import make_progress

PARTS = ("equations", "figures", "claims")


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


def _require_parser() -> None:
    try:
        import antlr4  # noqa: F401
    except ImportError:
        raise CheckCannotRun("the LaTeX parser needs antlr4-python3-runtime 4.11: "
                             "pip install -e '.[latex]'") from None


def run(args) -> int:
    parts = tuple(args.only) if args.only else PARTS
    if "equations" in parts:
        _require_parser()
    out_dir = Path(args.out) if args.out else None
    # The whole report is one transaction: an unwritable DIR fails before the first
    # check, and an interrupted or failed check leaves none of its files.
    with OutputTransaction(out_dir) if out_dir else contextlib.nullcontext() as tx:
        ents = _check(args, parts, out_dir, tx)
    if tx is not None:
        print(f"report written to {out_dir / 'report.md'} (and report.html)",
              file=sys.stderr)
    if args.json:
        print(json.dumps(ents, indent=1, allow_nan=False))
    else:
        width = max((len(e["id"]) for e in ents), default=4)
        for e in ents:
            print(f"{e['kind']:9s} {e['id']:{width}s} {e['verdict']:14s} {e['detail'][:160]}")
    return 0


def _check(args, parts, out_dir, tx) -> list[dict]:
    """Run the selected parts; with ``tx``, stage every panel and the report in it."""
    from paper_check import claims as C
    from paper_check import equations as E
    from paper_check import figures as F
    from paper_check import report as R
    from paper_check import verdicts as V

    eq_list = list(E.equations()) if "equations" in parts else []
    panel_list = F.panel_ids() if "figures" in parts else []
    claim_list = list(C.CLAIMS) if "claims" in parts else []
    total = len(eq_list) + len(panel_list) + len(claim_list)
    n_points = 6 if args.quick else V.N_POINTS
    eqs, panels, claims = [], [], []
    with make_progress(total, "check-paper", "checks", quiet=args.quiet,
                       stream=sys.stderr) as bar:
        for e in eq_list:
            bar.note(f"equation {e.id}")
            eqs.append(V.check_equation(e, n=n_points))
            bar.update()
        for pid in panel_list:
            bar.note(f"panel {pid}")
            res = F.compute_panel(pid, quick=args.quick)
            if tx is not None:
                F.write_panel(res, out_dir, write=tx.write)
            panels.append(res)
            bar.update()
        for c in claim_list:
            bar.note(f"claim {c.id}")
            claims.extend(C.check_claims([c.id], quick=args.quick))
            bar.update()
    if tx is not None:
        R.write_report(out_dir, eqs, panels, claims, quick=args.quick, tx=tx)
    return R.entries(eqs, panels, claims)
