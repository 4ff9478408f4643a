"""Fault injection on input: a scene that is not UTF-8 text, is binary, a directory or a
device; integers too large for a float; values outside a parameter's physical band; keys
in the wrong table; paths that look like TOML; negative numbers on the command line.
Each is one line on stderr naming the file or key (and the valid range), exit code 2, and
no output file."""
from __future__ import annotations

import errno
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from scalebeam_sym.cli.app import main
from scalebeam_sym.errors import InputError
from scalebeam_sym.scene.scene import (KEYS, MAX_SCENE_BYTES, SceneError, from_dict, load_scene,
                                 load_scene_file, load_scene_text)
from scalebeam_sym.symbols import PARAMS

HUGE = 10 ** 400  # a TOML integer: valid syntax, but no float holds it


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.startswith("scalebeam: error: ") and err.count("\n") == 1, err
    return err


def _run_scene_file(tmp_path, capsys, data: bytes) -> str:
    scene = tmp_path / "scene.toml"
    scene.write_bytes(data)
    out = tmp_path / "out"
    assert main(["run", str(scene), "--out", str(out)]) == 2
    assert not out.exists()
    err = _one_line_error(capsys)
    assert str(scene) in err
    return err


# ----------------------------------------------------------------------------- not text
def test_latin1_scene(tmp_path, capsys):
    err = _run_scene_file(tmp_path, capsys, "# Viskosität\n[fluid]\nmu0 = 1.0\n"
                          .encode("latin-1"))
    assert "not UTF-8" in err and "0xe4" in err


def test_binary_scene(tmp_path, capsys):
    err = _run_scene_file(tmp_path, capsys, b"\x7fELF\x02\x01\x01\x00\x00\x00" * 20)
    assert "binary" in err


