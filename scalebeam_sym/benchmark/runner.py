"""Run the benchmark: cases, timing (best of k with time.perf_counter), errors, progress.

Every row holds the largest relative error against a 50-digit mpmath reference and the
time per result; speed claims are ratios between rows of the same run.
"""
from __future__ import annotations

import datetime
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from . import methods as M
from .builds import c_build_costs
from .laws import law_costs
from .measure import (_ACTIVE, Config, Results, Row, best_time, best_times_in_turns,  # noqa: F401
                      cli_once, cli_seconds,
                      progress, rel_err, PEAK_KIB)
from . import reference as R

#: the published script values as groups (mm–MPa–s inputs, see the paper-data README)
K_S = 0.17814973182030255
TAU_F0 = 0.2205882352941177   # at δ_L = 2e-4
TAU_C0 = 1250.0               # at δ_L = 2e-4, η = 5
DELTA_L0 = 2e-4
MU_RATIO = 0.01
ETA = 5.0
OMEGA_N = 2.1945              # the scripts' natural frequency (their density)


# ---------------------------------------------------------------- integration


def _sweep(P: int, m_values=(0.75, 1.0, 1.25)):
    """δ_L on cubic spacing 2e-5..2e-3 (the paper's h sweep) × m cycled: (τ_f, τ_c, m)."""
    dl = np.linspace((2e-5) ** (1 / 3), (2e-3) ** (1 / 3), P) ** 3
    m = np.resize(np.asarray(m_values, float), P)
    return TAU_F0 * DELTA_L0 / dl, TAU_C0 * DELTA_L0 / dl, m


#: the integration case the sweep-size rows and the headline ratios are measured on
BASE_CASE = "ramp"


def integration_cases(cfg: Config) -> list[M.IntegrationCase]:
    """Ramp, sine quarter and cycle, θ0 > 0 and ψ_end near ψ_lock, each a Carreau sweep."""
    tf, tc, m = _sweep(cfg.sweep_points)
    mr = np.full(tf.size, MU_RATIO)
    ref = tuple(int(i) for i in np.linspace(0, tf.size - 1, cfg.ref_points).round())
    pl = float(R.psi_lock(ETA))
    common = dict(eta=ETA, K_s=K_S, tau_f=tf, tau_c=tc, mu_ratio=mr, m=m, ref_index=ref)
    cases = [
        M.RampCase("ramp", "RED", theta0=0.0, psi_end=0.9 / ETA,
                          description="ramp to 0.9/η at ψ̇ = 1 rad/s, θ0 = 0", **common),
        M.RampCase("ramp_theta0", "RED", theta0=math.radians(40),
                          psi_end=0.9 / ETA, description="ramp, θ0 = 40°", **common),
        M.RampCase("ramp_near_lock", "RED", theta0=0.0,
                          psi_end=pl * (1 - 1e-6), description="ramp to ψ_lock(1 − 1e-6)",
                          **common),
        M.SineCase("sine_quarter", "RED", theta0=0.0, amplitude=0.9 / ETA,
                          omega=OMEGA_N, part="quarter",
                          description="ψ = (0.9/η) sin(Ω_n t), first quarter", **common),
        M.SineCase("sine_cycle", "W_D", theta0=0.0, amplitude=0.9 / ETA,
                          omega=OMEGA_N, part="cycle",
                          description="the same sine, W_D over one full cycle", **common),
    ]
    return [c for c in cases if cfg.cases is None or c.name in cfg.cases]


def case_reference(case: M.IntegrationCase) -> np.ndarray:
    """50-digit references of the case's quantity at its reference indices."""
    out = []
    for i in case.ref_index:
        fl = R.Fluid(float(case.tau_f[i]), float(case.tau_c[i]), float(case.mu_ratio[i]),
                     float(case.m[i]))
        out.append(float(case.reference(fl)))
    return np.array(out)


