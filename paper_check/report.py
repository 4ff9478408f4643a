"""The paper check as JSON entries and as a report a referee can read without the code.

Entries: ``{id, kind: "equation"|"figure"|"claim", where, verdict, detail, measured}``.
The report (``report.md`` with the panel PNGs beside it, and a self-contained
``report.html`` with the PNGs embedded) shows each equation with its printed form, the
parsed and the derived form and the verdict; each figure beside the published data; each
claim with its number.
"""
from __future__ import annotations

import base64
import contextlib
import html
import math
from pathlib import Path
from typing import Any

from scalebeam_sym.results.transaction import OutputTransaction

from .claims import ClaimResult
from .figures import PanelResult
from .verdicts import EquationResult


def _finite(x: Any) -> Any:
    """JSON-safe: NaN/inf become None, numpy scalars become Python numbers."""
    if isinstance(x, dict):
        return {str(k): _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if hasattr(x, "item") and not isinstance(x, (str, bytes)):
        try:
            x = x.item()
        except (ValueError, AttributeError):
            pass
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def equation_entry(r: EquationResult) -> dict:
    return _finite({"id": r.id, "kind": "equation", "where": r.where, "verdict": r.verdict,
                    "detail": r.detail,
                    "measured": {**r.measured, "printed_latex": r.printed,
                                 "parsed": r.printed_sympy, "derived": r.derived_sympy,
                                 "derivation": r.derivation, "readings": r.readings}})


def figure_entry(r: PanelResult) -> dict:
    verdict, text = r.verdict()
    if r.notes:
        text += ". Notes: " + "; ".join(r.notes)
    measured = dict(r.deviation())
    measured.update({"png": r.png, "csv": r.csv, "title": r.title})
    return _finite({"id": r.id, "kind": "figure", "where": r.title, "verdict": verdict,
                    "detail": text, "measured": measured})


def claim_entry(r: ClaimResult) -> dict:
    return _finite({"id": r.id, "kind": "claim", "where": r.where, "verdict": r.verdict,
                    "detail": f"{r.claim} — {r.detail}", "measured": r.measured})


def entries(eqs: list[EquationResult], panels: list[PanelResult], claims: list[ClaimResult]
            ) -> list[dict]:
    return ([equation_entry(e) for e in eqs] + [figure_entry(p) for p in panels]
            + [claim_entry(c) for c in claims])


# ------------------------------------------------------------------------------ Markdown
def _count(items: list[dict]) -> str:
    c: dict[str, int] = {}
    for e in items:
        c[e["verdict"]] = c.get(e["verdict"], 0) + 1
    return ", ".join(f"{v}: {n}" for v, n in sorted(c.items()))


def markdown(eqs: list[EquationResult], panels: list[PanelResult], claims: list[ClaimResult],
             quick: bool = False) -> str:
    ents = entries(eqs, panels, claims)
    out = ["# Paper check: printed formulas, figures and claims", ""]
    out.append("Every verdict below comes from computation: printed LaTeX parsed by SymPy and "
               "compared with the symbolic derivation (exact difference where SymPy decides "
               "it, random 40-digit evaluation always); figures regenerated from the scenes in "
               "`paper_check/scenes/` and compared with the authors' published data; claims "
               "measured on the model." + (" **Reduced grids (--quick).**" if quick else ""))
    out.append("")
    for kind in ("equation", "figure", "claim"):
        sub = [e for e in ents if e["kind"] == kind]
        out.append(f"- {kind}s: {len(sub)} ({_count(sub)})")
    out += ["", "| id | kind | verdict |", "|---|---|---|"]
    out += [f"| {e['id']} | {e['kind']} | {e['verdict']} |" for e in ents]
    out += ["", "## Equations", ""]
    for r in eqs:
        out.append(f"### {r.id}: {r.title} — **{r.verdict}**")
        out.append(f"*Where:* {r.where}")
        out.append("")
        out.append("Printed (verbatim LaTeX):")
        out += ["```latex", r.printed, "```"]
        out.append(f"Printed, parsed by SymPy: `{' = '.join(r.printed_sympy)}`")
        out.append("")
        out.append(f"Derived ({r.derivation}): `{_short(r.derived_sympy)}`")
        out.append("")
        out.append(f"Verdict: **{r.verdict}** — {r.detail}")
        if r.correction:
            out += ["", "Nearest corrected form that agrees:", "```latex",
                    r.correction["latex"], "```"]
        out.append("")
    out += ["## Figures", ""]
    for p in panels:
        verdict, text = p.verdict()
        out.append(f"### {p.id}: {p.title} — **{verdict}**")
        if p.png:
            out.append(f"![{p.id}]({p.png})")
        out.append("")
        out.append("Lines: computed; open circles (or white dashed contours): the authors' "
                   "published data." + (f" Data: [{p.csv}]({p.csv})." if p.csv else ""))
        out.append("")
        out.append(text + ".")
        for n in p.notes:
            out.append(f"- {n}")
        out.append("")
    out += ["## Claims of the Results section", ""]
    for c in claims:
        out.append(f"### {c.id} — **{c.verdict}**")
        out.append(f"*Where:* {c.where}. *Claim:* {c.claim}")
        out.append("")
        out.append(c.detail)
        out.append("")
    return "\n".join(out) + "\n"


def _short(s: str, n: int = 600) -> str:
    return s if len(s) <= n else s[:n] + " …"


def to_html(md_text: str, out_dir: Path, read=None) -> str:
    """A self-contained HTML page from the report's Markdown (images inlined)."""
    lines = md_text.splitlines()
    body: list[str] = []
    in_code, in_table, in_list = False, False, False
    for line in lines:
        if line.startswith("```"):
            body.append("</pre>" if in_code else "<pre>")
            in_code = not in_code
            continue
        if in_code:
            body.append(html.escape(line))
            continue
        if in_list and not line.startswith("- "):
            body.append("</ul>")
            in_list = False
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if set("".join(cells)) <= set("-"):
                continue
            if not in_table:
                body.append("<table border='1' cellspacing='0' cellpadding='3'>")
                in_table = True
            body.append("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in cells) + "</tr>")
            continue
        if in_table:
            body.append("</table>")
            in_table = False
        if line.startswith("!["):
            src = line[line.index("(") + 1:-1]
            path = out_dir / src
            data = read(path) if read is not None else None
            if data is None and path.exists():
                data = path.read_bytes()
            if data is not None:
                b64 = base64.b64encode(data).decode()
                body.append(f"<img src='data:image/png;base64,{b64}' style='max-width:720px'>")
            continue
        if line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            body.append(f"<h{level}>{_inline(line[level:].strip())}</h{level}>")
        elif line.startswith("- "):
            if not in_list:
                body.append("<ul>")
                in_list = True
            body.append(f"<li>{_inline(line[2:])}</li>")
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
    if in_table:
        body.append("</table>")
    if in_list:
        body.append("</ul>")
    return ("<!doctype html><html><head><meta charset='utf-8'><title>Paper check</title>"
            "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto}"
            "pre{background:#f4f4f4;padding:.5em;white-space:pre-wrap}</style></head><body>"
            + "\n".join(body) + "</body></html>\n")


def _inline(text: str) -> str:
    import re

    t = html.escape(text)
    t = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", t)
    t = re.sub(r"`(.+?)`", r"<code>\1</code>", t)
    t = re.sub(r"\*(.+?)\*", r"<i>\1</i>", t)
    t = re.sub(r"\[(.+?)\]\((.+?)\)", r"<a href='\2'>\1</a>", t)
    return t


def write_report(out_dir: Path, eqs, panels, claims, quick: bool = False,
                 tx: OutputTransaction | None = None) -> Path:
    """report.md and report.html (+ the panels' PNG/CSV already in ``out_dir``, or staged
    in ``tx``).  With ``tx`` the files join that transaction (committed by its owner);
    without, they are written all or nothing on their own."""
    out_dir = Path(out_dir)
    md = markdown(eqs, panels, claims, quick)
    with contextlib.nullcontext(tx) if tx is not None else OutputTransaction(out_dir) as t:
        t.write(out_dir / "report.md", md)
        t.write(out_dir / "report.html", to_html(md, out_dir, read=t.read))
    return out_dir / "report.md"


__all__ = ["entries", "equation_entry", "figure_entry", "claim_entry", "markdown", "to_html",
           "write_report"]
