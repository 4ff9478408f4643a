"""Every panel of Figs. 2–7 regenerated from a scene in ``scenes/``, beside the published data.

A panel file holds ``[panel]`` (what is plotted, the series, the published file and its
columns) and ``[scene]`` (a scene for :func:`scalebeam_sym.scene.scene.load_scene`).  Values come
from the scene API: ``Scene.resolve`` with array overrides gives the groups of every grid
point, and :mod:`scalebeam_sym.numerics.energy` integrates the energies (adaptive, error
estimates attached).  Curves are generated functions evaluated pointwise.

For each panel the largest deviation from the published numbers is compared with the
published method's own numerical error, *computed*:

* RED (integrated) — the authors' trapezoid rule on 100 (ramp) / 200 (sine) uniform points
  with MATLAB's heaviside(0) = 0.5, ported in ``numerics.published.published_trapezoid_red``; its
  error is |trapezoid − adaptive quadrature| at each point.  The replica's distance from the
  published numbers shows whether the inputs are the authors'.
* pointwise curves (ṙ̄/ψ̇, M̄) — the first-order rounding error of a double-precision
  evaluation, ε·(Σ|x ∂f/∂x| + |f|), with the derivatives taken by central differences.
"""
from __future__ import annotations

import csv
import io
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from scalebeam_sym.evaluators import registry
from scalebeam_sym.evaluators.backends import get_backend
from scalebeam_sym.results.transaction import atomic_write
from scalebeam_sym.numerics import energy as en
from scalebeam_sym.loads.published import published_red
from scalebeam_sym.package_files import package_file
from scalebeam_sym.scene.scene import load_scene

EPS = np.finfo(float).eps
#: published ψ̄ = ψ/3.1416 (the authors' π)
PI_PUBLISHED = 3.1416


def _pkg_file(*parts: str) -> Path:
    return package_file("paper_check", *parts)


def panel_ids() -> list[str]:
    """The panels with a scene file, in figure order."""
    names = [p.name[:-5] for p in _pkg_file("scenes").iterdir() if p.name.endswith(".toml")]
    return sorted(names, key=lambda s: (int(s[3]), s))


def load_panel(panel_id: str) -> dict:
    with _pkg_file("scenes", f"{panel_id}.toml").open("rb") as fh:
        spec = tomllib.load(fh)
    spec["id"] = panel_id
    return spec


def read_csv(name: str) -> list[list[str]]:
    """A published CSV as rows of strings (empty cells kept)."""
    with _pkg_file("published_data", name).open("r", encoding="utf-8") as fh:
        return list(csv.reader(fh))


def _col(rows, j: int, start: int = 0) -> np.ndarray:
    """Column j (1-based) as floats, NaN where the cell is empty or missing."""
    out = []
    for r in rows[start:]:
        v = r[j - 1].strip() if len(r) >= j else ""
        out.append(float(v) if v else np.nan)
    return np.asarray(out)


def _col_quantum(rows, j: int, start: int = 0) -> np.ndarray:
    """Half a unit in the last printed digit of each cell of column j (the file's own
    rounding: some cells carry 15 significant digits, others 17)."""
    out = []
    for r in rows[start:]:
        v = r[j - 1].strip() if len(r) >= j else ""
        if not v:
            out.append(np.nan)
            continue
        mant, _, ex = v.upper().partition("E")
        digits = mant.replace("-", "").replace("+", "")
        if "." not in digits:
            out.append(0.0)  # an integer cell (e.g. the initial 0) is exact
            continue
        decimals = len(digits.split(".")[1])
        out.append(0.5 * 10.0 ** (-decimals + (int(ex) if ex else 0)))
    return np.asarray(out)


@dataclass
class Series:
    label: str
    x: np.ndarray
    y: np.ndarray
    published: np.ndarray | None = None
    #: the published method re-run on our inputs (RED panels)
    replica: np.ndarray | None = None
    #: estimated numerical error of the published method at each point
    method_error: np.ndarray | None = None
    #: our own error estimate (quadrature) at each point
    error: np.ndarray | None = None
    #: a guess at what an unlabelled published curve is: reported, not part of the verdict
    candidate: bool = False


