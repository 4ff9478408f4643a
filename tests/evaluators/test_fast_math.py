"""The vectorizable forms of the generated C (derive/printers.py C_HELPERS) against mpmath.

sin/cos on |x| ≤ 0.65 (ψ/2 on the valid domain): Taylor polynomials, ≤ 1 ulp.  Kinematic
hypot as √(a² + b²): relative error ≤ eps from the four roundings of u = eps/2 each (the
squares and the sum: 2u on the sum of squares, halved by the root, plus the root's u).  Carreau power (1 + z²)^(k/2) as
exp(k/2 · log(1 + z²)): the exp polynomial and the scaling cost 1 ulp, and t = k/2 · log
is off by at most 2 ulp of t (log within 1.5, the products 0.5), i.e. 2|t| ulp of the
result: bound 1 + 2|t| ulp.  Outside the fast forms' ranges (and at NaN, ±inf, ±0) the
selectors must give exactly the libm result.  The helpers are compiled with the flags
the backend uses, so what is tested is what runs.
"""
from __future__ import annotations

import ctypes
import math
import subprocess

import mpmath
import numpy as np
import pytest

from scalebeam_sym.evaluators import backends as B

mpmath.mp.prec = 120

WRAPPERS = """
double t_sin_poly(double x) { return sb_sin_poly(x); }
double t_cos_poly(double x) { return sb_cos_poly(x); }
double t_sin(double x) { return sb_sin(x); }
double t_cos(double x) { return sb_cos(x); }
double t_libm_sin(double x) { return sin(x); }
double t_libm_cos(double x) { return cos(x); }
double t_norm2(double a, double b) { return sb_norm2(a, b); }
double t_pow(double z, double k) { return sb_pow_1p2_sel(z, k); }
double t_pow_libm(double z, double k) { return sb_pow_1p2(z, k); }
"""


@pytest.fixture(scope="module", params=["native", "portable"])
def lib(request, tmp_path_factory):
    from scalebeam_derive.printers import C_HELPERS

    cc = B._compiler()
    if cc is None:
        pytest.skip("no C compiler: the C helpers cannot be tested here")
    d = tmp_path_factory.mktemp(f"fast_math_{request.param}")
    src = d / "helpers.c"
    src.write_text("#include <math.h>\n#include <stdint.h>\n#include <string.h>\n"
                   + C_HELPERS + WRAPPERS, "utf-8")
    flags = B.CFLAGS + (B.NATIVE_FLAGS if request.param == "native" else ())
    so = d / "helpers.so"
    proc = subprocess.run([*cc, *flags, "-o", str(so), str(src), "-lm"],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        if request.param == "native":
            pytest.skip(f"{cc[0]} does not take {B.NATIVE_FLAGS}: the backend uses the portable "
                        "flags only")
        raise AssertionError(proc.stderr)
    L = ctypes.CDLL(str(so))
    for name in ("t_sin_poly", "t_cos_poly", "t_sin", "t_cos", "t_libm_sin", "t_libm_cos"):
        getattr(L, name).restype = ctypes.c_double
        getattr(L, name).argtypes = [ctypes.c_double]
    for name in ("t_norm2", "t_pow", "t_pow_libm"):
        getattr(L, name).restype = ctypes.c_double
        getattr(L, name).argtypes = [ctypes.c_double, ctypes.c_double]
    return L


def _ulps(got: float, exact) -> float:
    return float(abs(mpmath.mpf(got) - exact) / np.spacing(abs(float(exact))))


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1, a)
                                                 == math.copysign(1, b))


def test_polynomial_sin_cos_within_one_ulp_on_the_whole_range(lib):
    xs = np.concatenate([np.linspace(-0.65, 0.65, 4001),
                         np.geomspace(1e-300, 0.65, 400), -np.geomspace(1e-300, 0.65, 400),
                         [np.nextafter(0.65, 0), 0.62]])
    worst_s = max(_ulps(lib.t_sin_poly(float(x)), mpmath.sin(mpmath.mpf(float(x)))) for x in xs)
    worst_c = max(_ulps(lib.t_cos_poly(float(x)), mpmath.cos(mpmath.mpf(float(x)))) for x in xs)
    assert worst_s <= 1.0 and worst_c <= 1.0, (worst_s, worst_c)


def test_sin_cos_fall_back_to_libm_outside_the_range(lib):
    inside = 0.65
    outside = [np.nextafter(0.65, 1), -np.nextafter(0.65, 1), 1.0, 3.0, -100.0, 1e300,
               math.inf, -math.inf, math.nan]
    for x in outside:
        assert _same(lib.t_sin(x), lib.t_libm_sin(x)), x
        assert _same(lib.t_cos(x), lib.t_libm_cos(x)), x
        assert math.isnan(x) or math.isinf(x) or lib.t_sin(x) == math.sin(x)
    assert lib.t_sin(inside) == lib.t_sin_poly(inside)
    assert _same(lib.t_sin(0.0), 0.0) and _same(lib.t_sin(-0.0), -0.0)
    assert lib.t_cos(0.0) == 1.0 and lib.t_cos(-0.0) == 1.0