def _integration_methods(case: M.IntegrationCase, cfg: Config):
    """(method, setting, callable, per_point) for one case."""
    out = [("default (adaptive GK15)", "rtol 1e-10", lambda c: M.default(c, 1e-10), False),
           ("default (adaptive GK15)", "rtol 1e-6", lambda c: M.default(c, 1e-6), False)]
    for n in cfg.gl_orders:
        out.append(("Gauss-Legendre", f"n={n}", lambda c, n=n: M.gauss_legendre(c, n), False))
    for N in cfg.uniform_points:
        out.append(("trapezoid (engaged)", f"N={N}", lambda c, N=N: M.trapezoid(c, N), False))
        out.append(("Simpson (engaged)", f"N={N}", lambda c, N=N: M.simpson(c, N), False))
    pub_n = case.published_points
    out.append(("published trapezoid", f"N={pub_n}, H(0)=1/2", lambda c: M.published(c),
                True))
    out.append(("published trapezoid", "N=10000, H(0)=1/2",
                lambda c: M.published(c, 10000), True))
    if case.vectorized_published:
        out.append(("published, vectorized", f"N={pub_n}",
                    lambda c: M.published_vectorized(c), False))
    out.append(("scipy quad per point", "epsrel 1e-10", lambda c: M.scipy_quad(c), True))
    return out


#: sweep points on which the cheap per-point methods are timed (best of k)
PER_POINT_TIMED = 30


def run_integration(res: Results) -> None:
    cfg = res.config
    for case in integration_cases(cfg):
        progress(f"references for {case.name} ({len(case.ref_index)} points, 50 digits)")
        t0 = time.perf_counter()
        refs = case_reference(case)
        res.facts.setdefault("reference_seconds", {})[case.name] = time.perf_counter() - t0
        res.references[case.name] = refs
        sub = case.subset(case.ref_index)
        # per-point methods run on the reference points (a loop over points costs the same
        # per point whatever the sweep size); the cheap ones are timed on more points
        wide = case.subset(np.linspace(0, case.size - 1, min(case.size, PER_POINT_TIMED)
                                       ).round().astype(int))
        for name, setting, fn, per_point in _integration_methods(case, cfg):
            timed = sub if per_point else case
            t, out = best_time(lambda: fn(timed), 1 if per_point else cfg.repeats)
            if per_point and t < 0.1:
                # cheap enough to repeat: best of k on more points, like every other row,
                # so a one-off stall of the shared machine does not decide the ratio
                timed = wide
                t, _ = best_time(lambda: fn(timed), cfg.repeats)
            vals = out if per_point else np.asarray(out)[list(case.ref_index)]
            res.add(Row("integration", case.name, name, setting, rel_err(vals, refs),
                        t / timed.size, timed.size,
                        note=f"{case.quantity}; {case.description}"))


#: sweep sizes of the fixed-cost series: Fig. 5a (30 δ_L × 3 m = 90) to Fig. 7 maps (900)
#: and beyond; all ≡ 0 mod 3, so they share their first and last points
SWEEP_SIZES = (30, 90, 900, 3000)
assert all(P % 3 == 0 for P in SWEEP_SIZES)


def run_sweep_sizes(res: Results) -> None:
    """The default's time per point of the ramp sweep at other sizes: a vectorized call
    has a fixed cost, so the speedup over a per-point loop grows with the sweep."""
    cfg = res.config
    base = next((c for c in integration_cases(cfg) if c.name == BASE_CASE), None)
    if base is None:  # the ramp case was not selected (and so not run)
        return
    progress(f"ramp sweep at sizes {', '.join(map(str, SWEEP_SIZES))}")
    refs = None
    for P in SWEEP_SIZES:
        tf, tc, m = _sweep(P)
        case = type(base)(**{**base.__dict__, "tau_f": tf, "tau_c": tc, "m": m,
                                    "mu_ratio": np.full(P, MU_RATIO), "ref_index": (0, P - 1)})
        if refs is None:
            # every size shares its first and last points (P ≡ 0 mod 3): one reference pair,
            # the ramp case's own when it has the same end points
            same = (tf[0] == base.tau_f[0] and tf[-1] == base.tau_f[-1]
                    and m[0] == base.m[0] and m[-1] == base.m[-1])
            refs = res.references[BASE_CASE][[0, -1]] if same else case_reference(case)
        t, out = best_time(lambda: M.default(case, 1e-10), cfg.repeats)
        err = rel_err([out[0], out[-1]], refs)
        res.add(Row("integration", "ramp", "default (adaptive GK15)",
                    f"rtol 1e-10, sweep of {P}", err, t / P, P,
                    note="the ramp case's parameter range at another sweep size"))


