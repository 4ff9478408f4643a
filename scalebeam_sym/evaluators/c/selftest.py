"""Known-answer self-test of a loaded C library against the NumPy evaluators.

Every evaluator of the library is called at a few fixed points, and every panel kernel
and graded driver on a fixed short interval (:func:`probe`); the C values must agree with
the NumPy reference's within ``RTOL`` and be finite exactly where NumPy's are
(:func:`failure`).  Both backends are accurate to
8 ulp·(1 + condition number) of the exact value, and the fixed points are well
conditioned (cond < 1e3), so a correct build passes with a wide margin and a
miscompiled, tampered or foreign library fails.  The points come from the parameter
table (defaults, scaled), so a new parameter of the model needs no entry here.

``python -m scalebeam_sym.evaluators.c.selftest LIB`` probes a library in a child process, reading
the library's entries (:meth:`CLibrary.spec`) as JSON on stdin and writing the probe as
JSON on stdout; the loader does so before a new library enters the cache, so that one
which crashes when called is never cached.
"""
from __future__ import annotations

import json
import sys
from functools import lru_cache
from types import SimpleNamespace

import numpy as np

#: allowed relative difference between C and NumPy (both within ~1e-12 at these points)
RTOL = 1e-11
#: the same for a derivative output (``d_<arg>`` of a gradient kernel): its terms have both
#: signs and cancel by up to ~1e3 at these points (a user law's ∂M̄/∂E_B: 4e-11 between two
#: correct builds), which says nothing about the build; a miscompiled or tampered library
#: is off by far more than this
RTOL_DERIVATIVE = 1e-8
#: ψ at the test points; η at them is 5, 6.25 and 4 (ψ_lock 0.20, 0.16, 0.25)
PSI = (0.1, 0.13, -0.07)
SCALE = (1.0, 1.25, 0.8)
#: values of parameters without a default in the table (the dimensionless groups)
GROUP_VALUE = 0.5
#: the amplitude of the phase forms (ψ = s_ψ A sin φ): small enough that ψ stays below
#: ψ_lock at every test point, where M̄ is finite
AMPLITUDE = 0.2
#: an argument whose table default is 0 takes these instead (θ0: engaged at every ψ > 0),
#: or, where 0 is the end of its band (a relaxation time: 0 means none, and the rates
#: with it are infinite), the second
ZERO_DEFAULT = (0.0, 0.02, 0.05)
ZERO_END_DEFAULT = (0.01, 0.02, 0.05)


def point_values(name: str) -> np.ndarray:
    """The values of argument ``name`` at the test points."""
    from ...symbols import PARAMS

    if name == "psi":
        return np.array(PSI)
    p = PARAMS.get(name)
    base = p.default if p is not None and p.default is not None else (
        AMPLITUDE if name == "A" else GROUP_VALUE)
    if base == 0.0:
        return np.array(ZERO_END_DEFAULT if p is not None and p.lower == 0.0 else ZERO_DEFAULT)
    return base * np.array(SCALE)


#: the kernels' panel and the drivers' interval (ψ; η = 6.25 there, ψ_lock = 0.16)
PANEL = (0.02, 0.06)
INTERVAL = (0.02, 0.1)
#: (q, r, first, split, share) with near = far = 1: an ungraded two-panel mesh; then the
#: floor's factor, 1 so that the floor is max(|a|, |b|)·(|f(a)| + |f(b)|) itself
MESH_OPTIONS = (8.0, 0.5, 10.0, 0.25, 1e-4)
DRIVER_OPTIONS = (*MESH_OPTIONS, 1.0)


def _kernel_pars(entry: dict) -> list[float]:
    # the second point: m ≠ 1 there, so a non-integer power in a kernel is exercised
    return [float(point_values(p)[1]) for p in entry["parameters"]]


def probe(c: SimpleNamespace, spec: dict) -> dict:
    """The library's values at the fixed points: per evaluator a list of outputs, per
    kernel its K15 on PANEL, per driver (value, error, panels, floor) on INTERVAL."""
    out: dict = {"functions": {}, "panel_rules": {}, "graded_drivers": {}}
    with np.errstate(all="ignore"):
        for e in spec["functions"]:
            got = getattr(c, e["name"])(*(point_values(a) for a in e["args"]))
            out["functions"][e["name"]] = [np.asarray(g, float).tolist() for g in
                                           (got if isinstance(got, tuple) else (got,))]
        for rule in spec["panel_rules"]:
            k15, _ = getattr(c, rule["integrand"]).gk15(
                np.array([PANEL[0]]), np.array([PANEL[1]]), np.array([0]), *_kernel_pars(rule))
            out["panel_rules"][rule["name"]] = np.asarray(k15, float).reshape(-1).tolist()
        for drv in spec["graded_drivers"]:
            value, error, _, floor, panels = getattr(c, drv["integrand"]).graded(
                *INTERVAL, 1.0, 1.0, DRIVER_OPTIONS, *_kernel_pars(drv))
            out["graded_drivers"][drv["name"]] = [float(value[0]), float(error[0]),
                                                  int(panels[0]), float(floor[0])]
    return out


