"""Free vibration: the toolkit's ring-down against the code a researcher would write.

The toolkit runs on its compiled path (numerics/compiled: the right-hand side and the
integrator in one C call) and, for the ratio of the two, on its Python reference path.
The baseline is ``scipy.integrate.solve_ivp`` (DOP853, the same rtol) driving a
hand-written NumPy right-hand side: the Galerkin force of each mode is
``scipy.integrate.quad`` over the span of the hand-typed M̄ (bending + scales + Newtonian
film, engagement where θ ≥ θ0 and ψ > 0), from the paper's formulas and c_k = 2k⁴.
Both are measured against a reference ring-down of the toolkit at rtol 1e-13: the
largest error of mid-span ψ over the run, relative to the amplitude.
"""
from __future__ import annotations

import time

import numpy as np

from . import handwritten

AMPLITUDE = 0.15


def scene(modes: int, periods: int, rtol: float) -> dict:
    return {"effects": ["bending", "scales", "fluid"], "rtol": rtol,
            "load": {"kind": "free", "amplitude": AMPLITUDE, "periods": periods,
                     "modes": modes}}


def baseline(values: dict, modes: int, periods: int, rtol: float, t_eval: np.ndarray,
             amplitude: float = AMPLITUDE, peaks: bool = False):
    """(τ, ψ_mid at t_eval, RHS calls) of the hand-written NumPy + quad ring-down."""
    from scipy.integrate import quad, solve_ivp

    eta, theta0 = values["eta"], values["theta0"]
    K_s, tau_f, om = values["K_s"], values["tau_f"], values["omega_n"]
    k = 2.0 * np.arange(modes) + 1.0
    c = 2.0 * k**4
    calls = [0]

    def mbar(x, a, adot):
        s = np.sin(k * np.pi * x)
        psi = np.dot(a, s)
        M = psi
        if psi > 0:
            theta, dtheta, _, drbar = handwritten.kinematics(psi, eta)
            if theta >= theta0:
                M = M + K_s * (theta - theta0) * dtheta + tau_f * om * np.dot(adot, s) * drbar**2
        return M

    def rhs(tau, y):
        calls[0] += 1
        a, adot = y[:modes], y[modes:]
        F = np.empty(modes)
        for j in range(modes):
            F[j] = quad(lambda x: mbar(x, a, adot) * np.sin(k[j] * np.pi * x), 0.0, 1.0,
                        epsabs=1e-3 * rtol * amplitude, epsrel=1e-2 * rtol, limit=200)[0]
        return np.concatenate([adot, -c * F])

    y0 = np.zeros(2 * modes)
    y0[0] = amplitude
    s_mid = np.sin(k * np.pi / 2)

    def maximum(tau, y):  # the script's own peaks: where mid-span psi' falls through 0
        return float(s_mid @ y[modes:])
    maximum.direction = -1.0
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), y0, method="DOP853", rtol=rtol,
                    atol=rtol * amplitude, t_eval=t_eval, events=maximum if peaks else None)
    if peaks:
        return sol.t, s_mid @ sol.y[:modes], calls[0], sol.t_events[0]
    return sol.t, s_mid @ sol.y[:modes], calls[0]


def toolkit(modes: int, periods: int, rtol: float, samples: int, backend: str = "auto",
            compiled: bool = True):
    """(the RingDown, seconds) of the toolkit's ring-down (``compiled``: its compiled
    path, else its Python reference path)."""
    from ..loads.ringdown import ring_down
    from ..scene.scene import load_scene

    sc = load_scene(scene(modes, periods, rtol))
    v = sc.resolve()
    t = time.perf_counter()
    rd = ring_down(sc, v, backend, samples=samples, compiled=compiled)
    return rd, time.perf_counter() - t


