"""Progress of a free vibration's ring-down in simulated periods: on stderr from
``scalebeam run`` (plain lines off a terminal, none with --quiet), from ``run`` only when
asked, throttled, closed on an error and an interrupt, and without effect on the result."""
from __future__ import annotations

import io
import json

import numpy as np
import pytest

from scalebeam_sym.analysis.run import run
from scalebeam_sym.cli.app import main
from scalebeam_sym.results.progress import LineProgress, Progress

#: short: three periods of one mode (a fraction of a second)
FREE = {"load": {"kind": "free", "amplitude": 0.15, "periods": 3}}
FREE_TOML = '[load]\nkind = "free"\namplitude = 0.15\nperiods = 3\n'


class Recorder(Progress):
    """A silent progress that keeps what it was told."""

    made: list["Recorder"] = []

    def __init__(self, total, label, unit):
        super().__init__(total, label, unit)
        self.updates, self.restarts, self.closed = 0, [], False
        Recorder.made.append(self)

    def update(self, n: int = 1) -> None:
        self.updates += 1
        super().update(n)

    def restart(self, status: str = "") -> None:
        self.restarts.append(status)
        super().restart(status)

    def close(self) -> None:
        self.closed = True
        super().close()


@pytest.fixture
def recorder():
    Recorder.made = []
    return Recorder


@pytest.fixture
def long_run(monkeypatch):
    """Lines from the start, as for a run longer than QUIET_BELOW seconds."""
    monkeypatch.setattr("scalebeam_sym.results.progress.QUIET_BELOW", 0.0)


@pytest.mark.slow
def test_cli_run_of_a_free_load_shows_periods_on_stderr_and_none_when_quiet(
        tmp_path, capsys, long_run):
    scene = tmp_path / "ring.toml"
    scene.write_text(FREE_TOML)
    argv = ["run", str(scene), "--json", "--backend", "numpy"]
    assert main(argv) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["load"]["kind"] == "free"  # stdout stays the JSON alone
    err = out.err.splitlines()
    assert err and all(line.startswith("[ring-down] ") for line in err), err
    assert len(err) <= 12 and "\r" not in out.err  # plain lines off a terminal
    assert err[-1].startswith("[ring-down] 3/3 periods (100%)"), err[-1]
    assert main([*argv, "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_run_is_silent_unless_asked(capsys, long_run):
    run(FREE, backend="numpy")
    assert capsys.readouterr().err == ""
    run(FREE, backend="numpy", progress=True)
    err = capsys.readouterr().err.splitlines()
    assert err and err[-1].startswith("[ring-down] 3/3 periods (100%)")
    # a quick load reports nothing even when asked
    run({"load": {"kind": "ramp"}}, backend="numpy", progress=True)
    assert capsys.readouterr().err == ""


def test_the_result_is_the_same_bit_for_bit_with_progress(recorder):
    plain = run(FREE, backend="numpy")
    shown = run(FREE, backend="numpy", progress=recorder)
    assert shown.to_json() == plain.to_json()
    for name, curve in plain.curves.items():
        assert np.array_equal(shown.curves[name], curve), name
    (p,) = recorder.made
    assert (p.total, p.label, p.unit) == (3, "ring-down", "periods")
    assert p.done == 3 and p.closed
    # throttled: a look at the time every PROGRESS_EVERY evaluations at most, not one each
    from scalebeam_sym.loads.ringdown import PROGRESS_EVERY

    assert 1 <= p.updates <= plain.scalars["rhs_evaluations"] // PROGRESS_EVERY + 1


def test_the_progress_is_closed_on_an_interrupt(monkeypatch, recorder):
    from scalebeam_sym.numerics.vibration import ModalModel

    rhs, calls = ModalModel.rhs, []

    def interrupted(self, tau, y):
        calls.append(tau)
        if len(calls) > 2000:
            raise KeyboardInterrupt
        return rhs(self, tau, y)

    monkeypatch.setattr(ModalModel, "rhs", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run(FREE, backend="numpy", progress=recorder)
    (p,) = recorder.made
    assert p.closed and p.done < p.total


def test_the_progress_is_closed_when_the_budget_stops_the_run(monkeypatch, recorder):
    from scalebeam_sym.errors import CannotRun
    from scalebeam_sym.loads import ringdown

    monkeypatch.setattr(ringdown, "MAX_RHS_EVALUATIONS", 2000)
    monkeypatch.setattr(ringdown, "RHS_PER_PERIOD", 1.0)  # past the estimate before it
    with pytest.raises(CannotRun):
        run(FREE, backend="numpy", progress=recorder)
    (p,) = recorder.made
    assert p.closed and p.done < p.total


@pytest.mark.slow
def test_a_rerun_with_more_panels_starts_the_count_again(monkeypatch, recorder):
    from scalebeam_sym.numerics.vibration import ModalModel

    # two panels, too few for the film's quadrature: the run finds it out and reruns
    monkeypatch.setattr(ModalModel, "choose_panels", lambda self, *a, **k: self.panels)
    r = run({**FREE, "rtol": 1e-10}, backend="numpy", progress=recorder)
    (p,) = recorder.made
    assert p.restarts and all(s.startswith("rerun with ") for s in p.restarts)
    assert f"rerun with {r.scalars['panels']} panels" in p.restarts[-1]
    assert p.done == p.total == 3 and p.closed


def test_plain_lines_say_a_restart_at_once_and_count_again():
    class Clock:
        t = 0.0

        def __call__(self):
            return self.t

    clock, buf = Clock(), io.StringIO()
    p = LineProgress(10, "ring-down", "periods", stream=buf, clock=clock, quiet_below=0.0)
    for _ in range(10):
        clock.t += 1.0
        p.update()
    p.restart("rerun with 8 panels")
    for _ in range(10):
        clock.t += 3.0
        p.update()
    p.close()
    lines = buf.getvalue().splitlines()
    said = [i for i, line in enumerate(lines) if "0/10 periods (0%)" in line]
    assert len(said) == 1 and "; rerun with 8 panels" in lines[said[0]]
    assert any("5/10" in line for line in lines[said[0]:])  # counted again from 0
    assert lines[-1].startswith("[ring-down] 10/10 periods (100%)")


FORCED = {"effects": ["bending", "kelvin_voigt"], "beam": {"tau_B": 0.02},
          "load": {"kind": "forced", "force": 0.01, "omega_ratio_range": [0.95, 1.05],
                   "curve_points": 3}}


def test_a_forced_curve_tells_the_share_of_its_range_passed(recorder):
    r = run(FORCED, progress=recorder)
    (p,) = recorder.made
    assert (p.total, p.unit) == (100, "% of the range") and p.closed
    assert p.done == p.total and p.updates >= 2  # the first point, then the end
    plain = run(FORCED)
    assert np.array_equal(plain.curves["amplitude"], r.curves["amplitude"])
