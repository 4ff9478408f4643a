"""A standard output that cannot take the result is an output fault: exit 3, one line on
stderr, no traceback, whether stdout was closed before the start or its reader went away
(``scalebeam run --json | head -c0``)."""
from __future__ import annotations

import os
import subprocess
import sys

from scalebeam_sym.cli.app import main

RUN = [sys.executable, "-m", "scalebeam_sym", "run", "dry", "--backend", "numpy", "--json"]


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith("scalebeam: error: cannot write standard output: "), err
    return lines[0]


def test_a_pipe_without_a_reader_is_exit_3_and_one_line():
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first byte: every write is EPIPE
    try:
        proc = subprocess.run(RUN, stdout=write, stderr=subprocess.PIPE, text=True,
                              timeout=300)
    finally:
        os.close(write)
    assert proc.returncode == 3, proc.stderr
    assert "broken pipe" in _one_line(proc.stderr)


def test_a_closed_stdout_is_exit_3_and_one_line(tmp_path):
    # the shell closes fd 1 of the command it execs: Python starts with no sys.stdout
    proc = subprocess.run(["sh", "-c", 'exec "$0" "$@" >&-', *RUN, "--out", "o"],
                          cwd=tmp_path, stderr=subprocess.PIPE, text=True, timeout=300)
    assert proc.returncode == 3, proc.stderr
    assert "it is closed" in _one_line(proc.stderr)
    assert list(tmp_path.iterdir()) == []  # refused before any work: no --out either


def test_closed_stdout_in_process_is_refused_before_any_work(monkeypatch, tmp_path, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "stdout", None)
    assert main(["run", "dry", "--backend", "numpy", "--out", "o"]) == 3
    assert "it is closed" in _one_line(capsys.readouterr().err)
    assert list(tmp_path.iterdir()) == []


def test_a_bad_option_with_a_closed_stdout_is_still_exit_2(monkeypatch, capsys):
    monkeypatch.setattr(sys, "stdout", None)
    assert main(["run", "--out", ""]) == 2
    assert "argument --out" in capsys.readouterr().err
