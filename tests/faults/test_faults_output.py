"""Fault injection on output: every failure of a command's --out is one line naming the
path and the reason, exit code 3 (2 for bad input, 130/143 for SIGINT/SIGTERM), and leaves
no file of the command and no temporary in the target directory.

Failures that need privileges to produce for real (a read-only directory for root, a full
disk) are simulated by making the system call fail with the errno it would give.
"""
from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import scalebeam_sym.results.transaction as sio
from scalebeam_sym.cli.app import main
from scalebeam_sym.errors import OutputError, UserError
from scalebeam_sym.results.transaction import OutputTransaction

RUN = ["run", "dry"]
SWEEP = ["sweep", "dry", "--vary", "eta=3:5:3"]


def _entries(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir()) if d.exists() else []


def _one_line_error(capsys) -> str:
    """The one error line on stderr (progress lines of check-paper and bench start with
    "["); no traceback."""
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if not ln.startswith("[")]
    assert len(lines) == 1 and lines[0].startswith("scalebeam: error: "), err
    return lines[0]


def _read_only(monkeypatch, directory: Path) -> None:
    """Make ``directory`` refuse new files: for real (chmod) unless we are root, whom
    permissions do not stop; then the creation fails with the EACCES it would give."""
    if os.geteuid() != 0:
        directory.chmod(0o555)
        return
    real = tempfile.mkstemp

    def mkstemp(*args, dir=None, **kwargs):
        if dir is not None and Path(dir).resolve() == directory.resolve():
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(dir))
        return real(*args, dir=dir, **kwargs)

    monkeypatch.setattr(sio.tempfile, "mkstemp", mkstemp)


# ----------------------------------------------------------------------------- where --out points
@pytest.mark.parametrize("argv", [RUN, SWEEP], ids=["run", "sweep"])
def test_read_only_directory_exit_3_names_it(tmp_path, monkeypatch, capsys, argv):
    out = tmp_path / "ro"
    out.mkdir()
    _read_only(monkeypatch, out)
    try:
        assert main([*argv, "--out", str(out)]) == 3
    finally:
        out.chmod(0o755)
    err = _one_line_error(capsys)
    assert str(out) in err and "ermission denied" in err
    assert _entries(out) == []


@pytest.mark.parametrize("argv", [RUN, SWEEP, ["check-paper", "--only", "figures", "--quick"],
                                  ["bench", "--quick"], ["compare"]],
                         ids=["run", "sweep", "check-paper", "bench", "compare"])
def test_out_below_a_file_exit_3_before_any_work(tmp_path, monkeypatch, capsys, argv):
    blocker = tmp_path / "results.txt"
    blocker.write_text("not a directory")
    # the command must refuse the target before computing anything
    import scalebeam_sym.benchmark.runner as runner
    import scalebeam_sym.analysis.run as simulate
    import paper_check.figures as figures

    def no_work(*a, **k):
        raise AssertionError("work started before the output target was checked")

    monkeypatch.setattr(runner, "run", no_work)
    monkeypatch.setattr(simulate, "run", no_work)
    monkeypatch.setattr(figures, "compute_panel", no_work)
    monkeypatch.setattr("scalebeam_sym.sweeps.driver.run_sweep", no_work)
    monkeypatch.setattr("scalebeam_sym.studies.compare.compare", no_work)
    for out in (blocker / "sub", blocker):
        assert main([*argv, "--out", str(out)]) == 3
        err = _one_line_error(capsys)
        assert str(blocker) in err and "not a directory" in err
    assert _entries(tmp_path) == ["results.txt"]
    assert blocker.read_text() == "not a directory"


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="no /proc pseudo file system")
@pytest.mark.parametrize("target", ["/proc", "/proc/scalebeam-out"])
def test_pseudo_file_system_exit_3(capsys, target):
    assert main([*RUN, "--out", target]) == 3
    assert target in _one_line_error(capsys)
    assert not Path("/proc/scalebeam-out").exists()


