"""What derive emits: one FunctionSpec per generated function, built from the model.

Every expression here comes out of scalebeam_sym.model; this file only chooses names,
and which outputs are fused into one function.  Argument lists are read off the
expressions, and :func:`build_specs` refuses a function whose expression uses a symbol
beyond its arguments (:class:`ModelError`, naming the function and the symbols).
"""
from __future__ import annotations

import sympy as sp

from scalebeam_sym.model import kinematics as kin
from scalebeam_sym.model.effects import COMPOSITIONS, EFFECTS, STATE_COMPOSITIONS
from scalebeam_sym.model.energies import natural_frequency
from scalebeam_sym.model import modes
from scalebeam_sym.model.film_lever import film_lever
from scalebeam_sym.model.phase import (HARMONIC_ARGS, PHASE_ARGS, at_phase, harmonic_forms,
                                       phase_form)
from scalebeam_sym.model.groups import GROUPS
from scalebeam_sym.model.moment import (DRB, DTH, RB, TH, energy_term, moment_term, odd_in,
                                        viscosity_ratio)
from scalebeam_sym.symbols import SYMBOLS, d, eta, l, psi, psidot, theta0

from .function_spec import _ARG_CANON, FunctionSpec, ModelError, _args_of, _checked  # noqa: F401
from .gradients import D2RB, D2TH, closed_gradient, gradient_outputs
from .printers import real_abs_sign
from .rewrites import stable_gradients
from .state_spec import memory_specs


#: r̄' and r̄'' in their stable forms (rewrites.hypot_gradient), put in before substitution
DRBAR = stable_gradients(kin.drbar_dpsi)
D2RBAR = stable_gradients(kin.d2rbar_dpsi2)
_KINEMATICS = {TH: kin.theta, DTH: kin.dtheta_dpsi, RB: kin.rbar, DRB: DRBAR,
               D2TH: kin.d2theta_dpsi2, D2RB: D2RBAR}


def substitute_kinematics(expr: sp.Expr) -> sp.Expr:
    """moment.substitute_kinematics with the stable r̄' (same mathematics); |·| and sign of
    the real kinematic symbols stay printable (printers.RealAbs).  xreplace: the values
    are in ψ and η alone, so one exact pass is the same substitution, and ``subs`` spent
    about 10 s of a scene law's 25 s first run on its checks."""
    return real_abs_sign(expr).xreplace(_KINEMATICS)


def _with_psi(args: tuple[sp.Symbol, ...]) -> tuple[sp.Symbol, ...]:
    return args if psi in args else (psi,) + args


#: the kinematics' arguments: ψ and whatever parameters the kinematic relation uses
_KIN_EXPRS = (kin.theta, kin.dtheta_dpsi, kin.rbar, DRBAR, kin.lock_residual)
KIN_ARGS = _with_psi(_args_of(sp.Add(*_KIN_EXPRS)))


def _engagement(expr: sp.Expr) -> sp.Expr:
    """H(θ − θ0) with H(0) = 1: engaged from θ = θ0 on (the paper's θ ≥ θ0)."""
    return sp.Heaviside(TH - theta0, 1) * expr


def _kinematic(name: str, expr: sp.Expr, doc: str) -> FunctionSpec:
    return FunctionSpec(name, KIN_ARGS, ((name, expr),), doc, "kinematics")


def _moment_total(effects: tuple[str, ...]) -> sp.Expr:
    total = sp.Integer(0)
    for e in effects:
        term = moment_term(e)
        total += _engagement(term) if EFFECTS[e].engaged_only else term
    return substitute_kinematics(total)


def linear_factors(expr: sp.Expr, args) -> tuple[str, ...]:
    """Arguments x (other than ψ) with expr = x·g, g free of x: a sweep over x then needs
    the integral of g once (W_D of a film linear in its rate is τ_f ψ̇ ∫ r̄'² dψ)."""
    out = []
    for a in args:
        if a == psi:
            continue
        indep, dep = expr.as_independent(a, as_Add=False)
        if dep == a and not indep.has(a):
            out.append(a.name)
    return tuple(out)


