"""Damping mechanisms side by side: loss factor against frequency and amplitude.

A *comparison set* is a TOML file (the built-in ``scenes/compare/set.toml``) listing
mechanisms, each a sine scene with a label, and the two axes::

    omega_ratio = [1e-3, 1e3, 61]    # log axis at the scene's amplitude
    amplitude = [0.005, 0.18, 36]    # linear axis (rad) at Omega = Omega_n
    reference = "film, m = 1"
    [[mechanism]]
    label = "..."; scene = "path.toml" (relative to the set); match = "KEY" (optional)

A mechanism with ``match`` has that numeric scene key set so that its loss factor at
Ω = Ω_n (and the scene's amplitude) equals the reference mechanism's, by a secant
iteration in log–log (one step when the loss factor is proportional to the key).  The
measured statements (:func:`statements`) come from the curves: the local exponents
d ln η/d ln Ω at both ends of the frequency axis, the change of η over the amplitude
axis, and the share of W_cycle dissipated by engaged effects, which act only on the
positive half-cycle where the scales touch.  Nothing here names an effect.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..sweeps.driver import sweep
from ..package_files import package_file
from ..evaluators.registry import effects as registry_effects
from ..scene.scene import Scene, SceneError, load_scene
from ..results.summary import Summary, capped, number, pandas, span


@dataclass
class Mechanism:
    """One mechanism's curves."""

    label: str
    scene: Scene = field(repr=False)
    overrides: dict[str, float]
    # the curves stay out of the repr (the comparison's to_dataframe() has them)
    omega_ratio: np.ndarray = field(repr=False)
    loss_factor_omega: np.ndarray = field(repr=False)
    tan_delta_omega: np.ndarray = field(repr=False)
    amplitude: np.ndarray = field(repr=False)
    loss_factor_amplitude: np.ndarray = field(repr=False)
    #: loss factor at Ω = Ω_n and the scene's amplitude, and W_cycle's engaged share there
    loss_factor_at_n: float = math.nan
    engaged_share: float = math.nan
    converged: bool = True


@dataclass(repr=False)
class Comparison(Summary):
    reference: str
    mechanisms: list[Mechanism] = field(default_factory=list)

    def to_dataframe(self):
        """The comparison's table, one row per mechanism and point of an axis: columns
        ``mechanism``, ``axis`` ("omega_ratio" or "amplitude"), ``x``, ``loss_factor``
        and ``tan_delta`` (NaN on the amplitude axis, which does not have it), as a
        ``pandas.DataFrame`` (needs pandas)."""
        pd = pandas()
        frames = []
        for m in self.mechanisms:
            for axis, x, eta, tan in (
                    ("omega_ratio", m.omega_ratio, m.loss_factor_omega, m.tan_delta_omega),
                    ("amplitude", m.amplitude, m.loss_factor_amplitude,
                     np.full(len(m.amplitude), np.nan))):
                frames.append(pd.DataFrame({"mechanism": m.label, "axis": axis,
                                            "x": np.asarray(x, float),
                                            "loss_factor": np.asarray(eta, float),
                                            "tan_delta": np.asarray(tan, float)}))
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(
            columns=["mechanism", "axis", "x", "loss_factor", "tan_delta"])

    def _summary(self):
        rows = capped([(m.label, f"loss factor {number(m.loss_factor_at_n)} at Omega_n"
                                 + ("" if m.converged else ", not converged"))
                       for m in self.mechanisms], 8)
        if self.mechanisms:
            m = self.mechanisms[0]
            rows += [("omega_ratio", span(m.omega_ratio)), ("amplitude", span(m.amplitude, "rad"))]
        rows.append(("converged", str(all(m.converged for m in self.mechanisms))))
        return f"{len(self.mechanisms)} mechanisms, reference {self.reference}", rows

    def by_label(self, label: str) -> Mechanism:
        return next(m for m in self.mechanisms if m.label == label)

    def to_dict(self) -> dict[str, Any]:
        from ..results.result import jsonable

        return jsonable({"reference": self.reference, "mechanisms": [
            {"label": m.label, "scene": m.scene.name, "set": m.overrides,
             "loss_factor_at_omega_n": m.loss_factor_at_n, "engaged_share": m.engaged_share,
             "omega_ratio": m.omega_ratio, "loss_factor_vs_omega": m.loss_factor_omega,
             "tan_delta_vs_omega": m.tan_delta_omega, "amplitude": m.amplitude,
             "loss_factor_vs_amplitude": m.loss_factor_amplitude,
             "converged": m.converged} for m in self.mechanisms],
            "statements": statements(self)})


