"""Independent high-precision evaluation of every generated function, for tests and benchmarks.

The reference evaluates the *unrewritten* model expressions (scalebeam_sym.model with the
kinematics substituted) in mpmath at ``dps`` significant digits.  It shares nothing with the
generated code or derive's stability rewrites, so agreement between the two is evidence about
the generated forms.  Engagement is applied as a Piecewise (θ ≥ θ0, H(0) = 1), independent of
the printers' Heaviside.

API (stable):

- ``names()``: the function names covered (every name in generated/manifest.json).
- ``arguments(name)``: argument names, in the generated functions' order (read from the
  manifest; a closed form needing anything else raises RuntimeError).
- ``outputs(name)``: output names (one, or several for fused functions).
- ``reference(name, *args, dps=50)``: the value as ``mpmath.mpf`` (a tuple of them for fused
  functions); ``mpf('nan')`` where the real function is undefined (e.g. |ψ| > ψ_lock).
- ``reference_mp(name, *args)``: the value at mpmath arguments as given, at the caller's
  working precision (quadrature of the reference at 50 digits).
- ``reference_array(name, *arrays, dps=50)``: broadcasting; float64 array(s) of the values.
- ``reference_derivative(name, *args, wrt=0, order=1, dps=50)``: ∂ⁿf/∂x_wrtⁿ by mpmath.diff.
- ``sensitivity(name, *args, dps=50)``: Σ_i |x_i ∂f/∂x_i| (absolute; finite where f = 0).
- ``condition_number(name, *args, dps=50)``: Σ_i |x_i ∂f/∂x_i| / |f| as float (inf if f = 0).

Arguments are taken as exact binary floats: ``mpmath.mpf(float(x))``.
"""
from __future__ import annotations

from functools import lru_cache
from typing import Callable, Sequence

import mpmath
import numpy as np
import sympy as sp

from ..model import kinematics as kin
from ..model.effects import COMPOSITIONS, EFFECTS, STATE_COMPOSITIONS
from ..model.energies import natural_frequency
from ..model import modes
from ..model.groups import GROUPS
from ..model.moment import TH, energy_term, moment_term, substitute_kinematics, viscosity_ratio
from ..model.film_lever import film_lever
from ..model.memory import STRUCTURE, TAU
from ..model.phase import PHASE_ARGS, at_phase, harmonic_forms, phase_form
from ..symbols import SYMBOLS, d, eta, l, psi, theta0

#: every symbol a generated function may take, by argument name
_ARG_SYMBOLS: dict[str, sp.Symbol] = {**SYMBOLS, **{k: g.symbol for k, g in GROUPS.items()},
                                      "k": modes.k, **{s.name: s for s in PHASE_ARGS},
                                      TAU.name: TAU, STRUCTURE.name: STRUCTURE}

_KIN_NAMES = ("theta", "dtheta_dpsi", "d2theta_dpsi2", "rbar", "drbar_dpsi", "d2rbar_dpsi2",
              "lock_residual", "dlock_residual_dpsi")
_FUSED_KIN = {"kinematics": ("theta", "dtheta_dpsi", "rbar", "drbar_dpsi"),
              "theta_with_slope": ("theta", "dtheta_dpsi"),
              "lock_residual_with_slope": ("lock_residual", "dlock_residual_dpsi")}


def _gradient_bases(t: dict) -> list[tuple[str, str]]:
    """(value function, its value output's name in the gradient kernel) for every value
    whose gradient derive emits: each effect's M̄ and Ū, θ, the groups and Ω_n."""
    out = [(f"Mbar_{e}", "Mbar") for e in EFFECTS]
    out += [(f"U_{e}", "U") for e in EFFECTS if f"U_{e}" in t]
    out += [("theta", "theta"), ("omega_n", "omega_n")]
    out += [(f"group_{g}", g) for g in GROUPS]
    return [(b, v) for b, v in out if b in t]


def _engaged(expr: sp.Expr) -> sp.Expr:
    # θ ≥ θ0 engages (the paper's convention, H(0) = 1).
    return sp.Piecewise((expr, sp.Ge(TH - theta0, 0)), (0, True))


def _total(effects: Sequence[str]) -> sp.Expr:
    total = sp.Integer(0)
    for e in effects:
        term = moment_term(e)
        total += _engaged(term) if EFFECTS[e].engaged_only else term
    return substitute_kinematics(total)