def branch_structure(term: sp.Expr) -> tuple[sp.Expr, sp.Expr] | None:
    """(rate, exponent) if the term's only non-polynomial dependence on r̄' is one power
    (α + β r̄'²)^k, k not a constant integer: it branches where r̄' = ±i/rate, rate =
    √(β/α), with rate ∝ |ψ̇|.  None otherwise (no branch information: meshes then grade
    toward the lock only and the adaptive rule resolves the rest)."""
    pows = {p for p in term.atoms(sp.Pow) if p.base.has(DRB) and not p.exp.is_Integer}
    if len(pows) != 1:
        return None
    (p,) = pows
    try:
        poly = sp.Poly(sp.expand(p.base), DRB)
    except sp.PolynomialError:
        return None
    coeffs = dict(zip(poly.monoms(), poly.coeffs()))
    if set(coeffs) != {(0,), (2,)}:
        return None
    alpha, beta = coeffs[(0,)], coeffs[(2,)]
    if alpha.has(psi) or beta.has(psi):
        return None
    rate = sp.sqrt(sp.powsimp(beta / alpha, force=True))
    # the sine loads scale the rate with the amplitude of ψ̇: rate(ψ̇) = |ψ̇| rate(1)
    if sp.simplify(rate - sp.Abs(psidot) * rate.subs(psidot, 1)) != 0:
        return None
    return rate, p.exp


def _effect_specs(name: str) -> list[FunctionSpec]:
    eff = EFFECTS[name]
    term = moment_term(name)
    expr = substitute_kinematics(term)
    args = _with_psi(_args_of(expr))
    dissipated = eff.kind == "dissipated"
    specs = [FunctionSpec(
        f"Mbar_{name}", args, ((f"Mbar_{name}", expr),),
        f"{eff.description}: its M̄ term"
        + (" when engaged (θ ≥ θ0); the caller applies engagement" if eff.engaged_only
           else ""), name,
        # the kinematics do not depend on the rate, so the symmetry of the term in the
        # groups is the symmetry of the generated function
        odd_in=("psidot",) if odd_in(name, psidot) else (),
        linear_in=linear_factors(term, args) if dissipated else (),
        integrand=dissipated)]
    specs.append(FunctionSpec(
        f"grad_Mbar_{name}", args, gradient_outputs(term, args, "Mbar", substitute_kinematics,
                                          _KINEMATICS),
        f"{eff.description}: its M̄ term and ∂M̄/∂(each argument) at fixed ψ, kinematics "
        "included (engaged form)", name, gradient_integrand=dissipated))
    if eff.kind == "stored":
        u = substitute_kinematics(energy_term(name))
        u_args = _with_psi(_args_of(u))
        specs.append(FunctionSpec(
            f"U_{name}", u_args, ((f"U_{name}", u),),
            f"{eff.description}: normalized stored energy Ū"
            + (" when engaged" if eff.engaged_only else ""), name))
        specs.append(FunctionSpec(
            f"grad_U_{name}", u_args,
            gradient_outputs(energy_term(name), u_args, "U", substitute_kinematics,
                             _KINEMATICS),
            f"{eff.description}: Ū and ∂Ū/∂(each argument) (engaged form)", name))
    # every term: the first harmonic of a sine load integrates the stored ones too
    rest = tuple(a for a in args if a not in (psi, psidot))
    specs.append(FunctionSpec(
        f"Mphase_{name}", PHASE_ARGS + rest, ((f"Mphase_{name}", phase_form(expr)),),
        f"{eff.description}: M̄ at ψ = s_ψ A sin φ, ψ̇ = s_r A Ω cos φ, weighted by "
        "w_sin sin φ + w_cos cos φ (a sine load's integrals over its phase)", name,
        phase_integrand=True))
    # the storage and loss parts of the first harmonic share M̄: one pass gives both
    specs.append(FunctionSpec(
        f"Mharmonic_{name}", HARMONIC_ARGS + rest,
        tuple(zip((f"Mharmonic_{name}_storage", f"Mharmonic_{name}_loss"),
                  harmonic_forms(expr))),
        f"{eff.description}: M̄ s_ψ sin φ and M̄ s_r cos φ at ψ = s_ψ A sin φ, "
        "ψ̇ = s_r A Ω cos φ (the first harmonic's storage and loss integrands, fused)", name,
        phase_integrand=True))
    if dissipated:
        branch = branch_structure(term)
        if branch is not None:
            for what, e in zip(("branch_rate", "branch_exponent"), branch):
                specs.append(FunctionSpec(
                    f"{what}_{name}", _args_of(e) or (psidot,), ((f"{what}_{name}", e),),
                    ("rate c of the branch points r̄' = ±i/c of " if what == "branch_rate"
                     else "exponent k of the branching power (α + β r̄'²)^k of ")
                    + f"the {name} term", name))
    if eff.viscosity is not None:
        ratio = substitute_kinematics(viscosity_ratio(name))
        label = eff.variant or name
        specs.append(FunctionSpec(
            f"viscosity_ratio_{label}", _with_psi(_args_of(ratio)),
            ((f"viscosity_ratio_{label}", ratio),),
            f"{label} μ/μ0 at the sliding rate ṙ = l ψ̇ ∂r̄/∂ψ", name))
    return specs