def test_scene_larger_than_any_scene(tmp_path, capsys):
    err = _run_scene_file(tmp_path, capsys, b"# padding\n" * (MAX_SCENE_BYTES // 10 + 1))
    assert "larger than" in err


def test_directory_as_scene(tmp_path, capsys):
    d = tmp_path / "scenes.toml"
    d.mkdir()
    assert main(["run", str(d)]) == 2
    assert "is a directory" in _one_line_error(capsys)


def test_unreadable_scene(tmp_path, monkeypatch, capsys):
    scene = tmp_path / "secret.toml"
    scene.write_text("[fluid]\nmu0 = 1.0\n")
    real = os.open

    def deny(path, *a, **k):  # permission bits do not stop root: fail as the kernel would
        if Path(path) == scene:
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
        return real(path, *a, **k)

    monkeypatch.setattr(os, "open", deny)
    assert main(["run", str(scene)]) == 2
    err = _one_line_error(capsys)
    assert str(scene) in err and "Permission denied" in err


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero")
def test_endless_device_does_not_hang():
    # a subprocess with a time limit: if reading were not capped this would never return
    proc = subprocess.run([sys.executable, "-m", "scalebeam_sym", "run", "/dev/zero"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "/dev/zero" in proc.stderr


def test_file_entry_point_refuses_text_errors_directly(tmp_path):
    p = tmp_path / "x.toml"
    p.write_bytes(b"[beam]\nE_B = 1e6\n\xff\n")
    with pytest.raises(SceneError, match="not UTF-8"):
        load_scene_file(p)
    with pytest.raises(SceneError, match="binary"):
        load_scene_text("[beam]\x00")


# ----------------------------------------------------------------------------- numbers
NUMERIC = [p for p, k in KEYS.items() if k.kind in ("float", "int")]


def _raw(path: str, value) -> dict:
    table, _, name = path.rpartition(".")
    return {table: {name: value}} if table else {name: value}


@pytest.mark.parametrize("path", NUMERIC)
@pytest.mark.parametrize("sign", [1, -1], ids=["+", "-"])
def test_integer_too_large_for_a_float_in_every_numeric_key(path, sign):
    with pytest.raises(SceneError) as info:
        from_dict(_raw(path, sign * HUGE))
    msg = str(info.value)
    assert msg.startswith(f"{path} = ") and "too large for a float" in msg
    assert KEYS[path].range_text() in msg and "\n" not in msg


def test_huge_integer_from_a_file_via_the_cli(tmp_path, capsys):
    scene = tmp_path / "big.toml"
    scene.write_text(f"[beam]\nE_B = {HUGE}\n")
    assert main(["run", str(scene), "--json"]) == 2
    err = _one_line_error(capsys)
    assert "beam.E_B" in err and "[0.001, 1e+15]" in err


def test_every_parameter_band_is_finite():
    for p in PARAMS.values():
        assert math.isfinite(p.lower) and math.isfinite(p.upper), p.name
        assert p.lower < p.upper
        if p.default is not None:
            assert p.contains(p.default), p.name


def _outside(k) -> list[float]:
    below = k.lower / 10 if k.lower > 0 else k.lower - 1.0
    above = k.upper * 10 if k.upper > 0 else k.upper + 1.0
    return [v for v in (below, above) if math.isfinite(v)]


BANDED = [p for p in NUMERIC if KEYS[p].name in PARAMS]


@pytest.mark.parametrize("path", BANDED)
def test_values_outside_the_band_are_refused_naming_key_and_range(path):
    k = KEYS[path]
    assert k.contains(k.lower) == (not k.lower_open)
    assert k.contains(k.upper) == (not k.upper_open)
    for v in _outside(k):
        with pytest.raises(SceneError) as info:
            from_dict(_raw(path, v))
        msg = str(info.value)
        assert msg.startswith(f"{path} = ") and k.range_text() in msg, msg


@pytest.mark.parametrize("path,value", [
    ("beam.E_B", 1e-320), ("fluid.delta_L", 1e-320), ("fluid.alpha_L", 1e308),
    ("beam.H", 1e-320), ("scales.d", 1e308), ("scales.C_B", 1e308), ("fluid.mu0", 1e308),
    ("load.psidot", 1e308), ("fluid.Lambda", 1e300),
])
def test_the_extreme_values_of_the_report_are_refused_at_input(tmp_path, capsys, path,
                                                                value):
    table, _, name = path.partition(".")
    extra = "kind = 'ramp'\n" if table == "load" else ""
    if name == "Lambda":
        extra = "model = 'carreau'\nm = 10.0\n"
    scene = tmp_path / "extreme.toml"
    scene.write_text(f"[{table}]\n{extra}{name} = {value!r}\n")
    assert main(["run", str(scene), "--out", str(tmp_path / "out")]) == 2
    err = _one_line_error(capsys)
    assert path in err and "valid range" in err and KEYS[path].range_text() in err
    assert not (tmp_path / "out").exists()


def test_band_edges_are_accepted():
    s = from_dict({"beam": {"E_B": 1e15}, "scales": {"C_B": 1e-9}})
    v = s.resolve()
    assert v["E_B"] == 1e15 and v["C_B"] == 1e-9


# ----------------------------------------------------------------------------- keys and tables
@pytest.mark.parametrize("raw,table", [
    ({"eta": 5.0}, "[scales]"), ({"beam": {"eta": 5.0}}, "[scales]"),
    ({"scales": {"mu0": 1.0}}, "[fluid]"), ({"psidot": 1.0}, "[load]"),
])
def test_key_in_the_wrong_table_names_its_table(raw, table):
    with pytest.raises(SceneError) as info:
        from_dict(raw)
    msg = str(info.value)
    assert f"belongs in table {table}" in msg
    assert "did you mean 'beam'" not in msg


def test_top_level_key_inside_a_table():
    with pytest.raises(SceneError, match="'rtol' is a top-level key"):
        from_dict({"beam": {"rtol": 1e-9}})


# ----------------------------------------------------------------------------- entry points
def test_path_with_equals_sign_is_not_found_not_parsed(tmp_path, capsys):
    missing = tmp_path / "runs" / "eta=5.toml"
    with pytest.raises(SceneError, match="not found"):
        load_scene(str(missing))
    with pytest.raises(SceneError, match="not found"):
        load_scene("eta=5")
    assert main(["run", "eta=5"]) == 2
    assert "not found" in _one_line_error(capsys)


def test_file_text_and_dict_entry_points_agree(tmp_path):
    text = "[scales]\neta = 4.0\n"
    p = tmp_path / "eta=4.toml"  # an '=' in an existing path is fine
    p.write_text(text)
    a, b, c = load_scene_file(p), load_scene_text(text), load_scene(str(p))
    d = load_scene({"scales": {"eta": 4.0}})
    assert a.name == c.name == "eta=4" and b.name == "scene"
    assert a.resolve()["tau_f"] == b.resolve()["tau_f"] == c.resolve()["tau_f"] == \
        d.resolve()["tau_f"]
    assert load_scene("sine").load == "sine"  # built-in names still work


# ----------------------------------------------------------------------------- the command line
def test_negative_infinity_is_a_value_not_an_option(capsys):
    assert main(["kinematics", "--eta", "-inf", "--psi", "0.1"]) == 2
    err = _one_line_error(capsys)
    assert "--eta = -inf is out of range" in err


def test_negative_numbers_with_exponents_are_values(capsys):
    assert main(["kinematics", "--eta", "5", "--psi", "-1e-3", "-.05", "2E-2", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["psi"] == [-1e-3, -0.05, 2e-2]


def test_negative_number_in_a_sweep_axis_is_checked_as_a_value(capsys):
    assert main(["sweep", "--vary", "psidot=-1e-3:1:3"]) == 2
    err = _one_line_error(capsys)
    assert "load.psidot = -0.001 is out of range" in err


def test_kinematics_eta_outside_its_band(capsys):
    assert main(["kinematics", "--eta", "1e308", "--psi", "1e-309"]) == 2
    assert "--eta = 1e+308 is out of range: valid range (1, 1000]" in _one_line_error(capsys)


# ----------------------------------------------------------------------------- fit data


def _rows(column: str, value: str) -> str:
    """Five data rows with one more column of one value."""
    return f"psi,Mbar,{column}\n" + "".join(f"{0.01 * k},{0.1 * k},{value}\n"
                                            for k in range(1, 6))


#: a data file's text -> a fragment of its one-line refusal
DATA_FAULTS = {
    _rows("sigma", "1e-300"): "sigma = 1e-300 at data row 1 is out of range",
    _rows("sigma", "1e-17"): "below the data's own float64 rounding",
    _rows("psidot", "1e7"):
        "psidot = 10000000.0 at data row 1 is out of range: valid range (0, 1e+06]",
    _rows("psidot", "0"): "psidot = 0.0 at data row 1",
    "psi,Mbar\n" + "1" * (10 << 20) + ",1\n": "line 2 is not CSV: field larger than field limit",
    "psi,Mbar\n0.1,1\x00\n": "binary",
}


@pytest.mark.parametrize("text", list(DATA_FAULTS), ids=lambda t: t[:24].replace("\n", "|"))
def test_a_bad_data_file_is_one_line_exit_2(tmp_path, capsys, text):
    path = tmp_path / "data.csv"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["fit", "default", str(path), "--free", "mu0", "--out", str(out)]) == 2
    err = _one_line_error(capsys)
    assert DATA_FAULTS[text] in err, err
    assert len(err) < 400 and not out.exists()


def test_the_sigma_floor_follows_the_data_scale():
    from scalebeam_sym.analysis.fit_data import check_data

    eps = sys.float_info.epsilon
    ok = check_data({"psi": [0.1, 0.2], "Mbar": [1e-9, 2e-9], "sigma": [2e-9 * eps] * 2})
    assert ok["sigma"][0] == 2e-9 * eps
    with pytest.raises(InputError, match="sigma"):
        check_data({"psi": [0.1, 0.2], "Mbar": [1e-9, 2e-9], "sigma": [1.9e-9 * eps] * 2})


@pytest.mark.parametrize("kind", ["fifo", "dev_zero", "directory"])
def test_a_data_path_that_is_no_file_is_refused_at_once(tmp_path, capsys, kind):
    if kind == "fifo":
        path = tmp_path / "pipe"
        os.mkfifo(path)
        fragment = "gave nothing to read"
    elif kind == "dev_zero":
        path = Path("/dev/zero")
        if not path.exists():
            pytest.skip("no /dev/zero")
        fragment = "larger than"
    else:
        path = tmp_path
        fragment = "is a directory"
    assert main(["fit", "default", str(path), "--free", "mu0"]) == 2
    assert fragment in _one_line_error(capsys)


# ----------------------------------------------------------------------------- dask
def _garbage_server():
    """A TCP port that answers every connection with bytes no scheduler sends (dask
    reads their first eight as a frame length of exabytes)."""
    import socket
    import threading

    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)

    def serve():
        while True:
            try:
                conn, _ = srv.accept()
            except OSError:
                return
            try:
                conn.sendall(b"\xff\x7f" * 512)
            except OSError:
                pass
            conn.close()

    threading.Thread(target=serve, daemon=True).start()
    return srv


@pytest.mark.parametrize("answer", ["garbage", pytest.param("closed port", marks=pytest.mark.slow)])
def test_a_dask_address_without_a_scheduler_is_one_line_exit_2(capsys, answer):
    pytest.importorskip("distributed")
    import socket

    if answer == "garbage":
        srv = _garbage_server()
        port = srv.getsockname()[1]
    else:
        srv = socket.socket()
        srv.bind(("127.0.0.1", 0))
        port = srv.getsockname()[1]  # bound, never listening: connections are refused
    try:
        code = main(["sweep", "dry", "--vary", "eta=3:5:3", "--quiet",
                     "--dask", f"tcp://127.0.0.1:{port}"])
    finally:
        srv.close()
    assert code == 2
    err = _one_line_error(capsys)
    assert "--dask" in err and "no scheduler answered" in err and len(err) < 400, err
