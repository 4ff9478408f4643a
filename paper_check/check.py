"""``check_paper()``: the paper's printed formulas, its figures beside the published data
and its Results section's claims, each with a verdict and its evidence.

``scalebeam check-paper`` is this one call; from Python, ``sb.check_paper()``.
"""
from __future__ import annotations

import contextlib
import sys
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from scalebeam_sym.errors import CannotRun, InputError
from scalebeam_sym.results.progress import make_progress
from scalebeam_sym.results.transaction import OutputTransaction

#: the parts of the check, in the order they run
PARTS = ("equations", "figures", "claims")


@dataclass
class PaperCheck:
    """The verdicts: one entry per equation, figure panel and claim, each a dict with
    ``id``, ``kind``, ``where``, ``verdict``, ``detail`` and ``measured``."""

    entries: list[dict]
    parts: tuple[str, ...]
    quick: bool
    out: str | None = None
    counts: dict[str, int] = field(init=False)

    def __post_init__(self) -> None:
        self.counts = dict(Counter(e["verdict"] for e in self.entries))

    def to_dict(self) -> dict:
        """The verdicts as JSON-ready data (``check-paper --json`` prints ``entries``)."""
        return {"parts": list(self.parts), "quick": self.quick, "counts": self.counts,
                "entries": self.entries, "out": self.out}

    def to_dataframe(self):
        """One row per check (pandas)."""
        import pandas as pd

        return pd.DataFrame(self.entries)

    def __repr__(self) -> str:
        counts = ", ".join(f"{v} {k}" for k, v in sorted(self.counts.items()))
        return (f"<PaperCheck {len(self.entries)} checks of {', '.join(self.parts)}"
                f"{' (quick)' if self.quick else ''}: {counts}>")


def require_parser() -> None:
    """The LaTeX parser's runtime, or one line saying how to install it."""
    try:
        import antlr4  # noqa: F401
    except ImportError:
        raise CannotRun("the LaTeX parser needs antlr4-python3-runtime 4.11: "
                        "pip install -e '.[latex]'", argument="parts") from None


def check_paper(parts: Sequence[str] | None = None, *, quick: bool = False,
                out: str | Path | None = None, quiet: bool = True) -> PaperCheck:
    """Check the paper: ``parts`` of :data:`PARTS` (default all), on reduced grids with
    ``quick``; with ``out``, report.md, report.html and each panel's PNG and CSV are
    written there, all or nothing.  Progress goes to stderr unless ``quiet``.

    >>> r = check_paper(["claims"], quick=True)          # doctest: +SKIP
    >>> r.counts                                          # doctest: +SKIP
    {'confirmed': ...}
    """
    parts = tuple(parts) if parts else PARTS
    unknown = [p for p in parts if p not in PARTS]
    if unknown:
        raise InputError(f"parts: {unknown[0]!r} is not a part of the check: valid are "
                         f"{', '.join(PARTS)}", argument="parts", key="parts",
                         value=unknown[0], valid=", ".join(PARTS))
    if "equations" in parts:
        require_parser()
    out_dir = Path(out) if out is not None else None
    # the whole report is one transaction: an unwritable directory fails before the first
    # check, and an interrupted or failed check leaves none of its files
    with OutputTransaction(out_dir) if out_dir else contextlib.nullcontext() as tx:
        entries = _check(parts, quick, out_dir, tx, quiet)
    return PaperCheck(entries, parts, quick, str(out_dir) if out_dir else None)


def _check(parts, quick: bool, out_dir, tx, quiet: bool) -> list[dict]:
    """Run the selected parts; with ``tx``, stage every panel and the report in it."""
    from . import claims as C
    from . import equations as E
    from . import figures as F
    from . import report as R
    from . import verdicts as V

    eq_list = list(E.equations()) if "equations" in parts else []
    panel_list = F.panel_ids() if "figures" in parts else []
    claim_list = list(C.CLAIMS) if "claims" in parts else []
    total = len(eq_list) + len(panel_list) + len(claim_list)
    n_points = 6 if quick else V.N_POINTS
    eqs, panels, claims = [], [], []
    with make_progress(total, "check-paper", "checks", quiet=quiet, stream=sys.stderr) as bar:
        for e in eq_list:
            bar.note(f"equation {e.id}")
            eqs.append(V.check_equation(e, n=n_points))
            bar.update()
        for pid in panel_list:
            bar.note(f"panel {pid}")
            res = F.compute_panel(pid, quick=quick)
            if tx is not None:
                F.write_panel(res, out_dir, write=tx.write)
            panels.append(res)
            bar.update()
        for c in claim_list:
            bar.note(f"claim {c.id}")
            claims.extend(C.check_claims([c.id], quick=quick))
            bar.update()
    if tx is not None:
        R.write_report(out_dir, eqs, panels, claims, quick=quick, tx=tx)
    return R.entries(eqs, panels, claims)


__all__ = ["PARTS", "PaperCheck", "check_paper", "require_parser"]