def compare(modes: int, periods: int, rtol: float = 1e-8, baseline_periods: int | None = None,
            samples_per_period: int = 40, backend: str = "auto") -> dict:
    """Times and errors of one free-vibration run of both; the baseline may run fewer
    periods (its time is then compared per period)."""
    from ..scene.scene import load_scene

    bp = baseline_periods or periods
    n = samples_per_period * periods + 1
    nb = samples_per_period * bp + 1
    # the errors of both are taken over the periods the baseline runs (the reference
    # also loads the compiled path, so its one-time cost is not in the timings)
    ref, _ = toolkit(modes, bp, 1e-13, nb, backend)
    rd, t_ours = toolkit(modes, periods, rtol, n, backend)
    err_ours = float(np.max(np.abs(rd.psi_mid[:nb] - ref.psi_mid)) / AMPLITUDE)
    py, t_py = toolkit(modes, bp, rtol, nb, backend, compiled=False)
    err_py = float(np.max(np.abs(py.psi_mid - ref.psi_mid)) / AMPLITUDE)
    v = load_scene(scene(modes, periods, rtol)).resolve()
    t_eval = 2 * np.pi * np.linspace(0.0, bp, nb)
    t = time.perf_counter()
    _, psi_b, calls = baseline(v, modes, bp, rtol, t_eval)
    t_base = time.perf_counter() - t
    err_base = float(np.max(np.abs(psi_b - ref.psi_mid[:nb])) / AMPLITUDE)
    return {"modes": modes, "periods": periods, "baseline_periods": bp, "rtol": rtol,
            "toolkit_seconds": t_ours, "toolkit_error": err_ours,
            "toolkit_rhs": rd.model.n_rhs, "toolkit_energy_error": rd.energy_error,
            "baseline_seconds": t_base, "baseline_error": err_base, "baseline_rhs": calls,
            "python_seconds": t_py, "python_error": err_py, "python_rhs": py.model.n_rhs,
            "speedup_per_period": (t_base / bp) / (t_ours / periods),
            "compiled_over_python": (t_py / bp) / (t_ours / periods),
            "backend": rd.model.be.name}


def backbone(points: int, periods: int, rtol: float = 1e-8) -> dict:
    """The cost of an amplitude sweep of ring-downs (a backbone: the first positive
    cycle's frequency against the amplitude) through sweep() on one worker, each point
    with its companion run for the error estimates, and of the baseline script in a loop
    over the same amplitudes (its peaks from an event on ψ_mid' = 0); each one's largest
    relative error of that frequency against the toolkit's sweep at rtol 1e-12."""
    from ..scene.scene import load_scene
    from ..sweeps.driver import sweep

    amps = np.linspace(0.05, AMPLITUDE, points)
    sc = scene(1, periods, rtol)
    ref = sweep(scene(1, periods, 1e-12), {"amplitude": amps}, workers=1)
    f_ref = np.asarray(ref.results["frequency_positive"], float).ravel()
    t = time.perf_counter()
    out = sweep(sc, {"amplitude": amps}, workers=1)
    t_ours = time.perf_counter() - t
    f_ours = np.asarray(out.results["frequency_positive"], float).ravel()
    v = load_scene(sc).resolve()
    om = float(v["omega_n"])
    t_eval = 2 * np.pi * np.linspace(0.0, periods, 40 * periods + 1)
    t = time.perf_counter()
    f_base = []
    for A in amps:
        *_, tops = baseline(v, 1, periods, rtol, t_eval, amplitude=float(A), peaks=True)
        tops = tops[tops > 1e-9]  # the start, at rest, is the first maximum
        f_base.append(2 * np.pi * om / tops[0] if tops.size else np.nan)
    t_base = time.perf_counter() - t
    conv = np.asarray(out.results["converged"], bool).ravel()
    rel = lambda f: float(np.max(np.abs(np.asarray(f) / f_ref - 1)))  # noqa: E731
    return {"points": points, "periods": periods, "rtol": rtol, "toolkit_seconds": t_ours,
            "baseline_seconds": t_base, "converged": int(conv.sum()),
            "toolkit_error": rel(f_ours), "baseline_error": rel(f_base),
            "ratio": t_base / t_ours}


__all__ = ["baseline", "toolkit", "compare", "scene", "backbone"]
