"""The up and down sweeps of a rig read off a continued curve: a synthetic S-curve with
known jumps, a curve without folds, and one whose fold has nowhere to land."""
from __future__ import annotations

import numpy as np

from scalebeam_sym.numerics.rig_sweeps import sweep


def _s_curve():
    # upper branch A to the fold at 1.4, the middle branch B back to 1.35, lower branch C
    a_r = np.linspace(0.9, 1.4, 20)
    b_r = np.linspace(1.4, 1.35, 6)[1:]
    c_r = np.linspace(1.35, 1.6, 11)[1:]
    a_y = 0.1 + 1.8 * (a_r - 0.9)
    b_y = np.linspace(1.0, 0.3, 6)[1:]
    c_y = np.linspace(0.3, 0.05, 11)[1:]
    stable = np.r_[np.ones(20, bool), np.zeros(5, bool), np.ones(10, bool)]
    return np.r_[a_r, b_r, c_r], np.r_[a_y, b_y, c_y], stable


def test_an_s_curve_jumps_down_at_the_upper_fold_and_up_at_the_lower():
    r, y, st = _s_curve()
    up, down = sweep(r, y, st, True), sweep(r, y, st, False)
    (ju,), (jd,) = up.jumps, down.jumps
    # the lower branch at 1.4: 0.3 - 0.25 (1.4 - 1.35)/0.25 = 0.25; the upper at 1.35: 0.91
    assert ju[0] == 1.4 and abs(ju[1] - 1.0) < 1e-12 and abs(ju[2] - 0.25) < 1e-12
    assert jd[0] == 1.35 and abs(jd[1] - 0.3) < 1e-12 and abs(jd[2] - 0.91) < 1e-12
    assert np.all(np.diff(up.omega_ratio) >= 0) and np.all(np.diff(down.omega_ratio) <= 0)
    assert (up.omega_ratio[0], up.omega_ratio[-1]) == (0.9, 1.6)
    assert (down.omega_ratio[0], down.omega_ratio[-1]) == (1.6, 0.9)
    # the middle branch is never on a path (its last point is the lower fold, which the
    # lower branch starts from)
    middle = y[20:24]
    assert not np.isin(up.response, middle).any() and not np.isin(down.response, middle).any()


def test_a_curve_without_folds_is_its_own_sweep_both_ways():
    r = np.linspace(0.5, 2.0, 30)
    y = 1 / np.abs(1 - r**2 + 0.1j * r)
    st = np.ones(30, bool)
    up, down = sweep(r, y, st, True), sweep(r, y, st, False)
    assert not up.jumps and not down.jumps
    assert np.array_equal(up.omega_ratio, r) and np.array_equal(down.response, y[::-1])


def test_a_fold_with_no_branch_beyond_ends_the_sweep_there():
    # the curve turns back and stops: an up-sweep ends at the fold, without a jump
    r = np.r_[np.linspace(1.0, 1.4, 10), np.linspace(1.4, 1.3, 5)[1:]]
    y = np.r_[np.linspace(0.1, 1.0, 10), np.linspace(1.0, 0.6, 5)[1:]]
    up = sweep(r, y, np.ones(r.size, bool), True)
    assert not up.jumps and up.omega_ratio[-1] == 1.4
