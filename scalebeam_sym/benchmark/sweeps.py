"""Benchmark rows of whole sweeps: against the published method, from Python and from the
CLI, thread scaling and chunk size, Dask against threads, and a big sweep to Zarr.

Every speed is a ratio between rows of the same run; errors are against 50-digit
references at a few grid points.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from . import methods as M
from . import reference as R

#: the (θ0, ψ̇) Carreau sweep of the issue, on the built-in Carreau ramp scene
SCENE = "ramp_carreau"
PUBLISHED_SAMPLE = 30


def _vary(n0: int, n1: int) -> dict[str, np.ndarray]:
    """The (θ0, ψ̇) grid: ψ̇ on a log axis (:data:`LOG`)."""
    return {"theta0_deg": np.linspace(0, 50, n0), "psidot": np.geomspace(0.1, 10, n1)}


#: the log axis of :func:`_vary`
LOG = ("psidot",)


def _cli_vary(n0: int, n1: int) -> list[str]:
    """The command-line words of the same grid as :func:`_vary`."""
    return ["--vary", f"theta0_deg=0:50:{n0}", "--vary", f"psidot=0.1:10:{n1}:log"]


def _point_values(scene, axes, p) -> dict[str, float]:
    """The scene's resolved single values at the grid point ``p`` (an index tuple)."""
    from ..sweeps.grid import resolve_block

    v = resolve_block(scene, axes, tuple(slice(i, i + 1) for i in p))
    return {k: float(np.ravel(x)[0]) for k, x in v.items()
            if isinstance(x, (float, int, np.ndarray)) and np.size(x) == 1}


def _reference_points(scene, axes, pts) -> np.ndarray:
    """50-digit RED at the grid points ``pts`` (index tuples)."""
    out = []
    for p in pts:
        v = _point_values(scene, axes, p)
        fl = R.Fluid(v["tau_f"], v["tau_c"], v["mu_ratio"], v["m"])
        out.append(float(R.ramp_RED(v["eta"], v["theta0"], v["psi_end"], v["psidot"],
                                    v["K_s"], fl)[0]))
    return np.array(out)


def _sine_reference_points(scene, axes, pts) -> np.ndarray:
    """30-digit W_cycle (the dissipated terms' sum) at the grid points ``pts``."""
    from ..evaluators import reference as ref

    out = []
    for p in pts:
        v = _point_values(scene, axes, p)
        out.append(float(sum(ref.sine_work_reference(i.name, v, v["amplitude"], v["omega"],
                                                     engaged_only=i.engaged_only)[1]
                             for i in scene.infos if i.dissipated)))
    return np.array(out)


def _sine_sweep(res, sweep, Row, rel_err, best_time, progress) -> None:
    """The built-in sine scene over (Ω/Ω_n, θ0) with every damping measure: the first
    harmonic integrates every term through its generated phase form."""
    from ..sweeps.grid import prepare

    cfg = res.config
    n0, n1 = (20, 10) if cfg.quick else (100, 50)
    vary = {"omega_ratio": np.geomspace(0.01, 100, n0), "theta0_deg": np.linspace(0, 40, n1)}
    scene, axes = prepare("sine", vary, ("omega_ratio",))
    pts = [(0, 0), (n0 - 1, n1 - 1)]
    progress(f"sweeps: sine {n0}x{n1} (omega_ratio, theta0), references at {len(pts)} points")
    refs = _sine_reference_points(scene, axes, pts)
    t, out = best_time(lambda: sweep(scene, vary, log=("omega_ratio",)), cfg.repeats)
    w = out.results["W_cycle"]
    res.add(Row("sweeps", f"sine {n0}x{n1} (omega_ratio, theta0)", "sweep() (C, threads)",
                f"workers {out.stats['workers']}", rel_err([w[p] for p in pts], refs),
                t / (n0 * n1), n0 * n1,
                note="every damping measure; W_cycle against 30 digits"))
    # the same map with the Carreau film of the ramp scene: its M̄ depends on ψ̇ other
    # than linearly, so every point integrates it (the fused first harmonic's case)
    carreau = _sine_of(SCENE)
    scene, axes = prepare(carreau, vary, ("omega_ratio",))
    progress(f"sweeps: sine {n0}x{n1} with the Carreau film, references at {len(pts)} "
             "points")
    refs = _sine_reference_points(scene, axes, pts)
    t, out = best_time(lambda: sweep(scene, vary, log=("omega_ratio",)), cfg.repeats)
    w = out.results["W_cycle"]
    res.add(Row("sweeps", f"sine carreau {n0}x{n1} (omega_ratio, theta0)",
                "sweep() (C, threads)", f"workers {out.stats['workers']}",
                rel_err([w[p] for p in pts], refs), t / (n0 * n1), n0 * n1,
                note="every damping measure; W_cycle against 30 digits"))


