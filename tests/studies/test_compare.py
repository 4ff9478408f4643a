"""`scalebeam compare`: the built-in set of damping mechanisms and its measured sentences."""
from __future__ import annotations

import json

import numpy as np
import pytest

from scalebeam_sym.cli.app import main
from scalebeam_sym.studies.compare import compare


@pytest.fixture(scope="module")
def builtin():
    return compare()


def test_matched_mechanism_has_the_reference_loss_factor(builtin):
    ref = builtin.by_label(builtin.reference)
    matched = [m for m in builtin.mechanisms if m.overrides]
    assert matched
    for m in matched:
        assert abs(m.loss_factor_at_n / ref.loss_factor_at_n - 1) < 1e-13
        # and on the frequency curve, at the sample Omega/Omega_n = 1
        k = int(np.argmin(abs(np.log(m.omega_ratio))))
        assert m.omega_ratio[k] == pytest.approx(1.0, rel=1e-12)


def test_film_work_is_all_engaged_and_the_substrate_is_not(builtin):
    shares = {m.label: m.engaged_share for m in builtin.mechanisms}
    films = [v for k, v in shares.items() if k.startswith("film")]
    assert films and all(v == 1.0 for v in films)
    assert 0 < shares["Kelvin-Voigt substrate"] < 1


def test_statements_are_measured(builtin):
    from scalebeam_sym.studies.compare import statements

    text = statements(builtin)
    assert len(text) == 2 * len(builtin.mechanisms) - 1
    assert all(m.label in " ".join(text) for m in builtin.mechanisms)


def test_cli_writes_the_figure(tmp_path, capsys):
    assert main(["compare", "--out", str(tmp_path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert {m["label"] for m in d["mechanisms"]} >= {"film, m = 1", "Kelvin-Voigt substrate"}
    assert (tmp_path / "compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_set_is_one_line_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "set.toml"
    bad.write_text('omega_ratio = [1, 0.1, 5]\namplitude = [0.01, 0.1, 3]\n'
                   'reference = "x"\n')
    assert main(["compare", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "omega_ratio" in err[0]