def test_missing_parents_are_created_and_removed_again(tmp_path, monkeypatch, capsys):
    out = tmp_path / "a" / "b" / "c"
    _fail_on_write(monkeypatch, 1)
    assert main([*RUN, "--out", str(out)]) == 3
    _one_line_error(capsys)
    assert _entries(tmp_path) == []  # a, a/b and a/b/c were ours: all gone


# ----------------------------------------------------------------------------- writing fails
def _fail_on_write(monkeypatch, n_ok: int, err: int = errno.ENOSPC) -> None:
    """The (n_ok+1)-th chunk written by any output fails with ``err`` (ENOSPC: full disk)."""
    calls = [0]
    real = sio._write_all

    def write_all(fd, chunk):
        calls[0] += 1
        if calls[0] > n_ok:
            raise OSError(err, os.strerror(err))
        real(fd, chunk)

    monkeypatch.setattr(sio, "_write_all", write_all)


@pytest.mark.parametrize("argv,n_ok", [(RUN, 0), (RUN, 1), (SWEEP, 1), (SWEEP, 2)],
                         ids=["run-first", "run-second", "sweep-second", "sweep-third"])
def test_full_disk_exit_3_nothing_left(tmp_path, monkeypatch, capsys, argv, n_ok):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("someone else's file")
    _fail_on_write(monkeypatch, n_ok)
    assert main([*argv, "--out", str(out)]) == 3
    err = _one_line_error(capsys)
    assert "No space left on device" in err and str(out) in err
    assert _entries(out) == ["keep.txt"]


def test_full_disk_during_check_paper_report(tmp_path, monkeypatch, capsys):
    import paper_check.figures as figures

    monkeypatch.setattr(figures, "panel_ids", lambda: ["fig3b"])
    out = tmp_path / "report"
    _fail_on_write(monkeypatch, 3)  # the panel's PNG and CSV, report.md; report.html fails
    assert main(["check-paper", "--only", "figures", "--quick", "--out", str(out)]) == 3
    err = _one_line_error(capsys)
    assert "report.html" in err and "No space left" in err
    assert not out.exists()


@pytest.mark.slow
def test_full_disk_during_bench(tmp_path, monkeypatch, capsys):
    from scalebeam_sym.benchmark import runner

    tiny = runner.Config(quick=True, sweep_points=4, ref_points=2, repeats=1, eval_points=50,
                         eval_ref_points=2, evalf_points=1, map_side=3, map_pointwise=2,
                         gl_orders=(8,), uniform_points=(11,), big_sweep=0, derive=False,
                         cases=("ramp",))
    monkeypatch.setattr(runner.Config, "make", staticmethod(lambda quick: tiny))
    out = tmp_path / "bench"
    _fail_on_write(monkeypatch, 1)
    assert main(["bench", "--sections", "integration", "--no-plot", "--out", str(out)]) == 3
    assert "bench.md" in _one_line_error(capsys)
    assert not out.exists()


@pytest.mark.parametrize("argv,name", [(RUN, "dry.csv"), (SWEEP, "dry_sweep.csv")],
                         ids=["run", "sweep"])
def test_directory_named_like_an_output_file(tmp_path, capsys, argv, name):
    out = tmp_path / "out"
    (out / name).mkdir(parents=True)
    assert main([*argv, "--out", str(out)]) == 3
    err = _one_line_error(capsys)
    assert str(out / name) in err and "directory" in err
    assert _entries(out) == [name] and _entries(out / name) == []