def _own_args(*exprs: sp.Expr) -> tuple[str, ...]:
    """The arguments the closed forms need (ψ first, then in the parameter table's order;
    the generated order, read from the manifest, takes precedence in :func:`arguments`)."""
    order = ["psi"] + [n for n in _ARG_SYMBOLS if n != "psi"]
    free = set().union(*(e.free_symbols for e in exprs))
    names_ = {s.name for s in free}
    return tuple(n for n in order if n in names_)


def _away_from_jumps(expr: sp.Expr) -> sp.Expr:
    """A derivative with the Dirac masses of sign and |·| dropped: the derivative away
    from their jump or kink, where every test point lies (at the point itself it is not
    defined, and mpmath has no DiracDelta).  The derivative of sign(u) is one too, left
    unevaluated by SymPy when it cannot show u real (a film's sign(ψ̇ r̄') with the
    kinematics put in, a law entering through its stress), and dropped alike."""
    expr = expr.replace(lambda e: isinstance(e, sp.Derivative) and isinstance(e.expr, sp.sign),
                        lambda e: sp.Integer(0))
    return expr.replace(sp.DiracDelta, lambda *a: sp.Integer(0))


def _branch_reference(term: sp.Expr):
    """(rate, exponent) of the term's branching power, found here on the unrewritten term
    independently of derive: one power (α + β r̄'²)^k, α and β nonzero and free of r̄', k
    not an integer, with rate √(β/α); None for any other form (a power of |r̄'| alone,
    as a power-law film's, has no branch points off the real line)."""
    from ..model.moment import DRB

    pows = [p for p in term.atoms(sp.Pow) if p.base.has(DRB) and not p.exp.is_Integer]
    if len(pows) != 1:
        return None
    base = sp.expand(pows[0].base)
    beta = base.coeff(DRB, 2)
    alpha = base.coeff(DRB, 0)
    if alpha == 0 or beta == 0 or alpha.has(DRB) or beta.has(DRB) \
            or sp.expand(base - alpha - beta * DRB**2) != 0:
        return None
    return sp.sqrt(beta / alpha), pows[0].exp


def _memory_reference(name: str) -> tuple[tuple[str, sp.Expr], ...]:
    """A Maxwell film's rate and terms by another route than derive's: its lever from the
    viscous film's own M̄ (the energy balance's term, divided by μ γ̇_s), the groups
    written out in their parameters, and the Maxwell element written plainly, τ̇ =
    G(γ̇_s − τ/μ), G = μ0/λ_M, stored τ²/(2G) and dissipated τ²/μ per unit volume."""
    from ..model.moment import DRB
    from ..symbols import delta_L, lambda_M, mu0, psidot

    tau = TAU
    rate = eta * DRB * psidot / delta_L           # ṙ/h with ṙ = l r̄' ψ̇, h = δ_L d, l = η d
    ratio = viscosity_ratio(name)                 # μ/μ0 at that rate
    lever = sp.cancel(moment_term(name) / (mu0 * ratio * rate))
    volume = sp.cancel(lever * psidot / rate)
    dimensional = {g.symbol: g.definition.subs(l, eta * d) for g in GROUPS.values()}
    mu = mu0 * ratio
    G = mu0 / lambda_M
    outs = (("dtau_film_dt", G * (rate - tau / mu)), ("Mbar", lever * tau),
            ("stored", volume * tau**2 / (2 * G)), ("dissipation", volume * tau**2 / mu))
    return tuple((n, substitute_kinematics(e.subs(dimensional))) for n, e in outs)


def _structure_reference(name: str, memory: bool) -> tuple[tuple[str, sp.Expr], ...]:
    """A Moore film's rates and terms the same other way: the lever and the volume from
    the viscous film's M̄, μ = μ∞ + (μ(γ̇) − μ∞) λ_s written plainly, the structure's rate
    (1 − λ_s)/t_b − k_b |γ̇| λ_s; without memory its stress is μ γ̇, it stores nothing
    and dissipates μ γ̇² per unit volume."""
    from ..model.moment import DRB
    from ..symbols import delta_L, k_b, lambda_M, mu0, mu_inf, psidot, t_b

    lam = STRUCTURE
    rate = eta * DRB * psidot / delta_L
    ratio = viscosity_ratio(name)
    lever = sp.cancel(moment_term(name) / (mu0 * ratio * rate))
    volume = sp.cancel(lever * psidot / rate)
    dimensional = {g.symbol: g.definition.subs(l, eta * d) for g in GROUPS.values()}
    mu = mu_inf + (mu0 * ratio - mu_inf) * lam
    structure = ("dlambda_s_dt", (1 - lam) / t_b - k_b * sp.Abs(rate) * lam)
    if memory:
        G = mu0 / lambda_M
        outs = (("dtau_film_dt", G * (rate - TAU / mu)), structure, ("Mbar", lever * TAU),
                ("stored", volume * TAU**2 / (2 * G)), ("dissipation", volume * TAU**2 / mu))
    else:
        outs = (structure, ("Mbar", lever * mu * rate), ("stored", sp.Integer(0)),
                ("dissipation", volume * mu * rate**2))
    return tuple((n, substitute_kinematics(e.subs(dimensional))) for n, e in outs)


