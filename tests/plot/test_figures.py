"""``sb.figure(result)`` is the Figure behind the PNG the command line writes: saved as a
PNG at the command's resolution it is the same bytes, for every kind of result; a
one-panel figure draws into a given Axes and a figure of several panels refuses one."""
from __future__ import annotations

import io

import numpy as np
import pytest
from matplotlib.figure import Figure

import scalebeam_sym as sb
from scalebeam_sym.cli.app import main
from figure_runs import free, ramp, sine  # noqa: F401 (fixtures)

PNG = b"\x89PNG\r\n\x1a\n"


def png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    return buf.getvalue()


def saved(result, tmp_path, **kw) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sb.save(result, tmp_path, **kw)
            if p.suffix == ".png"}


@pytest.fixture(scope="module")
def fitted():
    r = sb.run("ramp_carreau", backend="numpy")
    return sb.fit("ramp_carreau", {"psi": r.psi[::10], "Mbar": r.Mbar[::10] * 1.01},
                  free=["m"], start={"m": 1.2}, backend="numpy")


def test_a_run_is_what_the_command_writes(tmp_path, capsys):
    assert main(["run", "dry", "--backend", "numpy", "--out", str(tmp_path)]) == 0
    fig = sb.figure(sb.run("dry", backend="numpy"))
    assert isinstance(fig, Figure)
    assert png(fig) == (tmp_path / "dry.png").read_bytes()


def test_every_figure_of_a_run_is_its_file(ramp, sine, tmp_path):
    files = saved(ramp, tmp_path / "ramp")
    assert set(files) == {"default.png", "default_tornado.png"}
    assert png(sb.figure(ramp)) == files["default.png"]
    assert png(sb.figure(ramp, which="tornado")) == files["default_tornado.png"]
    files = saved(sine, tmp_path / "sine")
    assert png(sb.figure(sine)) == files["sine.png"]
    assert png(sb.figure(sine, which="loop")) == files["sine_loop.png"]


@pytest.mark.slow
def test_a_free_vibration_has_its_history_and_backbone(tmp_path):
    r = sb.run("free", backend="numpy")
    files = saved(r, tmp_path)
    assert png(sb.figure(r)) == files["free_history.png"]
    assert png(sb.figure(r, which="history")) == files["free_history.png"]
    assert png(sb.figure(r, which="backbone")) == files["free_backbone.png"]


@pytest.mark.parametrize("vary", [{"theta0_deg": np.linspace(5, 40, 7)},
                                  {"theta0_deg": np.linspace(5, 40, 7), "d": [1e-3, 4e-3]}])
def test_a_sweep_line_and_map(vary, tmp_path):
    w = sb.sweep("default", vary=vary, backend="numpy")
    assert png(sb.figure(w)) == saved(w, tmp_path)["default_sweep.png"]


def test_a_sine_sweep_has_its_damping_figure(tmp_path):
    w = sb.sweep("sine", vary={"omega_ratio": np.geomspace(0.1, 10, 5)}, log=("omega_ratio",),
                 backend="numpy")
    files = saved(w, tmp_path)
    assert png(sb.figure(w, which="damping")) == files["sine_damping.png"]
    assert png(sb.figure(w)) == files["sine_sweep.png"]


def test_a_fit_and_a_design(fitted, tmp_path):
    assert png(sb.figure(fitted)) == saved(fitted, tmp_path / "f")["ramp_carreau_fit.png"]
    d = sb.design("default", maximize="RED", vary={"theta0_deg": (5, 40)}, backend="numpy")
    files = saved(d, tmp_path / "d", scene="default", backend="numpy")
    assert png(sb.figure(d, scene="default", backend="numpy")) == files["default_design.png"]
    with pytest.raises(TypeError, match="scene="):
        sb.figure(d)


def test_a_comparison_is_what_the_command_writes(tmp_path, capsys):
    assert main(["compare", "--backend", "numpy", "--out", str(tmp_path)]) == 0
    fig = sb.figure(sb.compare(backend="numpy"))
    assert png(fig) == (tmp_path / "compare.png").read_bytes()


def test_sensitivities_are_the_runs_tornado(ramp):
    fig = sb.figure(sb.sensitivities("default", backend="numpy"))
    assert png(fig) == png(sb.figure(ramp, which="tornado"))


def test_ax_draws_into_the_given_axes(ramp, sine):
    fig = Figure()
    ax = fig.add_subplot(1, 2, 2)
    assert sb.figure(ramp, ax=ax) is fig
    assert len(ax.lines) == 1 + sum(k.startswith("Mbar_") for k in ramp.curves)
    assert len(fig.axes) == 1
    ax2 = fig.add_subplot(1, 2, 1)
    sb.figure(sine, ax=ax2, which="loop")
    assert ax2.lines and png(fig)[:8] == PNG
    w = sb.sweep("default", vary={"theta0_deg": [5.0, 20.0, 40.0]}, backend="numpy")
    ax3 = Figure().add_subplot()
    sb.figure(w, ax=ax3)
    np.testing.assert_array_equal(ax3.lines[0].get_xdata(), [5.0, 20.0, 40.0])


def test_several_panels_refuse_ax(ramp, sine, fitted):
    ax = Figure().add_subplot()
    for result, kw in ((sine, {}), (fitted, {}), (ramp, {"which": "tornado"})):
        with pytest.raises(ValueError, match="one-panel") as e:
            sb.figure(result, ax=ax, **kw)
        assert "\n" not in str(e.value)
    assert not ax.lines


def test_what_has_no_figure_is_refused(ramp):
    with pytest.raises(TypeError, match="not dict"):
        sb.figure({})
    with pytest.raises(ValueError, match="'tornado'"):
        sb.figure(ramp, which="loop")
    w = sb.sweep("default", vary={"theta0_deg": [5.0, 20.0], "d": [1e-3, 2e-3],
                                  "l": [0.02, 0.03]}, backend="numpy")
    with pytest.raises(ValueError, match="3 axes"):
        sb.figure(w)


def test_several_forcing_levels_on_one_figure():
    runs = [sb.run({"effects": ["bending", "kelvin_voigt"], "beam": {"tau_B": 0.02},
                    "load": {"kind": "forced", "force": F, "omega_ratio_range": [0.95, 1.05],
                             "curve_points": 3}}) for F in (0.01, 0.005)]
    fig = sb.figure(runs)
    top = fig.axes[0]
    labels = [t.get_text() for t in top.get_legend().get_texts()]
    # one entry per level, in the order of F, and the dashed key
    assert labels[:2] == ["F = 0.005 rad", "F = 0.01 rad"] and "unstable" in labels
    with pytest.raises(TypeError, match="response curve"):
        sb.figure([sb.run("dry", backend="numpy")])
