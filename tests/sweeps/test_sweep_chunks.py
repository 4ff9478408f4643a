"""Chunked sweeps: the chunk plan, identical results for any chunking and any number of
threads, merged stats, refusals, and the progress printer."""
import io
import itertools
import json
import math

import numpy as np
import pytest

from scalebeam_sym.cli.app import main
from scalebeam_sym.cli.grammar import parse_grid, parse_vary
from scalebeam_sym.errors import InputError
from scalebeam_sym.sweeps import chunks as ch
from scalebeam_sym.sweeps.grid import evaluate_points, prepare
from scalebeam_sym.sweeps.driver import sweep
from scalebeam_sym.sweeps.driver import MemorySink, merge_stats, run_sweep
from scalebeam_sym.results.progress import BarProgress, LineProgress, Progress, make_progress
from scalebeam_sym.scene.scene import SceneError

#: scenes covering both loads, both fluids, the separable Newtonian path, never-engaged
#: points (θ0 up to 70°) and more than 16 distinct geometries in a chunk (vectorized roots)
CASES = {
    "carreau_theta0_psidot": ({"fluid": {"model": "carreau", "m": 1.25}},
                              {"theta0_deg": np.linspace(0, 70, 13),
                               "psidot": np.geomspace(0.1, 10, 11)}),
    "newtonian_eta_delta": (None, {"eta": np.linspace(3, 8, 19),
                                   "delta_L": np.geomspace(1e-4, 1e-2, 7)}),
    "sine_carreau": ({"load": {"kind": "sine", "omega_ratio": 1.0},
                      "fluid": {"model": "carreau", "m": 0.75}},
                     {"omega_ratio": np.linspace(0.3, 3, 5), "theta0_deg": np.linspace(0, 40, 4)}),
    "sine_newtonian_3d": ({"load": {"kind": "sine", "omega_ratio": 1.0}},
                          {"eta": np.linspace(3, 8, 4), "theta0_deg": np.linspace(0, 40, 3),
                           "alpha_L": np.linspace(0.005, 0.02, 3)}),
}

#: a 30 x 40 (delta_L, eta) grid of the default scene
GRID_30_40 = {"delta_L": np.linspace(1e-4, 1e-3, 30), "eta": np.linspace(3, 5, 40)}


def test_plan_tiles_the_grid_with_contiguous_chunks():
    cases = [((7,), 3), ((4, 5), 7), ((3, 4, 5), 12), ((3, 4, 5), 1), ((2, 3), 100),
             ((5, 4, 3), 25), ((1, 37, 5), 20), ((13, 11), 48), ((400,), 100)]
    plans = [ch.plan_chunks(shape, cp) for shape, cp in cases]
    staggered = [ch.staggered(p) for p in plans]
    assert sum(p.lead > 0 for p in staggered) == 3  # the single-row plans of 4+ rows
    for plan, cp in zip(plans + staggered, [cp for _, cp in cases] * 2):
        shape = plan.shape
        assert plan.chunk_points <= max(cp, 1)
        seen = np.zeros(shape, int)
        starts = []
        for k in range(len(plan)):
            b = plan.block(k)
            seen[b] += 1
            idx = np.ravel_multi_index(np.meshgrid(*(np.arange(s.start, s.stop) for s in b),
                                                   indexing="ij"), shape).ravel()
            # a chunk is a contiguous range of the C-order grid, and chunks come in order
            np.testing.assert_array_equal(idx, np.arange(idx[0], idx[0] + idx.size))
            starts.append((idx[0], idx.size))
            assert plan.points(k) == idx.size
        assert (seen == 1).all(), (shape, cp)
        assert [s for s, _ in starts] == list(itertools.accumulate(
            [0] + [n for _, n in starts[:-1]]))
    with pytest.raises(IndexError):
        ch.plan_chunks((3,), 1).block(3)