def test_rename_failing_half_way_undoes_the_renames(tmp_path, monkeypatch, capsys):
    """The second rename fails: the first file is taken back and the file it replaced (an
    earlier run's output) is restored byte for byte."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "dry.json").write_text("previous run")
    real, calls = os.replace, [0]

    def replace(src, dst):
        if str(src).endswith(".tmp"):
            calls[0] += 1
            if calls[0] == 2:
                raise OSError(errno.EIO, os.strerror(errno.EIO))
        return real(src, dst)

    monkeypatch.setattr(sio.os, "replace", replace)
    assert main([*RUN, "--out", str(out)]) == 3
    assert "Input/output error" in _one_line_error(capsys)
    assert calls[0] == 2  # one rename had happened and was undone
    assert _entries(out) == ["dry.json"]
    assert (out / "dry.json").read_text() == "previous run"


def test_a_successful_run_replaces_old_output_and_leaves_no_backup(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "dry.json").write_text("previous run")
    assert main([*RUN, "--out", str(out)]) == 0
    assert _entries(out) == ["dry.csv", "dry.json", "dry.png"]
    assert json.loads((out / "dry.json").read_text())["scene"] == "dry"


def test_bad_input_after_the_target_was_created_removes_it(tmp_path, capsys):
    out = tmp_path / "new"
    assert main(["sweep", "dry", "--vary", "eta=0.5:2:3", "--out", str(out)]) == 2
    assert "eta" in _one_line_error(capsys)
    assert not out.exists()


def test_internal_error_while_rendering_leaves_nothing(tmp_path, monkeypatch):
    import scalebeam_sym.plot.base as plots

    monkeypatch.setattr(plots, "sweep_figure", lambda r: 1 / 0)
    out = tmp_path / "out"
    with pytest.raises(ZeroDivisionError):
        main([*SWEEP, "--out", str(out)])
    assert not out.exists()


def test_output_error_is_a_user_error_with_exit_code_3():
    assert issubclass(OutputError, UserError) and issubclass(OutputError, OSError)
    assert OutputError.exit_code == 3


def test_transaction_used_directly_rolls_back_on_exception(tmp_path):
    with pytest.raises(KeyError):
        with OutputTransaction(tmp_path / "t") as tx:
            tx.write("a.txt", "a")
            tx.write("b.bin", (b"x" * 10 for _ in range(3)))
            assert tx.read("a.txt") == b"a"
            raise KeyError("boom")
    assert not (tmp_path / "t").exists()
    with OutputTransaction(tmp_path / "t") as tx:
        tx.write("a.txt", "a")
        tx.write("b.bin", (b"x" * 10 for _ in range(3)))
    assert _entries(tmp_path / "t") == ["a.txt", "b.bin"]
    assert (tmp_path / "t" / "b.bin").read_bytes() == b"x" * 30


# ----------------------------------------------------------------------------- plots
@pytest.mark.slow
@pytest.mark.parametrize("values", [[1.0, np.inf, 2.0], [np.nan] * 3, [np.inf] * 3,
                                    [1e308, -1e308, 0.0], [5e-324, 1.0, 1e308],
                                    [1e-320, 2e-320, 3e-320]],
                         ids=["inf", "all-nan", "all-inf", "huge", "span", "subnormal"])
@pytest.mark.parametrize("two_axes", [False, True])
def test_sweep_plot_with_non_finite_or_extreme_values(values, two_axes):
    from scalebeam_sym.sweeps.result import SweepResult
    from scalebeam_sym.plot.base import render_sweep_png

    z = np.array(values)
    axes = {"delta_L": np.array([1e-4, 1e-3, 1e-2])}
    if two_axes:
        axes["eta"] = np.array([3.0, 4.0])
        z = np.stack([z, z], axis=1)
    res = SweepResult("s", "ramp", ["bending", "scales", "fluid"], axes, {"RED": z},
                      log_axes=("delta_L",))
    png = render_sweep_png(res)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_sweep_with_infinite_results_writes_its_plot(tmp_path, monkeypatch, capsys):
    import scalebeam_sym.sweeps.driver as sw

    real = sw.run_sweep

    def with_inf(*a, **k):
        res = real(*a, **k)
        res.results["U_el"][1] = np.inf
        return res

    monkeypatch.setattr(sw, "run_sweep", with_inf)
    assert main([*SWEEP, "--out", str(tmp_path)]) == 0
    assert (tmp_path / "dry_sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((tmp_path / "dry_sweep.json").read_text())["results"]["U_el"][1] is None


# ----------------------------------------------------------------------------- sizes
def test_grid_too_large_for_memory_is_refused_before_resolving(monkeypatch, capsys):
    from scalebeam_sym.scene.scene import Scene

    def no_resolve(*a, **k):
        raise AssertionError("the grid was resolved before its size was checked")

    monkeypatch.setattr(Scene, "resolve", no_resolve)
    monkeypatch.setattr(np, "meshgrid", no_resolve)
    assert main(["sweep", "--vary", "delta_L=1e-5:1e-2:100000:log",
                 "--vary", "eta=3:10:100000"]) == 2
    err = _one_line_error(capsys)
    assert "100000 x 100000" in err and "memory" in err
    # the library's hint, as the command line says it
    assert err.startswith("scalebeam: error: --vary: grid") and "--out DIR --format zarr" in err


def test_grid_size_estimate_against_given_memory():
    from scalebeam_sym.errors import InputError
    from scalebeam_sym.sweeps.sizes import check_grid_size, grid_bytes

    need = grid_bytes((1000, 1000))
    check_grid_size((1000, 1000), available=need)
    with pytest.raises(InputError, match="1000 x 1000"):
        check_grid_size((1000, 1000), available=need / 2)


@pytest.mark.parametrize("scene", ["default", "sine", "dry"])
def test_grid_size_estimate_covers_the_arrays_a_sweep_returns(scene):
    from scalebeam_sym.sweeps.sizes import WORK_FACTOR, grid_bytes
    from scalebeam_sym.sweeps.driver import sweep

    extra = {"sine": {"omega_ratio": np.linspace(0.5, 2, 5)}}.get(
        scene, {"eta": np.linspace(3, 6, 5)})
    res = sweep(scene, {"delta_L": np.geomspace(1e-4, 1e-2, 4), **extra} if scene != "dry"
                else extra)
    points = int(np.prod(res.shape))
    held = sum(np.asarray(a).nbytes for a in res.results.values()) + \
        len(res.axes) * points * 8  # the results and the grids of the axes
    # the result arrays alone, before the working factor: RESULTS_PER_POINT is a bound
    assert held <= grid_bytes(res.shape) / WORK_FACTOR


def test_a_store_too_large_for_its_disk_is_refused_before_it_exists(tmp_path, monkeypatch,
                                                                   capsys):
    from scalebeam_sym.sweeps import sizes

    monkeypatch.setattr(sizes, "free_disk", lambda path: 2.0**20)  # a disk with 1 MiB free
    out = tmp_path / "out"
    assert main(["sweep", "dry", "--format", "zarr", "--out", str(out), "--quiet",
                 "--vary", "eta=3:5:1000", "--vary", "n=1:9:1000"]) == 2
    err = _one_line_error(capsys)
    assert "1000 x 1000" in err and "of disk for its store" in err and "1 MiB" not in err
    assert "0.000977 GiB is free" in err
    assert not out.exists()


def test_store_size_estimate_covers_a_real_store(tmp_path):
    from scalebeam_sym.errors import InputError
    from scalebeam_sym.sweeps.driver import sweep
    from scalebeam_sym.sweeps.sizes import check_store_size, store_bytes

    store = tmp_path / "s.zarr"
    sweep("default", {"eta": np.linspace(3, 6, 40), "delta_L": np.geomspace(1e-4, 1e-2, 30)},
          store=store, backend="numpy")
    written = sum(p.stat().st_size for p in store.rglob("*") if p.is_file())
    # the estimate is an upper bound of what the store holds (metadata included)
    assert written <= store_bytes((40, 30), parts=1)
    need = store_bytes((40, 30))
    check_store_size((40, 30), tmp_path / "new.zarr", available=need)
    with pytest.raises(InputError, match="40 x 30"):
        check_store_size((40, 30), tmp_path / "new.zarr", available=need / 2)
    # a store being resumed counts what it holds already as room
    check_store_size((40, 30), store, available=None)


# ----------------------------------------------------------------------------- signals
_DRIVER = textwrap.dedent("""
    import os, sys, time
    from pathlib import Path
    import scalebeam_sym.results.transaction as sio
    from scalebeam_sym.cli.app import main

    marker, where, argv = Path(sys.argv[1]), sys.argv[2], sys.argv[3:]
    if where == "write":    # stall while a temporary is being written
        real = sio._write_all
        def stall(fd, chunk):
            real(fd, chunk)
            marker.touch()
            time.sleep(60)
        sio._write_all = stall
    elif where == "compute":  # stall while the sweep computes, the target already open
        import scalebeam_sym.sweeps.driver as sw
        def stall(*a, **k):
            marker.touch()
            time.sleep(60)
        sw.run_sweep = stall
    else:                   # stall between two renames of the commit
        real = os.replace
        def stall(src, dst):
            real(src, dst)
            if str(src).endswith(".tmp") and not marker.exists():
                marker.touch()
                time.sleep(1.0)
        sio.os.replace = stall
    sys.exit(main(argv))