def _compare(what: str, got, want, rtol: float = RTOL, scale=None) -> str | None:
    """The first disagreement beyond rtol·|want| (rtol·``scale`` where given: an integral
    that may cancel to ~0 is judged against ∫|f|), or a differing finite pattern."""
    got = np.atleast_1d(np.asarray(got, float))
    want = np.atleast_1d(np.asarray(want, float))
    if got.shape != want.shape:
        return f"{what}: shape {got.shape}, expected {want.shape}"
    fin = np.isfinite(want)
    if not np.array_equal(np.isfinite(got), fin):
        return f"{what}: finite at {np.isfinite(got).tolist()}, expected {fin.tolist()}"
    diff = np.abs(got[fin] - want[fin])
    size = (np.maximum(np.abs(want[fin]), 1e-300) if scale is None
            else np.atleast_1d(np.asarray(scale, float))[fin])
    bad = ~(diff <= rtol * size)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        return f"{what}: {got[fin][k]!r}, expected {want[fin][k]!r}"
    return None


@lru_cache(maxsize=None)
def _legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on [-1, 1] (Golub–Welsch: the eigenvalues of the
    Jacobi matrix and the first components of its eigenvectors), computed once per load.
    numpy.polynomial would give the same rule and cost every load its import."""
    k = np.arange(1.0, n)
    beta = k / np.sqrt(4.0 * k * k - 1.0)
    x, v = np.linalg.eigh(np.diag(beta, 1) + np.diag(beta, -1))
    return x, 2.0 * v[0] ** 2


def _gauss(f, a: float, b: float, pars, panels: int = 8, n: int = 20
           ) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss–Legendre of the NumPy integrand, the reference of the kernels: per
    output, ∫ f_k and ∫ |f_k|."""
    x, w = _legendre(n)
    edges = np.linspace(a, b, panels + 1)
    half = 0.5 * np.diff(edges)
    nodes = (edges[:-1] + half)[:, None] + half[:, None] * x
    outs = f(nodes, *pars)
    weights = half[:, None] * w
    vals = [np.broadcast_to(np.asarray(o, float), nodes.shape)
            for o in (outs if isinstance(outs, tuple) else (outs,))]
    return (np.array([np.sum(weights * v) for v in vals]),
            np.array([np.sum(weights * np.abs(v)) for v in vals]))


def _failure(got: dict, ref: SimpleNamespace, spec: dict) -> str | None:
    for e in spec["functions"]:
        want = getattr(ref, e["name"])(*(point_values(a) for a in e["args"]))
        want = want if isinstance(want, tuple) else (want,)
        outs = got["functions"].get(e["name"], [])
        if len(outs) != len(want):
            return f"{e['name']}: {len(outs)} outputs, expected {len(want)}"
        for out_name, g, w in zip(e["outputs"], outs, want):
            rtol = RTOL_DERIVATIVE if out_name.startswith("d_") else RTOL
            if (msg := _compare(f"{e['name']} ({out_name})", g, w, rtol)) is not None:
                return msg
    for rule in spec["panel_rules"]:
        want, l1 = _gauss(getattr(ref, rule["integrand"]), *PANEL, _kernel_pars(rule),
                          panels=1)
        k15 = np.asarray(got["panel_rules"][rule["name"]], float)
        names = rule.get("outputs") or [rule["integrand"]]
        if k15.shape != want.shape or len(names) != want.size:
            return f"{rule['name']}: {k15.size} outputs, expected {want.size}"
        for name, g, w, s in zip(names, k15, want, l1):
            rtol = RTOL_DERIVATIVE if name.startswith("d_") else RTOL
            # a derivative may integrate to nearly 0: the scale is ∫|f_k|, not |∫ f_k|
            if (msg := _compare(f"{rule['name']} ({name})", g, w, rtol, scale=s)):
                return msg
    for drv in spec["graded_drivers"]:
        value, error, panels, floor = got["graded_drivers"][drv["name"]]
        f, pars = getattr(ref, drv["integrand"]), _kernel_pars(drv)
        want = float(_gauss(f, *INTERVAL, pars)[0][0])
        if panels < 1:
            return f"{drv['name']}: no mesh ({panels} panels)"
        ends = max(map(abs, INTERVAL)) * sum(abs(float(np.asarray(f(x, *pars))))
                                             for x in INTERVAL)
        if (msg := _compare(f"{drv['name']} (floor)", floor, ends)) is not None:
            return msg
        # the driver's own error estimate bounds its difference from the reference
        tol = max(abs(error), RTOL * abs(want))
        if not abs(value - want) <= tol:
            return f"{drv['name']}: {value!r}, expected {want!r} ± {tol:.3g}"
    return None


def failure(got: dict, ref: SimpleNamespace, spec: dict) -> str | None:
    """The first disagreement of a :func:`probe` result with the NumPy namespace ``ref``
    (one line), or None when every check passes."""
    try:
        with np.errstate(all="ignore"):
            return _failure(got, ref, spec)
    except (KeyError, TypeError, ValueError) as exc:
        return f"a malformed probe ({type(exc).__name__}: {exc})"


def main(argv: list[str] | None = None) -> int:
    """Bind the library named on the command line (entries as JSON on stdin) and write its
    probe as JSON on stdout; exit 1 with the reason on stderr when it does not bind."""
    from .bind import bind_library

    argv = sys.argv[1:] if argv is None else argv
    spec = json.loads(sys.stdin.read())
    try:
        ns = bind_library(argv[0], spec)
        result = probe(ns, spec)
    except (OSError, AttributeError, TypeError, ValueError) as exc:
        print(f"{type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    # NaN and inf travel as JSON's NaN/Infinity extensions, which json.loads reads back
    sys.stdout.write(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
