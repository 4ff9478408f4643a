"""Known-answer self-test of a loaded C library against the generated NumPy backend.

Every generated evaluator is called at a few fixed points, and every panel kernel and
graded driver on a fixed short interval; the C values must agree with NumPy's within
``RTOL`` and be finite exactly where NumPy's are.  Both backends are accurate to
8 ulp·(1 + condition number) of the exact value, and the fixed points are well
conditioned (cond < 1e3), so a correct build passes with a wide margin and a
miscompiled, tampered or foreign library fails.  The points come from the parameter
table (defaults, scaled), so a new parameter of the model needs no entry here.

``python -m scalebeam_sym.c_selftest LIB`` runs the test on a library in a child process
(the builder does so before a new library enters the cache, so one that crashes is never
cached): exit 0 when it passes, 1 with the first failure on stderr otherwise.
"""
from __future__ import annotations

import sys
from types import SimpleNamespace

import numpy as np

#: allowed relative difference between C and NumPy (both within ~1e-12 at these points)
RTOL = 1e-11
#: ψ at the test points; η at them is 5, 6.25 and 4 (ψ_lock 0.20, 0.16, 0.25)
PSI = (0.1, 0.13, -0.07)
SCALE = (1.0, 1.25, 0.8)
#: values of parameters without a default in the table (the dimensionless groups)
GROUP_VALUE = 0.5
#: an argument whose table default is 0 takes these instead (θ0: engaged at every ψ > 0)
ZERO_DEFAULT = (0.0, 0.02, 0.05)


def point_values(name: str) -> np.ndarray:
    """The values of argument ``name`` at the test points."""
    from .symbols import PARAMS

    if name == "psi":
        return np.array(PSI)
    p = PARAMS.get(name)
    base = p.default if p is not None and p.default is not None else GROUP_VALUE
    if base == 0.0:
        return np.array(ZERO_DEFAULT)
    return base * np.array(SCALE)


def _compare(what: str, got, want) -> str | None:
    got = np.atleast_1d(np.asarray(got, float))
    want = np.atleast_1d(np.asarray(want, float))
    if got.shape != want.shape:
        return f"{what}: shape {got.shape}, expected {want.shape}"
    fin = np.isfinite(want)
    if not np.array_equal(np.isfinite(got), fin):
        return f"{what}: finite at {np.isfinite(got).tolist()}, expected {fin.tolist()}"
    diff = np.abs(got[fin] - want[fin])
    bad = diff > RTOL * np.maximum(np.abs(want[fin]), 1e-300)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        return f"{what}: {got[fin][k]!r}, expected {want[fin][k]!r}"
    return None


def _evaluators(c: SimpleNamespace, ref: SimpleNamespace, entries) -> str | None:
    for e in entries:
        args = [point_values(a) for a in e["args"]]
        got, want = getattr(c, e["name"])(*args), getattr(ref, e["name"])(*args)
        outs = zip(got if isinstance(got, tuple) else (got,),
                   want if isinstance(want, tuple) else (want,))
        for out_name, (g, w) in zip(e["outputs"], outs):
            if (msg := _compare(f"{e['name']} ({out_name})", g, w)) is not None:
                return msg
    return None


def _gauss(f, a: float, b: float, pars, panels: int = 8, n: int = 20) -> float:
    """Composite Gauss–Legendre of the NumPy integrand: the reference of the kernels."""
    x, w = np.polynomial.legendre.leggauss(n)
    edges = np.linspace(a, b, panels + 1)
    half = 0.5 * np.diff(edges)
    nodes = (edges[:-1] + half)[:, None] + half[:, None] * x
    return float(np.sum(half[:, None] * w * f(nodes, *pars)))


def _kernels(c: SimpleNamespace, ref: SimpleNamespace, rules, drivers) -> str | None:
    # the second point: m ≠ 1 there, so the Carreau power is exercised
    for rule in rules:
        pars = [float(point_values(p)[1]) for p in rule["parameters"]]
        lo, hi = 0.02, 0.06
        k15, _ = getattr(c, rule["integrand"]).gk15(np.array([lo]), np.array([hi]),
                                                    np.array([0]), *pars)
        want = _gauss(getattr(ref, rule["integrand"]), lo, hi, pars, panels=1)
        if (msg := _compare(rule["name"], k15, want)) is not None:
            return msg
    for drv in drivers:
        pars = [float(point_values(p)[1]) for p in drv["parameters"]]
        a, b = 0.02, 0.1
        # near = far = 1: an ungraded two-panel mesh, the same on every build
        options = (8.0, 0.5, 10.0, 0.25, 1e-4)
        value, error, _, panels = getattr(c, drv["integrand"]).graded(a, b, 1.0, 1.0,
                                                                      options, *pars)
        want = _gauss(getattr(ref, drv["integrand"]), a, b, pars)
        if panels[0] < 1:
            return f"{drv['name']}: no mesh ({int(panels[0])} panels)"
        # the driver's own error estimate bounds its difference from the reference
        tol = max(abs(float(error[0])), RTOL * abs(want))
        if not abs(float(value[0]) - want) <= tol:
            return f"{drv['name']}: {float(value[0])!r}, expected {want!r} ± {tol:.3g}"
    return None


def failure(c: SimpleNamespace, ref: SimpleNamespace) -> str | None:
    """The first disagreement of the C namespace ``c`` with the NumPy namespace ``ref``
    (a one-line description), or None when every check passes."""
    from .backends import graded_drivers, manifest, panel_rules

    try:
        with np.errstate(all="ignore"):
            return _evaluators(c, ref, manifest()) or _kernels(c, ref, panel_rules(),
                                                              graded_drivers())
    except (AttributeError, TypeError, ValueError) as exc:
        return f"{type(exc).__name__}: {exc}"


def main(argv: list[str] | None = None) -> int:
    """Load the library named on the command line and self-test it (exit 0 or 1)."""
    from .backends import bind_library, get_backend

    argv = sys.argv[1:] if argv is None else argv
    try:
        ns = bind_library(argv[0])
    except (OSError, AttributeError) as exc:
        print(f"does not load: {exc}", file=sys.stderr)
        return 1
    msg = failure(ns, get_backend("numpy"))
    if msg is not None:
        print(msg, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
