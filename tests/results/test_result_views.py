"""A run's Result as a person reads it: a short repr and HTML table with the numbers and
units that matter, and its curves as a pandas DataFrame (exact values, one row per
sample); the JSON view is untouched by them."""
from __future__ import annotations

import sys

import numpy as np
import pytest

import scalebeam_sym as sb
from scalebeam_sym.errors import CannotRun
from scalebeam_sym.results.summary import html_view, number, text_view


@pytest.fixture(scope="module")
def ramp():
    return sb.run("default", backend="numpy")


@pytest.fixture(scope="module")
def sine():
    return sb.run("sine", backend="numpy")


def test_repr_names_scene_load_quantities_units_and_status(ramp, sine):
    text = repr(ramp)
    assert text.startswith("<Result default: ramp (psi_end = 0.18, psidot = 1)")
    assert f"RED = {ramp.RED:.6g}" in text and f"U_el = {ramp.U_el:.6g}" in text
    assert f"psi_lock = {ramp.psi_lock:.6g} rad" in text
    assert "converged = True" in text and "backend = numpy" in text
    assert "200 samples" in text and len(text.splitlines()) <= 6 and len(text) < 500
    s = repr(sine)
    assert f"RED_quarter = {sine.RED_quarter:.6g}" in s and "rad/s" in s
    assert "not shown" in s and len(s.splitlines()) <= 8 and "[" not in s


def test_html_is_a_short_escaped_table(ramp):
    h = ramp._repr_html_()
    assert h.startswith("<table>") and h.endswith("</table>") and len(h) < 1500
    assert f"<th>RED</th><td>{ramp.RED:.6g}</td>" in h
    assert f"{ramp.psi_lock:.6g} rad" in h
    assert "&lt;b&gt;" in html_view("X", "<b>", [("a&b", "<i>")])
    assert "<i>" not in html_view("X", "t", [("a", "<i>")])


def test_text_view_wraps_and_formats():
    rows = [(f"q{k}", number(k / 3, "m")) for k in range(20)]
    lines = text_view("T", "title", rows).splitlines()
    assert all(len(line) <= 90 for line in lines) and lines[-1].endswith(">")
    assert number(None) == "null" and number(True) == "True" and number(2.0, "1") == "2"
    assert number(float("inf"), "rad") == "inf rad"


def test_to_dict_is_the_json_object_without_the_units(ramp):
    d = ramp.to_dict()
    assert "units" not in d and list(d)[:3] == ["scene", "effects", "load"]
    assert ramp.units["psi_lock"] == "rad"


def test_to_dataframe_holds_the_curves_exactly(ramp, sine):
    pytest.importorskip("pandas")
    for r in (ramp, sine):
        df = r.to_dataframe()
        assert list(df.columns) == list(r.curves) and len(df) == len(r.psi)
        for k, v in r.curves.items():
            assert np.array_equal(df[k].to_numpy(), np.asarray(v))


def test_without_pandas_a_one_line_cannot_run(ramp, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(CannotRun, match="pip install pandas") as e:
        ramp.to_dataframe()
    assert "\n" not in str(e.value)