@dataclass
class PanelResult:
    id: str
    title: str
    quantity: str
    x_label: str
    y_label: str
    series: list[Series] = field(default_factory=list)
    #: maps: (x grid, y grid, computed z[y, x], published z or None, replica or None,
    #: method error or None)
    grid: tuple | None = None
    log: bool = False
    #: "rounding" (pointwise curves) or "quadrature" (integrated RED)
    error_kind: str = "quadrature"
    notes: list[str] = field(default_factory=list)
    png: str | None = None
    csv: str | None = None

    # ---------------------------------------------------------------- summary numbers
    def _pairs(self):
        if self.grid is not None:
            gx, gy, z, pub, rep, err = self.grid
            if pub is not None:
                yield z.ravel(), pub.ravel(), None if rep is None else rep.ravel(), \
                    None if err is None else err.ravel()
            return
        for s in self.series:
            if s.published is not None and not s.candidate:
                yield s.y, s.published, s.replica, s.method_error

    def deviation(self) -> dict[str, Any]:
        """Largest |computed − published|, relative, and the ratio to the method's error."""
        worst_abs, worst_rel, ratio, rep_dev, err_max = 0.0, 0.0, 0.0, None, 0.0
        n = 0
        for y, pub, rep, err in self._pairs():
            ok = np.isfinite(y) & np.isfinite(pub)
            if not ok.any():
                continue
            n += int(ok.sum())
            d = np.abs(y[ok] - pub[ok])
            worst_abs = max(worst_abs, float(d.max()))
            # relative to the series' magnitude: pointwise ratios blow up at zero crossings
            scale = max(float(np.max(np.abs(pub[ok]))), 1e-300)
            worst_rel = max(worst_rel, float(d.max()) / scale)
            if err is not None:
                e = err[ok]
                err_max = max(err_max, float(e.max()))
                if self.error_kind == "rounding":
                    # rounding errors scatter from point to point: compare the series'
                    # largest deviation with its largest measured evaluation error
                    r = np.array([0.0 if d.max() == 0 else d.max() / e.max()])
                else:
                    with np.errstate(divide="ignore", invalid="ignore"):
                        r = np.where(d == 0, 0.0, d / e)
                ratio = max(ratio, float(np.nanmax(r)))
            if rep is not None:
                rd = float(np.nanmax(np.abs(rep[ok] - pub[ok])))
                rep_dev = rd if rep_dev is None else max(rep_dev, rd)
        return {"points": n, "max_abs_dev": worst_abs, "max_rel_dev": worst_rel,
                "max_method_error": err_max, "max_dev_over_method_error": ratio,
                "replica_max_abs_dev": rep_dev}

    def verdict(self) -> tuple[str, str]:
        """('agrees' | 'disagrees' | 'not checkable', text with the numbers)."""
        dv = self.deviation()
        if dv["points"] == 0:
            return "not checkable", "no published data for this panel: computed only"
        within = dv["max_dev_over_method_error"] <= WITHIN_FACTOR
        text = (f"largest deviation {dv['max_abs_dev']:.3g} (relative {dv['max_rel_dev']:.3g}) "
                f"over {dv['points']} points; published method's own error up to "
                f"{dv['max_method_error']:.3g}; worst deviation/error = "
                f"{dv['max_dev_over_method_error']:.3g}")
        if dv["replica_max_abs_dev"] is not None:
            text += (f"; the published method re-run on these inputs matches the published "
                     f"numbers to {dv['replica_max_abs_dev']:.3g}")
        return ("agrees" if within else "disagrees"), \
            text + (" — within the method's error" if within else " — outside it")


#: a deviation counts as within the published method's error when it is at most this many
#: times the computed error at the same point (2: two independent evaluations, each
#: with at most the estimated error, can differ by twice that)
WITHIN_FACTOR = 2.0


# ------------------------------------------------------------------------ evaluation
def _series_overrides(entry: dict) -> tuple[str, dict, bool]:
    ov = {k: v for k, v in entry.items() if k not in ("label", "dry", "candidate")}
    return entry["label"], ov, bool(entry.get("dry", False))


def _scene(spec: dict, dry: bool = False, extra: dict | None = None):
    raw = dict(spec["scene"])
    if dry:
        raw = dict(raw)
        raw["effects"] = ["bending", "scales"]
        raw.pop("fluid", None)
    if extra:
        raw.update(extra)
    return load_scene(raw)