@lru_cache(maxsize=None)
def _table() -> dict[str, tuple[tuple[str, ...], tuple[tuple[str, sp.Expr], ...]]]:
    """name → (argument names, ((output name, closed form in the arguments), ...))."""
    t: dict[str, tuple[tuple[str, ...], tuple[tuple[str, sp.Expr], ...]]] = {}

    def add(name: str, outs: tuple[tuple[str, sp.Expr], ...], args=None) -> None:
        t[name] = (args or _own_args(*(e for _, e in outs)), outs)

    kin_args = _own_args(*(getattr(kin, k) for k in _KIN_NAMES))
    for name in _KIN_NAMES:
        add(name, ((name, getattr(kin, name)),), kin_args)
    for name, outs in _FUSED_KIN.items():
        add(name, tuple((k, getattr(kin, k)) for k in outs), kin_args)
    for name, eff in EFFECTS.items():
        term = moment_term(name)
        add(f"Mbar_{name}", ((f"Mbar_{name}", substitute_kinematics(term)),))
        # the unrewritten term in a sine load's phase
        add(f"Mphase_{name}", ((f"Mphase_{name}", phase_form(substitute_kinematics(term))),))
        add(f"Mharmonic_{name}", tuple(zip(
            (f"Mharmonic_{name}_storage", f"Mharmonic_{name}_loss"),
            harmonic_forms(substitute_kinematics(term)))))
        if eff.kind == "stored":
            add(f"U_{name}", ((f"U_{name}", substitute_kinematics(energy_term(name))),))
        if eff.kind == "dissipated":
            br = _branch_reference(term)
            if br is not None:
                add(f"branch_rate_{name}", ((f"branch_rate_{name}", br[0]),))
                add(f"branch_exponent_{name}", ((f"branch_exponent_{name}", br[1]),))
        if eff.viscosity is not None:
            label = eff.variant or name
            add(f"viscosity_ratio_{label}", ((f"viscosity_ratio_{label}",
                                             substitute_kinematics(viscosity_ratio(name))),))
    for comp, effects in COMPOSITIONS.items():
        add(f"Mbar_{comp}", ((f"Mbar_{comp}", _total(effects)),))
    for state, comp in STATE_COMPOSITIONS.items():
        add(state, tuple((k, getattr(kin, k)) for k in
                         ("theta", "dtheta_dpsi", "rbar", "drbar_dpsi"))
            + (("Mbar", _total(COMPOSITIONS[comp])),))
    for gname, g in GROUPS.items():
        add(f"group_{gname}", ((f"group_{gname}", g.definition.subs(l, eta * d)),))
    add("omega_n", (("omega_n", natural_frequency()),))
    # gradient kernels: the value and d_<arg> of the unrewritten closed form, differentiated
    # here after the kinematics are substituted (derive differentiates before, through the
    # placeholders, on its stable forms): two routes to the same derivative
    for base, value_name in _gradient_bases(t):
        args, ((_, expr),) = t[base]
        order = _manifest_args().get(f"grad_{base}", args)
        t[f"grad_{base}"] = (args, ((value_name, expr),) + tuple(
            (f"d_{a}", _away_from_jumps(sp.diff(expr, _ARG_SYMBOLS[a]))) for a in order))
    # the film's lever and rate (M̄ = K·τ(γ̇) of a scene's law), their gradients
    # differentiated here after substitution, and their phase forms
    lever, rate = (substitute_kinematics(e) for e in film_lever())
    add("film_lever", (("lever", lever), ("rate", rate)))
    add("film_rate", (("rate", rate),))
    order = _manifest_args().get("grad_film_lever", t["film_lever"][0])
    t["grad_film_lever"] = (t["film_lever"][0], (("lever", lever), ("rate", rate)) + tuple(
        (f"{pre}d_{a}", _away_from_jumps(sp.diff(e, _ARG_SYMBOLS[a])))
        for pre, e in (("", lever), ("rate_", rate)) for a in order))
    add("film_lever_phase", (("lever", phase_form(lever)), ("rate", at_phase(rate))))
    add("film_lever_harmonic", tuple(zip(("storage", "loss"), harmonic_forms(lever)))
        + (("rate", at_phase(rate)),))
    for name, eff in EFFECTS.items():
        if eff.viscosity is not None:
            add(f"memory_{name}", _memory_reference(name))
            add(f"structure_{name}", _structure_reference(name, memory=False))
            add(f"memory_structure_{name}", _structure_reference(name, memory=True))
    add("modal_force_factor", (("modal_force_factor", modes.force_factor()),))
    add("modal_kinetic_factor", (("modal_kinetic_factor", modes.kinetic_factor()),))
    return t


