"""What every section of the benchmark shares: the run's sizes (:class:`Config`), its rows
and results, best-of-k timing with ``time.perf_counter``, the error of a row, the wall
time of a command in a fresh process, and the progress of the run."""
from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np


#: Python source of ``peak_kib()``, a process's own peak memory in KiB, for the bench's
#: subprocesses: VmHWM, not ru_maxrss, which for a child also counts its parent's memory
#: at the fork (Linux keeps the larger across exec), here the bench's own
PEAK_KIB = ("def peak_kib():\n"
            "    import resource\n"
            "    try:\n"
            "        with open('/proc/self/status') as fh:\n"
            "            return next(int(x.split()[1]) for x in fh if x.startswith('VmHWM:'))\n"
            "    except (OSError, StopIteration):\n"
            "        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n")


@dataclass(frozen=True)
class Config:
    """Sizes of one benchmark run (``quick`` finishes within a minute on 2 cores)."""

    quick: bool = False
    sweep_points: int = 300
    ref_points: int = 6
    repeats: int = 5
    eval_points: int = 1_000_000
    eval_ref_points: int = 400
    evalf_points: int = 20
    map_side: int = 200
    map_pointwise: int = 200
    gl_orders: tuple[int, ...] = (8, 16, 32, 64)
    uniform_points: tuple[int, ...] = (101, 1001, 10001)
    big_sweep: int = 10_000_000
    derive: bool = True
    #: integration cases to run (None: all)
    cases: tuple[str, ...] | None = None
    #: whole sweeps (benchmark/sweeps.py): the (θ0, ψ̇) map's side, the scaling map's
    #: side, the Dask and Zarr sweeps' points (0: not run)
    sweep_side: int = 200
    scaling_side: int = 400
    #: the side of the grid on which threads meet two independent processes (0: not run)
    executor_side: int = 1500
    dask_points: int = 1_000_000
    zarr_points: int = 10_000_000
    #: free-vibration runs: (modes, periods of the toolkit, periods of the baseline)
    vibration_runs: tuple[tuple[int, int, int], ...] = ((1, 20, 20), (3, 20, 2))
    #: the amplitude sweep of ring-downs (a backbone): (amplitudes, periods each)
    backbone_run: tuple[int, int] = (20, 4)

    @staticmethod
    def make(quick: bool) -> "Config":
        if not quick:
            return Config()
        return Config(quick=True, sweep_points=300, ref_points=3, repeats=3,
                      eval_points=1_000_000, eval_ref_points=150, evalf_points=5,
                      map_pointwise=40, gl_orders=(8, 32), uniform_points=(101, 1001),
                      big_sweep=0, dask_points=0, zarr_points=0, executor_side=0,
                      vibration_runs=((1, 1, 1),), backbone_run=(3, 1))


#: the progress of the command's run (commands/bench.py), while it runs; without one each
#: step is a line on stderr, as for a run from Python
_ACTIVE: list = []


def progress(msg: str) -> None:
    """Say what the bench does now: the command's bar or lines, else a line on stderr."""
    if _ACTIVE:
        _ACTIVE[-1].note(msg)
    else:
        print(f"[bench] {msg}", file=sys.stderr, flush=True)


def best_time(fn: Callable[[], object], repeats: int) -> tuple[float, object]:
    """Best wall time of ``repeats`` calls (one warm-up call first) and the last result.
    The previous call's result is freed before the clock starts: freeing it (megabytes of
    arrays for a sweep) is not the cost of the call being timed."""
    out = fn()
    best = math.inf
    for _ in range(repeats):
        out = None
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def best_times_in_turns(fns: dict[str, Callable[[], object]], repeats: int
                        ) -> tuple[dict[str, float], dict[str, object]]:
    """Best wall time of each callable and its last result, the calls taken in turns (one
    warm-up call of each, then ``repeats`` turns of one call each): a load that comes and
    goes on a shared machine weighs on every callable, not on the one it met."""
    outs = {k: fn() for k, fn in fns.items()}
    best = {k: math.inf for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            outs[k] = None  # freed before the clock starts, as in best_time
            t = time.perf_counter()
            outs[k] = fn()
            best[k] = min(best[k], time.perf_counter() - t)
    return best, outs


def rel_err(values, refs) -> float:
    v = np.asarray(values, float).ravel()
    r = np.asarray(refs, float).ravel()
    if not np.all(np.isfinite(v)):
        return math.inf
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.where(r != 0, np.abs(v - r) / np.abs(r), np.abs(v - r))
    return float(np.max(e)) if e.size else math.nan


@dataclass
class Row:
    group: str
    case: str
    method: str
    setting: str
    max_rel_error: float
    time_per_result: float
    results: int
    dtype: str = "float64"
    note: str = ""

    def as_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class Results:
    config: Config
    rows: list[Row] = field(default_factory=list)
    ratios: dict = field(default_factory=dict)
    facts: dict = field(default_factory=dict)
    #: 50-digit references per integration case, at its ref_index (not reported)
    references: dict = field(default_factory=dict, repr=False)

    def add(self, row: Row) -> Row:
        self.rows.append(row)
        progress(f"{row.group:11s} {row.case:16s} {row.method:24s} {row.setting:14s} "
                 f"err {row.max_rel_error:9.2e}  {row.time_per_result:9.3e} s/result")
        return row

    def find(self, group: str, case: str, method: str, setting: str = "") -> Row | None:
        for r in self.rows:
            if (r.group, r.case, r.method) == (group, case, method) and (
                    not setting or r.setting == setting):
                return r
        return None


def cli_once(args: list[str], env: dict[str, str] | None = None) -> float:
    """Wall time of ``python -m scalebeam_sym ARGS`` in a fresh process, with byte-compiled
    modules as an installed package has them (PYTHONDONTWRITEBYTECODE would make every
    start compile the package again, about 60 ms); ``env``: variables set for it; raises
    RuntimeError when it fails."""
    env = {**{k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"},
           **(env or {})}
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "scalebeam_sym", *args],
                          capture_output=True, text=True, env=env)
    dt = time.perf_counter() - t
    if proc.returncode != 0:
        raise RuntimeError(f"scalebeam {' '.join(args)} failed: {proc.stderr.strip()}")
    return dt


def cli_seconds(args: list[str], repeats: int) -> float:
    """Best :func:`cli_once` time of ``repeats`` runs after one warm-up run (which writes
    the bytecode; the C library is cached by then)."""
    cli_once(args)
    return min(cli_once(args) for _ in range(repeats))
