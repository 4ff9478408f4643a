"""Output paths the system refuses end in one short line and exit 3, in every sweep format,
before any work and with nothing left behind: a name over NAME_MAX, a component that is a
file, a directory that is a file; and every error line stays bounded, however long the
path or value it echoes."""
import pytest

import scalebeam_sym as sb
from scalebeam_sym.cli.app import LINE_MAX, OUTPUT_LINE_MAX, bounded, main, render_error
from scalebeam_sym.errors import InputError, OutputError

GRID = ["--vary", "eta=3:4:2", "--quiet", "--backend", "numpy"]
LONG = "x" * 300  # over NAME_MAX (255) on every common file system


def _err(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


@pytest.mark.parametrize("fmt", [[], ["--format", "npz"], ["--format", "zarr"],
                                 ["--format", "netcdf"], ["--format", "csv"]])
@pytest.mark.parametrize("where", ["long", "under_a_file", "a_file"])
def test_a_refused_output_path_is_exit_3_in_one_line(fmt, where, tmp_path, monkeypatch,
                                                      capsys):
    if fmt[1:] == ["zarr"]:
        pytest.importorskip("zarr")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")
    out = {"long": LONG, "under_a_file": "afile/sub", "a_file": "afile"}[where]
    assert main(["sweep", *GRID, "--out", out, *fmt]) == 3
    line = _err(capsys)
    assert len(line.encode()) <= OUTPUT_LINE_MAX + len("scalebeam: error: \n")
    assert "Traceback" not in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]  # nothing written


def test_a_zarr_store_the_system_refuses_is_an_output_error_from_python(tmp_path):
    pytest.importorskip("zarr")
    (tmp_path / "afile").write_text("x")
    with pytest.raises(OutputError) as info:
        sb.sweep(None, {"eta": [3.0, 4.0]}, backend="numpy", store=tmp_path / "afile" / "s.zarr")
    assert "afile" in str(info.value)
    with pytest.raises(OutputError):
        sb.sweep(None, {"eta": [3.0, 4.0]}, backend="numpy", store=tmp_path / f"{LONG}.zarr")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_an_error_line_is_bounded_whatever_it_echoes():
    exc = InputError(f"value = {'9' * 1_000_000} is out of range: valid range [0, 1]",
                     key="value", value="9" * 10)
    line = render_error(exc)
    assert len(line) <= LINE_MAX and "(1000000 characters)" in line
    assert line.startswith("value = 9999") and line.endswith("[0, 1]")
    many = " ".join(["word"] * 1000)
    assert len(bounded(many)) == LINE_MAX and bounded(many).endswith("…")
    assert bounded("short line") == "short line"


@pytest.mark.parametrize("where", ["long", "a_file"])
def test_design_refuses_the_same_paths_the_same_way(where, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")
    out = {"long": LONG, "a_file": "afile"}[where]
    assert main(["design", "--maximize", "RED", "--vary", "theta0_deg=0:55", "--backend",
                 "numpy", "--out", out]) == 3
    assert "Traceback" not in _err(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
