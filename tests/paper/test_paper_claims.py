"""Claims of the Results section: measured numbers, and the check-paper command."""
from __future__ import annotations

import json

import numpy as np
import pytest

from paper_check import claims as C
from scalebeam_sym.cli.app import main

#: pinned to the paper's model (its printed formulas and values): after a model change,
#: `pytest -m "not paper"` runs the consistency tests alone
pytestmark = pytest.mark.paper


def _one(cid):
    return C.check_claims([cid], quick=True)[0]


def test_psi_lock_is_close_to_one_over_eta_and_closer_for_larger_eta():
    r = _one("psi_lock_1_over_eta")
    assert r.verdict == "agrees"
    gaps = np.abs(r.measured["rel_gap"])
    assert np.all(np.diff(gaps) < 0)
    # η ψ cos(ψ/2) = 1 ⇒ ψ_lock = 1/η + 1/(8η³) + O(η⁻⁵): check the leading correction
    eta = np.asarray(r.measured["eta"])
    pl = np.asarray(r.measured["psi_lock"])
    assert np.allclose((pl - 1 / eta) * 8 * eta**3, 1.0, atol=0.05 + 2 / eta[0] ** 2)


def test_iso_dissipation_slope_is_exactly_one_for_newtonian():
    r = _one("fig6_iso_exponent")
    assert r.verdict == "disagrees"
    n = r.measured["newtonian"]
    assert abs(n["min"] - 1) < 1e-6 and abs(n["max"] - 1) < 1e-6


def test_density_units_move_the_natural_frequency_by_sqrt_1000():
    r = _one("rho_B_units")
    m = r.measured
    assert m["omega_n_scripts"] == pytest.approx(2.1944702718943883, rel=1e-12)
    assert m["omega_n_consistent"] / m["omega_n_scripts"] == pytest.approx(1000**0.5)


def test_red_definition_matches_the_external_work():
    r = _one("red_energy_balance")
    assert r.verdict == "agrees"
    assert max(r.measured["rel_diff"]) < 1e-9


def test_newtonian_exponent_is_one_minus_red():
    # d log RED/d log δ_L = −(1 − RED) for RED = 1/(1 + c δ_L): the claim check relies on it
    x = np.geomspace(2e-5, 2e-3, 61)
    red = C.red_ramp({"fluid.delta_L": x})
    s = np.gradient(np.log(red), np.log(x))
    assert np.allclose(s[1:-1], -(1 - red[1:-1]), atol=2e-3)


def test_every_claim_runs_to_a_verdict():
    res = C.check_claims(quick=True)
    assert len(res) == len(C.CLAIMS)
    assert all(r.verdict in ("agrees", "disagrees", "not checkable") for r in res)
    assert not [r.id for r in res if r.detail.startswith("computation failed")]


@pytest.mark.slow
def test_check_paper_command_json_and_progress(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr("scalebeam_sym.results.progress.QUIET_BELOW", 0.0)  # lines from the start
    rc = main(["check-paper", "--json", "--quick", "--only", "claims", "--only", "figures",
               "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert rc == 0
    entries = json.loads(out)  # stdout is JSON only
    kinds = {e["kind"] for e in entries}
    assert kinds == {"claim", "figure"}
    for e in entries:
        assert set(e) == {"id", "kind", "where", "verdict", "detail", "measured"}
    assert "[check-paper] " in err and "checks (100%)" in err and "; panel fig" in err
    report = (tmp_path / "report.md").read_text()
    assert "fig4a.png" in report and "## Claims" in report
    assert (tmp_path / "report.html").read_text().count("data:image/png;base64") == 16


def test_check_paper_bad_out_is_a_one_line_error(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    rc = main(["check-paper", "--only", "claims", "--out", str(f)])
    assert rc == 3  # an output I/O failure (docs/reliability.md's promises)
    err = capsys.readouterr().err
    assert err.startswith("scalebeam: error: ") and err.count("\n") == 1 and str(f) in err
