"""The run and sweep commands: JSON shape, output files, exit codes, atomic writes."""
import json

import pytest

from scalebeam_sym.cli.app import main


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_run_default_json(capsys):
    d = _json(capsys, ["run", "--json"])
    for k in ("effects", "load", "assumptions", "parameters", "psi", "Mbar", "U_el", "W_D",
              "RED", "beta", "psi_engage", "error_estimate"):
        assert k in d
    assert len(d["psi"]) == len(d["Mbar"]) == 200
    assert d["effects"] == ["bending", "scales", "fluid"]


def test_run_summary_names_the_backend_that_ran(capsys):
    from scalebeam_sym.evaluators.backends import backend_name

    for argv, be in ((["run"], backend_name("auto")), (["run", "--backend", "numpy"], "numpy")):
        assert main(argv) == 0
        first = capsys.readouterr().out.splitlines()[0]
        assert first == f"scene default: effects bending, scales, fluid; load ramp; backend {be}"


def test_run_sine_json(capsys):
    d = _json(capsys, ["run", "sine", "--json"])
    for k in ("t", "t_over_Tn", "psi", "Mbar", "omega_n", "RED_quarter", "RED_cycle",
              "error_estimate"):
        assert k in d
    assert d["omega_n"] == pytest.approx(2.1945, abs=1e-4)


def test_run_out_writes_csv_png_json(tmp_path, capsys):
    assert main(["run", "dry", "--out", str(tmp_path)]) == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["dry.csv", "dry.json", "dry.png"]
    head = (tmp_path / "dry.csv").read_text().splitlines()
    assert head[0] == "psi,Mbar,Mbar_bending,Mbar_scales" and len(head) == 201
    assert (tmp_path / "dry.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "W_D" not in json.loads((tmp_path / "dry.json").read_text())


@pytest.mark.parametrize("text", [
    "[scales]\ntheta0 = 5\n",                       # misspelt key
    "[fluid]\nmodel = 'carreau'\n",                 # missing required key
    "[beam]\nE_B = 'soft'\n",                       # wrong type
    "[fluid]\nmu0 = -1.0\n",                        # out of range
    "effects = ['bending', 'fluid']\n",             # nonsense composition
    "[load]\nkind = 'ramp'\npsi_end = 0.3\n",       # beyond psi_lock
])
def test_bad_scene_exit_2_one_line_no_files(tmp_path, capsys, text):
    scene = tmp_path / "bad.toml"
    scene.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(scene), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("scalebeam: error: ") and err.count("\n") == 1
    assert not out.exists() or not any(out.iterdir())


def test_failure_while_rendering_leaves_no_files(tmp_path, monkeypatch):
    import scalebeam_sym.plot.files as files

    def fail(*_):
        raise RuntimeError("render failed")

    monkeypatch.setattr(files, "figure_bytes", fail)
    with pytest.raises(RuntimeError):
        main(["run", "--out", str(tmp_path)])
    assert list(tmp_path.iterdir()) == []


def test_sweep_json(capsys, tmp_path):
    d = _json(capsys, ["sweep", "--vary", "delta_L=1e-4:1e-2:4:log", "--vary", "eta=3:5:2",
                       "--json", "--out", str(tmp_path)])
    assert list(d["axes"]) == ["delta_L", "eta"] and d["shape"] == [4, 2]
    assert len(d["results"]["RED"]) == 4 and len(d["results"]["RED"][0]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["default_sweep.csv",
                                                         "default_sweep.json",
                                                         "default_sweep.png"]


def test_sweep_bad_key_exit_2(capsys):
    assert main(["sweep", "--vary", "delta=1:2:3"]) == 2
    assert "delta_L" in capsys.readouterr().err


@pytest.mark.slow  # a whole ring-down
def test_run_free_summary_gives_the_damping_ratio_and_the_frequency(capsys):
    import scalebeam_sym as sb

    assert main(["run", "free", "--backend", "numpy"]) == 0
    out = capsys.readouterr().out
    res = sb.run("free", backend="numpy").to_dict()
    for key, unit in (("zeta", ""), ("frequency", " rad/s")):
        first, last = res[key]["positive"][0], res[key]["positive"][-1]
        n = len(res[key]["positive"])
        assert f"{key} positive" in out
        assert f"{first:.6g}{unit} (cycle 1) .. {last:.6g}{unit} (cycle {n})" in out
