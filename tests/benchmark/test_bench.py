"""The benchmark machinery on a tiny configuration: rows, errors, atomic output, CLI.

No timing assertions: times are recorded, never compared with a threshold.
"""
from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from scalebeam_sym.benchmark import methods as M
from scalebeam_sym.benchmark import report, runner
from scalebeam_sym.cli.app import main

from bench_config import TINY


@pytest.fixture(scope="module")
def results():
    return runner.run(TINY)


@pytest.mark.slow
def test_every_section_has_rows(results):
    groups = {r.group for r in results.rows}
    assert groups == {"integration", "map", "evaluators", "derivatives", "sweeps",
                      "vibration", "sensitivities", "fit", "design", "state"}
    methods = {(r.group, r.method) for r in results.rows}
    for need in [("integration", "default (adaptive GK15)"),
                 ("integration", "published trapezoid"), ("integration", "Gauss-Legendre"),
                 ("integration", "trapezoid (engaged)"), ("integration", "Simpson (engaged)"),
                 ("integration", "scipy quad per point"),
                 ("evaluators", "hand-written NumPy"), ("evaluators", "generated numpy"),
                 ("evaluators", "lambdify cse=True"), ("evaluators", "lambdify (no cse)"),
                 ("evaluators", "SymPy subs/evalf"), ("derivatives", "generated symbolic"),
                 ("derivatives", "central difference")]:
        assert need in methods, need
    assert any(r.dtype == "float32" for r in results.rows)


@pytest.mark.slow
def test_errors_are_measured_against_the_reference(results):
    for r in results.rows:
        assert r.results > 0 and r.time_per_result > 0
        assert math.isfinite(r.max_rel_error) or r.method == "Gauss-Legendre", r
    dflt = results.find("integration", "ramp", "default (adaptive GK15)", "rtol 1e-10")
    pub = results.find("integration", "ramp", "published trapezoid", "N=100, H(0)=1/2")
    # the tolerance-driven default meets its tolerance against the 50-digit reference;
    # the published method is off by 4e-4..7e-2 (issue), far more than rounding
    assert dflt.max_rel_error <= 1e-10
    assert 1e-5 < pub.max_rel_error < 1e-1
    f32 = [r for r in results.rows if r.dtype == "float32"]
    assert all(1e-9 < r.max_rel_error < 1e-3 for r in f32)
    ratios = results.ratios
    assert "carreau_sweep_speedup_vs_published" in ratios
    # the sweep-size series: every size measured against its own end-point references
    for P in runner.SWEEP_SIZES:
        row = results.find("integration", "ramp", "default (adaptive GK15)",
                           f"rtol 1e-10, sweep of {P}")
        assert row is not None and row.results == P and row.max_rel_error <= 1e-10
        assert f"carreau_sweep_speedup_vs_published[sweep of {P}]" in ratios
    assert "newtonian_map_speedup" in ratios
    assert "evaluator_time_vs_handwritten[generated numpy, curve]" in ratios
    assert "evaluator_time_vs_handwritten[generated c, random]" in ratios


@pytest.mark.slow
def test_reference_is_independent_of_its_splitting():
    # two different graded splittings of the same 50-digit integral agree far below 1e-10
    from scalebeam_sym.benchmark import reference as R

    fl = R.Fluid(0.2205882352941177, 1250.0, 0.01, 1.25)
    a = R.ramp_WD(5.0, 0.0, 0.18, 1.0, fl)[0]
    import mpmath
    with mpmath.workdps(50):
        b = mpmath.quad(lambda x: fl.moment(x, mpmath.mpf(5), mpmath.mpf(1)),
                        mpmath.linspace(0, mpmath.mpf(0.18), 40))
    assert abs(a - b) <= mpmath.mpf(10) ** -30 * abs(a)