def names() -> list[str]:
    """Every function the reference evaluates."""
    return list(_table())


def _entry(name: str):
    try:
        return _table()[name]
    except KeyError:
        raise KeyError(f"no reference for {name!r}; valid: {', '.join(_table())}") from None


@lru_cache(maxsize=None)
def _manifest_args() -> dict[str, tuple[str, ...]]:
    from .backends import manifest

    return {e["name"]: tuple(e["args"]) for e in manifest()}


def arguments(name: str) -> tuple[str, ...]:
    """Argument names of ``name``, in the generated functions' order (the manifest's)."""
    own = _entry(name)[0]
    return _manifest_args().get(name, own)


def outputs(name: str) -> tuple[str, ...]:
    """Output names of ``name``."""
    return tuple(k for k, _ in _entry(name)[1])


def expressions(name: str) -> tuple[sp.Expr, ...]:
    """The unrewritten closed forms of ``name``'s outputs."""
    return tuple(e for _, e in _entry(name)[1])


@lru_cache(maxsize=None)
def _lambdified(name: str) -> tuple[Callable, ...]:
    outs = _entry(name)[1]
    syms = [_ARG_SYMBOLS[a] for a in arguments(name)]
    for out, e in outs:
        extra = e.free_symbols - set(syms)
        if extra:  # a closed form must depend on its arguments only
            raise RuntimeError(f"{name}.{out} depends on {sorted(map(str, extra))} "
                               "besides its arguments")
    # cse: a gradient's closed form repeats its subexpressions thousands of times (a
    # yield-stress film's ∂M̄/∂ψ has 76 000 operations); evaluated once each, a point's
    # sensitivity (each argument's derivative at 110 digits) took 0.1 s instead of 19 s,
    # with the same digits
    return tuple(sp.lambdify(syms, e, modules="mpmath", cse=True) for _, e in outs)


def _real(v) -> mpmath.mpf:
    # Outside the real domain (asin of |x| > 1) mpmath returns mpc: report NaN like IEEE.
    v = mpmath.mpmathify(v)
    if isinstance(v, mpmath.mpc):
        if v.imag == 0:
            return mpmath.mpf(v.real)
        return mpmath.mpf("nan")
    return v


def _mp_args(name: str, args) -> list[mpmath.mpf]:
    n = len(arguments(name))
    if len(args) != n:
        raise TypeError(f"{name}() takes {n} arguments ({', '.join(arguments(name))}), "
                        f"got {len(args)}")
    return [mpmath.mpf(float(a)) for a in args]


def _eval_all(name: str, xs: Sequence[mpmath.mpf]) -> tuple[mpmath.mpf, ...]:
    out = []
    for f in _lambdified(name):
        try:
            out.append(_real(f(*xs)))
        except (ZeroDivisionError, ValueError, TypeError):
            # TypeError: a Piecewise comparison met a complex value (outside the real
            # domain), reported as NaN like every other out-of-domain value
            out.append(mpmath.mpf("nan"))
    return tuple(out)


def reference(name: str, *args: float, dps: int = 50):
    """``name`` at exact binary-float ``args`` with ``dps`` digits (tuple if fused)."""
    with mpmath.workdps(dps):
        vals = _eval_all(name, _mp_args(name, args))
    return vals[0] if len(vals) == 1 else vals


def reference_mp(name: str, *args):
    """``name`` at mpmath ``args`` taken as they are (no rounding to binary floats), at the
    caller's working precision (``mpmath.workdps``): for integrals of the reference."""
    vals = _eval_all(name, [mpmath.mpmathify(a) for a in args])
    return vals[0] if len(vals) == 1 else vals