def default_set_path() -> Path:
    return package_file("scalebeam_sym", "scenes", "compare", "set.toml")


def _axis(raw: dict, key: str, log: bool) -> np.ndarray:
    v = raw.get(key)
    if not (isinstance(v, list) and len(v) == 3 and all(isinstance(x, (int, float))
                                                        for x in v)):
        raise SceneError(f"{key} = {v!r} is not valid: expected [START, STOP, N]")
    a, b, n = float(v[0]), float(v[1]), int(v[2])
    if n < 2 or not (a > 0 and b > a):
        raise SceneError(f"{key} = {v!r} is out of range: valid 0 < START < STOP, N >= 2")
    return np.geomspace(a, b, n) if log else np.linspace(a, b, n)


def _point(scene: Scene, overrides: dict[str, float],
           backend: str = "numpy") -> dict[str, np.ndarray]:
    res = sweep(scene, {"omega_ratio": [1.0], **{k: [v] for k, v in overrides.items()}},
                backend=backend)
    return {k: np.asarray(v).reshape(-1)[0] for k, v in res.results.items()}


def _match(scene: Scene, key: str, target: float, backend: str) -> float:
    """The value of ``key`` giving loss factor ``target`` at Ω = Ω_n (secant in log–log,
    from the scene's own value)."""
    x0 = float(scene.resolve()[key])
    x1 = 2 * x0
    y0 = float(_point(scene, {key: x0}, backend)["loss_factor"])
    for _ in range(40):
        y1 = float(_point(scene, {key: x1}, backend)["loss_factor"])
        if abs(y1 / target - 1) < 1e-13:
            return x1
        slope = math.log(y1 / y0) / math.log(x1 / x0)
        x0, y0 = x1, y1
        x1 = x1 * (target / y1) ** (1 / slope)
    raise SceneError(f"match = {key!r}: the loss factor does not reach {target:g} "
                     "(no value of the key found)")


def _engaged_share(scene: Scene, point: dict) -> float:
    reg = registry_effects()
    W = float(point.get("W_cycle", 0.0))
    if W == 0:
        return math.nan
    engaged = sum(float(point.get(f"W_cycle_{reg[n].label}", 0.0))
                  for n in scene.model_effects if reg[n].dissipated and reg[n].engaged_only)
    return engaged / W