#: the names of the film's lever functions (a scene's law composes its M̄ terms from them)
LEVER, LEVER_GRADIENT, LEVER_PHASE, LEVER_HARMONIC, RATE = (
    "film_lever", "grad_film_lever", "film_lever_phase", "film_lever_harmonic", "film_rate")


def lever_specs() -> list[FunctionSpec]:
    """The film's lever K and rate γ̇ (model.film_lever: M̄ = K·τ(γ̇) for any law), their
    gradients (d_<arg> of K, rate_d_<arg> of γ̇) and their forms in a sine load's phase
    (K weighted, or its storage and loss parts, beside γ̇)."""
    lever, rate = film_lever()
    k, g = substitute_kinematics(lever), substitute_kinematics(rate)
    args = _with_psi(_args_of(k + g))
    grad = (gradient_outputs(lever, args, "lever", substitute_kinematics, _KINEMATICS)
            + tuple((f"rate_{n}", e) for n, e in gradient_outputs(
                rate, args, "rate", substitute_kinematics, _KINEMATICS)[1:]))
    grad = grad[:1] + (("rate", g),) + grad[1:]
    rest = tuple(a for a in args if a not in (psi, psidot))
    storage, loss = harmonic_forms(k)
    what = "the film's lever K (M̄ = K·τ(γ̇) for a law's stress τ) and rate γ̇ = |ṙ|/h [1/s]"
    return [
        FunctionSpec(LEVER, args, (("lever", k), ("rate", g)), what + " (engaged form)",
                     "film_lever"),
        FunctionSpec(LEVER_GRADIENT, args, grad,
                     what + ", ∂K/∂(each argument) (d_<arg>) and ∂γ̇/∂(each argument) "
                     "(rate_d_<arg>) at fixed ψ, kinematics included", "film_lever"),
        FunctionSpec(LEVER_PHASE, PHASE_ARGS + rest,
                     (("lever", phase_form(k)), ("rate", at_phase(g))),
                     what + " at ψ = s_ψ A sin φ, ψ̇ = s_r A Ω cos φ, K weighted by "
                     "w_sin sin φ + w_cos cos φ", "film_lever"),
        FunctionSpec(LEVER_HARMONIC, HARMONIC_ARGS + rest,
                     (("storage", storage), ("loss", loss), ("rate", at_phase(g))),
                     what + ": K s_ψ sin φ and K s_r cos φ and γ̇ at ψ = s_ψ A sin φ, "
                     "ψ̇ = s_r A Ω cos φ", "film_lever"),
        FunctionSpec(RATE, _with_psi(_args_of(g)), (("rate", g),),
                     "the film's shear rate γ̇ = |ṙ|/h [1/s]", "film_lever")]