def _mbar(be, v: dict, psi, psidot, scene):
    """M̄ of the scene's composition by its fused generated evaluator."""
    name, args = _mbar_call(v, psi, psidot, scene)
    return registry.call(be, name, args)


def _naive_double(name: str):
    """The unrewritten model expression of a generated function, lambdified in float64:
    how a script that types the printed formula evaluates it."""
    import sympy as sp

    from scalebeam_sym.evaluators import reference as R

    syms = [sp.Symbol(a) for a in R.arguments(name)]
    expr = R.expressions(name)[0]
    subs = {s: sp.Symbol(s.name) for s in expr.free_symbols}
    return sp.lambdify(syms, expr.xreplace(subs), modules="numpy")


def _double_error(name: str, values: dict, ours: np.ndarray) -> np.ndarray:
    """Measured double-precision evaluation error at the panel's points: the larger of
    |generated − exact| and |naive printed formula − exact| (exact: 50-digit mpmath);
    the function's arguments are taken from ``values`` by name."""
    from scalebeam_sym.evaluators import reference as R

    arrs = np.broadcast_arrays(*[np.asarray(values[a], float) for a in R.arguments(name)])
    exact = R.reference_array(name, *arrs)
    with np.errstate(all="ignore"):
        naive = np.asarray(_naive_double(name)(*arrs), float)
    return np.abs(ours - exact) + np.abs(np.broadcast_to(naive, exact.shape) - exact)


def _authors_psi(xb: np.ndarray, psi_end: float, scale: float) -> tuple[np.ndarray, bool]:
    """The authors' ψ grid, linspace(0, ψ_end, n), when it reproduces the published ψ̄ to
    rounding (then ψ is theirs bit for bit, not ψ̄·3.1416 with an extra rounding)."""
    grid = np.linspace(0.0, psi_end, xb.size)
    if np.max(np.abs(grid / scale - xb)) <= 1e-14 * np.max(np.abs(xb)):
        return grid, True
    return xb * scale, False


def _mbar_call(v: dict, psi, psidot, scene) -> tuple[str, dict]:
    """(fused M̄ function of the scene's effects, the values it takes its arguments from)."""
    name = registry.composition_function(scene.model_effects)
    if name is None:
        raise ValueError(f"no fused M̄ evaluator for {scene.model_effects}")
    return name, {**v, "psi": psi, "psidot": psidot}


def unit_system_input_errors(v: dict) -> dict[str, float]:
    """Relative differences of the groups computed in SI and in the scripts' mm–MPa–s
    units (double precision): how far the authors' inputs can sit from ours."""
    from scalebeam_sym.numerics.paths import natural_frequency

    be = get_backend("numpy")
    eta = float(np.ravel(v["eta"])[0])
    mm = {"d": 5.0, "L": 1.0, "D": 0.1, "H": 5.0, "E_B": 0.34, "mu0": 1e-6}
    out = {}
    K_s, tau_f = (registry.groups()[g].function for g in ("K_s", "tau_f"))
    k_si = float(registry.call(be, K_s, v))
    k_mm = float(registry.call(be, K_s, v, **mm))
    out["K_s"] = abs(k_si - k_mm) / k_si
    if "mu0" in v:
        si = {"eta": eta, "E_B": 0.34e6, "mu0": 1.0, "alpha_L": 0.01, "delta_L": 2e-4}
        t_si = float(registry.call(be, tau_f, v, **si))
        t_mm = float(registry.call(be, tau_f, v, **{**si, **mm, "delta_L": 1e-3 / 5.0}))
        out["tau_f"] = abs(t_si - t_mm) / t_si
    om_si = float(natural_frequency(0.34e6, 5e-3, 854e3, 64e-3))
    om_mm = float(natural_frequency(0.34, 5.0, 854e-9, 64.0))
    out["omega"] = abs(om_si - om_mm) / om_si
    return {k: max(val, EPS) for k, val in out.items()}