def reference_array(name: str, *arrays, dps: int = 50):
    """``reference`` elementwise over broadcast ``arrays``; float64 array(s)."""
    arrs = np.broadcast_arrays(*[np.asarray(a, dtype=np.float64) for a in arrays])
    shape = arrs[0].shape if arrs else ()
    nout = len(outputs(name))
    res = [np.empty(shape, dtype=np.float64) for _ in range(nout)]
    with mpmath.workdps(dps):
        for idx in np.ndindex(shape):
            vals = _eval_all(name, _mp_args(name, [a[idx] for a in arrs]))
            for r, v in zip(res, vals):
                r[idx] = float(v)
    return res[0] if nout == 1 else tuple(res)


def reference_derivative(name: str, *args: float, wrt: int = 0, order: int = 1,
                         dps: int = 50):
    """∂^order f/∂x_wrt^order at ``args`` (mpmath.diff, steps far below the precision)."""
    with mpmath.workdps(dps):
        xs = _mp_args(name, args)
        out = []
        for f in _lambdified(name):
            def g(x, f=f):
                ys = list(xs)
                ys[wrt] = x
                return _real(f(*ys))
            # A step relative to |x| (inputs span 1e-300 to 1e300), absolute at x = 0,
            # with the working precision doubled so the difference quotient keeps ``dps``
            # digits.  (mpmath.diff's own relative mode returns wrong, complex values
            # for |x| below about 1e-240.)
            x0 = xs[wrt]
            step = (abs(x0) if x0 != 0 else mpmath.mpf(1)) * mpmath.mpf(10) ** (-dps)
            try:
                with mpmath.workdps(2 * dps + 10):
                    out.append(_real(mpmath.diff(g, x0, order, h=step)))
            except (ZeroDivisionError, ValueError, TypeError):
                out.append(mpmath.mpf("nan"))
    return out[0] if len(out) == 1 else tuple(out)


def sensitivity(name: str, *args: float, dps: int = 50):
    """Σ_i |x_i ∂f/∂x_i|: the absolute first-order effect of relative input errors."""
    n = len(arguments(name))
    with mpmath.workdps(dps):
        xs = _mp_args(name, args)
        total = [mpmath.mpf(0)] * len(outputs(name))
        for i in range(n):
            if xs[i] == 0:
                continue  # an exactly-zero input carries no relative error
            der = reference_derivative(name, *args, wrt=i, dps=dps)
            der = der if isinstance(der, tuple) else (der,)
            total = [t + abs(xs[i] * dv) for t, dv in zip(total, der)]
    return total[0] if len(total) == 1 else tuple(total)


def condition_number(name: str, *args: float, dps: int = 50):
    """Relative condition number Σ_i |x_i ∂f/∂x_i| / |f| (inf where f = 0)."""
    s = sensitivity(name, *args, dps=dps)
    v = reference(name, *args, dps=dps)
    s = s if isinstance(s, tuple) else (s,)
    v = v if isinstance(v, tuple) else (v,)
    out = tuple(float(si / abs(vi)) if vi != 0 else (0.0 if si == 0 else float("inf"))
                for si, vi in zip(s, v))
    return out[0] if len(out) == 1 else out


# ---------------------------------------------------------------- integrated quantities
def _at(name: str, values, **given):
    """``name`` with arguments by name, at full working precision (no float rounding)."""
    xs = []
    for a in arguments(name):
        v = given[a] if a in given else values[a]
        xs.append(v if isinstance(v, mpmath.mpf) else mpmath.mpf(float(v)))
    out = _eval_all(name, xs)
    return out[0] if len(out) == 1 else out


def _kin_values(values) -> dict:
    return {a: values[a] for a in arguments("theta") if a != "psi"}


def psi_lock_reference(values, dps: int = 50) -> mpmath.mpf:
    """ψ_lock: the first positive root of the unrewritten locking residual."""
    kin = _kin_values(values)
    with mpmath.workdps(dps):
        f = lambda x: _at("lock_residual", kin, psi=x)  # noqa: E731
        # bracket on a coarse scan from 0 (g(0) < 0), then refine
        lo, hi, x = mpmath.mpf(0), None, mpmath.mpf("0.001")
        while x < 4:
            if f(x) >= 0:
                hi = x
                break
            lo, x = x, x * mpmath.mpf("1.25")
        if hi is None:
            raise ValueError("no locking curvature below 4 rad")
        return mpmath.findroot(f, (lo, hi), solver="anderson")