def compare(path: str | Path | None = None, backend: str = "auto") -> Comparison:
    """Evaluate a comparison set (default: the built-in one) with ``backend`` ("auto": C
    when it can be had, as every command and the rest of the Python API).

    Units: the loss factors are dimensionless, the frequency axis is Ω/Ω_n
    (dimensionless), the amplitude axis is in rad, and a matched key is in its scene
    key's SI unit (``tau_B`` in s).

    >>> c = compare(backend="numpy")
    >>> [(m.label, round(m.loss_factor_at_n, 5)) for m in c.mechanisms][:2]
    [('film, m = 0.75', 0.0027), ('film, m = 1', 0.01003)]
    >>> matched = c.mechanisms[-1]   # its tau_B (in s) set to match the reference
    >>> list(matched.overrides), round(matched.loss_factor_at_n
    ...                                / c.by_label(c.reference).loss_factor_at_n, 9)
    (['tau_B'], 1.0)
    """
    from ..evaluators.backends import backend_name

    backend = backend_name(backend)  # resolved once, for every sweep of the set
    path = Path(path) if path is not None else default_set_path()
    if not path.is_file():
        raise SceneError(f"comparison set {str(path)!r} not found")
    try:
        raw = tomllib.loads(path.read_text("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"comparison set {path.name!r} is not valid TOML: {exc}") from None
    om = _axis(raw, "omega_ratio", log=True)
    amp = _axis(raw, "amplitude", log=False)
    mechs = raw.get("mechanism") or []
    labels = [m.get("label") for m in mechs]
    ref = raw.get("reference")
    if ref not in labels:
        raise SceneError(f"reference = {ref!r} is not valid: expected one of "
                         f"{', '.join(repr(x) for x in labels)}")
    out = Comparison(ref)
    # the reference first: the matched mechanisms need its loss factor
    order = sorted(mechs, key=lambda m: m.get("label") != ref)
    target = math.nan
    for m in order:
        scene = load_scene(path.parent / m["scene"])
        if not scene.loading.cyclic:
            raise SceneError(f"mechanism {m['label']!r}: scene {m['scene']!r} has no steady "
                             f"cycle to compare (load.kind = {scene.load!r})")
        overrides: dict[str, float] = {}
        if "match" in m:
            overrides[m["match"]] = _match(scene, m["match"], target, backend)
        point = _point(scene, overrides, backend)
        by_om = sweep(scene, {"omega_ratio": om, **{k: [v] for k, v in overrides.items()}},
                      backend=backend)
        by_amp = sweep(scene, {"amplitude": amp, **{k: [v] for k, v in overrides.items()}},
                       backend=backend)
        flat = lambda r, k: np.asarray(r.results[k]).reshape(-1)  # noqa: E731
        mech = Mechanism(m["label"], scene, overrides, om, flat(by_om, "loss_factor"),
                         flat(by_om, "tan_delta"), amp, flat(by_amp, "loss_factor"),
                         float(point["loss_factor"]), _engaged_share(scene, point),
                         bool(flat(by_om, "converged").all() and
                              flat(by_amp, "converged").all()))
        if m["label"] == ref:
            target = mech.loss_factor_at_n
        out.mechanisms.append(mech)
    out.mechanisms.sort(key=lambda x: labels.index(x.label))
    return out


def _slope(x, y, end: int) -> float:
    """d ln y/d ln x between the two samples at one end of an axis."""
    i, j = (0, 1) if end == 0 else (-2, -1)
    return math.log(y[j] / y[i]) / math.log(x[j] / x[i])


def statements(c: Comparison) -> list[str]:
    """A few measured sentences on how the mechanisms differ."""
    out = []
    ref = c.by_label(c.reference)
    for m in c.mechanisms:
        matched = "".join(f" with {k} = {v:.6g}" for k, v in m.overrides.items())
        lo, hi = _slope(m.omega_ratio, m.loss_factor_omega, 0), \
            _slope(m.omega_ratio, m.loss_factor_omega, -1)
        a_ratio = m.loss_factor_amplitude[-1] / m.loss_factor_amplitude[0]
        out.append(
            f"{m.label}{matched}: loss factor {m.loss_factor_at_n:.4g} at Omega = Omega_n; "
            f"it grows as (Omega/Omega_n)^{lo:.3f} at {m.omega_ratio[0]:g} and "
            f"^{hi:.3f} at {m.omega_ratio[-1]:g}, and changes by a factor {a_ratio:.3g} "
            f"from A = {m.amplitude[0]:g} to {m.amplitude[-1]:g} rad; "
            + (f"{100 * m.engaged_share:.1f}% of its cycle's work is dissipated by "
               "engaged effects, i.e. only while psi > psi_e on the positive half-cycle"
               if math.isfinite(m.engaged_share) else "it dissipates nothing"))
    for m in c.mechanisms:
        if m is ref:
            continue
        k_om = m.loss_factor_omega / ref.loss_factor_omega
        k_a = m.loss_factor_amplitude / ref.loss_factor_amplitude
        out.append(
            f"{m.label} / {ref.label}: loss factor ratio {k_om[0]:.3g} at Omega/Omega_n = "
            f"{m.omega_ratio[0]:g}, {k_om[-1]:.3g} at {m.omega_ratio[-1]:g}; "
            f"{k_a[0]:.3g} at A = {m.amplitude[0]:g} and {k_a[-1]:.3g} at "
            f"A = {m.amplitude[-1]:g} rad (Omega = Omega_n).")
    return out


__all__ = ["Mechanism", "Comparison", "compare", "statements", "default_set_path"]