def run_newtonian_map(res: Results) -> None:
    """Fig. 6: a side×side (α_L, δ_L) Newtonian map, separable against point by point."""
    cfg = res.config
    n = cfg.map_side
    aL = np.logspace(-3, -1, n)
    dL = np.logspace(-5, -2, n)
    tf = TAU_F0 * (aL[:, None] / 0.01) * (DELTA_L0 / dL[None, :])
    pe = 0.9 / ETA
    progress(f"Newtonian map {n}x{n}: separable")
    t_sep, red = best_time(lambda: M.newtonian_map_separable(ETA, 0.0, pe, 1.0, K_S, tf),
                           cfg.repeats)
    # references at the four corners and the centre (independent mpmath integrals)
    pts = [(0, 0), (0, n - 1), (n - 1, 0), (n - 1, n - 1), (n // 2, n // 2)]
    refs = np.array([float(R.ramp_RED(ETA, 0.0, pe, 1.0, K_S,
                                      R.Fluid(float(tf[i, j]), newtonian=True))[0])
                     for i, j in pts])
    err_sep = rel_err([red[i, j] for i, j in pts], refs)
    res.add(Row("map", "newtonian_200x200", "separable (geometry integral once)",
                f"{n}x{n}", err_sep, t_sep / tf.size, tf.size))
    k = min(cfg.map_pointwise, tf.size)
    sample = np.concatenate([[tf[i, j] for i, j in pts],
                             tf.ravel()[np.linspace(0, tf.size - 1, k).astype(int)]])
    progress(f"Newtonian map: point by point on {sample.size} of {tf.size} points")
    t_pt, vals = best_time(lambda: M.newtonian_map_pointwise(ETA, 0.0, pe, 1.0, K_S, sample),
                           1)
    err_pt = rel_err(vals[:len(pts)], refs)
    res.add(Row("map", "newtonian_200x200", "point by point (adaptive each)",
                f"{sample.size} of {tf.size}", err_pt, t_pt / sample.size, sample.size,
                note="time per point measured on a sample; the full map costs "
                     f"{tf.size} times that"))
    res.ratios["newtonian_map_speedup"] = (t_pt / sample.size) / (t_sep / tf.size)


# ---------------------------------------------------------------- evaluators


def _eval_inputs(n: int, seed: int = 12345):
    """n random valid points: η ∈ [1.5, 10], ψ/ψ_lock ∈ [1e-3, 0.95], θ0 = 0, ψ̇ ∈ [0.1, 2],
    m ∈ [0.5, 1.5], τ_f, τ_c from δ_L ∈ [2e-5, 2e-3] (engaged everywhere)."""
    from ..numerics.roots import psi_lock

    rng = np.random.default_rng(seed)
    eta = rng.uniform(1.5, 10.0, n)
    psi = rng.uniform(1e-3, 0.95, n) * psi_lock(eta)
    dl = 10 ** rng.uniform(np.log10(2e-5), np.log10(2e-3), n)
    tf = TAU_F0 * DELTA_L0 / dl * (eta / 5.0) ** 3
    tc = TAU_C0 * DELTA_L0 / dl * (eta / 5.0)
    return (psi, eta, np.zeros(n), rng.uniform(0.1, 2.0, n), np.full(n, K_S), tf, tc,
            np.full(n, MU_RATIO), rng.uniform(0.5, 1.5, n))


def _curve_inputs(n: int, seed: int = 54321):
    """n random ψ ∈ [1e-3, 0.95]ψ_lock at η = 5 with every other argument a scalar (one
    M̄–ψ curve of the published parameters, m = 1.25): the common use."""
    from ..numerics.roots import psi_lock

    rng = np.random.default_rng(seed)
    psi = rng.uniform(1e-3, 0.95, n) * psi_lock(ETA)
    return (psi, ETA, 0.0, 1.0, K_S, TAU_F0, TAU_C0, MU_RATIO, 1.25)


def _state_reference(args, k: int):
    from ..evaluators.reference import reference_array

    sub = tuple(a[:k] if np.ndim(a) else a for a in args)
    return reference_array("state_carreau", *sub)


def run_evaluators(res: Results) -> None:
    cfg = res.config
    n = cfg.eval_points
    label = "1e6" if n == 1_000_000 else f"{n}"
    for scenario, args in (("curve", _curve_inputs(n)), ("random", _eval_inputs(n))):
        setting = (f"{label} psi, scalar params" if scenario == "curve"
                   else f"{label} random, all 9 args")
        k = cfg.eval_ref_points
        progress(f"evaluators ({scenario}): references at {k} points")
        refs = _state_reference(args, k)

        def err(outs):
            return max(rel_err(np.broadcast_to(o, (n,))[:k], r) for o, r in zip(outs, refs))

        rows: dict[str, float] = {}
        candidates = [("hand-written NumPy", M.handwritten_state(), "float64")]
        for be in ("numpy", "c"):
            try:
                candidates.append((f"generated {be}", M.generated(be), "float64"))
            except (RuntimeError, OSError) as exc:
                progress(f"generated {be} unavailable: {exc}")
        candidates += [("lambdify cse=True", M.lambdified(True), "float64"),
                       ("lambdify (no cse)", M.lambdified(False), "float64"),
                       ("hand-written NumPy", M.float32(M.handwritten_state()), "float32"),
                       ("generated numpy", M.float32(M.generated("numpy")), "float32")]
        for name, fn, dtype in candidates:
            t, outs = best_time(lambda: fn(*args), cfg.repeats)
            row = res.add(Row("evaluators", "state_carreau (5 outputs)", name, setting,
                              err(outs), t / n, n, dtype))
            if dtype == "float64":
                rows[name] = row.time_per_result
        base = rows["hand-written NumPy"]
        for name, t in rows.items():
            if name != "hand-written NumPy":
                res.ratios[f"evaluator_time_vs_handwritten[{name}, {scenario}]"] = t / base
    j = cfg.evalf_points
    fn = M.sympy_evalf()
    sub = tuple(a[:j] for a in args)
    t, outs = best_time(lambda: fn(*sub), 1)
    res.add(Row("evaluators", "state_carreau (5 outputs)", "SymPy subs/evalf",
                f"{j} random points", max(rel_err(o, r[:j]) for o, r in zip(outs, refs)),
                t / j, j))


def run_derivatives(res: Results) -> None:
    cfg = res.config
    from ..evaluators.reference import reference_array

    args = _eval_inputs(cfg.eval_points)
    psi, eta = args[0], args[1]
    k = cfg.eval_ref_points
    progress(f"derivatives: references at {k} points")
    r_th = reference_array("dtheta_dpsi", psi[:k], eta[:k])
    r_rb = reference_array("drbar_dpsi", psi[:k], eta[:k])
    cands = [("generated symbolic", "exact", M.derivatives_generated("numpy"))]
    cands += [("central difference", f"h={h:g}*abs(psi)", M.derivatives_fd(h))
              for h in (1e-3, 1e-5, 1e-7, 1e-9)]
    for name, setting, fn in cands:
        t, (d1, d2) = best_time(lambda: fn(psi, eta), cfg.repeats)
        e = max(rel_err(d1[:k], r_th), rel_err(d2[:k], r_rb))
        res.add(Row("derivatives", "theta', rbar'", name, setting, e,
                    t / cfg.eval_points, cfg.eval_points))


# ---------------------------------------------------------------- whole-model costs


def run_startup(res: Results) -> None:
    """What a command costs before it computes: the CLI's start-up (imports, manifest,
    the verified C cache) and a whole built-in run, with and without SymPy imported."""
    progress("CLI start-up: `scalebeam kinematics` and `scalebeam run` in fresh processes")
    k = 3 if res.config.quick else 5
    res.facts["cli_startup_seconds[kinematics]"] = cli_seconds(
        ["kinematics", "--eta", "5", "--psi", "0.1", "--json"], k)
    res.facts["cli_startup_seconds[run default]"] = cli_seconds(["run", "--json"], k)
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import sympy"], capture_output=True)
    res.facts["sympy_import_seconds"] = time.perf_counter() - t


def run_costs(res: Results) -> None:
    cfg = res.config
    run_startup(res)
    if cfg.derive:
        progress("python -m derive (whole model, to a temporary directory)")
        with tempfile.TemporaryDirectory() as tmp:
            t = time.perf_counter()
            proc = subprocess.run([sys.executable, "-m", "derive", "--out", tmp],
                                  capture_output=True, text=True,
                                  cwd=str(Path(__file__).resolve().parents[2]))
            res.facts["derive_seconds"] = time.perf_counter() - t
            res.facts["derive_ok"] = proc.returncode == 0
        progress("a scene's own law: its first run (derived and compiled), a cached run, "
                 "the built-in law's run")
        res.facts.update(law_costs(3 if cfg.quick else 5))
        if not cfg.quick:
            progress("the generated C library's build: every unit, then one unit changed")
            res.facts.update(c_build_costs())
    if cfg.big_sweep:
        progress(f"{cfg.big_sweep:.0e}-point state_carreau sweep: peak memory (subprocess)")
        for be in ("numpy", "c"):
            code = (
                PEAK_KIB + "import numpy as np\n"
                "from scalebeam_sym.evaluators.backends import get_backend\n"
                f"b = get_backend({be!r})\n"
                f"psi = np.linspace(1e-3, 0.19, {cfg.big_sweep})\n"
                "out = b.state_carreau(psi, 5.0, 0.0, 1.0, 0.178, 0.22, 1250.0, 0.01, 1.25)\n"
                "print(peak_kib())\n")
            proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
            try:
                res.facts[f"sweep_1e7_peak_MiB[{be}]"] = int(proc.stdout.split()[-1]) / 1024
            except (ValueError, IndexError):
                res.facts[f"sweep_1e7_peak_MiB[{be}]"] = None


# ---------------------------------------------------------------- ratios


def _targets(res: Results) -> None:
    pub = res.find("integration", "ramp", "published trapezoid", "N=100, H(0)=1/2")
    dflt = res.find("integration", "ramp", "default (adaptive GK15)", "rtol 1e-10")
    if pub and dflt:
        res.ratios["carreau_sweep_speedup_vs_published"] = (pub.time_per_result
                                                            / dflt.time_per_result)
        res.ratios["carreau_sweep_default_error"] = dflt.max_rel_error
        res.ratios["carreau_sweep_published_error"] = pub.max_rel_error
    if pub:
        for r in res.rows:
            if r.case == BASE_CASE and r.setting.startswith("rtol 1e-10, sweep of "):
                P = r.setting.rsplit(" ", 1)[-1]
                res.ratios[f"carreau_sweep_speedup_vs_published[sweep of {P}]"] = (
                    pub.time_per_result / r.time_per_result)
    vec = res.find("integration", "ramp", "published, vectorized")
    if vec and dflt:
        res.ratios["carreau_sweep_speedup_vs_published_vectorized"] = (
            vec.time_per_result / dflt.time_per_result)


def _run_integration_and_sizes(res: Results) -> None:
    run_integration(res)
    run_sweep_sizes(res)


def _run_sweeps(res: Results) -> None:
    from .executors import run_executors
    from .sweeps import run_sweeps

    run_sweeps(res)
    run_executors(res)


def run_vibration(res: Results) -> None:
    from .vibration import backbone, compare

    for modes, periods, base_periods in res.config.vibration_runs:
        progress(f"free vibration, {modes} mode(s): toolkit {periods} periods, baseline "
                 f"{base_periods}")
        c = compare(modes, periods, baseline_periods=base_periods)
        case = f"free, {modes} mode{'s' if modes > 1 else ''}"
        res.add(Row("vibration", case, "toolkit, compiled (one C call: span panels, "
                    "DOP853, events)", f"rtol 1e-8, {periods} periods", c["toolkit_error"],
                    c["toolkit_seconds"] / periods, periods,
                    note=f"{c['toolkit_rhs']} RHS calls, energy error "
                         f"{c['toolkit_energy_error']:.1e}, backend {c['backend']}"))
        res.add(Row("vibration", case, "toolkit, Python reference path (NumPy modal "
                    "sums, solve_ivp)", f"rtol 1e-8, {base_periods} periods",
                    c["python_error"], c["python_seconds"] / base_periods, base_periods,
                    note=f"{c['python_rhs']} RHS calls"))
        res.add(Row("vibration", case, "solve_ivp + quad (hand-written NumPy)",
                    f"rtol 1e-8, {base_periods} periods", c["baseline_error"],
                    c["baseline_seconds"] / base_periods, base_periods,
                    note=f"{c['baseline_rhs']} RHS calls"))
        res.ratios[f"free_vibration_speedup[{modes} modes]"] = c["speedup_per_period"]
        res.ratios[f"free_vibration_compiled_over_python[{modes} modes]"] = \
            c["compiled_over_python"]
    points, periods = res.config.backbone_run
    progress(f"backbone: {points} ring-downs of {periods} periods, toolkit and baseline")
    b = backbone(points, periods)
    res.add(Row("vibration", f"backbone, {points} amplitudes", "sweep() (compiled, with "
                "companion runs)", f"rtol 1e-8, {periods} periods each",
                b["toolkit_error"], b["toolkit_seconds"] / points, points,
                note=f"{b['converged']} of {points} converged; error of the first cycle's "
                     "frequency against the sweep at rtol 1e-12"))
    res.add(Row("vibration", f"backbone, {points} amplitudes", "solve_ivp + quad script "
                "in a loop", f"rtol 1e-8, {periods} periods each", b["baseline_error"],
                b["baseline_seconds"] / points, points,
                note="peaks from an event on psi_mid' = 0"))
    res.ratios[f"backbone_speedup[{points} amplitudes]"] = b["ratio"]


def _run_sensitivities(res: Results) -> None:
    from .sensitivities import run_sensitivities

    run_sensitivities(res)


def _run_fit(res: Results) -> None:
    from .fitting import run_fit

    run_fit(res)


def _run_design(res: Results) -> None:
    from .design import run_design

    run_design(res)


def _run_state(res: Results) -> None:
    from .state import run_state

    run_state(res)


SECTIONS = {"integration": _run_integration_and_sizes, "map": run_newtonian_map,
            "evaluators": run_evaluators, "derivatives": run_derivatives, "costs": run_costs,
            "sweeps": _run_sweeps, "vibration": run_vibration,
            "sensitivities": _run_sensitivities, "fit": _run_fit,
            "design": _run_design, "state": _run_state}


def run(cfg: Config, sections: tuple[str, ...] = tuple(SECTIONS), bar=None) -> Results:
    """Run the selected sections; rows, ratios and facts of one run.  ``bar``: a
    scalebeam_sym.results.progress.Progress over the sections, which also shows each step."""
    res = Results(cfg)
    res.facts["cpu_count"] = os.cpu_count()
    res.facts["date"] = datetime.date.today().isoformat()
    res.facts["sections"] = list(sections)
    t0 = time.perf_counter()
    if bar is not None:
        _ACTIVE.append(bar)
    try:
        for s in sections:
            SECTIONS[s](res)
            if bar is not None:
                bar.update()
    finally:
        if bar is not None:
            _ACTIVE.remove(bar)
    _targets(res)
    res.facts["total_seconds"] = time.perf_counter() - t0
    return res
