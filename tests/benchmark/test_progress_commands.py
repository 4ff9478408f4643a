"""Progress of check-paper and bench: the sweep's printer (a bar on a terminal, a few plain
lines otherwise, none with --quiet), with the step running shown beside the counts."""
import io
import os

import pytest

from scalebeam_sym.benchmark import runner
from scalebeam_sym.cli.app import main
from scalebeam_sym.results.progress import BarProgress, LineProgress

from bench_config import TINY


class _Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_a_note_shows_on_the_bar_at_once_and_on_lines_with_their_count(monkeypatch):
    clock, buf = _Clock(), io.StringIO()
    monkeypatch.setattr("shutil.get_terminal_size",
                        lambda fallback=None: os.terminal_size((200, 24)))
    bar = BarProgress(3, "bench", "sections", stream=buf, clock=clock)
    clock.t = 1.0
    bar.note("sweeps: 400x400 scaling")
    assert buf.getvalue().endswith("; sweeps: 400x400 scaling\033[K")
    # a long step name is cut at the terminal's width: a wrapped line is not redrawn
    monkeypatch.setattr("shutil.get_terminal_size",
                        lambda fallback=None: os.terminal_size((40, 24)))
    clock.t = 2.0
    bar.note("x" * 200)
    last = buf.getvalue().rsplit("\r", 1)[1]
    assert len(last.replace("\033[K", "")) == 39
    monkeypatch.setattr("shutil.get_terminal_size",
                        lambda fallback=None: os.terminal_size((200, 24)))
    clock.t = 3.0
    bar.update(3)
    bar.close()
    assert buf.getvalue().endswith("left\033[K\n")  # the total, without a step's name

    buf = io.StringIO()
    lines = LineProgress(10, "check-paper", "checks", stream=buf, clock=clock,
                         quiet_below=0.0, min_interval=0.0)
    lines.note("equation eq1")
    assert buf.getvalue() == ""  # a note alone prints no line
    for k in range(10):
        lines.note(f"panel fig{k}")
        clock.t += 1.0
        lines.update()
    lines.close()
    out = buf.getvalue().splitlines()
    assert 5 <= len(out) <= 11 and "; panel fig0" in out[0]
    assert out[-1].startswith("[check-paper] 10/10 checks (100%)")


def test_check_paper_progress_lines_and_quiet(capsys, monkeypatch):
    monkeypatch.setattr("scalebeam_sym.results.progress.QUIET_BELOW", 0.0)  # as for a long run
    argv = ["check-paper", "--json", "--quick", "--only", "claims"]
    assert main(argv) == 0
    err = capsys.readouterr().err.splitlines()
    assert err and all(line.startswith("[check-paper] ") for line in err)
    assert len(err) <= 12 and "checks (100%)" in err[-1] and "left" in err[0]
    assert "; claim " in err[0]
    assert main([*argv, "--quiet"]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.slow
def test_bench_progress_over_sections_and_quiet(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(runner.Config, "make", staticmethod(lambda quick: TINY))
    monkeypatch.setattr("scalebeam_sym.results.progress.QUIET_BELOW", 0.0)
    argv = ["bench", "--quick", "--sections", "derivatives,costs", "--json", "--no-plot"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err and all(line.startswith("[bench] ") for line in err)
    assert any("/2 sections" in line and "left; " in line for line in err)
    assert sum("wrote" in line for line in err) == 3  # bench.json, bench.md, performance.md
    assert main([*argv, "--quiet", "--out", str(tmp_path / "b")]) == 0
    assert capsys.readouterr().err == ""
    # from Python, without a bar, each step is still a line
    runner.progress("a step")
    assert capsys.readouterr().err == "[bench] a step\n"


@pytest.mark.parametrize("command", ["check-paper", "bench"])
def test_quiet_is_in_the_help(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    assert "--quiet" in capsys.readouterr().out
