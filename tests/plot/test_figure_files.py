"""Figures a paper can use: PNG, PDF or SVG at a chosen dpi, all or nothing, the same
bytes when written twice; every axis labelled with its unit; a ring-down's energies;
a weak film's loop with the stored parts taken off; legends beside the data."""
from __future__ import annotations

import io
import struct

import numpy as np
import pytest

import scalebeam_sym as sb
from scalebeam_sym.errors import InputError
from scalebeam_sym.loads.loop import loop_area
from scalebeam_sym.plot.damping import dissipated_loop, has_dissipated_loop, loop_parts
from scalebeam_sym.plot.formats import DPI_RANGE, FIGURE_FORMATS, figure_bytes
from scalebeam_sym.plot.sensitivity import ELASTICITY, input_label
from scalebeam_sym.scene.scene import load_scene
from figure_runs import free, ramp, sine  # noqa: F401 (fixtures)

PNG = b"\x89PNG\r\n\x1a\n"


def png_size(data: bytes) -> tuple[int, int]:
    """(width, height) in pixels from a PNG's IHDR chunk."""
    assert data[:8] == PNG
    return struct.unpack(">II", data[16:24])


# ------------------------------------------------------------------ formats and dpi
@pytest.mark.parametrize("fmt, magic", [("pdf", b"%PDF"), ("svg", b"<svg")])
def test_a_run_saves_its_figures_as_pdf_or_svg_the_same_twice(sine, tmp_path, fmt, magic):
    first = {p.name: p.read_bytes() for p in sb.save(sine, tmp_path / "a",
                                                     figure_format=fmt, dpi=300)}
    second = {p.name: p.read_bytes() for p in sb.save(sine, tmp_path / "b",
                                                      figure_format=fmt, dpi=300)}
    figures = sorted(n for n in first if n.endswith("." + fmt))
    assert figures == [f"sine.{fmt}", f"sine_loop.{fmt}", f"sine_loop_dissipated.{fmt}"]
    assert not any(n.endswith(".png") for n in first)
    for name in figures:
        head = first[name][:400]
        assert head.startswith(magic) if fmt == "pdf" else magic in head
        assert first[name] == second[name], name  # no date, no random ids
    assert first["sine.json"] == second["sine.json"]


def test_dpi_sets_a_pngs_pixels(ramp, tmp_path):
    small = (tmp_path / "s" / "default.png", 60)
    large = (tmp_path / "l" / "default.png", 240)
    for path, dpi in (small, large):
        sb.save(ramp, path.parent, write=["png"], dpi=dpi)
    w1, h1 = png_size(small[0].read_bytes())
    w2, h2 = png_size(large[0].read_bytes())
    assert (w2, h2) == (4 * w1, 4 * h1)
    fig = sb.figure(ramp)
    assert w1 == round(fig.get_figwidth() * 60)


def test_png_by_default_is_the_figures_bytes(sine, tmp_path):
    files = {p.name: p.read_bytes() for p in sb.save(sine, tmp_path)}
    buf = io.BytesIO()
    sb.figure(sine, which="loop_dissipated").savefig(buf, format="png", dpi=120)
    assert files["sine_loop_dissipated.png"] == buf.getvalue()


@pytest.mark.parametrize("kw, argument, valid", [
    ({"figure_format": "jpg"}, "figure_format", "'png', 'pdf', 'svg'"),
    ({"figure_format": "PNG"}, "figure_format", "'png', 'pdf', 'svg'"),
    ({"dpi": 49}, "dpi", "[50, 1200]"), ({"dpi": 1201}, "dpi", "[50, 1200]"),
    ({"dpi": float("nan")}, "dpi", "[50, 1200]"), ({"dpi": True}, "dpi", "[50, 1200]"),
    ({"dpi": "300"}, "dpi", "[50, 1200]")])
def test_a_bad_figure_option_is_a_typed_error_and_writes_nothing(sine, tmp_path, kw,
                                                                   argument, valid):
    out = tmp_path / "out"
    with pytest.raises(InputError) as e:
        sb.save(sine, out, **kw)
    assert e.value.argument == argument and e.value.valid == valid
    assert e.value.value is kw[argument] or e.value.value == kw[argument]
    assert str(e.value).startswith(f"{argument} = ") and "\n" not in str(e.value)
    assert not out.exists()