def _rounding_error(f: Callable[..., np.ndarray], args: list[np.ndarray], n_groups: int = 0,
                    rel: list[float] | None = None) -> np.ndarray:
    """Σ δ_i |x_i ∂f/∂x_i| over the given inputs (δ_i = ε unless ``rel`` says): the effect
    of the inputs' rounding (ψ is rebuilt from the published ψ̄, so it differs from the
    authors' ψ by an ulp; groups differ by their unit-system rounding)."""
    rel = rel or [EPS] * len(args)
    total = np.zeros(np.shape(np.asarray(f(*args), float)))
    for i, x in enumerate(args):
        x = np.asarray(x, float)
        h = 1e-6 * np.maximum(np.abs(x), 1e-3)
        up = list(args)
        dn = list(args)
        up[i], dn[i] = x + h, x - h
        with np.errstate(invalid="ignore"):
            der = (np.asarray(f(*up), float) - np.asarray(f(*dn), float)) / (2 * h)
        total = total + rel[i] * np.abs(x * np.nan_to_num(der))
    return total


def _pointwise_panel(spec: dict):
    """What every pointwise panel starts from: backend, panel spec, its published data
    table, and an empty result whose error budget is rounding (no discretisation)."""
    p, data = spec["panel"], spec["panel"]["data"]
    res = PanelResult(spec["id"], p["title"], p["quantity"], p["x_label"], p["y_label"])
    res.error_kind = "rounding"
    return get_backend("numpy"), p, data, read_csv(data["file"]), res


def _published_columns(rows, cx: int, cy: int, need_y: bool = True):
    """x, y and their printed quanta from two published columns, on the rows with a
    finite x (and y, when ``need_y``)."""
    x, y = _col(rows, cx), _col(rows, cy)
    qx, qy = _col_quantum(rows, cx), _col_quantum(rows, cy)
    ok = np.isfinite(x) & (np.isfinite(y) if need_y else True)
    return x[ok], y[ok], qx[ok], qy[ok]


def _thinned(quick: bool, *arrays):
    """Every fifth sample for --quick (after the authors' grid is recognised on all)."""
    return tuple(a[::5] for a in arrays) if quick else arrays


def _panel_drbar(spec: dict, quick: bool) -> PanelResult:
    be, p, data, rows, res = _pointwise_panel(spec)
    scale = data.get("x_scale", 1.0)
    for entry, (cx, cy) in zip(p["series"], data["columns"]):
        label, ov, _ = _series_overrides(entry)
        v = _scene(spec).resolve(ov)
        xb, pub, _, q = _published_columns(rows, cx, cy, need_y=False)
        psi, exact_grid = _authors_psi(xb, 0.9 / v["eta"], scale)
        xb, pub, psi, q = _thinned(quick, xb, pub, psi, q)
        y = registry.call(be, "drbar_dpsi", v, psi=psi)
        err = _double_error("drbar_dpsi", {**v, "psi": psi}, y) + q
        if not exact_grid:
            err = err + _rounding_error(lambda a: registry.call(be, "drbar_dpsi", v, psi=a),
                                        [psi], 0)
        res.series.append(Series(label, xb, y, pub, None, err))
    res.notes.append("rdot_bar/psidot = rbar'(psi) (the ramp's psidot cancels); psi = "
                     "psi_bar * 3.1416 as published")
    return res


def _panel_mbar_ramp(spec: dict, quick: bool) -> PanelResult:
    be, p, data, rows, res = _pointwise_panel(spec)
    scale = data.get("x_scale", 1.0)
    for entry, (cx, cy) in zip(p["series"], data["columns"]):
        label, ov, _ = _series_overrides(entry)
        scene = _scene(spec)
        v = scene.resolve(ov)
        xb, pub, _, q = _published_columns(rows, cx, cy)
        psi, exact_grid = _authors_psi(xb, v["psi_end"], scale)
        xb, pub, psi, q = _thinned(quick, xb, pub, psi, q)
        pd = v["psidot"]
        y = _mbar(be, v, psi, pd, scene)
        dl = unit_system_input_errors(v)

        def fm(a, ks, tf, v=v, pd=pd):
            return _mbar(be, {**v, "K_s": ks, "tau_f": tf}, a, pd, scene)
        err = _rounding_error(fm, [psi, np.full_like(psi, v["K_s"]),
                                   np.full_like(psi, v["tau_f"])], 0,
                              [0.0 if exact_grid else EPS, dl["K_s"], dl["tau_f"]]) + \
            _double_error(*_mbar_call(v, psi, pd, scene), y) + q
        res.series.append(Series(label, xb, y, pub, None, err))
    res.notes.append("Carreau with the physical sliding rate rdot = l psidot rbar' "
                     "(tau_c = Lambda eta/delta_L); m = 1 is the Newtonian film")
    return res