def test_a_staggered_plan_leads_with_a_quarter_chunk_on_single_row_grids_only():
    plan = ch.staggered(ch.plan_chunks((400, 400), 40_000))
    assert plan.chunk_shape == (100, 400) and plan.lead == 25
    assert [plan.block(k)[0] for k in range(len(plan))] == [
        slice(0, 25), slice(25, 125), slice(125, 225), slice(225, 325), slice(325, 400)]
    assert [plan.points(k) for k in range(len(plan))] == [10_000, 40_000, 40_000, 40_000,
                                                        30_000]
    assert ch.staggered(plan) is plan  # once
    # the axes before the cut one are one value wide: one row of chunks only
    assert ch.staggered(ch.plan_chunks((1, 400, 400), 40_000)).lead == 25
    for shape, cp in [((3, 400, 400), 40_000),  # many rows: the start's wait is small
                      ((400, 400), 160_000),    # one chunk: nothing to stagger
                      ((13, 11), 33)]:          # chunks of 3 rows: no lead of 1/4
        plan = ch.plan_chunks(shape, cp)
        assert ch.staggered(plan) is plan, shape


def test_default_chunk_size():
    # a grid too small to split is one chunk; a big one gets a multiple of the workers
    assert ch.default_chunk_points(20_000, 2) == 20_000
    assert ch.default_chunk_points(40_000, 1) == 40_000
    assert ch.default_chunk_points(10, 1) == 10
    # the 200 x 200 map on two workers: one chunk each; 400 x 400: two each
    assert ch.default_chunk_points(40_000, 2) == 20_000
    assert ch.default_chunk_points(160_000, 2) == 40_000
    assert ch.default_chunk_points(5_000, 2, min_points=2048) == 2_500
    assert ch.default_chunk_points(4_000, 2, min_points=2048) == 4_000
    for total, w in [(40_000, 2), (160_000, 2), (10**6, 2), (10**7, 2), (10**6, 3), (10**5, 8)]:
        size = ch.default_chunk_points(total, w)
        n = -(-total // size)
        # at least MIN points, unless that would leave a worker without a chunk
        assert min(ch.MIN_CHUNK_POINTS, -(-total // w)) <= size <= ch.MAX_CHUNK_POINTS
        assert n % w == 0 or n * size - total >= size - w, (total, w, size)


def _same(a, b):
    assert a.results.keys() == b.results.keys()
    for k in a.results:
        # bit for bit: the same bytes (NaN where NaN)
        assert a.results[k].dtype == b.results[k].dtype
        assert a.results[k].tobytes() == b.results[k].tobytes(), k


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_results_are_identical_for_any_chunking_and_workers(case, backend):
    scene, vary = CASES[case]
    one = sweep(scene, vary, backend=backend.name, workers=1, chunk_points=10**9)
    assert one.stats["chunks"] == 1
    total = one.stats["points"]
    for cp, w in [(1, 1), (7, 2), (total // 3 + 1, 3), (total - 1, 2)]:
        res = sweep(scene, vary, backend=backend.name, workers=w, chunk_points=cp)
        assert res.stats["chunks"] == len(ch.plan_chunks(res.shape, cp)) > 1
        _same(one, res)
        assert res.notes == one.notes
        assert res.stats["points"] == total


def test_chunks_evaluated_in_any_order_assemble_the_same_grid():
    scene, vary = CASES["carreau_theta0_psidot"]
    s, axes = prepare(*CASES["carreau_theta0_psidot"])
    whole, _ = evaluate_points(s, axes, tuple(slice(None) for _ in axes), "c")
    plan = ch.plan_chunks(tuple(len(a.values) for a in axes), 17)
    out = {k: np.full(plan.shape, np.nan) for k in whole}
    for k in reversed(range(len(plan))):
        part, _ = evaluate_points(s, axes, plan.block(k), "c")
        for n, v in part.items():
            out[n][plan.block(k)] = v
    for n in whole:
        assert np.asarray(out[n], whole[n].dtype).tobytes() == whole[n].tobytes()


def test_stats_add_up_over_chunks():
    res = sweep(*CASES["newtonian_eta_delta"], workers=2, chunk_points=7 * 3)
    assert res.stats["chunks"] == 7 and res.stats["computed_chunks"] == 7
    # one geometry integral per distinct η in each chunk: 19 η over 7 chunks
    assert res.stats["distinct_points"] == 19
    assert res.stats["chunk_shape"] == [3, 7]
    assert merge_stats([{"a": 1, "s": "x"}, {"a": 2, "s": "x"}]) == {"a": 3, "s": "x"}
    assert merge_stats([{"s": "x"}, {"s": "y"}]) == {"s": "varies by chunk"}


def test_never_engaged_notes_survive_chunking():
    res = sweep(None, {"theta0_deg": np.linspace(0, 80, 5)}, chunk_points=1)
    assert res.stats["never_engaged"] == 2
    assert any("never engage" in n for n in res.notes)


def test_refusals():
    with pytest.raises(SceneError, match="N = 0"):
        sweep(None, {"delta_L": []})
    with pytest.raises(SceneError, match="did you mean"):
        sweep(None, {"dleta_L": np.linspace(1e-4, 1e-3, 3)})
    with pytest.raises(InputError, match="out of range"):
        parse_vary("delta_L=1e-4:1e-3:0")
    with pytest.raises(InputError, match="workers"):
        sweep(None, {"delta_L": np.linspace(1e-4, 1e-3, 3)}, workers=0)
    s, axes = prepare(None, GRID_30_40)
    with pytest.raises(InputError, match="chunk by chunk to a Zarr store"):
        run_sweep(s, axes, sink=MemorySink(memory=10_000), workers=1)


def test_a_bad_value_anywhere_fails_before_any_chunk_is_computed(monkeypatch):
    import scalebeam_sym.sweeps.driver as drv

    calls = []
    monkeypatch.setattr(drv, "evaluate_chunk", lambda *a: calls.append(a))
    # psi_end above psi_lock only for the last η values: found by resolving every chunk
    with pytest.raises(SceneError, match="psi_lock"):
        sweep({"load": {"kind": "ramp", "psi_end": 0.15}}, {"eta": np.linspace(3, 8, 60)},
              chunk_points=5)
    assert calls == []


def test_cli_refusals(capsys, tmp_path):
    assert main(["sweep", "--vary", "delta_L=1e-4:1e-2:400:log", "--vary", "eta=3:5:400",
                 "--json"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out" in err and "too many" in err
    assert main(["sweep", "--vary", "delta_L=1e-4:1e-2:0:log"]) == 2
    assert "N = 0" in capsys.readouterr().err
    assert main(["sweep", "--vary", "nokey=1:2:3"]) == 2
    assert "nokey" in capsys.readouterr().err
    assert main(["sweep", "--vary", "eta=3:4:2", "--format", "zarr"]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["sweep", "--vary", "eta=3:4:2", "--out", str(tmp_path), "--resume"]) == 2
    assert "zarr" in capsys.readouterr().err
    assert main(["sweep", "--vary", "eta=3:4:2", "--workers", "0"]) == 2
    assert list(tmp_path.iterdir()) == []


def test_cli_workers_and_chunks_print_the_same_json(capsys):
    outs = []
    for extra in ([], ["--workers", "1", "--chunk", "3"], ["--workers", "2", "--chunk", "5"]):
        assert main(["sweep", "--vary", "eta=3:7:5", "--vary", "delta_L=1e-4:1e-2:4:log",
                     "--json", "--quiet", *extra]) == 0
        cap = capsys.readouterr()
        assert cap.err == ""
        d = json.loads(cap.out)
        outs.append(json.dumps([d["axes"], d["results"], d["notes"]]))
    assert outs[0] == outs[1] == outs[2]


def test_a_sine_map_of_a_rate_law_splits_where_cheap_points_would_not():
    # every point of a Carreau film under a sine load integrates the film through the
    # adaptive phase integrals (tens of µs), so 5 000 points are worth two threads; the
    # Newtonian film's (one integral per geometry) and a ramp's stay one chunk
    from scalebeam_sym.benchmark.sweeps import _sine_of
    from scalebeam_sym.sweeps.grid import min_chunk_points

    vary = {"omega_ratio": np.geomspace(0.01, 100, 100), "theta0_deg": np.linspace(0, 40, 50)}
    carreau, _ = prepare(_sine_of("ramp_carreau"), vary)
    newtonian, _ = prepare("sine", vary)
    ramp, _ = prepare("ramp_carreau", {"theta0_deg": np.linspace(0, 50, 100),
                                       "psidot": np.geomspace(0.1, 10, 50)})
    assert min_chunk_points(carreau) < min_chunk_points(newtonian) == ch.MIN_CHUNK_POINTS
    assert min_chunk_points(ramp) == ch.MIN_CHUNK_POINTS
    two = sweep(carreau, vary, workers=2)
    # two chunks' worth (100 x 50 points), staggered on threads taking turns: a lead of
    # a quarter of a chunk, then the rest
    assert two.stats["chunk_shape"] == [50, 50] and two.stats["chunks"] == 3
    assert sweep(newtonian, vary, workers=2).stats["chunks"] == 1
    one = sweep(carreau, vary, workers=1)
    assert one.stats["chunks"] == 1
    assert all(one.results[k].tobytes() == two.results[k].tobytes() for k in one.results)


def test_cli_summary_says_how_the_sweep_ran(capsys):
    from scalebeam_sym.evaluators.backends import backend_name

    be = backend_name("auto")
    for extra, head in (([], f"= 20 points in 1 chunk on 1 thread, backend {be}"),
                        (["--workers", "2", "--chunk", "5"],
                         f"= 20 points in 5 chunks on 2 threads, backend {be}"),
                        (["--workers", "1", "--chunk", "5", "--backend", "numpy"],
                         "= 20 points in 5 chunks on 1 thread, backend numpy")):
        assert main(["sweep", "--vary", "eta=3:7:5", "--vary", "delta_L=1e-4:1e-2:4:log",
                     "--quiet", *extra]) == 0
        first = capsys.readouterr().out.splitlines()[0]
        assert first.endswith(head), first


class _Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_line_progress_prints_a_few_lines_with_rate_and_time_left():
    clock, buf = _Clock(), io.StringIO()
    p = LineProgress(1000, "sweep", "points", stream=buf, clock=clock)
    for _ in range(100):
        clock.t += 1.0
        p.update(10)
    p.close()
    lines = buf.getvalue().splitlines()
    assert 5 <= len(lines) <= 12
    assert lines[-1].startswith("[sweep] 1k/1k points (100%)")
    assert "10 points/s" in lines[0] and "left" in lines[0]
    # half way at 10 points/s: 50 s left
    p2 = Progress(1000, "x", clock=clock)
    clock.t = 0.0
    p2._t0 = 0.0
    clock.t = 50.0
    p2.update(500)
    assert p2.rate == 10.0 and p2.remaining == 50.0


def test_bar_progress_redraws_in_place():
    clock, buf = _Clock(), io.StringIO()
    p = BarProgress(4, "sweep", stream=buf, clock=clock)
    for _ in range(4):
        clock.t += 1.0
        p.update(1)
    p.close()
    out = buf.getvalue()
    assert out.count("\r") >= 2 and out.endswith("\n") and "[####" in out


def test_quiet_and_non_terminal_streams(monkeypatch):
    buf = io.StringIO()
    assert make_progress(10, "x", stream=buf).update(10) is None and buf.getvalue() == ""
    monkeypatch.setattr("scalebeam_sym.results.progress.QUIET_BELOW", 0.0)  # as for a long run
    assert type(make_progress(10, "x", quiet=True)) is Progress
    p = make_progress(10, "x", stream=buf)
    assert isinstance(p, LineProgress)
    p.update(10)
    p.close()
    assert "x" in buf.getvalue() and "\r" not in buf.getvalue()
    q = make_progress(10, "x", quiet=True)
    q.update(5)
    q.close()
    assert q.done == 5 and math.isfinite(q.rate)


def test_a_big_grid_that_cannot_fit_is_refused_before_any_chunk(monkeypatch):
    import scalebeam_sym.sweeps.driver as drv

    calls = []
    real = drv.evaluate_chunk
    monkeypatch.setattr(drv, "evaluate_chunk", lambda *a: calls.append(a) or real(*a))
    monkeypatch.setattr(drv, "PROBE_ABOVE", 0)  # as for a grid above a million points
    s, axes = prepare(None, GRID_30_40)
    with pytest.raises(InputError, match="chunk by chunk to a Zarr store"):
        run_sweep(s, axes, sink=MemorySink(memory=10_000), workers=2, chunk_points=40)
    assert calls == []
    # with room, the probed variables are the ones the chunks produce
    res = run_sweep(s, axes, workers=2, chunk_points=40)
    assert len(calls) == 30 and set(res.results) == set(sweep(None, {"eta": [3.0, 4.0]}).results)


def test_cli_progress_on_stderr_unless_quiet(capsys, monkeypatch):
    # lines start only for work still running after QUIET_BELOW seconds: as for a long run
    monkeypatch.setattr("scalebeam_sym.results.progress.QUIET_BELOW", 0.0)
    argv = ["sweep", "--vary", "eta=3:7:5", "--vary", "delta_L=1e-4:1e-2:4:log",
            "--chunk", "4"]
    assert main(argv) == 0
    err = capsys.readouterr().err.splitlines()
    assert err and all(line.startswith("[sweep] ") for line in err)
    assert "20/20 points (100%)" in err[-1] and "points/s" in err[-1]
    assert main([*argv, "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_python_api_progress_is_opt_in(capsys, monkeypatch):
    monkeypatch.setattr("scalebeam_sym.results.progress.QUIET_BELOW", 0.0)
    sweep(None, {"eta": np.linspace(3, 7, 5)}, chunk_points=2)
    assert capsys.readouterr().err == ""
    sweep(None, {"eta": np.linspace(3, 7, 5)}, chunk_points=2, progress=True)
    assert "[sweep] 5/5 points (100%)" in capsys.readouterr().err


def test_chunk_ranges_skip_non_finite_values():
    from scalebeam_sym.sweeps.grid import result_ranges as _ranges

    got = _ranges({"nan": np.array([1.0, np.nan, 3.0]), "inf": np.array([np.inf, 2.0, -1.0]),
                   "flag": np.array([True, False]), "none": np.array([np.nan, -np.inf]),
                   "empty": np.zeros(0), "plain": np.array([[5.0, 2.0], [4.0, 7.0]])})
    assert got == {"nan": [1.0, 3.0], "inf": [-1.0, 2.0], "flag": [0.0, 1.0], "none": None,
                   "empty": None, "plain": [2.0, 7.0]}


def test_chunk_results_are_contiguous_and_hold_no_larger_buffer():
    from scalebeam_sym.sweeps.grid import _block_array

    fresh = np.arange(6.0).reshape(2, 3)
    assert _block_array(fresh, (2, 3)) is fresh  # nothing to copy
    wide = _block_array(np.float64(2.5), (2, 3))  # a scalar result of the whole block
    assert wide.shape == (2, 3) and wide.flags.c_contiguous and np.all(wide == 2.5)
    rows = np.arange(24.0).reshape(4, 6)  # a driver's outputs, one per row
    one = _block_array(rows[1].reshape(2, 3), (2, 3))
    assert np.array_equal(one, rows[1].reshape(2, 3))
    assert not np.shares_memory(one, rows)  # a view would keep all four rows alive
    strided = _block_array(rows[:, ::2][:2], (2, 3))
    assert strided.flags.c_contiguous and np.array_equal(strided, rows[:2, ::2])


def test_threads_taking_turns_run_a_staggered_plan_into_memory_and_a_store_keeps_its_own(
        monkeypatch, tmp_path):
    from conftest import need_c
    import scalebeam_sym.sweeps.driver as driver

    need_c()  # without a compiler no turns are taken
    blocks = []
    orig = driver.evaluate_chunk

    def spy(scene, axes, block, *a, **k):
        blocks.append((block[0].start, block[0].stop))
        return orig(scene, axes, block, *a, **k)
    monkeypatch.setattr(driver, "evaluate_chunk", spy)
    text = ["theta0_deg=5:45:16", "psidot=0.1:10:6:log"]  # chunks of 8 x 6: a lead of 2
    vary, _ = parse_grid(text)
    scene = CASES["carreau_theta0_psidot"][0]
    runs, cut = {}, {}
    for name, backend, workers in [("turns", "c", 2), ("one", "c", 1),
                                   ("numpy", "numpy", 2)]:
        blocks.clear()
        runs[name] = sweep(scene, vary, backend=backend, workers=workers, chunk_points=48)
        cut[name] = sorted(blocks)
    assert cut["turns"] == [(0, 2), (2, 10), (10, 16)]
    assert runs["turns"].stats["chunks"] == 3 and runs["turns"].stats["chunk_shape"] == [8, 6]
    assert cut["one"] == cut["numpy"] == [(0, 8), (8, 16)]
    _same(runs["one"], runs["turns"])
    # a Zarr store is written in its regular chunks, whoever computes them
    blocks.clear()
    assert main(["sweep", "ramp_carreau", *sum((["--vary", v] for v in text), []),
                 "--out", str(tmp_path), "--format", "zarr", "--quiet", "--backend", "c",
                 "--workers", "2", "--chunk", "48"]) == 0
    assert sorted(blocks) == [(0, 8), (8, 16)]
