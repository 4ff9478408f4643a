"""The command line and its Python twins give the same files and objects: ``scalebeam run
--out`` and ``sb.save(sb.run(...))``, ``scalebeam sweep --out`` and
``sb.save(sb.sweep(...))``, ``--format`` and ``sweep(store=...)``, ``--json`` and
``to_dict()`` (the command is one call of the library, so any difference is a defect)."""
import json
import sys
from pathlib import Path

import numpy as np
import pytest

import scalebeam_sym as sb
from scalebeam_sym.cli.app import main
from scalebeam_sym.cli.grammar import parse_grid

VARY_TEXT = ["eta=3:7:4", "delta_L=1e-4:1e-2:3:log"]
VARY, LOG = parse_grid(VARY_TEXT)
GRID = sum((["--vary", v] for v in VARY_TEXT), [])


def _files(d: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(d.iterdir())}


def _same(cli: dict[str, bytes], py: dict[str, bytes]) -> None:
    assert sorted(cli) == sorted(py)
    for name in cli:
        if name.endswith(".png"):  # a figure: drawn from the same arrays; its bytes are
            assert py[name][:8] == b"\x89PNG\r\n\x1a\n"  # the renderer's, not ours
        else:
            assert cli[name] == py[name], name


@pytest.mark.parametrize("scene", ["default", "sine",
                                   pytest.param("free", marks=pytest.mark.slow)])
def test_run_out_equals_save_of_run(scene, tmp_path):
    assert main(["run", scene, "--backend", "numpy", "--out", str(tmp_path / "cli")]) == 0
    res = sb.run(scene, backend="numpy")
    written = sb.save(res, tmp_path / "py")
    assert sorted(p.name for p in written) == sorted(_files(tmp_path / "py"))
    _same(_files(tmp_path / "cli"), _files(tmp_path / "py"))


def test_sweep_out_equals_save_of_sweep(tmp_path):
    assert main(["sweep", *GRID, "--backend", "numpy", "--quiet", "--out",
                 str(tmp_path / "cli")]) == 0
    res = sb.sweep(None, VARY, log=LOG, backend="numpy")
    sb.save(res, tmp_path / "py")
    cli, py = _files(tmp_path / "cli"), _files(tmp_path / "py")
    # the stats say how the work was spread (chunks, workers); the values are the same
    strip = lambda doc: {k: v for k, v in json.loads(doc).items() if k != "stats"}  # noqa: E731
    assert strip(cli.pop("default_sweep.json")) == strip(py.pop("default_sweep.json"))
    _same(cli, py)