def test_the_dpi_range_ends_are_valid(ramp):
    fig = sb.figure(ramp)
    for dpi in DPI_RANGE:
        assert png_size(figure_bytes(fig, "png", dpi))[0] == round(fig.get_figwidth() * dpi)
    assert FIGURE_FORMATS == ("png", "pdf", "svg")


def test_write_png_means_the_figures_in_the_chosen_format(sine, tmp_path):
    names = {p.name for p in sb.save(sine, tmp_path / "a", write=["json"],
                                     figure_format="svg")}
    assert names == {"sine.json"}
    names = {p.name for p in sb.save(sine, tmp_path / "b", write=["png"], figure_format="pdf")}
    assert names == {"sine.pdf", "sine_loop.pdf", "sine_loop_dissipated.pdf"}


def test_a_tornado_is_a_figure_written_only_with_the_figures(ramp, tmp_path):
    names = {p.name for p in sb.save(ramp, tmp_path / "a", write=["json"])}
    assert names == {"default.json"}
    names = {p.name for p in sb.save(ramp, tmp_path / "b", write=["png"], figure_format="svg")}
    assert names == {"default.svg", "default_tornado.svg"}


def test_a_sweep_fit_and_design_take_the_format(tmp_path):
    w = sb.sweep("sine", vary={"omega_ratio": np.geomspace(0.1, 10, 4)},
                 log=("omega_ratio",), backend="numpy")
    names = {p.name for p in sb.save(w, tmp_path / "w", figure_format="pdf", dpi=72)}
    assert {"sine_sweep.pdf", "sine_damping.pdf"} <= names
    assert (tmp_path / "w" / "sine_sweep.pdf").read_bytes()[:4] == b"%PDF"
    r = sb.run("ramp_carreau", backend="numpy")
    f = sb.fit("ramp_carreau", {"psi": r.psi[::20], "Mbar": r.Mbar[::20] * 1.01},
               free=["m"], start={"m": 1.2}, backend="numpy")
    names = {p.name for p in sb.save(f, tmp_path / "f", figure_format="svg")}
    assert names == {"ramp_carreau_fit.json", "ramp_carreau_fit.svg"}


# ------------------------------------------------------------------ labels and units
def test_every_axis_says_its_unit(ramp, sine, free):
    for fig in (sb.figure(ramp), sb.figure(sine), sb.figure(sine, which="loop"),
                sb.figure(sine, which="loop_dissipated"), sb.figure(free),
                sb.figure(free, which="backbone")):
        for ax in fig.axes:
            x, y = ax.get_xlabel(), ax.get_ylabel()
            assert x and y, (x, y)
            for label in (x, y):
                # a unit in parentheses, or a ratio of like quantities (ψ/π, t/T_n, ω/Ω_n)
                assert "(" in label or "/" in label, label
    w = sb.sweep("default", vary={"theta0_deg": [5.0, 20.0, 40.0]}, backend="numpy")
    ax = sb.figure(w).axes[0]
    assert ax.get_xlabel() == r"$\theta_0$ (deg)" and "(dimensionless)" in ax.get_ylabel()


def test_the_tornado_labels_its_bars_and_its_axis(ramp):
    fig = sb.figure(ramp, which="tornado")
    first = fig.axes[0]
    labels = [t.get_text() for t in first.get_yticklabels()]
    assert "mu0 (Pa s): zero-shear viscosity" in labels
    assert "theta0_deg (deg)" in labels  # its meaning is too long for a bar
    assert any(t.startswith("delta_L: ") for t in labels)  # dimensionless: no unit
    assert all(ax.get_xlabel() == ELASTICITY for ax in fig.axes)
    assert "dimensionless" in ELASTICITY
    assert input_label("not_a_key") == "not_a_key"