""")


def _wait_for(cond, proc, limit=60.0):
    deadline = time.monotonic() + limit
    while not cond():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the command never reached the point to interrupt"
        time.sleep(0.005)


def _signal_case(tmp_path, where, sig):
    out = tmp_path / "out"
    marker = tmp_path / "marker"
    proc = subprocess.Popen([sys.executable, "-c", _DRIVER, str(marker), where, *SWEEP,
                             "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    _wait_for(marker.exists, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    return proc.returncode, err, out


@pytest.mark.slow
@pytest.mark.parametrize("where", ["compute", "write", "commit"])
@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)],
                         ids=["SIGTERM", "SIGINT"])
def test_signal_mid_output_leaves_nothing(tmp_path, where, sig, code):
    rc, err, out = _signal_case(tmp_path, where, sig)
    assert rc == code, err
    assert err.count("\n") == 1 and "interrupted" in err and "Traceback" not in err
    assert _entries(out) == []


@pytest.mark.slow
@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)],
                         ids=["SIGTERM", "SIGINT"])
def test_signal_during_a_real_sweep_write(tmp_path, sig, code):
    """The plain command on a grid large enough to be caught mid-write: the signal is sent
    as soon as its first temporary appears in the target directory."""
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "scalebeam_sym", "sweep", "--vary",
                             "delta_L=1e-4:1e-2:400:log", "--vary", "eta=3:5:400",
                             "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    _wait_for(lambda: any(n.endswith(".tmp") for n in _entries(out)), proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert _entries(out) == []


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
@pytest.mark.parametrize("argv", [["kinematics", "--eta", "5", "--psi", "0.1"],
                                  [*SWEEP, "--json"]], ids=["kinematics", "sweep"])
def test_full_standard_output_exit_3_one_line(argv):
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "scalebeam_sym", *argv], stdout=full,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    assert proc.returncode == 3
    assert proc.stderr == ("scalebeam: error: cannot write standard output: No space left "
                           "on device\n")


_STORE_DRIVER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    import scalebeam_sym.sweeps.stores as stores
    from scalebeam_sym.cli.app import main

    marker, argv = Path(sys.argv[1]), sys.argv[2:]
    real = stores._axis_attrs
    def stall(*a, **k):   # inside the store's creation, in its temporary directory
        marker.touch()
        time.sleep(2.0)
        return real(*a, **k)
    stores._axis_attrs = stall
    sys.exit(main(argv))
""")


