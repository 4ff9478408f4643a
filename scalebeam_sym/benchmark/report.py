"""Benchmark output: JSON, a Markdown table, a log-log error-against-time plot, and the
stated run as a page (``performance.md``: the date, the machine's cores, the command,
quick or full, what each section measures, then the run's tables).

The files are written as one output transaction (temporaries in the target directory,
renamed together at the end), so a failed or interrupted run leaves the previous output
intact and nothing of its own.
"""
from __future__ import annotations

import contextlib
import json
import math
from pathlib import Path

from ..results.transaction import OutputTransaction
from .measure import Results


def _clean(x):
    # JSON has no inf/nan: write them as strings so the file stays standard JSON
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


def to_json(res: Results) -> str:
    """The run as one JSON document: config, rows, ratios, facts."""
    doc = {"config": dict(res.config.__dict__), "rows": [r.as_dict() for r in res.rows],
           "ratios": res.ratios, "facts": res.facts}
    return json.dumps(_clean(doc), indent=1, ensure_ascii=False) + "\n"


def _cell(text: str) -> str:
    # a literal | would end the Markdown table cell
    return str(text).replace("|", "\\|")


def _fmt_err(e: float) -> str:
    if not math.isfinite(e):
        return "non-finite"
    return f"{e:.1e}"


def _fmt_time(t: float) -> str:
    # the unit is chosen after rounding to 3 digits: 999.6 ns prints as 1 µs, not 1e+03 ns
    r = float(f"{t:.3g}")
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6), ("ns", 1e-9)):
        if r >= scale:
            return f"{r / scale:.3g} {unit}"
    return f"{r / 1e-9:.3g} ns"


def to_markdown(res: Results) -> str:
    """Markdown: one table per group, then the target ratios and facts of this run."""
    lines = [f"Benchmark run ({'--quick' if res.config.quick else 'full'}), "
             f"{res.facts.get('cpu_count', '?')} CPUs; errors are the largest relative "
             "error against 50-digit mpmath references; times are best of "
             f"{res.config.repeats} per result.", ""]
    groups: dict[str, list] = {}
    for r in res.rows:
        groups.setdefault(r.group, []).append(r)
    for g, rows in groups.items():
        lines += [f"### {g}", "", "| case | method | setting | dtype | max rel. error | "
                  "time per result |", "|---|---|---|---|---:|---:|"]
        for r in rows:
            case, method, setting = (_cell(v) for v in (r.case, r.method, r.setting))
            lines.append(f"| {case} | {method} | {setting} | {r.dtype} | "
                         f"{_fmt_err(r.max_rel_error)} | {_fmt_time(r.time_per_result)} |")
        lines.append("")
    if res.ratios:
        lines += ["### ratios (this run)", "", "| quantity | value |", "|---|---:|"]
        for k, v in res.ratios.items():
            lines.append(f"| {k} | {v:.3g} |" if isinstance(v, float) else f"| {k} | {v} |")
        lines.append("")
    facts = {k: v for k, v in res.facts.items() if not isinstance(v, dict)}
    if facts:
        lines += ["### facts (this run)", "", "| quantity | value |", "|---|---:|"]
        for k, v in facts.items():
            if isinstance(v, (list, tuple)):
                v = ", ".join(str(x) for x in v)
            lines.append(f"| {k} | {v:.3g} |" if isinstance(v, float) else f"| {k} | {v} |")
        lines.append("")
    return "\n".join(lines)


#: what each section measures, in words (its numbers are the run's tables)
SECTION_TEXT = {
    "integration": "RED of a Carreau ramp sweep (η = 5, θ0 = 0, ψ_end = 0.9/η, "
                   "δ_L and m varied) by every method side by side: the default adaptive "
                   "Gauss–Kronrod 7–15 on a mesh graded toward ψ_e and ψ_lock, "
                   "Gauss–Legendre on one panel, Simpson, the published trapezoid method "
                   "(from ψ = 0 with H(0) = ½, a loop per point, and vectorized), and "
                   "scipy's quad per point; then the harder cases (θ0 > 0, an end near "
                   "ψ_lock, a sine's first quarter and full cycle) and the same sweep at "
                   "other sizes, where the fixed cost of a vectorized call shows",
    "map": "a Newtonian (α_L, δ_L) map, where W_D = τ_f ψ̇ G(η, θ0, ψ_end) separates, "
           "against the same map point by point",
    "evaluators": "θ, θ′, r̄, r̄′ and the Carreau M̄ (the fused state) on many points: "
                  "hand-written NumPy (the baseline), the generated NumPy and C, "
                  "sympy.lambdify with and without CSE, and float32",
    "derivatives": "the generated derivatives against the 50-digit reference",
    "costs": "start-up of fresh processes (the C library cached), importing SymPy, "
             "python -m derive, and the peak memory of a large sweep",
    "sweeps": "whole sweeps: the Carreau (θ0, ψ̇) map from Python and from the command "
              "line against the published loop, with gradients, sine maps, two workers "
              "against one and over the chunk size, processes, Dask, a large sweep "
              "to Zarr with its peak memory, and two threads against two independent "
              "processes (the machine's control) on a large grid",
    "vibration": "the free vibration's ring-down, compiled and on its Python reference "
                 "path, against solve_ivp with quad and hand-written NumPy, errors against "
                 "a ring-down at rtol 1e-13; an amplitude sweep of ring-downs (a backbone) "
                 "against the same script in a loop",
    "sensitivities": "the exact sensitivity vector (every input, every quantity) against "
                     "the value alone and against central differences",
    "fit": "a least-squares fit with the exact Jacobian against scipy's 2-point one",
    "design": "inverse design with exact gradients against SLSQP's 2-point differences",
    "state": "a ramp point and a sine point of a film with memory, with structure and "
             "with both (the state integrated along the path, for the sine to its periodic "
             "cycle) against the same film without state, each energy against a run at a "
             "thousandth of its tolerance",
}