def build_specs() -> list[FunctionSpec]:
    """Every generated function, in a fixed order; raises ModelError on an inconsistent
    model."""
    specs = [
        _kinematic("theta", kin.theta, "scale angle θ(ψ) [rad]"),
        _kinematic("dtheta_dpsi", kin.dtheta_dpsi, "∂θ/∂ψ"),
        _kinematic("d2theta_dpsi2", kin.d2theta_dpsi2, "∂²θ/∂ψ²"),
        _kinematic("rbar", kin.rbar, "sliding distance r̄ = r/l, r = |OE|"),
        _kinematic("drbar_dpsi", DRBAR, "∂r̄/∂ψ (= ṙ̄/ψ̇)"),
        _kinematic("d2rbar_dpsi2", D2RBAR, "∂²r̄/∂ψ²"),
        _kinematic("lock_residual", kin.lock_residual,
                   "locking residual g(ψ); ψ_lock is its first positive root"),
        _kinematic("dlock_residual_dpsi", kin.dlock_residual_dpsi, "∂g/∂ψ"),
        FunctionSpec("kinematics", KIN_ARGS,
                     (("theta", kin.theta), ("dtheta_dpsi", kin.dtheta_dpsi),
                      ("rbar", kin.rbar), ("drbar_dpsi", DRBAR)),
                     "θ, ∂θ/∂ψ, r̄, ∂r̄/∂ψ in one pass (shared subexpressions)", "kinematics"),
        FunctionSpec("theta_with_slope", KIN_ARGS,
                     (("theta", kin.theta), ("dtheta_dpsi", kin.dtheta_dpsi)),
                     "θ and ∂θ/∂ψ in one pass (a Newton step of ψ_e)", "kinematics"),
        FunctionSpec("grad_theta", KIN_ARGS, closed_gradient(kin.theta, KIN_ARGS, "theta"),
                     "θ and ∂θ/∂(each kinematic argument): the engagement point moves by "
                     "dψ_e = (dθ0 − ∂θ/∂p dp)/θ'", "kinematics"),
        FunctionSpec("lock_residual_with_slope", KIN_ARGS,
                     (("lock_residual", kin.lock_residual),
                      ("dlock_residual_dpsi", kin.dlock_residual_dpsi)),
                     "g and ∂g/∂ψ in one pass (a Newton step of ψ_lock)", "kinematics"),
    ]
    specs += lever_specs()
    for name in EFFECTS:
        specs += _effect_specs(name)
    specs += memory_specs(substitute_kinematics, _with_psi)
    for comp, effects in COMPOSITIONS.items():
        expr = _moment_total(effects)
        specs.append(FunctionSpec(
            f"Mbar_{comp}", _with_psi(_args_of(expr)), ((f"Mbar_{comp}", expr),),
            f"M̄ of {' + '.join(effects)}, engagement applied (H(0) = 1)", effects[-1]))
    for state, comp in STATE_COMPOSITIONS.items():
        effects = COMPOSITIONS[comp]
        outputs = (("theta", kin.theta), ("dtheta_dpsi", kin.dtheta_dpsi), ("rbar", kin.rbar),
                   ("drbar_dpsi", DRBAR), ("Mbar", _moment_total(effects)))
        args = _with_psi(_args_of(sp.Add(*(e for _, e in outputs))))
        specs.append(FunctionSpec(
            state, args, outputs,
            f"θ, ∂θ/∂ψ, r̄, ∂r̄/∂ψ and M̄ ({' + '.join(effects)}, engaged) fused in one pass",
            effects[-1]))
    for gname, g in GROUPS.items():
        definition = g.definition.subs(l, eta * d)
        args = tuple(sorted(definition.free_symbols, key=lambda s: _ARG_ORDER.index(s.name)))
        specs.append(FunctionSpec(f"group_{gname}", args, ((f"group_{gname}", definition),),
                                  f"{g.meaning} [{g.unit}]", "groups"))
        specs.append(FunctionSpec(f"grad_group_{gname}", args,
                                  closed_gradient(definition, args, gname),
                                  f"{gname} and its derivative in each parameter", "groups"))
    om = natural_frequency()
    specs.append(FunctionSpec(
        "omega_n", tuple(sorted(om.free_symbols, key=lambda s: _ARG_ORDER.index(s.name))),
        (("omega_n", om),), "natural frequency Ω_n of the unscaled simply supported beam "
        "[rad/s]", "load"))
    om_args = specs[-1].args
    specs.append(FunctionSpec("grad_omega_n", om_args, closed_gradient(om, om_args, "omega_n"),
                              "Ω_n and its derivative in each parameter", "load"))
    for fname, expr, doc in (
            ("modal_force_factor", modes.force_factor(),
             "c_k of mode k: a_k'' = -c_k Omega_n^2 * integral of Mbar sin(k pi xi) over the span"),
            ("modal_kinetic_factor", modes.kinetic_factor(),
             "kappa_k of mode k: kinetic energy kappa_k (da_k/dt)^2/Omega_n^2 in E_B I_B L_B/d^2")):
        specs.append(FunctionSpec(fname, (modes.k,), ((fname, expr),), doc, "load"))
    return [_checked(s) for s in specs]


_ARG_ORDER = list(SYMBOLS)