@pytest.mark.slow
@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)],
                         ids=["SIGTERM", "SIGINT"])
def test_a_signal_while_a_store_is_created_leaves_no_temporary(tmp_path, sig, code):
    out = tmp_path / "new" / "out"
    marker = tmp_path / "marker"
    proc = subprocess.Popen([sys.executable, "-c", _STORE_DRIVER, str(marker), *SWEEP,
                             "--format", "zarr", "--quiet", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for(marker.exists, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    # the creation finished before the signal took effect: the store is whole (a later
    # --resume computes its chunks), and no hidden temporary store is left beside it
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []
    assert (out / "dry_sweep.zarr" / "zarr.json").is_file()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_after_the_command_returned_does_not_kill_a_finished_command(sig):
    # the command's output is complete when main returns; a signal between then and the
    # interpreter's exit (its teardown) must not turn exit 0 into 143 or 130
    code = textwrap.dedent(f"""
        import os, sys, time
        import scalebeam_sym.cli.app as app
        real = app.main
        def main(argv=None):
            code = real(["kinematics", "--eta", "5", "--psi", "0.1"])
            return code
        app.main = main
        code = app.console_main()
        os.kill(os.getpid(), {int(sig)})
        time.sleep(0.5)
        sys.exit(code)
        """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout and not proc.stderr