def _left_out(cfg) -> list[str]:
    """What a run of these sizes does not measure that a full run does."""
    full, out = type(cfg)(), []
    for field, text in (("big_sweep", "the 10⁷-point sweep's memory"),
                        ("dask_points", "the Dask sweep"), ("zarr_points", "the sweep to Zarr"),
                        ("executor_side", "threads against two independent processes on "
                                          "a 1500 x 1500 grid"),
                        ("derive", "the timing of python -m derive")):
        if getattr(full, field) and not getattr(cfg, field):
            out.append(text)
    if cfg.vibration_runs != full.vibration_runs:
        runs = ", ".join(f"{m} mode{'s' if m > 1 else ''} over {p} period{'s' if p > 1 else ''}"
                         for m, p, _ in cfg.vibration_runs)
        out.append(f"the longer ring-downs (this run: {runs})")
    return out


def to_performance(res: Results, command: str) -> str:
    """docs/performance.md: the stated run (date, cores, ``command``, quick or full, the
    sections and what each measures), the files beside it, then :func:`to_markdown`'s
    tables."""
    f = res.facts
    kind = "quick (reduced sizes and repeats)" if res.config.quick else "full"
    sections = f.get("sections") or list(SECTION_TEXT)
    lines = ["# Performance", "",
             "<!-- Written by `scalebeam bench` into its output directory, beside bench.json, "
             "bench.md and bench.png; do not edit by hand. -->", "",
             "This page is one stated run of `scalebeam bench`, written by the run itself: "
             "every number below comes from it.  The machine is shared, so compare rows of "
             "the same run with each other (ratios), not with another run's.", "",
             f"- command: `{command}`", f"- run: {kind}",
             f"- date: {f.get('date', '?')}",
             f"- machine: {f.get('cpu_count', '?')} cores (os.cpu_count())",
             f"- wall time of the run: {_fmt_time(f['total_seconds'])}"
             if isinstance(f.get("total_seconds"), float) else "- wall time of the run: ?",
             "- errors: the largest relative error against 50-digit mpmath references "
             "(integrals split at ψ_e and taken on the unrewritten model); times: best of "
             f"{res.config.repeats} per result (`time.perf_counter`)", "",
             "The run's files: [bench.json](bench.json) (every row, ratio and fact), "
             "[bench.md](bench.md) (the tables below alone) and [bench.png](bench.png) "
             "(error against time, log-log).", "",
             "![error against time](bench.png)", "", "## What each section measures", ""]
    for name in sections:
        if name in SECTION_TEXT:
            lines.append(f"- **{name}**: {SECTION_TEXT[name]}.")
    left_out = _left_out(res.config)
    if left_out:
        lines += ["", f"This run leaves out {', '.join(left_out)}; the full run "
                  "(`scalebeam bench` alone) runs every case at its full size."]
    lines += ["", "## The run's tables", "", to_markdown(res)]
    return "\n".join(lines)


def plot_png(res: Results) -> bytes:
    """Log-log error against time per result, one marker per method and setting."""
    import io

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = sorted({r.group for r in res.rows})
    fig, axes = plt.subplots(1, max(len(groups), 1), figsize=(5.2 * max(len(groups), 1), 4.6),
                             squeeze=False)
    if not groups:  # sections of facts and ratios only (costs, say): no panel to draw
        axes[0][0].axis("off")
        axes[0][0].text(0.5, 0.5, "no error-against-time rows in this run\n"
                        "(its facts and ratios are in bench.md)", ha="center", va="center")
    floor = 1e-17  # an exact result is drawn at the floor, not dropped
    for ax, g in zip(axes[0], groups):
        rows = [r for r in res.rows if r.group == g]
        methods = sorted({r.method + (" (f32)" if r.dtype == "float32" else "") for r in rows})
        markers = "os^vD<>pPX*h"
        for k, meth in enumerate(methods):
            pts = [r for r in rows
                   if r.method + (" (f32)" if r.dtype == "float32" else "") == meth]
            xs = [r.time_per_result for r in pts]
            ys = [max(r.max_rel_error, floor) if math.isfinite(r.max_rel_error) else 10.0
                  for r in pts]
            ax.loglog(xs, ys, markers[k % len(markers)], label=meth, alpha=0.8)
        ax.set_xlabel("time per result [s]")
        ax.set_ylabel("max relative error")
        ax.set_title(g)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6, loc="best")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def write(res: Results, out_dir: Path, plot: bool = True,
          tx: OutputTransaction | None = None, command: str = "scalebeam bench") -> list[Path]:
    """bench.json, bench.md, performance.md (the stated run of ``command``) and (with
    ``plot``) bench.png in ``out_dir``, all or nothing.  With ``tx`` they join that
    transaction (its owner commits)."""
    out_dir = Path(out_dir)
    paths = [out_dir / "bench.json", out_dir / "bench.md", out_dir / "performance.md"]
    with contextlib.nullcontext(tx) if tx is not None else OutputTransaction(out_dir) as t:
        t.write(paths[0], to_json(res))
        t.write(paths[1], to_markdown(res))
        t.write(paths[2], to_performance(res, command))
        if plot:
            paths.append(out_dir / "bench.png")
            t.write(paths[3], plot_png(res))
    return paths
