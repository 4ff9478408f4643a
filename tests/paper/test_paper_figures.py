"""Figure regeneration on reduced grids: published data reproduced, files written."""
from __future__ import annotations

import csv
import io

import numpy as np
import pytest

from paper_check import figures as F

#: pinned to the paper's model (its printed formulas and values): after a model change,
#: `pytest -m "not paper"` runs the consistency tests alone
pytestmark = pytest.mark.paper


def test_every_panel_of_figs_2_to_7_has_a_scene():
    ids = F.panel_ids()
    assert ids == ["fig2", "fig3a", "fig3b", "fig3c", "fig3d", "fig4a", "fig4b", "fig4c",
                   "fig4d", "fig5a", "fig5b", "fig6", "fig7a", "fig7b", "fig7c", "fig7d"]
    for pid in ids:
        spec = F.load_panel(pid)
        assert "scene" in spec and "panel" in spec


@pytest.mark.parametrize("pid", ["fig2", "fig3a", "fig3c"])
def test_pointwise_panels_match_the_published_curves_to_rounding(pid):
    res = F.compute_panel(pid, quick=True)
    verdict, text = res.verdict()
    dv = res.deviation()
    assert verdict == "agrees", text
    assert dv["max_rel_dev"] < 1e-13  # double-precision level, not a loose tolerance


@pytest.mark.parametrize("pid", ["fig4a", "fig4b", "fig5a", "fig7c"])
def test_red_panels_reproduce_the_published_method_exactly(pid):
    res = F.compute_panel(pid, quick=True)
    dv = res.deviation()
    # the authors' trapezoid rule re-run on our inputs gives their numbers to rounding,
    # so the inputs (groups, grids, heaviside(0) = 0.5) are theirs
    assert dv["replica_max_abs_dev"] < 1e-12
    # and the adaptive RED differs from them by exactly that method's own error
    assert res.verdict()[0] == "agrees"
    assert dv["max_abs_dev"] == pytest.approx(dv["max_method_error"], rel=1e-6)


def test_trapezoid_error_is_large_where_it_straddles_engagement():
    # theta0 > 0: the published trapezoid integrates across the Heaviside jump
    res = F.compute_panel("fig4b", quick=True)
    errs = {s.label: float(np.max(s.method_error)) for s in res.series}
    assert errs["theta0 = 0 deg"] < 1e-3 < errs["theta0 = 58 deg"]


def test_fig6_map_has_no_data_and_is_still_computed():
    res = F.compute_panel("fig6", quick=True)
    gx, gy, z, pub, rep, err = res.grid
    assert pub is None and z.shape == (gy.size, gx.size)
    assert res.verdict()[0] == "not checkable"
    # Newtonian RED depends on alpha_L/delta_L only: equal ratios, equal RED
    assert np.all((z > 0) & (z < 1))


def test_panel_files_are_written(tmp_path):
    res = F.compute_panel("fig7c", quick=True)
    F.write_panel(res, tmp_path)
    png = (tmp_path / "fig7c.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    rows = list(csv.reader(io.StringIO((tmp_path / "fig7c.csv").read_text())))
    assert rows[0][:4] == ["x", "y", "computed", "published"]
    assert len(rows) - 1 == res.grid[2].size
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp left


def test_cell_quantum_reads_the_printed_digits():
    rows = [["0"], ["1.25E-3"], ["2.86318998605326"], [""]]
    q = F._col_quantum(rows, 1)
    assert q[0] == 0.0
    assert q[1] == pytest.approx(0.5e-5)
    assert q[2] == pytest.approx(0.5e-14)
    assert np.isnan(q[3])


def test_unit_system_rounding_of_the_groups_is_at_machine_level():
    v = F._scene(F.load_panel("fig3c")).resolve({})
    dl = F.unit_system_input_errors(v)
    assert all(d < 1e-14 for d in dl.values())