def test_sweep_json_equals_to_dict(capsys):
    assert main(["sweep", *GRID, "--backend", "numpy", "--quiet", "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)
    py = sb.sweep(None, VARY, log=LOG, backend="numpy").to_dict()
    assert cli["results"] == json.loads(json.dumps(py["results"]))
    assert cli["axes"] == json.loads(json.dumps(py["axes"]))


@pytest.mark.parametrize("fmt", ["npz", "csv", "json"])
def test_sweep_format_equals_sweep_store(fmt, tmp_path, capsys):
    assert main(["sweep", *GRID, "--backend", "numpy", "--quiet", "--out", str(tmp_path / "cli"),
                 "--format", fmt]) == 0
    out = capsys.readouterr().out
    name = f"default_sweep.{fmt}"
    assert f"wrote {tmp_path / 'cli' / name}" in out
    res = sb.sweep(None, VARY, log=LOG, backend="numpy", store=tmp_path / name)
    assert res.store == str(tmp_path / name)
    if fmt == "npz":
        with np.load(tmp_path / "cli" / name) as a, np.load(tmp_path / name) as b:
            assert sorted(a.files) == sorted(b.files)
            for k in a.files:
                np.testing.assert_array_equal(a[k], b[k])
    elif fmt == "csv":
        assert (tmp_path / "cli" / name).read_bytes() == (tmp_path / name).read_bytes()
    else:
        a, b = (json.loads((d / name).read_text()) for d in (tmp_path / "cli", tmp_path))
        a.pop("stats"), b.pop("stats")
        assert a == b


def test_zarr_sweep_json_is_the_store_summary_from_both(tmp_path, capsys):
    pytest.importorskip("zarr")
    assert main(["sweep", *GRID, "--backend", "numpy", "--quiet", "--json", "--out",
                 str(tmp_path / "cli"), "--format", "zarr"]) == 0
    cli = json.loads(capsys.readouterr().out)
    res = sb.sweep(None, VARY, log=LOG, backend="numpy", store=tmp_path / "py.zarr")
    py = json.loads(json.dumps(res.to_dict()))
    assert cli["store"] == str(tmp_path / "cli" / "default_sweep.zarr")
    assert py["store"] == str(tmp_path / "py.zarr")
    assert sorted(cli) == sorted(py) == ["effects", "load", "notes", "ranges", "scene",
                                          "shape", "stats", "store"]
    assert cli["ranges"] == py["ranges"] and cli["shape"] == py["shape"] == [4, 3]


def test_save_of_a_store_backed_sweep_is_refused(tmp_path):
    pytest.importorskip("zarr")
    res = sb.sweep(None, VARY, log=LOG, backend="numpy", store=tmp_path / "s.zarr")
    with pytest.raises(ValueError, match="store"):
        sb.save(res, tmp_path / "files")
    assert not (tmp_path / "files").exists()


def test_a_missing_dask_is_one_line_before_any_work(monkeypatch, tmp_path):
    from scalebeam_sym.errors import CannotRun

    monkeypatch.setitem(sys.modules, "distributed", None)  # import now raises ImportError
    with pytest.raises(CannotRun) as info:
        sb.sweep(None, VARY, log=LOG, dask="local", store=tmp_path / "s.npz")
    assert info.value.argument == "dask"
    assert not any(tmp_path.iterdir())


def test_fit_out_equals_save_of_fit(tmp_path):
    csv = Path(__file__).resolve().parents[2] / "paper_check" / "published_data" / \
        "fig3a_m125.csv"
    assert main(["fit", "ramp_carreau", str(csv), "--free", "m", "--start", "m=0.5",
                 "--backend", "numpy", "--out", str(tmp_path / "cli")]) == 0
    res = sb.fit("ramp_carreau", str(csv), ["m"], start={"m": 0.5}, backend="numpy")
    sb.save(res, tmp_path / "py")
    _same(_files(tmp_path / "cli"), _files(tmp_path / "py"))


def test_design_out_equals_save_of_design(tmp_path):
    argv = ["design", "--maximize", "RED", "--vary", "theta0_deg=0:55", "--backend", "numpy"]
    assert main([*argv, "--out", str(tmp_path / "cli")]) == 0
    res = sb.design(None, maximize="RED", vary={"theta0_deg": (0, 55)}, backend="numpy")
    with pytest.raises(TypeError, match="scene"):
        sb.save(res, tmp_path / "py")
    assert not (tmp_path / "py").exists()
    sb.save(res, tmp_path / "py", scene="default", backend="numpy")
    _same(_files(tmp_path / "cli"), _files(tmp_path / "py"))


def test_save_refuses_what_is_not_a_result(tmp_path):
    with pytest.raises(TypeError, match="run, sweep, fit or design"):
        sb.save({"RED": 1.0}, tmp_path)
    assert not any(tmp_path.iterdir())


@pytest.mark.slow
def test_check_paper_json_and_out_equal_check_paper(tmp_path, capsys):
    assert main(["check-paper", "--only", "claims", "--quick", "--quiet", "--json",
                 "--out", str(tmp_path / "cli")]) == 0
    cli = json.loads(capsys.readouterr().out)
    py = sb.check_paper(["claims"], quick=True, out=tmp_path / "py")
    assert cli == json.loads(json.dumps(py.entries))
    assert py.counts == {v: sum(e["verdict"] == v for e in cli) for v in py.counts}
    assert sorted(_files(tmp_path / "cli")) == sorted(_files(tmp_path / "py"))
    assert repr(py).startswith(f"<PaperCheck {len(cli)} checks of claims (quick)")


def test_check_paper_refuses_an_unknown_part():
    from scalebeam_sym.errors import InputError

    with pytest.raises(InputError, match="'nope' is not a part of the check"):
        sb.check_paper(["nope"])