@pytest.mark.slow
def test_outputs_written_atomically(results, tmp_path, monkeypatch):
    paths = report.write(results, tmp_path)
    assert sorted(p.name for p in paths) == ["bench.json", "bench.md", "bench.png",
                                             "performance.md"]
    doc = json.loads((tmp_path / "bench.json").read_text("utf-8"))
    assert len(doc["rows"]) == len(results.rows)
    md = (tmp_path / "bench.md").read_text("utf-8")
    assert "| case | method | setting | dtype | max rel. error | time per result |" in md
    assert (tmp_path / "bench.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    before = (tmp_path / "bench.json").read_bytes()

    def boom(src, dst):
        raise OSError("disk full")
    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        report.write(results, tmp_path, plot=False)
    monkeypatch.undo()
    # the old file is intact and no temporary file is left behind
    assert (tmp_path / "bench.json").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bench.json", "bench.md",
                                                          "bench.png", "performance.md"]


@pytest.mark.slow
def test_json_is_standard(results):
    text = report.to_json(results)
    json.loads(text, parse_constant=lambda c: pytest.fail(f"non-standard JSON {c}"))


def test_cli_bad_section_is_one_line_exit_2(capsys):
    assert main(["bench", "--sections", "nonsense"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--sections" in err[0] and "integration" in err[0]


def test_cli_runs_one_section(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(runner.Config, "make", staticmethod(lambda quick: TINY))
    assert main(["bench", "--quick", "--sections", "derivatives", "--json",
                 "--out", str(tmp_path), "--no-plot"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {r["group"] for r in doc["rows"]} == {"derivatives"}
    assert (tmp_path / "bench.json").is_file() and not (tmp_path / "bench.png").exists()


def test_a_run_without_rows_still_writes_its_files(tmp_path):
    # `bench --sections costs` records facts and ratios only: the plot says so instead
    # of failing on zero panels
    empty = runner.Results(TINY)
    empty.facts["total_seconds"] = 1.0
    paths = report.write(empty, tmp_path)
    assert [p.name for p in paths] == ["bench.json", "bench.md", "performance.md",
                                       "bench.png"]
    assert (tmp_path / "bench.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "total_seconds" in (tmp_path / "bench.md").read_text()


def test_the_performance_page_states_its_run(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(runner.Config, "make", staticmethod(lambda quick: TINY))
    out = tmp_path / "docs"
    assert main(["bench", "--quick", "--sections", "derivatives", "--out", str(out),
                 "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["bench.json", "bench.md", "bench.png",
                                                     "performance.md"]
    page = (out / "performance.md").read_text("utf-8")
    facts = json.loads((out / "bench.json").read_text("utf-8"))["facts"]
    # the command (the directory by its name, no path of the machine), quick, the date
    # and the cores of this run, and its tables
    assert "- command: `scalebeam bench --quick --sections derivatives --out docs/`" in page
    assert str(tmp_path) not in page
    assert "- run: quick" in page
    assert f"- date: {facts['date']}" in page and facts["sections"] == ["derivatives"]
    assert f"- machine: {os.cpu_count()} cores" in page
    assert "**derivatives**" in page and "**sweeps**" not in page
    assert (out / "bench.md").read_text("utf-8") in page
    full = runner.Results(runner.Config())
    full.facts.update(cpu_count=2, date="2000-01-01", total_seconds=1.0)
    assert "- run: full" in report.to_performance(full, "scalebeam bench")


def test_published_port_uses_matlab_heaviside():
    # at θ0 = 0 the first sample ψ = 0 sits exactly on the jump: H(0) = 1/2 there
    case = runner.integration_cases(TINY)[0].subset([0])
    psi, psidot = case.published_grid(100)
    assert psi[0] == 0.0 and psidot[0] == case.psidot
    assert np.isfinite(M.published(case)).all()


def test_times_print_in_the_unit_their_rounded_value_belongs_to():
    assert report._fmt_time(9.996e-7) == "1 µs"  # not "1e+03 ns"
    assert report._fmt_time(999.4e-9) == "999 ns"
    assert report._fmt_time(1.4e-6) == "1.4 µs"
    assert report._fmt_time(2.5) == "2.5 s"


@pytest.mark.slow
def test_vibration_rows_and_ratio(results):
    rows = [r for r in results.rows if r.group == "vibration"]
    runs = [r for r in rows if r.case.startswith("free")]
    assert {r.method for r in runs} == {
        "toolkit, compiled (one C call: span panels, DOP853, events)",
        "toolkit, Python reference path (NumPy modal sums, solve_ivp)",
        "solve_ivp + quad (hand-written NumPy)"}
    # each is measured against the rtol 1e-13 reference ring-down over the same periods
    assert all(0 < r.max_rel_error < 1e-5 for r in runs)
    assert results.ratios["free_vibration_speedup[1 modes]"] > 0
    assert results.ratios["free_vibration_compiled_over_python[1 modes]"] > 0
    backbone = [r for r in rows if r.case.startswith("backbone")]
    assert len(backbone) == 2 and all(r.results == 2 for r in backbone)
    assert results.ratios["backbone_speedup[2 amplitudes]"] > 0


@pytest.mark.slow
def test_fit_rows_and_ratio(results):
    rows = [r for r in results.rows if r.group == "fit"]
    assert {r.method for r in rows} == {"least_squares, exact Jacobian",
                                        "least_squares, 2-point Jacobian"}
    # noise-free 50-digit data: the exact-Jacobian fit recovers the parameters that made
    # them to far below the data's rounding-limited resolution
    exact = [r for r in rows if r.method == "least_squares, exact Jacobian"]
    assert all(r.max_rel_error < 1e-8 for r in exact)
    assert all(results.ratios[f"fit_time_2point_vs_exact[{r.case}]"] > 0 for r in exact)


@pytest.mark.slow
def test_design_rows_and_ratio(results):
    rows = [r for r in results.rows if r.group == "design"]
    assert {r.method for r in rows} == {"SLSQP, exact gradients",
                                        "SLSQP, 2-point finite differences"}
    # both end stationary (scaled gradient along the free variables; SLSQP ftol 1e-12)
    assert all(r.max_rel_error < 1e-3 for r in rows)
    assert any(k.startswith("design_time_2point_vs_exact[") for k in results.ratios)


@pytest.mark.slow
def test_sensitivity_rows_and_ratios(results):
    rows = [r for r in results.rows if r.group == "sensitivities"]
    assert {r.method for r in rows} == {"value alone", "exact sensitivity vector",
                                        "central differences"}
    # central differences at a step of 1e-6 agree with the exact vector to about
    # sqrt(eps)·(step-limited truncation), far below 1e-6: a wrong exact vector would not
    fd = [r for r in rows if r.method == "central differences"]
    assert all(r.max_rel_error < 1e-6 for r in fd)
    for key in ("ramp", "sine"):
        assert results.ratios[f"sensitivities_cost_vs_value[{key}]"] > 0
        assert results.ratios[f"inputs[{key}]"] >= 10


@pytest.mark.slow
def test_state_rows_and_ratios(results):
    rows = [r for r in results.rows if r.group == "state"]
    assert {(r.case, r.method) for r in rows} == {
        (f"{load} point", case) for load in ("ramp", "sine")
        for case in ("no state", "memory (lambda_M = 0.1 s)")}
    # each run meets rtol 1e-8 by its own estimate (inf where it did not converge), and
    # that estimate bounds its error: a run a thousand times tighter agrees to within it
    assert all(r.max_rel_error <= 1e-8 for r in rows)
    for load in ("ramp", "sine"):
        assert results.ratios[f"state_cost_vs_viscous[{load}, memory (lambda_M = 0.1 s)]"] > 0


def test_best_times_in_turns_alternates_the_calls_and_keeps_each_best(monkeypatch):
    import scalebeam_sym.benchmark.runner as runner

    now, order = [0.0], []
    costs = iter([0.03, 0.01, 0.02, 0.05, 0.04, 0.02])  # warm-ups, then two turns

    def fake(name):
        def call():
            order.append(name)
            now[0] += next(costs)
            return len(order)
        return call
    monkeypatch.setattr(runner.time, "perf_counter", lambda: now[0])
    best, outs = runner.best_times_in_turns({"a": fake("a"), "b": fake("b")}, 2)
    assert order == ["a", "b", "a", "b", "a", "b"]
    assert best == {"a": pytest.approx(0.02), "b": pytest.approx(0.02)}
    assert outs == {"a": 5, "b": 6}
