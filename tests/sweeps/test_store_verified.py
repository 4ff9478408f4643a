"""A resumed Zarr store is verified: each marked chunk is read back against the digest
written with it, so a chunk deleted, truncated, overwritten with garbage or with other
valid numbers is computed again and the finished store equals an uninterrupted sweep's;
a store whose structure is broken, or that was written for other gradients, is refused
with one line before any work; a resume with no store is refused."""
from pathlib import Path

import numpy as np
import pytest

xr = pytest.importorskip("xarray")
zarr = pytest.importorskip("zarr")

from scalebeam_sym.errors import InputError  # noqa: E402
from scalebeam_sym.sweeps import stores  # noqa: E402
from scalebeam_sym.sweeps.driver import sweep  # noqa: E402

VARY = {"eta": np.linspace(3, 7, 6), "delta_L": np.geomspace(1e-4, 1e-2, 5)}
#: five chunks of 6 points (one eta row each)
KW = dict(log=("delta_L",), backend="numpy", chunk_points=5, workers=1)


@pytest.fixture(scope="module")
def reference():
    return sweep(None, VARY, **{k: v for k, v in KW.items() if k != "chunk_points"})


def _store(tmp_path: Path) -> Path:
    path = tmp_path / "s.zarr"
    res = sweep(None, VARY, store=path, **KW)
    assert res.stats["chunks"] == 6
    return path


def _chunk_files(path: Path, var: str) -> list[Path]:
    return sorted(p for p in (path / var).rglob("*") if p.is_file() and p.name != "zarr.json")


def _resume(path: Path, reference, damaged: int):
    again = sweep(None, VARY, store=path, resume=True, **KW)
    assert again.stats["computed_chunks"] == damaged
    ds = stores.open_dataset(path).load()
    np.testing.assert_array_equal(ds["RED"].values, reference.results["RED"])
    np.testing.assert_array_equal(ds["W_D"].values, reference.results["W_D"])
    return again


@pytest.mark.parametrize("damage", ["delete", "truncate", "garbage"])
def test_a_damaged_chunk_file_is_computed_again(tmp_path, reference, damage):
    path = _store(tmp_path)
    f = _chunk_files(path, "RED")[2]
    if damage == "delete":
        f.unlink()
    elif damage == "truncate":
        f.write_bytes(f.read_bytes()[:7])
    else:
        f.write_bytes(b"\x00garbage" * 9)
    again = _resume(path, reference, damaged=1)
    assert any("computed again" in n for n in again.notes)


def test_other_valid_numbers_in_a_chunk_are_caught_by_its_digest(tmp_path, reference):
    path = _store(tmp_path)
    zarr.open_group(str(path), mode="r+")["RED"][3:4, :] = 0.5  # decodes fine, is wrong
    _resume(path, reference, damaged=1)


def test_an_intact_store_resumes_with_nothing_to_compute(tmp_path, reference):
    path = _store(tmp_path)
    again = _resume(path, reference, damaged=0)
    assert not any("computed again" in n for n in again.notes)


def test_a_missing_variable_is_refused_in_one_line(tmp_path):
    import shutil

    path = _store(tmp_path)
    shutil.rmtree(path / "W_D")
    with pytest.raises(InputError) as info:
        sweep(None, VARY, store=path, resume=True, **KW)
    assert info.value.argument == "resume" and "damaged" in str(info.value)
    assert "\n" not in str(info.value)


def test_a_changed_axis_is_refused(tmp_path):
    path = _store(tmp_path)
    zarr.open_group(str(path), mode="r+")["eta"][0] = 99.0
    with pytest.raises(InputError, match="axis eta"):
        sweep(None, VARY, store=path, resume=True, **KW)


def test_a_resume_with_other_gradients_is_refused(tmp_path):
    path = _store(tmp_path)
    with pytest.raises(InputError) as info:
        sweep(None, VARY, store=path, resume=True, gradients=True, **KW)
    assert info.value.key == "gradients"


def test_a_resume_without_a_store_is_refused(tmp_path):
    with pytest.raises(InputError) as info:
        sweep(None, VARY, store=tmp_path / "none.zarr", resume=True, **KW)
    assert info.value.argument == "resume"
    assert not any(tmp_path.iterdir())
