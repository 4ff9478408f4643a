"""Clean ends: every process and temporary a command starts is gone when it exits, by
success, SIGINT or SIGTERM.

Each command runs with a mark in its environment, which every process it starts
inherits (worker processes, a Dask nanny and its workers, a compiler); after the exit
the process table (``/proc/*/environ``) must hold no process with that mark.  The
command's TMPDIR must be empty again and its working directory must hold nothing
(no ``dask-scratch-space/``).
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not Path("/proc/self/environ").exists(),
                                 reason="no /proc to read the process table from")]

MARK = "SCALEBEAM_TEST_MARK"
#: a free-vibration sweep: each point a ring-down, long enough to be signalled mid-way
FREE = ["sweep", "free", "--vary", "amplitude=0.05:0.2:16", "--quiet", "--backend", "numpy"]
CASES = {
    "processes": FREE + ["--workers", "2"],
    "dask_local": FREE + ["--dask", "local", "--workers", "2"],
}


def marked(mark: str) -> list[int]:
    """The running processes (not zombies) whose environment carries ``mark``."""
    found = []
    needle = f"{MARK}={mark}".encode()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if needle not in (entry / "environ").read_bytes().split(b"\0"):
                continue
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:  # gone, or not ours to read
            continue
        if state not in ("Z", "X"):
            found.append(int(entry.name))
    return found


def start(argv, tmp_path):
    mark = uuid.uuid4().hex
    work, tmp = tmp_path / "work", tmp_path / "tmp"
    work.mkdir()
    tmp.mkdir()
    env = {**os.environ, MARK: mark, "TMPDIR": str(tmp)}
    proc = subprocess.Popen([sys.executable, "-m", "scalebeam_sym", *argv], cwd=work, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, mark, work, tmp


def gone(mark: str, wait: float = 30.0) -> list[int]:
    """The marked processes still running after up to ``wait`` s (a guard against a slow
    reaper on a busy machine, not a timing assertion)."""
    end = time.monotonic() + wait
    while (left := marked(mark)) and time.monotonic() < end:
        time.sleep(0.2)
    return left


@pytest.mark.parametrize("how", list(CASES))
def test_a_finished_sweep_leaves_no_process_and_no_scratch(tmp_path, how):
    proc, mark, work, tmp = start(CASES[how], tmp_path)
    out, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err
    assert "zeta_positive" in out
    assert not gone(mark)
    assert not list(work.iterdir()) and not list(tmp.iterdir())


def signalled(argv, tmp_path, sig, processes: int, settle: float):
    """Run ``argv``, send ``sig`` once ``processes`` marked processes run (the command
    and its workers) and ``settle`` s more have passed; then every process and scratch
    must be gone, with one line saying so and no traceback."""
    proc, mark, work, tmp = start(argv, tmp_path)
    try:
        end = time.monotonic() + 300
        while len(marked(mark)) < processes and proc.poll() is None \
                and time.monotonic() < end:
            time.sleep(0.05)
        assert proc.poll() is None, proc.communicate()
        time.sleep(settle)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    return proc.returncode, err, mark, work, tmp


def assert_clean_end(returncode, err, mark, work, tmp, code):
    assert returncode == code, err
    assert "Traceback" not in err and "never retrieved" not in err, err
    assert err.strip().splitlines()[-1].startswith("scalebeam: interrupted"), err
    assert not gone(mark), "processes left running"
    assert not list(work.iterdir()) and not list(tmp.iterdir())


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
@pytest.mark.parametrize("how", list(CASES))
def test_a_signalled_sweep_leaves_no_process_and_no_scratch(tmp_path, how, sig, code):
    # the command and at least two workers run; a second on, into the chunks' work
    assert_clean_end(*signalled(CASES[how], tmp_path, sig, 3, 1.0), code)


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_sweep_signalled_while_its_cluster_starts_leaves_nothing(tmp_path, sig, code):
    # the signal arrives while the nannies start their workers (a worker process has
    # appeared; a worker takes seconds to import its modules): dask's own close fails on
    # a nanny still starting, and its exit hook would print that failure
    assert_clean_end(*signalled(CASES["dask_local"], tmp_path, sig, 2, 0.0), code)