def _panel_mbar_sine(spec: dict, quick: bool) -> PanelResult:
    be, p, data, rows, res = _pointwise_panel(spec)
    for entry, (ct, cy) in zip(p["series"], data["columns"]):
        label, ov, dry = _series_overrides(entry)
        scene = _scene(spec, dry=dry)
        v = scene.resolve(ov)
        t, pub, qt, q = _thinned(quick, *_published_columns(rows, ct, cy))
        A, om = v["amplitude"], v["omega"]
        fluid = scene if scene.dissipates else None

        def f(tt, A=A, om=om, v=v, scene=scene, ks=None, tf=None):
            vv = {**v, "K_s": v["K_s"] if ks is None else ks,
                  "tau_f": v.get("tau_f") if tf is None else tf}
            return _mbar(be, vv, A * np.sin(om * tt), A * om * np.cos(om * tt), scene)
        y = f(t)
        dl = unit_system_input_errors(v)
        ins = [t, np.full_like(t, om), np.full_like(t, v["K_s"])]
        # t is read from the file: its printed digits are the input's rounding
        rel = [np.max(qt / np.maximum(np.abs(t), 1e-300)) + EPS, dl["omega"], dl["K_s"]]
        if fluid is not None:
            ins.append(np.full_like(t, v["tau_f"]))
            rel.append(dl.get("tau_f", EPS))
        err = _rounding_error(lambda tt, o, ks, *tf: f(tt, om=o, ks=ks, tf=tf[0] if tf else
                                                       None), ins, 0, rel) + _double_error(
            *_mbar_call(v, A * np.sin(om * t), A * om * np.cos(om * t), scene), y) + q
        res.series.append(Series(label, t / v["T_n"], y, pub, None, err,
                                 candidate=bool(entry.get("candidate", False))))
        if entry.get("candidate"):
            res.notes.append(f"{label}: the file's curve is not identified by the README; "
                             f"largest deviation from this guess "
                             f"{float(np.nanmax(np.abs(y - pub))):.3g} (not part of the "
                             "verdict)")
    for (ct, cy), entry in zip(data.get("inset_columns", []), p["series"]):
        label, ov, _ = _series_overrides(entry)
        v = _scene(spec).resolve(ov)
        t, pub = _col(rows, ct), _col(rows, cy)
        qt, q = _col_quantum(rows, ct), _col_quantum(rows, cy)
        ok = np.isfinite(t) & np.isfinite(pub)
        t, pub, qt, q = t[ok], pub[ok], qt[ok], q[ok]
        if quick:
            t, pub, qt, q = t[::5], pub[::5], qt[::5], q[::5]
        y = v["amplitude"] * np.sin(v["omega"] * t) / PI_PUBLISHED
        dl = unit_system_input_errors(v)
        err = _rounding_error(lambda tt, o: v["amplitude"] * np.sin(o * tt) / PI_PUBLISHED,
                              [t, np.full_like(t, v["omega"])], 0,
                              [np.max(qt / np.maximum(np.abs(t), 1e-300)) + EPS,
                               dl["omega"]]) + 2 * EPS * np.abs(y) + q
        res.series.append(Series("inset psi_bar: " + label, t / v["T_n"], y, pub, None, err))
    v0 = _scene(spec).resolve({})
    for (ct, _), ctn in zip(data["columns"], data.get("t_over_Tn_columns", [])):
        t, tn = _col(rows, ct), _col(rows, ctn)
        ok = np.isfinite(t) & np.isfinite(tn) & (tn > 0)
        implied = float(np.median(t[ok] / tn[ok]))
        res.notes.append(f"the file's t/T_n column {ctn} divides t by {implied:.10g} s "
                         f"(T_n = {v0['T_n']:.10g} s)")
    res.notes.append(f"Omega_n = {v0['omega_n']:.6g} rad/s, T_n = {v0['T_n']:.6g} s from "
                     f"rho_B = {v0['rho_B']:g} kg/m^3 (the scripts' value); t from column 1 "
                     "of the published file")
    return res


def _red_ramp(scene, v: dict, rtol: float = 1e-10):
    e = en.ramp(scene.model_effects, v, v["psi_end"], rtol=rtol)
    rep = published_red(scene.model_effects, v, kind="ramp", end=v["psi_end"])
    return np.asarray(e.RED), np.asarray(e.RED_error), np.asarray(rep)


