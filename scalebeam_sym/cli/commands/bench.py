"""scalebeam bench [--json] [--out DIR] [--quick] [--quiet]: accuracy against time, in one run.

``--out DIR`` writes bench.json, bench.md, bench.png and performance.md, the run stated
(date, cores, this command, quick or full) with its tables.

Each row: the largest relative error against a 50-digit mpmath reference and the time per
result, for integration (RED, W_D), evaluators, derivatives and float32; target ratios
between rows of the same run.  Progress goes to stderr (scalebeam_sym.results.progress, over the
sections: a bar with rate, time left and the step running on a terminal, a few plain
lines otherwise, none with ``--quiet``).
"""
from __future__ import annotations

import contextlib
import sys

from . import out_dir
from ...errors import InputError
from ...results.progress import make_progress


#: the one-line help of the command (read without building its options)
HELP = "accuracy against time of integration and evaluators"


def add_parser(sub, name):
    p = sub.add_parser(name, help=HELP)
    p.add_argument("--quick", action="store_true",
                   help="reduced sizes (within a minute on 2 cores)")
    p.add_argument("--json", action="store_true", help="print the JSON document on stdout")
    p.add_argument("--out", metavar="DIR", type=out_dir, default=None,
                   help="directory for bench.json, bench.md, performance.md and bench.png "
                        "(all or none)")
    p.add_argument("--sections", default=None,
                   help="comma-separated subset of: integration, map, evaluators, "
                        "derivatives, costs, sweeps, vibration, sensitivities, fit, design (default: all)")
    p.add_argument("--no-plot", action="store_true", help="do not write bench.png")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def _command(args) -> str:
    """The command line of this run as its page states it (the output directory by its
    name alone, so no path of the machine is written)."""
    words = ["scalebeam", "bench"] + (["--quick"] if args.quick else [])
    if args.sections:
        words += ["--sections", args.sections]
    if args.no_plot:
        words.append("--no-plot")
    return " ".join(words + ["--out", f"{args.out.name or '.'}/"])


def run(args) -> int:
    from ...benchmark import report, runner
    from ...results.transaction import OutputTransaction

    sections = tuple(runner.SECTIONS)
    if args.sections:
        sections = tuple(s.strip() for s in args.sections.split(",") if s.strip())
        bad = [s for s in sections if s not in runner.SECTIONS]
        if bad:
            raise InputError(f"--sections = {bad[0]!r} is not a section: valid are "
                             f"{', '.join(runner.SECTIONS)}")
    with OutputTransaction(args.out) if args.out else contextlib.nullcontext() as tx:
        with make_progress(len(sections), "bench", "sections", quiet=args.quiet,
                           stream=sys.stderr) as bar:
            res = runner.run(runner.Config.make(args.quick), sections, bar)
        written = report.write(res, args.out, plot=not args.no_plot, tx=tx,
                               command=_command(args)) if tx is not None else []
    if not args.quiet:
        for p in written:
            print(f"[bench] wrote {p}", file=sys.stderr)
    if args.json:
        print(report.to_json(res), end="")
    else:
        print(report.to_markdown(res))
    return 0