def _sine_of(name: str) -> dict:
    """The built-in scene ``name`` as a table, its load replaced by the built-in sine
    scene's (the effects and their parameters kept)."""
    import tomllib

    from ..package_files import package_file

    raw = tomllib.loads(package_file("scalebeam_sym", "scenes", f"{name}.toml").read_text())
    sine = tomllib.loads(package_file("scalebeam_sym", "scenes", "sine.toml").read_text())
    raw["load"] = sine["load"]
    raw.pop("output", None)
    return raw


def _published_loop(scene, axes, flat) -> tuple:
    """The published method (trapezoid on 100 points from ψ = 0, H(0) = ½) on the grid
    points ``flat``, one point at a time as a port of the scripts would run a map: returns
    a callable for the timing (the groups are resolved once, outside it)."""
    shape = tuple(len(a.values) for a in axes)
    idx = np.unravel_index(np.asarray(flat), shape)
    v = scene.resolve({a.key: a.values[i] for a, i in zip(axes, idx)})
    g = {k: np.broadcast_to(np.asarray(v[k], float), np.shape(flat)) for k in
         ("eta", "theta0", "K_s", "tau_f", "tau_c", "mu_ratio", "m", "psi_end", "psidot")}

    def loop() -> np.ndarray:
        out = np.empty(len(flat))
        for j in range(len(flat)):
            case = M.RampCase(
                "point", "RED", eta=float(g["eta"][j]), theta0=float(g["theta0"][j]),
                K_s=float(g["K_s"][j]), tau_f=g["tau_f"][j:j + 1], tau_c=g["tau_c"][j:j + 1],
                mu_ratio=g["mu_ratio"][j:j + 1], m=g["m"][j:j + 1],
                psi_end=float(g["psi_end"][j]), psidot=float(g["psidot"][j]))
            out[j] = M.published(case)[0]
        return out
    return loop


def _numpy_passes(n: int = 40_000, passes: int = 200) -> float:
    """Elementwise NumPy passes over arrays of a default chunk's size (the kind of work
    a chunk does outside its C calls)."""
    a, b = np.linspace(0.0, 1.0, n), np.linspace(1.0, 2.0, n)
    s = 0.0
    for _ in range(passes):
        s += float(np.where(a > 0.5, a * b + 1.0, np.hypot(a, b))[0])
    return s


def _threads_control(res, best_times_in_turns) -> None:
    """The machine's own parallelism, on 2 threads against 1: one GIL-free C evaluator
    call per thread, and NumPy passes over chunk-sized arrays per thread.  Near 1 means
    the second core was busy (the machine is shared), and then no thread or process
    ratio of this run can exceed it."""
    from concurrent.futures import ThreadPoolExecutor

    from ..evaluators.backends import get_backend

    be = get_backend("c")
    psi = np.linspace(1e-3, 0.19, 1_000_000)
    c_call = lambda: be.state_carreau(psi, 5.0, 0.0, 1.0, 0.178, 0.22, 1250.0, 0.01, 1.25)  # noqa: E731
    with ThreadPoolExecutor(2) as pool:
        for key, work in (("machine_control_two_C_calls_2_threads_vs_1", c_call),
                          ("machine_control_numpy_passes_2_threads_vs_1", _numpy_passes)):
            two = lambda: [f.result() for f in [pool.submit(work) for _ in "ab"]]  # noqa: E731
            best, _ = best_times_in_turns(  # in turns, like the sweeps
                {1: lambda: [work(), work()], 2: two}, res.config.repeats)
            res.ratios[key] = best[1] / best[2]


