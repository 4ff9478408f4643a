"""python -m derive --lint: the model as committed lacks nothing, and each omission of a
model change is named, with its file, and fails the run.

The planted change is the torsional spring at the scale base, ½k_pt(θ − θ0)² per scale:
a stored effect with a new constant k_pt and a group K_pt = 12 k_pt d/(E_B b H³), named
so that a user's own torsion term in the model beside it does not collide.  Written
completely (a symbols.py row, DIMENSIONS, the sign, the energy, the group and the effect)
it lints clean; each test leaves one piece out or
gets it wrong, in its own copy of the model (tests/model_overlay.py).
"""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

from derive import lint as L
from model_overlay import (COMPLETE, EFFECTS_PY, GROUPS_PY, ROOT,  # noqa: F401
                           SYMBOLS_PY, Overlay, torsion_spring as planted)


def _lines(proc: subprocess.CompletedProcess) -> list[str]:
    assert not proc.stderr.strip() or proc.returncode in (0, 1), proc.stderr[-2000:]
    return proc.stdout.strip().splitlines()


def test_the_model_lints_clean():
    findings, n_effects, n_params = L.lint()
    assert findings == []
    assert n_effects >= 6 and n_params >= 25


@pytest.mark.slow  # a model copy linted whole: seconds
def test_the_command_lints_clean_without_a_compiler():
    # no PATH and no CC: nothing of the C toolchain can be found, nor is it needed
    env = {k: v for k, v in os.environ.items() if k not in ("CC", "PATH")}
    proc = subprocess.run([sys.executable, "-m", "derive", "--lint"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    findings, n_effects, n_params = L.lint()
    assert proc.stdout.strip().splitlines() == [
        f"lint: {n_effects} effects, {n_params} parameters, nothing missing"]


@pytest.mark.slow  # a model copy linted whole: seconds
def test_a_complete_change_lints_clean(tmp_path):
    proc = planted(tmp_path).lint()
    assert proc.returncode == 0, proc.stdout + proc.stderr
    findings, n_effects, n_params = L.lint()
    assert _lines(proc) == [
        f"lint: {n_effects + 1} effects, {n_params + 1} parameters, nothing missing"]


@pytest.mark.slow  # a model copy linted whole: seconds
def test_a_required_key_stands_for_a_default(tmp_path):
    proc = planted(tmp_path, default="None", required_keys='("scales.k_pt",)').lint()
    assert proc.returncode == 0, proc.stdout + proc.stderr


_EFF = "effect 'planted_torsion', parameter 'k_pt'"
_PAR = "parameter 'k_pt'"
#: one omission each → a line the lint must print (among others it may print)
DEFECTS = {
    "no group": (dict(group=False, groups="()"),
                 "effect 'planted_torsion': its M̄ depends on E_B, H, b, d, k_pt outside any group "
                 "(define a dimensionless group or time scale of them in GROUPS and name it "
                 f"in the effect's groups) ({GROUPS_PY})"),
    "group not named by the effect": (
        dict(groups="()"),
        f"effect 'planted_torsion': its M̄ uses group 'K_pt' but its groups do not name it "
        f"({EFFECTS_PY})"),
    "no default": (dict(default="None"),
                   f"{_EFF}: no default ({SYMBOLS_PY}) and 'scales.k_pt' not in the effect's "
                   f"required_keys ({EFFECTS_PY})"),
    "no finite range": (dict(upper="INF"),
                        f"{_PAR}: no finite valid range ([0, inf]): the table's bands are "
                        f"wide but finite ({SYMBOLS_PY})"),
    "no meaning": (dict(meaning='""'), f"{_PAR}: no meaning (its documentation) ({SYMBOLS_PY})"),
    "no sample": (dict(default="None", upper="INF", required_keys='("scales.k_pt",)'),
                  f"{_PAR}: no sample value for the tests (tests/samples.py takes the default, "
                  f"or a point of a finite band) ({SYMBOLS_PY})"),
    "no DIMENSIONS": (dict(dims=None), f"{_PAR}: no DIMENSIONS entry ({SYMBOLS_PY})"),
    "unit against DIMENSIONS": (
        dict(unit='"N"'),
        f"{_PAR}: unit 'N' is (M, L, T) = (1, 1, -2), DIMENSIONS says (1, 2, -2) "
        f"({SYMBOLS_PY})"),
    "wrong dimensions": (
        dict(unit='"N"', dims="(1, 1, -2)"),
        "effect 'planted_torsion': its M̄ is not dimensionless with the DIMENSIONS of E_B, H, b, d, "
        f"k_pt, theta0 ({SYMBOLS_PY})"),
    "a parameter in the unit's exponent": (
        dict(unit='"Pa s^n"', dims=None),
        f"{_PAR}: unit 'Pa s^n' has a parameter for an exponent, and a dimension cannot "
        "depend on a value: reparametrize with fixed units, K γ̇^(n−1) = μ_K (Λ_K γ̇)^(n−1) "
        "with μ_K in Pa s and Λ_K in s; on the film's keys, μ0 (Λ γ̇)^(m−1) "
        f"(docs/changing-the-model.md) ({SYMBOLS_PY})"),
    "no sign": (dict(sign=False),
                f"{_PAR}: its range [0, 1000] is nonnegative but it is not in _NONNEGATIVE "
                f"(SymPy cannot use its sign) ({SYMBOLS_PY})"),
    "not a scene key": (dict(table="None"),
                        f"{_EFF}: not a scene key (give its row table='beam'|'scales'|'fluid')"
                        f" ({SYMBOLS_PY})"),
    "not in the effect's params": (
        dict(params='("E_B", "b", "H", "d", "theta0")'),
        f"{_EFF}: its M̄ uses it but its params do not list it ({EFFECTS_PY})"),
    "no description": (dict(description='""'),
                       f"effect 'planted_torsion': no description (its documentation) ({EFFECTS_PY})"),
    "no row": (dict(row=False, group=False, groups="()"),
               f"effect 'planted_torsion': lists parameter 'k_pt', which has no PARAMS row ({SYMBOLS_PY})"),
    "no row, not listed": (dict(row=False, group=False, groups="()",
                                params='("E_B", "b", "H", "d", "theta0")'),
                           f"{_EFF}: no PARAMS row ({SYMBOLS_PY})"),
}


@pytest.mark.slow  # a copy of the model per defect: about 3 s each
@pytest.mark.parametrize("defect", list(DEFECTS))
def test_each_omission_is_one_line_and_fails(tmp_path, defect):
    change, expected = DEFECTS[defect]
    proc = planted(tmp_path, **change).lint()
    lines = _lines(proc)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert expected in lines, "\n".join(lines)
    assert lines[-1].startswith("lint: ") and lines[-1].endswith(" missing")
    # every finding names its file, and none is about the model as committed
    assert all(line.endswith(".py)") and ("planted_torsion" in line or "k_pt" in line
                                          or "K_pt" in line) for line in lines[:-1]), lines


def test_units_as_the_table_writes_them():
    assert L.unit_dimensions("kg/m^3") == (1, -3, 0)
    assert L.unit_dimensions("Pa s") == (1, -1, -1)
    assert L.unit_dimensions("N/m^2") == L.unit_dimensions("Pa")
    assert L.unit_dimensions("rad/s") == (0, 0, -1)
    assert L.unit_dimensions("1") == (0, 0, 0)
    assert L.unit_dimensions("furlong") is None and L.unit_dimensions("m/") is None
    # a power law's consistency, "Pa s^n": no dimensions, and the line says why and what
    # to write instead; an integer power, or a unit lint does not know, says neither
    for unit in ("Pa s^n", "Pa s^(n-1)", "Pa s^n_fl", "Pa s^-n"):
        assert L.unit_dimensions(unit) is None and L.parameter_exponent(unit), unit
        why = L.unit_problem(unit)
        assert "\n" not in why and "cannot depend on a value" in why, why
        assert "μ_K (Λ_K γ̇)^(n−1)" in why and "μ0 (Λ γ̇)^(m−1)" in why, why
    for unit in ("kg/m^3", "s^-1", "furlong", "m/"):
        assert not L.parameter_exponent(unit), unit
    assert L.unit_problem("Pa s") is None
    assert "not one lint understands" in L.unit_problem("furlong")


def test_every_row_has_a_sample_inside_its_band():
    from scalebeam_sym.symbols import PARAMS

    for name, p in PARAMS.items():
        v = L.table_sample(p)
        assert v is not None and p.contains(v), (name, v)
        b = L.band_sample(p)
        assert b is not None and p.contains(b), (name, b)
