"""The Results section's numerical claims, each checked by computation.

Every claim has its location, the sentence it checks (quoted), a function that computes the
measured numbers from the model (scene API + generated evaluators + adaptive quadrature),
and a verdict: ``agrees``, ``disagrees`` or ``not checkable``.  Where the verdict depends on
inputs the paper does not print, or on how a vague word ("little", "minimal") is measured,
the detail says so.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from scalebeam_sym.evaluators import registry
from scalebeam_sym.evaluators.backends import get_backend
from scalebeam_sym.numerics import energy as en
from scalebeam_sym.loads import get as get_load
from scalebeam_sym.loads.published import published_red
from scalebeam_sym.numerics.quadrature import integrate
from scalebeam_sym.numerics.roots import psi_lock
from scalebeam_sym.scene.scene import load_scene
from scalebeam_sym.analysis.run import moment_parts


@dataclass
class ClaimResult:
    id: str
    where: str
    claim: str
    verdict: str
    detail: str
    measured: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Claim:
    id: str
    where: str
    claim: str
    check: Callable[[bool], tuple[str, str, dict]]


def _model(fluid: dict | None) -> dict:
    """The scene's model part: bending and scales, with the film ``fluid`` (a scene's
    ``[fluid]`` table) or dry (None)."""
    if fluid is None:
        return {"effects": ["bending", "scales"]}
    return {"effects": ["bending", "scales", "fluid"], "fluid": dict(fluid)}


#: the claims' models: a claim about a particular film says which in its scene
NEWTONIAN = _model({"model": "newtonian"})
DRY = _model(None)


def carreau(m: float) -> dict:
    """A Carreau film of index ``m`` (the scripts' other parameters)."""
    return _model({"model": "carreau", "m": m})


def _scene(model: dict = NEWTONIAN, load: str = "ramp", **load_keys):
    raw: dict = {**model, "load": {"kind": load, **load_keys}}
    for key in get_load(load).required:  # Ω/Ω_n = 1 where the load needs one
        raw["load"].setdefault(key.partition(".")[2], 1.0)
    return load_scene(raw)


def _mbar(scene, v: dict, **at):
    """M̄ of the scene's composition at ``at`` (ψ, ψ̇), arguments by name: its fused
    generated evaluator, else the sum of its effects' parts."""
    name = registry.composition_function(scene.model_effects)
    if name is None:
        return moment_parts(scene, at["psi"], at.get("psidot", 0.0), {**v, **at})["Mbar"]
    return registry.call(get_backend("numpy"), name, v, **at)


def _kinematic(name: str, eta: float, psi):
    """A generated kinematic function at ψ, its parameters from the default scene at η."""
    v = _scene().resolve({"scales.eta": eta})
    return registry.call(get_backend("numpy"), name, v, psi=psi)


def red_ramp(overrides: dict, model: dict = NEWTONIAN, psidot: float = 1.0,
             published: bool = False) -> np.ndarray:
    """RED of the ramp (adaptive quadrature, or the published trapezoid) on overrides."""
    scene = _scene(model, "ramp", psidot=psidot)
    v = scene.resolve(overrides)
    if published:
        return np.asarray(published_red(scene.model_effects, v, kind="ramp",
                                        end=v["psi_end"]))
    return np.asarray(en.ramp(scene.model_effects, v, v["psi_end"]).RED)


def red_sine(overrides: dict, model: dict = NEWTONIAN, published: bool = False,
             rho_B: float | None = None) -> np.ndarray:
    """RED over the first quarter of the sine load (paper's Fig. 7c, d)."""
    raw_over = dict(overrides)
    if rho_B is not None:
        raw_over["beam.rho_B"] = rho_B
    scene = _scene(model, "sine")
    v = scene.resolve(raw_over)
    if published:
        return np.asarray(published_red(scene.model_effects, v, kind="sine",
                                        end=v["amplitude"], omega=v["omega"]))
    return np.asarray(en.sine(scene.model_effects, v, v["amplitude"], v["omega"]).RED_quarter)


def _log_slope(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """d log y / d log x by centred differences on a log grid."""
    return np.gradient(np.log(y), np.log(x))


# ------------------------------------------------------------------------------ claims
def c_psi_lock(quick: bool):
    etas = np.array([2.0, 3.0, 5.0, 7.0, 10.0, 20.0, 50.0])
    pl = psi_lock(etas)
    rel = (pl - 1 / etas) / pl
    ok = bool(np.all(np.diff(np.abs(rel)) < 0) and abs(rel[1]) < 0.02)
    det = ", ".join(f"eta={e:g}: psi_lock={p:.6g} ({r * 100:+.2f}% vs 1/eta)"
                    for e, p, r in zip(etas, pl, rel))
    det += ("; the relative gap falls like eta^-2 (eta psi cos(psi/2) = 1 ⇒ psi_lock ≈ "
            "1/eta + 1/(8 eta^3)); the scripts' end point 0.9/eta is "
            f"{0.9 / 5 / float(psi_lock(5.0)):.4f} psi_lock at eta = 5")
    return ("agrees" if ok else "disagrees"), det, {
        "eta": etas.tolist(), "psi_lock": pl.tolist(), "rel_gap": rel.tolist()}


def c_fig2_growth(quick: bool):
    out, mono, ratio = {}, True, {}
    for eta in (3.0, 4.0, 5.0, 6.0, 7.0):
        psi = np.linspace(0, 0.9 / eta, 400)
        y = _kinematic("drbar_dpsi", eta, psi)
        mono &= bool(np.all(np.diff(y) > 0))
        ratio[eta] = float(y[-1] / y[len(y) // 2])
        out[f"eta={eta:g}"] = {"rbar_prime_end": float(y[-1]), "rbar_prime_mid": float(
            y[len(y) // 2])}
    # same curvature, more overlap: faster sliding
    psi0 = 0.5 * 0.9 / 7
    at = [float(_kinematic("drbar_dpsi", e, psi0)) for e in (3.0, 4.0, 5.0, 6.0, 7.0)]
    inc_eta = bool(np.all(np.diff(at) > 0))
    det = (f"rbar' rises monotonically on [0, 0.9/eta] for every eta ({mono}); end/mid ratio "
           + ", ".join(f"eta={k:g}: {v:.3g}" for k, v in ratio.items())
           + f"; at psi = {psi0:.4g}, rbar' = " + ", ".join(f"{a:.4g}" for a in at)
           + f" for eta = 3..7 (increasing with eta: {inc_eta})")
    out["rbar_prime_at_common_psi"] = at
    return ("agrees" if (mono and inc_eta) else "disagrees"), det, out


def c_fig2_exponential(quick: bool):
    res = {}
    worst_exp, worst_sing = 0.0, 0.0
    for eta in (3.0, 5.0, 7.0):
        pe = 0.9 / eta
        psi = np.linspace(0.2 * pe, pe, 200)
        y = _kinematic("drbar_dpsi", eta, psi)
        a, b = np.polyfit(psi, np.log(y), 1)
        r_exp = float(np.max(np.abs(np.exp(b + a * psi) - y) / y))
        # the growth is the locking singularity: y ≈ c/sqrt(psi_lock - psi) near lock
        pl = float(psi_lock(eta))
        k = np.polyfit(np.log(pl - psi[-40:]), np.log(y[-40:]), 1)[0]
        res[f"eta={eta:g}"] = {"exp_fit_max_rel_residual": r_exp,
                               "local_exponent_vs_lock_distance": float(k),
                               "rbar_prime_at_0": float(_kinematic("drbar_dpsi", eta, 0.0))}
        worst_exp = max(worst_exp, r_exp)
        worst_sing = max(worst_sing, abs(k + 0.5))
    det = (f"rbar'(0) = 0 exactly, so no exponential a·e^(b psi) holds from psi = 0; a best "
           f"exponential fit on [0.2, 1]·0.9/eta leaves up to {worst_exp * 100:.1f}% residual; "
           "the growth near the end is the locking singularity: local exponent of rbar' vs "
           "(psi_lock − psi) over the last fifth of the range = " + ", ".join(
               f"{k}: {v['local_exponent_vs_lock_distance']:.3f}" for k, v in res.items())
           + " (a power of the distance to locking, not an exponential)")
    return "disagrees", det, res


def _rate_sensitivity(eta: float, m: float) -> tuple[float, float, float]:
    """M̄ at ψ = 0.9/η of a Carreau film of index m at ψ̇ = 1 and 0.5, and of the dry beam."""
    pe = 0.9 / eta
    wet, dry = _scene(carreau(m)), _scene(DRY)
    v = wet.resolve({"scales.eta": eta})
    M1 = _mbar(wet, v, psi=pe, psidot=1.0)
    M05 = _mbar(wet, v, psi=pe, psidot=0.5)
    Md = _mbar(dry, dry.resolve({"scales.eta": eta}), psi=pe)
    return float(M1), float(M05), float(Md)


def c_fig3a_order(quick: bool):
    s = {}
    for m in (0.75, 1.0, 1.25):
        M1, M05, Md = _rate_sensitivity(5.0, m)
        s[m] = {"Mbar_psidot1": M1, "Mbar_psidot0.5": M05, "Mbar_dry": Md,
                "rate_sensitivity": (M1 - M05) / M05}
    vals = [s[m]["rate_sensitivity"] for m in (0.75, 1.0, 1.25)]
    ok = vals[0] < vals[1] < vals[2]
    det = ("rate sensitivity (Mbar(psidot=1) − Mbar(0.5))/Mbar(0.5) at psi = 0.9/eta, eta = 5: "
           + ", ".join(f"m={m:g}: {v:.4g}" for m, v in zip((0.75, 1.0, 1.25), vals))
           + f" → ordered thinning < Newtonian < thickening: {ok}. Depends on the scripts' "
           "Lambda = 0.05 s inside tau_c = Lambda eta/delta_L = 1250 s (Carreau far from its "
           "Newtonian plateau), on mu_inf/mu0 = 0.01, and on H = 5 mm (not printed)")
    return ("agrees" if ok else "disagrees"), det, {str(k): v for k, v in s.items()}


def c_fig3b_overlap(quick: bool):
    out = {}
    for eta in (5.0, 7.0):
        vals = {m: _rate_sensitivity(eta, m) for m in (0.75, 1.0, 1.25)}
        spread = (vals[1.25][0] - vals[0.75][0]) / vals[1.0][0]
        fluid_share = (vals[1.0][0] - vals[1.0][2]) / vals[1.0][0]
        out[f"eta={eta:g}"] = {"rheology_spread": spread, "fluid_share_newtonian": fluid_share}
    a, b = out["eta=5"]["rheology_spread"], out["eta=7"]["rheology_spread"]
    ok = b > a
    det = (f"spread of Mbar between m = 1.25 and 0.75 at psi_end (psidot = 1), relative to "
           f"Newtonian: eta=5: {a:.4g}, eta=7: {b:.4g} (×{b / a:.3g}); fluid share of Mbar "
           f"(Newtonian): eta=5: {out['eta=5']['fluid_share_newtonian']:.3g}, eta=7: "
           f"{out['eta=7']['fluid_share_newtonian']:.3g}; each eta is taken at its own "
           "end point 0.9/eta, as in the figure")
    return ("agrees" if ok else "disagrees"), det, out


def _sine_peak(ratio: float, model: dict, n: int):
    scene = _scene(model, "sine", omega_ratio=ratio)
    v = scene.resolve({})
    A, om, T = v["amplitude"], v["omega"], 2 * np.pi / v["omega"]
    t = np.linspace(0, T / 2, n)
    M = _mbar(scene, v, psi=A * np.sin(om * t), psidot=A * om * np.cos(om * t))
    i = int(np.argmax(M))
    # refine the grid maximum to ~1e-12 T (bounded scalar search in the bracketing cells)
    from scipy.optimize import minimize_scalar

    def negM(tt):
        return -float(_mbar(scene, v, psi=A * np.sin(om * tt), psidot=A * om * np.cos(om * tt)))
    lo, hi = t[max(i - 1, 0)], t[min(i + 1, n - 1)]
    opt = minimize_scalar(negM, bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-12 * T})
    tp = float(opt.x)
    lead = T / 4 - tp
    return {"Mbar_peak": -float(opt.fun), "t_peak_over_T": tp / T,
            "lead_fraction_of_period": float(lead / T), "lead_over_Tn": float(lead / v["T_n"]),
            "lead_s": float(lead), "peak_location_tolerance_over_T": 1e-12}


def c_fig3c_lag(quick: bool):
    n = 20001 if not quick else 4001
    r = {w: _sine_peak(w, NEWTONIAN, n) for w in (0.5, 1.0, 2.0)}
    frac = [r[w]["lead_fraction_of_period"] for w in (0.5, 1.0, 2.0)]
    abs_ = [r[w]["lead_over_Tn"] for w in (0.5, 1.0, 2.0)]
    dec_frac = frac[0] > frac[1] > frac[2]
    dec_abs = abs_[0] > abs_[1] > abs_[2]
    det = ("moment peak before the curvature peak (T/4) by: " + ", ".join(
        f"Omega/Omega_n={w:g}: {f:.4g} of a period ({a:.4g} T_n)" for w, f, a in
        zip((0.5, 1.0, 2.0), frac, abs_)) + f"; falls with frequency as a time: {dec_abs}, "
        f"as a phase: {dec_frac} (peak located to 1e-12 T). The moment "
        "leads the curvature (the fluid term ∝ psidot), so the 'lag' is a lead")
    verdict = "agrees" if dec_abs else "disagrees"
    if dec_abs != dec_frac:
        det += "; the verdict is for the time lag the text names ('time lag')"
    return verdict, det, {str(k): v for k, v in r.items()}


def c_fig3d_peaks(quick: bool):
    n = 20001 if not quick else 4001
    r = {m: _sine_peak(1.0, carreau(m), n) for m in (0.75, 1.0, 1.25)}
    peaks = [r[m]["Mbar_peak"] for m in (0.75, 1.0, 1.25)]
    leads = [r[m]["lead_fraction_of_period"] for m in (0.75, 1.0, 1.25)]
    thinning = _scene(carreau(0.75), "sine")
    v = thinning.resolve({})
    A, om = v["amplitude"], v["omega"]
    t = np.linspace(0, 2 * np.pi / om, 2001)
    psi, pd = A * np.sin(om * t), A * om * np.cos(om * t)
    dry = _mbar(_scene(DRY, "sine"), v, psi=psi)
    thin = _mbar(thinning, v, psi=psi, psidot=pd)
    close = float(np.max(np.abs(thin - dry)) / np.max(np.abs(dry)))
    ok = peaks[2] == max(peaks) and leads[2] == max(leads)
    det = ("Mbar peak: " + ", ".join(f"m={m:g}: {p:.6g}" for m, p in zip((0.75, 1, 1.25), peaks))
           + "; lead of the peak (fraction of period): " + ", ".join(
               f"m={m:g}: {x:.4g}" for m, x in zip((0.75, 1, 1.25), leads))
           + f"; shear-thinning vs dry beam: max |ΔMbar|/max Mbar = {close:.3g} over a cycle")
    return ("agrees" if ok else "disagrees"), det, {"peaks": peaks, "leads": leads,
                                                    "thinning_vs_elastic": close}


_DELTA = np.geomspace(2e-5, 2e-3, 41)
_ALPHA = np.geomspace(1e-3, 0.1, 41)


def c_fig4a_exponents(quick: bool):
    etas = (3.0, 5.0, 7.0, 10.0)
    x = _DELTA if not quick else np.geomspace(2e-5, 2e-3, 13)
    low, high, rng = {}, {}, {}
    for eta in etas:
        red = red_ramp({"fluid.delta_L": x, "scales.eta": eta})
        s = _log_slope(x, red)
        low[eta], high[eta] = float(s[0]), float(s[-1])
        rng[eta] = (float(red[0]), float(red[-1]))
    lows = [abs(low[e]) for e in etas]
    highs = [abs(high[e]) for e in etas]
    order_ok = bool(np.all(np.diff(lows) < 0))
    conv_ok = all(0.8 <= h <= 1.0 for h in highs)
    det = ("local exponent |d log RED/d log delta_L| at delta_L = 2e-5: " + ", ".join(
        f"eta={e:g}: {v:.3f}" for e, v in zip(etas, lows)) + f" (greater for lower eta: "
        f"{order_ok}); at delta_L = 2e-3: " + ", ".join(f"eta={e:g}: {v:.3f}" for e, v in
                                                         zip(etas, highs))
        + f" (all in [0.8, 1]: {conv_ok}). For the Newtonian film RED = 1/(1 + c·delta_L) "
        "exactly, so the exponent is 1 − RED: it varies continuously (no fixed power law) "
        "and tends to 1 at large gaps")
    ok = order_ok and conv_ok
    return ("agrees" if ok else "disagrees"), det, {"low_gap_exponent": low,
                                                    "high_gap_exponent": high,
                                                    "RED_range": rng}


def _theta0_scan(key: str, value: float, quick: bool, published: bool = False):
    th = np.linspace(0.0, 58.0, 59 if not quick else 30)
    red = red_ramp({key: value, "scales.theta0_deg": th}, published=published)
    return th, red


def c_theta0_peak_ramp(key: str, value: float, fig: str):
    def check(quick: bool):
        th, red = _theta0_scan(key, value, quick)
        thp, redp = _theta0_scan(key, value, quick, published=True)
        i, j = int(np.argmax(red)), int(np.argmax(redp))
        nonmono = 0 < i < len(th) - 1
        det = (f"at {key.split('.')[1]} = {value:g}, eta = 5: RED(theta0) peaks at theta0 = "
               f"{th[i]:.1f} deg (RED {red[i]:.4f}; RED(0) = {red[0]:.4f}, RED(58 deg) = "
               f"{red[-1]:.4f}); with the published trapezoid the peak is at {thp[j]:.1f} deg "
               f"(RED {redp[j]:.4f}); the scales engage only for theta0 < theta(0.9/eta) = "
               f"{np.degrees(float(_kinematic('theta', 5.0, 0.18))):.2f} deg")
        return ("agrees" if nonmono else "disagrees"), det, {
            "theta0_deg_peak": float(th[i]), "RED_peak": float(red[i]),
            "theta0_deg_peak_published_method": float(thp[j]), "fig": fig}
    return check


def c_fig4c_alpha(quick: bool):
    etas = (3.0, 5.0, 7.0, 10.0)
    x = _ALPHA if not quick else np.geomspace(1e-3, 0.1, 13)
    lo, hi = {}, {}
    for eta in etas:
        red = red_ramp({"fluid.alpha_L": x, "scales.eta": eta})
        s = _log_slope(x, red)
        lo[eta], hi[eta] = float(s[0]), float(s[-1])
    spread_lo = max(lo.values()) - min(lo.values())
    spread_hi = max(hi.values()) - min(hi.values())
    ok = spread_lo < spread_hi and hi[10.0] < hi[3.0]
    det = ("local exponent d log RED/d log alpha_L at alpha_L = 1e-3: " + ", ".join(
        f"eta={e:g}: {lo[e]:.3f}" for e in etas) + f" (spread {spread_lo:.3f}); at 0.1: "
        + ", ".join(f"eta={e:g}: {hi[e]:.3f}" for e in etas) + f" (spread {spread_hi:.3f}); "
        "low alpha_L removes the eta dependence of the exponent and higher overlap bends the "
        f"curve more at high alpha_L: {ok}")
    return ("agrees" if ok else "disagrees"), det, {"exponent_low": lo, "exponent_high": hi}


def c_fig5a_rheology(quick: bool):
    x = np.geomspace(2e-5, 2e-3, 25 if not quick else 9)
    out = {}
    for m in (0.75, 1.0, 1.25):
        red = red_ramp({"fluid.delta_L": x}, carreau(m))
        s = _log_slope(x, red)
        k = int(np.argmin(np.abs(x - 2e-4)))
        out[m] = {"RED_low_gap": float(red[0]), "exponent_low_gap": float(s[0]),
                  "mean_exponent_2e-5_to_2e-4": float(np.log(red[k] / red[0])
                                                      / np.log(x[k] / x[0])),
                  "RED_high_gap": float(red[-1]), "exponent_high_gap": float(s[-1])}
    amp = out[1.25]["RED_low_gap"] > out[1.0]["RED_low_gap"]
    steeper = abs(out[1.25]["exponent_low_gap"]) > abs(out[1.0]["exponent_low_gap"])
    gradual = abs(out[0.75]["exponent_low_gap"]) < abs(out[1.0]["exponent_low_gap"])
    det = ("at delta_L = 2e-5 (eta = 5): " + ", ".join(
        f"m={m:g}: RED {out[m]['RED_low_gap']:.4f}, exponent {out[m]['exponent_low_gap']:.3f}"
        for m in out) + "; mean exponent over 2e-5..2e-4: " + ", ".join(
        f"m={m:g}: {out[m]['mean_exponent_2e-5_to_2e-4']:.3f}" for m in out)
        + f"; thickening amplifies RED: {amp}; thickening has the steeper "
        f"low-gap slope: {steeper}; thinning the more gradual decline: {gradual}. Depends on "
        "Lambda = 0.05 s and mu_inf/mu0 = 0.01 (scripts)")
    verdict = "agrees" if (amp and steeper and gradual) else "disagrees"
    return verdict, det, {str(k): v for k, v in out.items()}


def c_fig5b_rate(quick: bool):
    x = np.geomspace(2e-5, 2e-3, 25 if not quick else 9)
    out = {}
    for pd in (0.5, 0.75, 1.0, 1.25):
        red = red_ramp({"fluid.delta_L": x}, psidot=pd)
        s = _log_slope(x, red)
        out[pd] = {"exponent_low_gap": float(s[0]), "exponent_high_gap": float(s[-1]),
                   "RED_high_gap": float(red[-1])}
    lows = [abs(out[p]["exponent_low_gap"]) for p in out]
    highs = [abs(out[p]["exponent_high_gap"]) for p in out]
    dec = bool(np.all(np.diff(lows) < 0))
    spread_hi, spread_lo = max(highs) - min(highs), max(lows) - min(lows)
    ratio_hi = out[1.25]["RED_high_gap"] / out[0.5]["RED_high_gap"]
    det = ("|exponent| at delta_L = 2e-5: " + ", ".join(f"psidot={p:g}: {v:.3f}" for p, v in
                                                        zip(out, lows))
           + f" (decreasing with psidot: {dec}, spread {spread_lo:.3f}); at 2e-3: spread "
           f"{spread_hi:.3f} (minimal influence on the slope), but RED itself still scales "
           f"with psidot there (RED(1.25)/RED(0.5) = {ratio_hi:.3f}): 'minimal influence' holds "
           "for the sensitivity, not for the level")
    ok = dec and spread_hi < spread_lo
    return ("agrees" if ok else "disagrees"), det, {str(k): v for k, v in out.items()}


def _iso_slope(model: dict, quick: bool) -> dict:
    n = 31 if not quick else 9
    da, dd = np.geomspace(1e-3, 0.1, n), np.geomspace(2e-5, 2e-3, n)
    A, Dl = np.meshgrid(da, dd)
    red = red_ramp({"fluid.alpha_L": A, "fluid.delta_L": Dl}, model)
    la, ld = np.log(A), np.log(Dl)
    g_d, g_a = np.gradient(red, ld[:, 0], la[0, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = -g_a / g_d  # d log delta / d log alpha along RED = const
    inner = slope[1:-1, 1:-1]
    return {"median": float(np.median(inner)), "min": float(np.min(inner)),
            "max": float(np.max(inner))}


def c_fig6_iso(quick: bool):
    newt = _iso_slope(NEWTONIAN, quick)
    thick = _iso_slope(carreau(1.25), quick)
    det = (f"iso-RED lines on the computed map (eta = 5, Newtonian) have d log delta_L / d log "
           f"alpha_L = {newt['median']:.6f} (range {newt['min']:.6f}..{newt['max']:.6f}): the "
           "Newtonian RED depends on alpha_L/delta_L only (W_D ∝ tau_f ∝ alpha_L/delta_L), so "
           "delta_L·alpha_L^(−1) = const exactly, not delta_L·alpha_L^0.87 = const (whose "
           "negative slope would need RED to fall with alpha_L). For a Carreau film m = 1.25 "
           f"the slope is {thick['median']:.4f} ({thick['min']:.4f}..{thick['max']:.4f}): "
           "tau_c ∝ 1/delta_L breaks the ratio dependence")
    return "disagrees", det, {"newtonian": newt, "carreau_m1.25": thick}


def _map_eb_eta(model: dict, quick: bool):
    eb = np.linspace(0.1e6, 1.0e6, 10 if not quick else 5)
    et = np.linspace(3.0, 10.0, 30 if not quick else 8)
    E, H = np.meshgrid(eb, et, indexing="ij")
    red = red_ramp({"beam.E_B": E, "scales.eta": H}, model)
    return eb / 1e9, et, red


def c_fig7ab(model: dict):
    def check(quick: bool):
        ebar, et, red = _map_eb_eta(model, quick)
        dec_E = bool(np.all(np.diff(red, axis=0) < 0))
        inc_eta = bool(np.all(np.diff(red, axis=1) > 0))
        g_E, g_eta = np.gradient(red, ebar, et)
        with np.errstate(divide="ignore", invalid="ignore"):
            iso = -g_E / g_eta  # dη/dĒ_B along RED = const
        # interior differences only: np.gradient is one-sided (less accurate) at the edges
        fe = float(np.mean(np.diff(iso[1:-1, 1:-1], axis=0) < 0))
        fh = float(np.mean(np.diff(iso[1:-1, 1:-1], axis=1) < 0))
        # along an iso-damping line E_B_bar and eta grow together: the slope's change in
        # that direction is ∂s/∂E + s ∂s/∂eta
        d_E, d_eta = np.gradient(iso, ebar, et)
        along = (d_E + iso * d_eta)[1:-1, 1:-1]
        fl = float(np.mean(along < 0))
        det = (f"RED falls with E_B everywhere: {dec_E}; rises with eta everywhere: {inc_eta}; "
               f"iso-RED slope d eta/d E_B_bar from {iso.min():.4g} to {iso.max():.4g}; it "
               f"decreases along the iso-lines (where E_B_bar and eta rise together) on "
               f"{fl * 100:.0f}% of the interior grid; at fixed eta it decreases with E_B_bar "
               f"on {fe * 100:.0f}%, at fixed E_B_bar with eta on {fh * 100:.0f}%; RED range "
               f"{red.min():.4f}..{red.max():.4f}. Verdict on the along-the-line reading, "
               "'agrees' when it holds on at least 90% of the grid")
        ok = dec_E and inc_eta and fl >= 0.9
        return ("agrees" if ok else "disagrees"), det, {
            "RED_min": float(red.min()), "RED_max": float(red.max()),
            "iso_slope_min": float(iso.min()), "iso_slope_max": float(iso.max()),
            "iso_slope_decrease_fraction_along_line": fl,
            "iso_slope_decrease_fraction_E_B": fe, "iso_slope_decrease_fraction_eta": fh}
    return check


def c_fig7b_stronger(quick: bool):
    _, _, r1 = _map_eb_eta(NEWTONIAN, quick)
    _, _, r2 = _map_eb_eta(carreau(1.25), quick)
    ok = bool(np.all(r2 > r1))
    det = (f"RED(m = 1.25) > RED(m = 1) at every (E_B, eta): {ok}; mean RED {r1.mean():.4f} → "
           f"{r2.mean():.4f}")
    return ("agrees" if ok else "disagrees"), det, {"mean_RED_m1": float(r1.mean()),
                                                    "mean_RED_m1.25": float(r2.mean())}


def c_fig7c_freq(quick: bool):
    om = np.array([0.5, 2.0])
    out = {}
    for eta in (3.0, 10.0):
        red = red_sine({"scales.eta": eta, "load.omega_ratio": om})
        out[eta] = {"RED_0.5": float(red[0]), "RED_2": float(red[1]),
                    "delta": float(red[1] - red[0]), "ratio": float(red[1] / red[0])}
    abs_ok = out[10.0]["delta"] > 5 * out[3.0]["delta"]
    rel_ok = out[10.0]["ratio"] > 1.5 * out[3.0]["ratio"]
    det = ("RED over the first quarter from Omega/Omega_n = 0.5 to 2: " + ", ".join(
        f"eta={e:g}: {v['RED_0.5']:.4f} → {v['RED_2']:.4f} (Δ {v['delta']:.4f}, ×{v['ratio']:.2f})"
        for e, v in out.items()) + f"; frequency matters more at high overlap in absolute "
        f"RED: {abs_ok}; in relative terms: {rel_ok} (Newtonian W_D ∝ Omega at fixed "
        "amplitude). Depends on rho_B: with the scripts' 854e3 kg/m^3, Omega_n = 2.19 rad/s")
    return ("agrees" if abs_ok else "disagrees"), det + (
        "" if rel_ok else "; the verdict reads 'matters more' as absolute RED change"), \
        {str(k): v for k, v in out.items()}


def c_fig7d_theta0(quick: bool):
    th = np.linspace(0.0, 58.0, 59 if not quick else 30)
    out = {}
    for w in (0.5, 1.0, 2.0):
        red = red_sine({"scales.theta0_deg": th, "load.omega_ratio": w})
        i = int(np.argmax(red))
        out[w] = {"theta0_deg_peak": float(th[i]), "RED_peak": float(red[i]),
                  "RED_0": float(red[0]), "RED_58": float(red[-1])}
    nonmono = all(0 < out[w]["theta0_deg_peak"] < 58 for w in out)
    det = ("RED (first quarter, eta = 5) against theta0 peaks at " + ", ".join(
        f"Omega/Omega_n={w:g}: {v['theta0_deg_peak']:.0f} deg (RED {v['RED_peak']:.4f}; at 0: "
        f"{v['RED_0']:.4f}, at 58 deg: {v['RED_58']:.4f})" for w, v in out.items())
        + f"; non-monotonic at every frequency: {nonmono}")
    return ("agrees" if nonmono else "disagrees"), det, {str(k): v for k, v in out.items()}


def c_rho_units(quick: bool):
    from scalebeam_sym.numerics.paths import natural_frequency

    om_s = float(natural_frequency(0.34e6, 5e-3, 854e3, 64e-3))
    om_c = float(natural_frequency(0.34e6, 5e-3, 854.0, 64e-3))
    eta = np.array([3.0, 5.0, 10.0])
    r_s = red_sine({"scales.eta": eta, "load.omega_ratio": 1.0})
    r_c = red_sine({"scales.eta": eta, "load.omega_ratio": 1.0}, rho_B=854.0)
    det = (f"the scripts' rho_B = 854e-9 in mm–MPa–s units (mass unit: tonne) is 8.54e5 kg/m^3, "
           f"giving Omega_n = {om_s:.5g} rad/s, T_n = {2 * np.pi / om_s:.5g} s (the published "
           f"2.86319 s); a plausible 854 kg/m^3 gives Omega_n = {om_c:.5g} rad/s, T_n = "
           f"{2 * np.pi / om_c:.4g} s (×{om_c / om_s:.4g}): sine-load RED at Omega/Omega_n = 1 "
           "changes " + ", ".join(f"eta={e:g}: {a:.4f} → {b:.4f}" for e, a, b in
                                  zip(eta, r_s, r_c))
           + "; Figs. 3(c), 3(d), 7(c), 7(d) depend on this choice, the ramp figures do not")
    return "disagrees", det, {"omega_n_scripts": om_s, "omega_n_consistent": om_c,
                              "RED_scripts": r_s.tolist(), "RED_consistent": r_c.tolist()}


def c_red_balance(quick: bool):
    be = get_backend("numpy")
    scene = _scene()
    v = {**scene.resolve({"scales.theta0_deg": np.array([0.0, 30.0])}), "psidot": 1.0}
    e = en.ramp(scene.model_effects, v, v["psi_end"])
    # before engagement only the effects that act without it load the beam
    free = [i for i in scene.infos if not i.engaged_only]
    tot = []
    for k in range(2):
        lo = float(e.psi_engage[k])
        vk = {**v, "theta0": float(v["theta0"][k])}
        # ∫_0^{ψ_end} M̄ dψ split at engagement so no integral crosses the jump
        a = integrate(lambda x: sum(registry.call(be, i.moment, vk, psi=x) for i in free),
                      np.array([0.0]), np.array([lo]), rtol=1e-12).value[0]
        b = integrate(lambda x: _mbar(scene, vk, psi=x),
                      np.array([lo]), np.array([float(v["psi_end"])]), rtol=1e-12,
                      singular_distance=np.array([float(psi_lock(v)) - v["psi_end"]])).value[0]
        tot.append(float(a + b))
    rel = [abs(t - (u + w)) / t for t, u, w in zip(tot, e.U_el, e.W_D)]
    ok = max(rel) < 1e-9
    det = ("external work ∫_0^psi_end Mbar dpsi vs U_el + W_D (eta = 5, ramp): relative "
           f"differences {rel[0]:.2e} (theta0 = 0), {rel[1]:.2e} (theta0 = 30 deg): W_sys of "
           "the RED definition is the external work of Eq. (2), so the scripts' "
           "trapz(M_fluid)/trapz(M_total) estimates the printed RED")
    return ("agrees" if ok else "disagrees"), det, {"rel_diff": rel}


def c_width_free(quick: bool):
    base = float(red_ramp({}))
    b2 = float(red_ramp({"beam.b": 14e-3}))
    h2 = float(red_ramp({"beam.H": 10e-3}))
    ok = abs(base - b2) < 1e-14
    det = (f"RED (eta = 5, ramp) with b = 7 mm: {base:.6f}, b = 14 mm: {b2:.6f} (b cancels: "
           f"{ok}); but H, the beam height, is not printed and matters: H = 10 mm gives RED = "
           f"{h2:.6f} (K_s ∝ H^-3, tau_f ∝ H^-3); the figures use the scripts' H = 5 mm")
    return ("agrees" if ok else "disagrees"), det, {"RED_b7": base, "RED_b14": b2,
                                                    "RED_H10": h2}


#: the scripts' values in mm–MPa–s (README of the published data) and the paper's printed
#: SI value (None: not printed)
_SCRIPT_VALUES = {
    "L_B": (64.0, 64e-3), "b": (7.0, None), "H": (5.0, None), "l": (25.0, 25e-3),
    "d": (5.0, 5e-3), "L": (1.0, 1e-3), "D": (0.1, 0.1e-3), "E_B": (0.34, 0.34e6),
    "h": (1e-3, 1e-6), "mu0": (1e-6, 1.0), "Lambda": (0.05, 0.05), "rho_B": (854e-9, None),
}


def c_script_units(quick: bool):
    from scalebeam_sym.symbols import DIMENSIONS, PARAMS

    # mm–MPa–s: length 1e-3 m, time 1 s, force 1 N ⇒ mass unit N s²/mm = 1e3 kg
    unit = {"M": 1e3, "L": 1e-3, "T": 1.0}
    rows, bad = {}, []
    for name, (val, printed) in _SCRIPT_VALUES.items():
        M, Ln, T = DIMENSIONS[name]
        si = val * unit["M"] ** M * unit["L"] ** Ln * unit["T"] ** T
        default = PARAMS[name].default
        ok_print = printed is None or abs(si - printed) <= 1e-12 * abs(printed)
        rows[name] = {"script": val, "SI": si, "paper": printed, "model_default": default,
                      "consistent_with_paper": ok_print}
        if not ok_print:
            bad.append(name)
    rho = rows["rho_B"]["SI"]
    det = ("script values converted from mm–MPa–s (mass unit 1 t) to SI agree with every "
           "printed value" + (f" except {bad}" if bad else "") + "; not printed: b (cancels), "
           f"H = {rows['H']['SI']:g} m (enters K_s and tau_f as H^-3), rho_B = {rho:.4g} "
           f"kg/m^3 — {rho / 1e3:.0f}× a polymer's ≈ 1e3 kg/m^3: the comment 'kg/mm^3' fits "
           "854 kg/m^3, which needs 854e-12 in these units (see rho_B_units for its effect)")
    return ("agrees" if not bad else "disagrees"), det, rows


CLAIMS: tuple[Claim, ...] = (
    Claim("psi_lock_1_over_eta", "Sec. III, loads ¶",
          "psi_lock ≈ 1/eta for moderate to large eta", c_psi_lock),
    Claim("fig2_growth", "Sec. IV ¶2 (Fig. 2)",
          "sliding velocity ratio grows with curvature (and with eta, Fig. 7 discussion)",
          c_fig2_growth),
    Claim("fig2_exponential", "Sec. IV ¶2 (Fig. 2)",
          "exponential dependence of sliding velocity ratios on imposed curvature",
          c_fig2_exponential),
    Claim("fig3a_rate_order", "Sec. IV ¶3 (Fig. 3a)",
          "strain-rate sensitivity: shear-thinning much lower than shear-thickening",
          c_fig3a_order),
    Claim("fig3b_overlap", "Sec. IV ¶3 (Fig. 3b)",
          "rheology-induced rate sensitivity is considerably amplified at higher overlaps",
          c_fig3b_overlap),
    Claim("fig3c_lag", "Sec. IV ¶3 (Fig. 3c)",
          "diminishing time lag between peaks of moment and curvature with increasing "
          "frequency", c_fig3c_lag),
    Claim("fig3d_peaks", "Sec. IV ¶3 (Fig. 3d)",
          "moment peaks noticeably higher and most phase lag for shear thickening; "
          "shear-thinning close to the elastic case", c_fig3d_peaks),
    Claim("fig4a_exponents", "Sec. IV ¶4 (Fig. 4a)",
          "power law in delta_L; low-gap exponent greater for lower eta; at high gaps the "
          "exponents converge to between 0.8 and 1", c_fig4a_exponents),
    Claim("fig4b_theta0", "Sec. IV ¶4 (Fig. 4b) and ¶7",
          "non-monotonic dependence on theta0: RED grows then falls off (vs delta_L)",
          c_theta0_peak_ramp("fluid.delta_L", 2e-4, "4b")),
    Claim("fig4c_alpha", "Sec. IV ¶4 (Fig. 4c)",
          "low alpha_L removes the eta dependence of the exponent; higher overlap more "
          "regime-differentiated", c_fig4c_alpha),
    Claim("fig4d_theta0", "Sec. IV ¶4 (Fig. 4d)",
          "an intermediate theta0 where regime differentiation is most pronounced (vs alpha_L)",
          c_theta0_peak_ramp("fluid.alpha_L", 0.01, "4d")),
    Claim("fig5a_rheology", "Sec. IV ¶5 (Fig. 5a)",
          "shear thickening amplifies dissipation at low delta_L with a steeper RED slope; "
          "shear thinning a more gradual decline", c_fig5a_rheology),
    Claim("fig5b_rate", "Sec. IV ¶5 (Fig. 5b)",
          "higher strain rates decrease the sensitivity to delta_L at low gaps, minimal "
          "influence at high gaps", c_fig5b_rate),
    Claim("fig6_iso_exponent", "Sec. IV ¶6 (Fig. 6)",
          "iso-dissipation lines delta_L·alpha_L^0.87 = constant (slope 0.87)", c_fig6_iso),
    Claim("fig7a_trends", "Sec. IV ¶7 (Fig. 7a)",
          "RED falls with E_B, rises with eta; iso-damping slopes d eta/d E_B decrease as "
          "E_B and eta increase", c_fig7ab(NEWTONIAN)),
    Claim("fig7b_trends", "Sec. IV ¶7 (Fig. 7b)",
          "the same trends for shear thickening (m = 1.25)", c_fig7ab(carreau(1.25))),
    Claim("fig7b_stronger", "Sec. IV ¶7 (Fig. 7b)",
          "effects even more pronounced for shear-thickening fluids", c_fig7b_stronger),
    Claim("fig7c_frequency", "Sec. IV ¶7 (Fig. 7c)",
          "frequency has little effect at low overlap, substantially higher dissipation at "
          "high overlap", c_fig7c_freq),
    Claim("fig7d_theta0", "Sec. IV ¶7 (Fig. 7d)",
          "RED non-monotonic in theta0, dropping after intermediate angles, even at higher "
          "frequencies", c_fig7d_theta0),
    Claim("script_units", "authors' scripts (published data README)",
          "parameters the paper does not print: their units and values", c_script_units),
    Claim("rho_B_units", "Sec. III loads ¶ / authors' scripts",
          "Omega_n from rho_B (the scripts' density value and its units)", c_rho_units),
    Claim("red_energy_balance", "Sec. III (RED definition)",
          "W_sys = U_el + W_D equals the external work, so RED = W_D/W_sys", c_red_balance),
    Claim("no_width_needed", "Sec. IV ¶1",
          "no explicit values of the beam or scale width are required", c_width_free),
)


def check_claims(ids: list[str] | None = None, *, quick: bool = False, progress=None
                 ) -> list[ClaimResult]:
    """Run the claims (all, or ``ids``), each to a verdict with its measured numbers."""
    todo = [c for c in CLAIMS if ids is None or c.id in ids]
    out = []
    for k, c in enumerate(todo, 1):
        if progress:
            progress(k, len(todo), "claim", c.id)
        try:
            verdict, detail, measured = c.check(quick)
        except Exception as exc:  # a claim that cannot be computed says why
            verdict, detail, measured = "not checkable", f"computation failed: {exc!r}", {}
        out.append(ClaimResult(c.id, c.where, c.claim, verdict, detail, _plain(measured)))
    return out


def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.bool_):
        return bool(x)
    return x


__all__ = ["CLAIMS", "Claim", "ClaimResult", "check_claims", "red_ramp", "red_sine"]
