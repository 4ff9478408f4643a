"""--figure-format and --dpi of the commands that write figures: the files in that format,
a PNG's pixels from the dpi, and a bad value is one line, exit 2, before any work and
with nothing written."""
from __future__ import annotations

import struct

import pytest

from scalebeam_sym.cli.app import build_parser, main

MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF", "svg": b"<svg"}
#: a quick invocation of every command that writes figures, before its --out
COMMANDS = {
    "run": ["run", "sine", "--backend", "numpy"],
    "sweep": ["sweep", "--vary", "theta0_deg=5:40:3", "--backend", "numpy", "--quiet"],
    "fit": None,  # needs a data file: built in the test
    "design": ["design", "--maximize", "RED", "--vary", "theta0_deg=5:40", "--starts", "1",
               "--backend", "numpy"],
}


def _figures(directory, ext):
    return sorted(p.name for p in directory.iterdir() if p.suffix == "." + ext)


def _has_magic(path, fmt) -> bool:
    head = path.read_bytes()[:400]
    return head.startswith(MAGIC[fmt]) if fmt != "svg" else MAGIC[fmt] in head


def _fit_argv(tmp_path):
    import scalebeam_sym as sb

    r = sb.run("ramp_carreau", backend="numpy")
    data = tmp_path / "data.csv"
    rows = "".join(f"{float(p)!r},{float(m) * 1.01!r}\n"
                   for p, m in zip(r.psi[::25], r.Mbar[::25]))
    data.write_text("psi,Mbar\n" + rows)
    return ["fit", "ramp_carreau", str(data), "--free", "m", "--start", "m=1.2",
            "--backend", "numpy"]


def _argv(command, tmp_path):
    return _fit_argv(tmp_path) if command == "fit" else list(COMMANDS[command])


@pytest.mark.parametrize("command", list(COMMANDS))
def test_every_figure_writing_command_has_the_flags(command):
    helps = {a.dest: a for a in build_parser(command)._subparsers._group_actions[0]
             .choices[command]._actions}
    assert helps["figure_format"].choices == ("png", "pdf", "svg")
    assert "50" in helps["dpi"].help and "1200" in helps["dpi"].help


@pytest.mark.parametrize("command, fmt", [("run", "svg"), ("sweep", "pdf"), ("fit", "svg"),
                                          ("design", "pdf")])
def test_the_figures_are_written_in_the_format(command, fmt, tmp_path, capsys):
    out = tmp_path / "out"
    argv = _argv(command, tmp_path) + ["--out", str(out), "--figure-format", fmt,
                                       "--dpi", "200"]
    assert main(argv) == 0, capsys.readouterr().err
    figures = _figures(out, fmt)
    assert figures and not _figures(out, "png")
    assert all(_has_magic(out / name, fmt) for name in figures)
    if command == "run":
        assert figures == ["sine.svg", "sine_loop.svg", "sine_loop_dissipated.svg"]


def test_dpi_sets_the_pixels_of_a_runs_png(tmp_path, capsys):
    sizes = []
    for dpi in ("60", "180"):
        out = tmp_path / dpi
        assert main(["run", "dry", "--backend", "numpy", "--out", str(out), "--dpi", dpi]) == 0
        sizes.append(struct.unpack(">II", (out / "dry.png").read_bytes()[16:24]))
    assert sizes[1] == (3 * sizes[0][0], 3 * sizes[0][1])


@pytest.mark.parametrize("command", list(COMMANDS))
@pytest.mark.parametrize("flags, says", [
    (["--dpi", "10"], "--dpi = 10 is out of range: valid range [50, 1200]"),
    (["--dpi", "5000"], "--dpi = 5000 is out of range: valid range [50, 1200]"),
    (["--dpi", "nan"], "--dpi = nan is out of range: valid range [50, 1200]"),
    (["--dpi", "x"], "argument --dpi: 'x' is not a number"),
    (["--figure-format", "jpg"], "argument --figure-format: invalid choice: 'jpg'")])
def test_a_bad_value_is_one_line_and_exit_2_with_nothing_written(command, flags, says,
                                                                 tmp_path, capsys,
                                                                 monkeypatch):
    import scalebeam_sym.plot.files as files

    argv = _argv(command, tmp_path)
    capsys.readouterr()

    def never(*_):
        raise AssertionError("work started")

    monkeypatch.setattr(files, "figure_bytes", never)
    out = tmp_path / "out"
    assert main(argv + ["--out", str(out)] + flags) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says in err, err
    assert not out.exists()


@pytest.mark.parametrize("argv, says", [
    (["run", "sine", "--dpi", "300"], "--dpi needs --out DIR"),
    (["sweep", "--vary", "eta=3:5:3", "--figure-format", "pdf"], "--figure-format needs"),
    (["fit", "ramp_carreau", "data.csv", "--free", "m", "--dpi", "300"], "--dpi needs"),
    (["design", "--maximize", "RED", "--vary", "eta=3:5", "--figure-format", "svg"],
     "--figure-format needs --out DIR")])
def test_a_flag_that_writes_nothing_is_refused(argv, says, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data.csv").write_text("psi,Mbar\n0.1,0.2\n0.2,0.5\n0.3,0.9\n")
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1, err


def test_a_sweep_to_a_store_writes_no_figure_so_refuses_the_flags(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["sweep", "--vary", "eta=3:5:3", "--out", str(out), "--format", "csv",
                 "--dpi", "300"]) == 2
    assert "--dpi needs --out DIR without --format" in capsys.readouterr().err
    assert not out.exists()


def test_a_scene_that_writes_no_figure_refuses_the_flags(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text('[output]\nwrite = ["json"]\n')
    out = tmp_path / "out"
    assert main(["run", str(scene), "--out", str(out), "--figure-format", "pdf"]) == 2
    assert 'output.write has "png"' in capsys.readouterr().err
    assert not out.exists()