def _red_sine(scene, v: dict, rtol: float = 1e-10):
    e = en.sine(scene.model_effects, v, v["amplitude"], v["omega"], rtol=rtol)
    rep = published_red(scene.model_effects, v, kind="sine", end=v["amplitude"],
                        omega=v["omega"])
    return np.asarray(e.RED_quarter), np.asarray(e.RED_quarter_error), np.asarray(rep)


def _panel_red_ramp(spec: dict, quick: bool) -> PanelResult:
    p, data = spec["panel"], spec["panel"]["data"]
    rows = read_csv(data["file"])
    start = data.get("header_rows", 0)
    res = PanelResult(spec["id"], p["title"], p["quantity"], p["x_label"], p["y_label"],
                      log=p.get("log", False))
    x_all = _col(rows, data["x_column"], start)
    for entry, cy in zip(p["series"], data["columns"]):
        label, ov, _ = _series_overrides(entry)
        pub = _col(rows, cy, start)
        ok = np.isfinite(x_all) & np.isfinite(pub)
        x, pub = x_all[ok], pub[ok]
        if quick:
            x, pub = x[::3], pub[::3]
        scene = _scene(spec)
        v = scene.resolve({**ov, p["x"]: x})
        red, err, rep = _red_ramp(scene, v)
        res.series.append(Series(label, x, red, pub, rep, np.abs(rep - red), err))
    res.notes.append("RED = W_D/(U_el + W_D) by adaptive quadrature from engagement "
                     "(rtol 1e-10); published method: trapezoid on 100 uniform points, "
                     "heaviside(0) = 0.5")
    return res