def psi_engage_reference(values, theta0_value, dps: int = 50) -> mpmath.mpf:
    """ψ_e: θ(ψ_e) = θ0 on (0, ψ_lock) from the unrewritten θ (0 if θ0 = θ(0))."""
    kin = _kin_values(values)
    with mpmath.workdps(dps):
        t0 = mpmath.mpf(float(theta0_value))
        rest = _at("theta", kin, psi=mpmath.mpf(0))
        if t0 == rest:
            return mpmath.mpf(0)
        pl = psi_lock_reference(values, dps)
        return mpmath.findroot(lambda x: _at("theta", kin, psi=x) - t0,
                               (mpmath.mpf(0), pl * (1 - mpmath.mpf(10) ** (-dps // 2))),
                               solver="anderson")


def _quad(f, a, b, pl, dps: int):
    # graded toward both ends: branch points near a, the lock singularity beyond b
    pts = [a]
    span = b - a
    for x in (mpmath.mpf("1e-6"), mpmath.mpf("1e-4"), mpmath.mpf("1e-2"), mpmath.mpf("0.1"),
              mpmath.mpf("0.5")):
        pts.append(a + span * x)
    c = pl - b
    for r in (8, 4, 2, 1):
        x = b - c * r
        if a < x < b and x > pts[-1]:
            pts.append(x)
    pts.append(b)
    return mpmath.quad(f, sorted(set(pts)))


def ramp_work_reference(effect: str, values, psi_end, *, engaged_only: bool = True,
                        dps: int = 30) -> mpmath.mpf:
    """∫ M̄_effect dψ over a ramp to ψ_end at ψ̇ = values["psidot"], from ψ_e (engaged
    effects) or 0, on the unrewritten model at ``dps`` digits (0 if never engaged)."""
    with mpmath.workdps(dps):
        b = mpmath.mpf(float(psi_end))
        a = mpmath.mpf(0)
        if engaged_only:
            kin = _kin_values(values)
            if mpmath.mpf(float(values["theta0"])) >= _at("theta", kin, psi=b):
                return mpmath.mpf(0)
            a = psi_engage_reference(values, values["theta0"], dps)
        pl = psi_lock_reference(values, dps)
        name = f"Mbar_{effect}"
        return _quad(lambda x: _at(name, values, psi=x), a, b, pl, dps)


def sine_work_reference(effect: str, values, amplitude, omega, *, engaged_only: bool = True,
                        dps: int = 30) -> tuple[mpmath.mpf, mpmath.mpf]:
    """(rising-quarter work, whole-cycle work) of ψ = A sin(Ωt) for one effect, both
    quarters of the positive half integrated (and the negative half for a term that is
    not engaged-only), on the unrewritten model at ``dps`` digits."""
    name = f"Mbar_{effect}"
    with mpmath.workdps(dps):
        A, om = mpmath.mpf(float(amplitude)), mpmath.mpf(float(omega))
        phi_e = mpmath.mpf(0)
        if engaged_only:
            kin = _kin_values(values)
            if mpmath.mpf(float(values["theta0"])) >= _at("theta", kin, psi=A):
                return mpmath.mpf(0), mpmath.mpf(0)
            phi_e = mpmath.asin(psi_engage_reference(values, values["theta0"], dps) / A)

        def f(phi, sign, amp):
            c = mpmath.cos(phi)
            return _at(name, values, psi=amp * mpmath.sin(phi),
                       psidot=sign * amp * om * c) * (sign * amp * c)
        half = mpmath.pi / 2
        pts = [phi_e, phi_e + (half - phi_e) * mpmath.mpf("1e-3"),
               phi_e + (half - phi_e) * mpmath.mpf("0.1"), half - (half - phi_e) / 10, half]
        up = mpmath.quad(lambda x: f(x, 1, A), pts)
        down = mpmath.quad(lambda x: f(x, -1, A), pts)
        cycle = up + down
        if not engaged_only:
            cycle += mpmath.quad(lambda x: f(x, 1, -A), pts) + mpmath.quad(
                lambda x: f(x, -1, -A), pts)
        return up, cycle


__all__ = ["names", "arguments", "outputs", "expressions", "reference", "reference_array",
           "reference_derivative", "sensitivity", "condition_number", "psi_lock_reference",
           "psi_engage_reference", "ramp_work_reference", "sine_work_reference"]