def test_norm2_within_one_ulp_and_exact_hypot_at_the_extremes(lib):
    rng = np.random.default_rng(7)
    a = rng.uniform(-3, 3, 3000) * 10.0 ** rng.uniform(-8, 4, 3000)
    b = rng.uniform(-3, 3, 3000) * 10.0 ** rng.uniform(-8, 4, 3000)
    eps = np.finfo(np.float64).eps
    for x, y in zip(a, b):
        exact = mpmath.sqrt(mpmath.mpf(float(x)) ** 2 + mpmath.mpf(float(y)) ** 2)
        got = lib.t_norm2(float(x), float(y))
        assert abs(mpmath.mpf(got) - exact) <= eps * exact, (x, y)
    for x, y in [(1e200, 3e199), (1e-200, -2e-201), (0.0, 0.0), (-0.0, 0.0), (5e-324, 0.0),
                 (math.inf, math.nan), (math.nan, -math.inf), (math.nan, 1.0),
                 (1.7e308, 1.7e308)]:
        assert _same(lib.t_norm2(x, y), math.hypot(x, y)), (x, y)


def test_carreau_power_within_its_conditioning(lib):
    rng = np.random.default_rng(11)
    z = np.concatenate([10.0 ** rng.uniform(-20, 150, 1500), rng.uniform(-3, 3, 1000)])
    k = rng.uniform(-0.75, 2.0, z.size)
    for zz, kk in zip(z, k):
        zz, kk = float(zz), float(kk)
        base = 1 + mpmath.mpf(zz) ** 2
        exact = base ** (mpmath.mpf(kk) / 2)
        t = float(abs(mpmath.mpf(kk) / 2 * mpmath.log(base)))
        assert _ulps(lib.t_pow(zz, kk), exact) <= 1 + 2 * t, (zz, kk)
    assert lib.t_pow(0.37, 0.0) == 1.0 and lib.t_pow(0.0, 0.25) == 1.0
    assert lib.t_pow(-0.0, -0.5) == 1.0


def test_carreau_power_is_libm_outside_its_range(lib):
    for z, k in [(1e151, 0.25), (-1e300, 1.5), (2.0, 2.5), (2.0, -0.8), (0.5, -0.99),
                 (math.inf, 0.25), (math.inf, -0.5), (math.nan, 0.25), (1.0, math.nan),
                 (math.nan, 0.0)]:
        assert _same(lib.t_pow(z, k), lib.t_pow_libm(z, k)), (z, k)


def test_chunk_paths_agree_with_one_point_at_a_time():
    """Mixed η < 2 / η ≥ 2 chunks (gathered per side), out-of-range ψ (libm repair) and
    NaN inside a chunk give what each point gives alone."""
    from conftest import need_c

    c = need_c()
    rng = np.random.default_rng(3)
    n = 700  # several chunks, the last one partial
    eta = rng.choice([1.2, 1.9, 2.0, 5.0, 50.0], n)
    psi = rng.uniform(-1.0, 1.0, n) * np.minimum(1.0, 1.3 / eta)
    psi[::97] = 1.4  # beyond the polynomials' range: the scalar repair (NaN past lock)
    psi[5] = np.nan
    m = rng.uniform(0.1, 3.5, n)  # both sides of the fast power's range
    args = (psi, eta, 0.0, rng.uniform(-2, 2, n), 0.18, 0.22, 10.0 ** rng.uniform(0, 4, n),
            0.01, m)
    whole = c.state_carreau(*args)
    for i in range(0, n, 7):
        one = c.state_carreau(*(a[i] if np.ndim(a) else a for a in args))
        for w, o in zip(whole, one):
            assert _same(float(w[i]), float(o)), i


def test_numpy_mixed_branches_take_each_point_from_its_own_branch():
    """η < 2 and η ≥ 2 in one input: the majority branch everywhere, the other gathered,
    each point from the branch its η selects (the two forms differ in rounding only, so
    compare bit for bit against each branch evaluated alone)."""
    from scalebeam_generated import numpy_backend as G

    rng = np.random.default_rng(5)
    n = 3 * G.NUMPY_CHUNK + 17  # chunked, the last chunk partial
    for frac in (0.1, 0.9):  # either branch the majority
        eta = np.where(rng.uniform(size=n) < frac, rng.uniform(1.0, 2.0, n),
                       rng.uniform(2.0, 50.0, n))
        eta[::211] = np.nan
        psi = rng.uniform(-0.9, 0.9, n) * np.minimum(1.0, 1.2 / np.nan_to_num(eta, nan=5.0))
        args = (psi, eta, 0.01, rng.uniform(-2, 2, n), 0.18, 0.22, 1250.0, 0.01, 1.25)
        got = G.state_carreau(*args)
        arrs = tuple(np.broadcast_to(np.asarray(a, dtype=float), (n,)) for a in args)
        b0, b1 = G._state_carreau_branch0(*arrs), G._state_carreau_branch1(*arrs)
        low = eta < 2
        for g, u, v in zip(got, b0, b1):
            want = np.where(low, u, v)
            assert np.array_equal(g, want, equal_nan=True)
        assert not np.shares_memory(got[0], psi)