def _grid_spec(g: dict, quick: bool) -> np.ndarray:
    n = g["points"] if not quick else max(4, g["points"] // 5)
    return np.logspace(math.log10(g["log_from"]), math.log10(g["log_to"]), n)


def _panel_red_map(spec: dict, quick: bool) -> PanelResult:
    p = spec["panel"]
    data = p.get("data")
    sine = p["quantity"] == "red_map_sine"
    res = PanelResult(spec["id"], p["title"], p["quantity"], p["x_label"], p["y_label"],
                      log=p.get("log", False))
    pub = None
    if data:
        rows = read_csv(data["file"])
        gx = np.array([float(c) for c in rows[0][1:] if c.strip()])
        gy = _col(rows, 1, 1)
        keep = np.isfinite(gy)
        gy = gy[keep]
        pub = np.array([[float(c) if c.strip() else np.nan for c in r[1:1 + gx.size]]
                        for r, k in zip(rows[1:], keep) if k])
        gy = gy * data.get("y_scale", 1.0)
        gx = gx * data.get("x_scale", 1.0)
        if quick:
            ix, iy = slice(None, None, 6), slice(None, None, 3)
            gx, gy, pub = gx[ix], gy[iy], pub[iy][:, ix]
    else:
        gx, gy = _grid_spec(p["x_grid"], quick), _grid_spec(p["y_grid"], quick)
    X, Y = np.meshgrid(gx, gy)
    scene = _scene(spec)
    v = scene.resolve({p["x"]: X, p["y"]: Y})
    red, err, rep = (_red_sine if sine else _red_ramp)(scene, v)
    ys = p.get("y_display_scale", 1.0)
    res.grid = (gx, gy * ys, red, pub, rep, np.abs(rep - red))
    res.notes.append(("RED over the first loading quarter (t in [0, T/4]); published "
                      "method: trapezoid on 200 uniform times") if sine else
                     "RED of the ramp to 0.9/eta; published method: trapezoid on 100 points")
    return res


_BUILDERS = {"drbar": _panel_drbar, "mbar_ramp": _panel_mbar_ramp,
             "mbar_sine": _panel_mbar_sine, "red_ramp": _panel_red_ramp,
             "red_map_ramp": _panel_red_map, "red_map_sine": _panel_red_map}


def compute_panel(panel_id: str, quick: bool = False) -> PanelResult:
    """Regenerate one panel (``quick``: reduced grids)."""
    spec = load_panel(panel_id)
    res = _BUILDERS[spec["panel"]["quantity"]](spec, quick)
    res.notes.extend(spec["panel"].get("notes", []))
    return res


# ------------------------------------------------------------------------ output
def panel_csv(res: PanelResult) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    if res.grid is not None:
        gx, gy, z, pub, rep, err = res.grid
        w.writerow(["x", "y", "computed", "published", "published_method_replica",
                    "published_method_error"])
        for i, yv in enumerate(gy):
            for j, xv in enumerate(gx):
                w.writerow([repr(float(xv)), repr(float(yv)), repr(float(z[i, j])),
                            "" if pub is None else repr(float(pub[i, j])),
                            "" if rep is None else repr(float(rep[i, j])),
                            "" if err is None else repr(float(err[i, j]))])
        return buf.getvalue()
    w.writerow(["series", "x", "computed", "published", "published_method_replica",
                "published_method_error"])
    for s in res.series:
        for k in range(len(s.x)):
            def cell(a):
                return "" if a is None or not np.isfinite(a[k]) else repr(float(a[k]))
            w.writerow([s.label, repr(float(s.x[k])), repr(float(s.y[k])), cell(s.published),
                        cell(s.replica), cell(s.method_error)])
    return buf.getvalue()


def panel_png(res: PanelResult, dpi: int = 110) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.2, 4.6))
    FigureCanvasAgg(fig)
    if res.grid is not None:
        gx, gy, z, pub, rep, err = res.grid
        ax = fig.add_subplot(1, 1, 1)
        cs = ax.contourf(gx, gy, z, levels=20, cmap="viridis")
        fig.colorbar(cs, ax=ax, label="RED (computed)")
        if pub is not None:
            lv = np.linspace(np.nanmin(pub), np.nanmax(pub), 8)[1:-1]
            ax.contour(gx, gy, pub, levels=lv, colors="w", linewidths=1.2, linestyles="--")
            c3 = ax.contour(gx, gy, z, levels=lv, colors="k", linewidths=0.8)
            ax.clabel(c3, fmt="%.2g", fontsize=7)
            ax.plot([], [], "w--", label="published (same levels)")
            ax.plot([], [], "k-", label="computed")
            ax.legend(loc="lower right", fontsize=7, facecolor="0.6")
        if res.log:
            ax.set_xscale("log")
            ax.set_yscale("log")
    else:
        main = [s for s in res.series if not s.label.startswith("inset")]
        inset = [s for s in res.series if s.label.startswith("inset")]
        if inset:
            fig.set_size_inches(7.2, 6.2)
            ax = fig.add_subplot(4, 1, (1, 3))
            ax2 = fig.add_subplot(4, 1, 4, sharex=ax)
        else:
            ax = fig.add_subplot(1, 1, 1)
        colors = [f"C{i}" for i in range(10)]
        for group, axis in ((main, ax), (inset, ax2 if inset else None)):
            for i, s in enumerate(group):
                c = colors[i % 10]
                axis.plot(s.x, s.y, "-", color=c, lw=1.5, label=s.label + " (computed)")
                if s.published is not None:
                    axis.plot(s.x, s.published, "o", color=c, ms=3, mfc="none",
                              label="published" if i == 0 else None)
        if inset:
            ax2.set_ylabel("psi_bar (inset)")
            ax2.set_xlabel(res.x_label)
            ax2.grid(alpha=0.3)
            ax2.legend(fontsize=6, ncol=2)
        if res.log:
            ax.set_xscale("log")
            ax.set_yscale("log")
        ax.legend(fontsize=6, ncol=2)
        ax.grid(alpha=0.3)
    ax.set_xlabel(res.x_label)
    ax.set_ylabel(res.y_label)
    ax.set_title(res.title, fontsize=9)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return buf.getvalue()


def write_panel(res: PanelResult, out_dir: Path, write=atomic_write) -> None:
    """PNG and CSV of a panel, written atomically into ``out_dir`` (``write(path, data)``:
    e.g. an output transaction's, to join the files of a whole command)."""
    out_dir = Path(out_dir)
    png, csv_path = out_dir / f"{res.id}.png", out_dir / f"{res.id}.csv"
    write(png, panel_png(res))
    write(csv_path, panel_csv(res))
    res.png, res.csv = png.name, csv_path.name


__all__ = ["panel_ids", "load_panel", "compute_panel", "write_panel", "panel_png",
           "panel_csv", "PanelResult", "Series", "read_csv", "WITHIN_FACTOR"]