def run_sweeps(res) -> None:
    """The sweep rows, ratios and facts (sizes from ``res.config``)."""
    from ..sweeps import chunks as ch
    from ..sweeps.grid import prepare
    from ..sweeps.driver import sweep
    from .measure import Row, rel_err, best_time, best_times_in_turns, cli_once, progress

    cfg = res.config
    n = cfg.sweep_side
    vary = _vary(n, n)
    scene, axes = prepare(SCENE, vary, LOG)
    # the corners first: every grid of this module shares them (same axis end points),
    # so their references serve the larger sweeps too
    pts = [(0, 0), (n - 1, n - 1), (n // 2, n // 3)]
    progress(f"sweeps: references at {len(pts)} points of the {n}x{n} (theta0, psidot) map")
    refs = _reference_points(scene, axes, pts)
    case = f"carreau {n}x{n} (theta0, psidot)"
    pick = lambda red: [red[p] for p in pts]  # noqa: E731

    progress(f"sweeps: {n}x{n} from Python, default settings and one worker, in turns")
    # twice the usual turns: a few tens of milliseconds each, and their ratio needs a
    # quiet turn for both
    t, outs = best_times_in_turns({"default": lambda: sweep(scene, vary, log=LOG),
                                   "one": lambda: sweep(scene, vary, log=LOG, workers=1)},
                                  2 * cfg.repeats)
    t_py, out, t1, out1 = t["default"], outs["default"], t["one"], outs["one"]
    workers = out.stats["workers"]
    row_py = res.add(Row("sweeps", case, "sweep() (C, threads)", f"workers {workers}",
                         rel_err(pick(out.results["RED"]), refs), t_py / n**2, n**2,
                         note=f"chunks {out.stats['chunks']}"))
    res.add(Row("sweeps", case, "sweep() (C, threads)", "workers 1",
                rel_err(pick(out1.results["RED"]), refs), t1 / n**2, n**2))

    progress(f"sweeps: {n}x{n} with the exact derivatives in both keys")
    t_g, out_g = best_time(lambda: sweep(scene, vary, log=LOG, gradients=True), cfg.repeats)
    res.add(Row("sweeps", case, "sweep(gradients=True) (C, threads)", f"workers {workers}",
                rel_err(pick(out_g.results["RED"]), refs), t_g / n**2, n**2,
                note="the values and their exact derivatives in both keys"))
    res.ratios[f"sweep_gradients_vs_values[{n}x{n}]"] = t_g / t_py
    _sine_sweep(res, sweep, Row, rel_err, best_time, progress)

    flat = np.linspace(0, n * n - 1, min(PUBLISHED_SAMPLE, n * n)).round().astype(int)
    ref_flat = [int(np.ravel_multi_index(p, (n, n))) for p in pts]
    progress(f"sweeps: published method, loop over {flat.size} points")
    t_pub, _ = best_time(_published_loop(scene, axes, flat), cfg.repeats)
    pub_ref = _published_loop(scene, axes, ref_flat)()
    row_pub = res.add(Row("sweeps", case, "published trapezoid, loop per point", "N=100",
                          rel_err(pub_ref, refs), t_pub / flat.size, int(flat.size),
                          note="timed on a sample of the grid"))
    res.ratios[f"sweep_speedup_vs_published[{n}x{n}, python]"] = (
        row_pub.time_per_result / row_py.time_per_result)

    with tempfile.TemporaryDirectory() as tmp:
        cli_vary = _cli_vary(n, n)
        for fmt in ("npz",) if cfg.quick else ("npz", "zarr"):
            progress(f"sweeps: {n}x{n} through the CLI (scalebeam sweep --out --format {fmt})")
            cmd = ["sweep", SCENE, *cli_vary, "--format", fmt, "--quiet", "--out"]
            cli_once([*cmd, os.path.join(tmp, f"{fmt}-warm")])  # writes the bytecode
            # a fresh output directory for each run: an existing store is refused
            best = min(cli_once([*cmd, os.path.join(tmp, f"{fmt}{r}")])
                       for r in range(cfg.repeats))
            out_dir = os.path.join(tmp, f"{fmt}{cfg.repeats - 1}")
            red = _read_red(os.path.join(out_dir, f"{SCENE}_sweep.{fmt}"), fmt)
            row = res.add(Row("sweeps", case, f"scalebeam sweep --out --format {fmt}",
                              "subprocess, start-up included",
                              rel_err(pick(red), refs), best / n**2, n**2))
            res.ratios[f"sweep_speedup_vs_published[{n}x{n}, scalebeam sweep --format {fmt}]"] = (
                row_pub.time_per_result / row.time_per_result)

    corners = lambda red: rel_err([red[(0,) * red.ndim], red[(-1,) * red.ndim]],  # noqa: E731
                                   refs[:2])
    _threads_control(res, best_times_in_turns)
    _scaling(res, ch, sweep, Row, best_times_in_turns, progress, corners)
    if not cfg.quick:
        _free_sweep(res, sweep, Row, progress)
    if cfg.dask_points:
        _dask(res, sweep, Row, best_time, progress, corners)
    if cfg.zarr_points:
        _zarr_big(res, Row, progress, corners)


def _read_red(path: str, fmt: str) -> np.ndarray:
    if fmt == "npz":
        with np.load(path) as z:
            return z["RED"]
    import zarr

    return zarr.open_group(path, mode="r")["RED"][...]


def _scaling(res, ch, sweep, Row, best_times_in_turns, progress, corners) -> None:
    """Two workers against one over the chunk size, and at the default chunk the same
    chunks on a pool of 2 processes (results shipped back by pickle), the alternative to
    threads, timed in the same turns so that the choice of threads stays checked."""
    from concurrent.futures import ProcessPoolExecutor

    from ..sweeps.grid import prepare
    from ..sweeps.grid import evaluate_chunk

    cfg = res.config
    s = cfg.scaling_side
    vary = _vary(s, s)
    total = s * s
    chosen = ch.default_chunk_points(total, 2)
    curve = (total // 16,) if cfg.quick else (total // 32, total // 8, total // 4, total // 2)
    sizes = sorted({chosen, *(c for c in curve if c >= 1)})
    progress(f"sweeps: {s}x{s} scaling, workers 1 and 2, chunks {sizes}; 2 processes at "
             f"chunk {chosen}")
    scene, axes = prepare(SCENE, vary, LOG)
    plan = ch.plan_chunks((s, s), chosen)
    blocks = [plan.block(k) for k in range(len(plan))]
    times = {}
    with ProcessPoolExecutor(2) as pool:
        def processes():
            return list(pool.map(evaluate_chunk, [scene] * len(blocks), [axes] * len(blocks),
                                 blocks, ["c"] * len(blocks)))
        for c in sizes:
            # one worker, two and (at the default chunk) two processes taken in turns, best
            # of k each: a load that comes and goes on the shared machine weighs on all
            fns = {w: (lambda w=w: sweep(SCENE, vary, log=LOG, workers=w, chunk_points=c))
                   for w in (1, 2)}
            if c == chosen:
                fns["processes"] = processes  # its warm-up call starts the processes
            # twice the usual turns: a ratio of two bests needs a quiet turn for each
            best, outs = best_times_in_turns(fns, 2 * cfg.repeats)
            times.update({(w, c): best[w] for w in (1, 2)})
            if c == chosen:
                times["processes"], parts = best["processes"], outs["processes"]
            for w in (1, 2):
                res.add(Row("sweeps", f"carreau {s}x{s} scaling", "sweep() (C, threads)",
                            f"workers {w}, chunk {c}", corners(outs[w].results["RED"]),
                            times[w, c] / total, total, note=f"{outs[w].stats['chunks']} chunks"))
    red = np.empty(plan.shape)
    for b, (r, _) in zip(blocks, parts):
        red[b] = r["RED"]
    res.add(Row("sweeps", f"carreau {s}x{s} scaling", "process pool (2 processes)",
                f"chunk {chosen}", corners(red), times["processes"] / total, total,
                note="the alternative to threads, timed in the same turns"))
    res.ratios[f"sweep_workers2_vs_workers1[{s}x{s}, default chunk]"] = (
        times[1, chosen] / times[2, chosen])
    res.ratios[f"sweep_processes2_vs_workers1[{s}x{s}, default chunk]"] = (
        times[1, chosen] / times["processes"])
    for c in sizes:
        res.ratios[f"sweep_workers2_vs_workers1[{s}x{s}, chunk {c}]"] = times[1, c] / times[2, c]
    res.facts[f"sweep_default_chunk_points[{s}x{s}, 2 workers]"] = chosen


#: a ring-down of the built-in free scene shortened to ten periods, six points over θ0
FREE_SWEEP = ({"load": {"kind": "free", "amplitude": 0.15, "periods": 10}, "rtol": 1e-7},
              {"theta0_deg": np.linspace(0, 20, 6)})


def _free_sweep(res, sweep, Row, progress) -> None:
    """A free-vibration sweep on one worker and on two (spawned processes, its points
    holding the GIL), one timed run each: the processes' start is part of the cost."""
    scene, vary = FREE_SWEEP
    progress("sweeps: free vibration, 6 points, 1 worker and 2 processes")
    times, outs = {}, {}
    for w in (1, 2):
        t = time.perf_counter()
        outs[w] = sweep(scene, vary, workers=w)
        times[w] = time.perf_counter() - t
    same = all(outs[1].results[k].tobytes() == outs[2].results[k].tobytes()
               for k in outs[1].results)
    for w in (1, 2):
        # no reference for a ring-down: the error column is its relative energy balance
        res.add(Row("sweeps", "free vibration, 6 points (theta0)", "sweep()",
                    f"workers {w} ({outs[w].stats['pool']})",
                    float(np.max(outs[w].results["energy_error"])), times[w] / 6, 6,
                    note="start-up included; error: the energy balance" + (
                        f"; identical to 1 worker: {same}" if w == 2 else "")))
    res.ratios["free_sweep_workers2_vs_workers1[6 points]"] = times[1] / times[2]


def _dask(res, sweep, Row, best_time, progress, corners) -> None:
    from ..sweeps.executors.dask_cluster import connect

    cfg = res.config
    side = int(round(math.sqrt(cfg.dask_points)))
    vary, total = _vary(side, side), side * side
    progress(f"sweeps: {total:.0e} points, threads against Dask (2 worker processes)")
    t_thr, ref = best_time(lambda: sweep(SCENE, vary, log=LOG, workers=2), 1)
    res.add(Row("sweeps", f"carreau {total:.0e} points", "sweep() (C, threads)", "workers 2",
                corners(ref.results["RED"]), t_thr / total, total))
    t = time.perf_counter()
    out = sweep(SCENE, vary, log=LOG, workers=2, dask="local")
    t_local = time.perf_counter() - t
    same = out.results["RED"].tobytes() == ref.results["RED"].tobytes()
    res.add(Row("sweeps", f"carreau {total:.0e} points", "sweep(dask='local')",
                "LocalCluster, 2 processes, start-up included", corners(out.results["RED"]),
                t_local / total, total, note=f"identical to threads: {same}"))
    client, close = connect("local", 2)
    try:
        address = client.scheduler.address
        t_run, run = best_time(lambda: sweep(SCENE, vary, log=LOG, workers=2, dask=address), 1)
    finally:
        close()
    res.add(Row("sweeps", f"carreau {total:.0e} points", "sweep(dask=ADDRESS)",
                "running cluster, 2 processes", corners(run.results["RED"]), t_run / total,
                total))
    res.ratios[f"dask_local_vs_workers2[{total:.0e}, start-up included]"] = t_local / t_thr
    res.ratios[f"dask_running_cluster_vs_workers2[{total:.0e}]"] = t_run / t_thr


def _zarr_big(res, Row, progress, corners) -> None:
    cfg = res.config
    total = cfg.zarr_points
    n0 = 1000
    n1 = -(-total // n0)
    progress(f"sweeps: {n0 * n1:.0e}-point sweep to Zarr (subprocess, peak RSS)")
    from .measure import PEAK_KIB

    code = (PEAK_KIB + "import sys, time\n"
            "from scalebeam_sym.cli.app import main\n"
            "t = time.perf_counter()\n"
            "rc = main(sys.argv[1:])\n"
            "dt = time.perf_counter() - t\n"
            "print(dt, peak_kib(), rc)\n")
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run([sys.executable, "-c", code, "sweep", SCENE,
                               *_cli_vary(n0, n1), "--out", tmp,
                               "--format", "zarr", "--quiet"], capture_output=True, text=True)
        try:
            import zarr

            g = zarr.open_group(os.path.join(tmp, f"{SCENE}_sweep.zarr"), mode="r")["RED"]
            err = corners(np.array([[g[0, 0], 0.0], [0.0, g[-1, -1]]]))
        except Exception:  # noqa: BLE001 - reported below as a failed run
            err = math.inf
    try:
        dt, rss, rc = proc.stdout.split()[-3:]
        ok = rc == "0"
    except ValueError:
        ok = False
    if not ok:
        res.facts["sweep_1e7_zarr_error"] = proc.stderr.strip().splitlines()[-1:] or "failed"
        return
    res.add(Row("sweeps", f"carreau {n0 * n1:.0e} points to Zarr", "scalebeam sweep --format zarr",
                "default workers and chunks", err, float(dt) / (n0 * n1), n0 * n1))
    res.facts["sweep_1e7_zarr_peak_MiB"] = int(rss) / 1024
    res.facts["sweep_1e7_zarr_points_per_s"] = (n0 * n1) / float(dt)


__all__ = ["run_sweeps"]