# ------------------------------------------------------------------ the energy panel
def test_the_ring_down_shows_its_energies_and_their_sum(free):
    fig = sb.figure(free)
    top, energy = fig.axes
    lines = {ln.get_label(): ln for ln in energy.lines}
    for key, label in (("E_kinetic", "kinetic"), ("E_stored", "stored"),
                       ("E_dissipated", "dissipated")):
        np.testing.assert_array_equal(lines[label].get_ydata(), free.curves[key])
    (total,) = [ln for name, ln in lines.items() if name.startswith("sum")]
    np.testing.assert_allclose(total.get_ydata(), 1.0, atol=1e-6)
    np.testing.assert_array_equal(total.get_xdata(), free.curves["t_over_Tn"])
    assert "initial energy" in energy.get_ylabel()
    with pytest.raises(ValueError, match="one-panel"):
        from matplotlib.figure import Figure

        sb.figure(free, ax=Figure().add_subplot())


# ------------------------------------------------------------------ the weak film's loop
def test_the_stored_parts_come_from_the_models_effect_infos(sine):
    scene = load_scene("sine")
    stored, dissipating = loop_parts(sine, scene)
    assert [n[5:] for n in stored] == [i.label for i in scene.infos if not i.dissipated]
    assert [n[5:] for n in dissipating] == [i.label for i in scene.infos if i.dissipated]
    assert loop_parts(sine) == (stored, dissipating)  # the run's own record agrees
    assert stored and dissipating


def test_the_loop_less_its_stored_parts_has_the_cycles_area(sine):
    cols = sine.tables["loop"]
    rest = dissipated_loop(sine)
    stored, dissipating = loop_parts(sine)
    np.testing.assert_allclose(rest, sum(np.asarray(cols[n]) for n in dissipating),
                               rtol=1e-12, atol=1e-12)
    area = loop_area({"psi": cols["psi"], "rest": rest}, "rest")
    assert area == pytest.approx(sine.scalars["W_cycle"], rel=1e-3)
    # the stored parts enclose no area (to the trapezoid rule's error, far below the
    # rest's): the whole loop and the rest enclose the same
    assert loop_area(cols) == pytest.approx(area, rel=1e-5)
    line = sb.figure(sine, which="loop_dissipated").axes[0].lines[0]
    np.testing.assert_array_equal(line.get_ydata(), rest)


def test_a_weak_film_shows_its_loop_where_the_total_hides_it():
    weak = sb.run({"load": {"kind": "sine", "omega_ratio": 1.0},
                   "fluid": {"mu0": 1e-3}}, backend="numpy")
    rest = dissipated_loop(weak)
    total = np.asarray(weak.tables["loop"]["Mbar"])
    assert np.max(np.abs(rest)) < 1e-3 * np.max(np.abs(total))  # lost in the total
    ax = sb.figure(weak, which="loop_dissipated").axes[0]
    lo, hi = ax.get_ylim()
    assert hi - lo < 10 * (rest.max() - rest.min())  # drawn at its own scale


def test_a_run_without_both_kinds_of_part_has_no_such_figure(ramp):
    dry = sb.run({"effects": ["bending", "scales"], "load": {"kind": "sine",
                                                           "omega_ratio": 1.0}},
                 backend="numpy")
    assert "loop" in dry.tables and not has_dissipated_loop(dry)
    with pytest.raises(ValueError, match="'loop'"):
        sb.figure(dry, which="loop_dissipated")
    assert loop_parts(ramp) is None


# ------------------------------------------------------------------ legends
def test_legends_stand_beside_the_axes(ramp, sine, free):
    figs = [sb.figure(ramp), sb.figure(sine), sb.figure(sine, which="loop"),
            sb.figure(sine, which="loop_dissipated"), sb.figure(free),
            sb.figure(free, which="backbone"), sb.figure(sb.compare(backend="numpy"))]
    for fig in figs:
        figure_bytes(fig)  # lays it out
        renderer = fig.canvas.get_renderer()
        for ax in fig.axes:
            legend = ax.get_legend()
            if legend is None:
                continue
            box, frame = legend.get_window_extent(renderer), ax.get_window_extent(renderer)
            assert box.x0 >= frame.x1, "a legend overlaps its axes"
            assert box.x1 <= fig.bbox.x1 + 1, "a legend is cut off by the figure"
