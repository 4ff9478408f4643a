"""Every printed equation of the paper, verbatim, with where it stands and what it means.

Each ``Equation`` holds the LaTeX exactly as printed in ``paper.tex`` (tests assert it
occurs there verbatim), its location, the meaning of each printed symbol in terms of the
symbolic model (``mapping``), the derived quantity it is compared to (``derived``) and the
domain on which random points are drawn.  Nothing printed is repaired here: misprints are
found by ``verdicts``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Callable

import sympy as sp

from scalebeam_sym import symbols as S
from scalebeam_sym.model import energies, kinematics, rheology
from scalebeam_sym.model import moment as mom

#: free symbols used only by the check (they stand for quantities the model has no name for)
theta_free = sp.Symbol("theta", real=True)          # θ as an independent angle
mu_free = sp.Symbol("mu", positive=True)            # a viscosity value
v_free = sp.Symbol("v", real=True)                  # a sliding velocity value
rdot_free = sp.Symbol("rdot", real=True)            # a sliding velocity in the Carreau law
U_free, W_free = sp.symbols("U_el W_D", positive=True)
I_free = sp.Symbol("I", positive=True)              # "I" read as a symbol of its own
A_free = sp.Symbol("A", positive=True)              # beam cross-section area
_t = sp.Symbol("t", real=True)
_s = sp.Symbol("s", real=True)                      # integration variable (same as energies)


@dataclass(frozen=True)
class Domain:
    """Where random points are drawn: ranges per symbol; ψ as a fraction of ψ_lock(η)."""

    ranges: dict[sp.Symbol, tuple[float, float]]
    #: ψ is drawn as u·ψ_lock(η) with u in this range (None: ψ has its own range or is absent)
    psi_fraction: tuple[float, float] | None = (-0.98, 0.98)
    #: θ0 drawn as u·θ(ψ_lock) with u in this range (None: absent or own range)
    theta0_fraction: tuple[float, float] | None = None
    #: symbols drawn log-uniformly
    log: frozenset = frozenset()


@dataclass(frozen=True)
class Equation:
    id: str
    title: str
    where: str
    #: the printed LaTeX, verbatim (a substring of paper.tex)
    latex: str
    #: printed symbol name (after normalization/decoding) → model expression
    mapping: Callable[[], dict[str, sp.Expr]]
    #: the derived quantity every side of the printed relation is compared with
    derived: Callable[[], sp.Expr]
    domain: Domain
    #: text the parser must not see (e.g. "\\( E \\) = " before a tuple); the printed part
    #: compared is ``latex`` with these prefixes removed
    strip_prefix: str = ""
    #: the printed relation is a tuple of components (point coordinates)
    components: bool = False
    #: derived per component, when ``components``
    derived_components: Callable[[], tuple[sp.Expr, ...]] | None = None
    #: printed sides (by index in the ``=`` chain) that are only the name being defined
    name_sides: tuple[int, ...] = (0,)
    #: how the derived side comes about, for the report
    derivation: str = ""
    #: alternative readings of the notation: label → mapping overrides
    readings: dict[str, dict[str, sp.Expr]] = field(default_factory=dict)
    #: rewrite applied to a parsed printed side before the mapping (e.g. ∫…dr → ∫…dψ)
    transform: Callable[[sp.Expr, dict[str, sp.Expr]], sp.Expr] | None = None


# ---------------------------------------------------------------------------------------
# Model quantities (closed forms in ψ, η) the printed symbols are mapped to.
TH, DTH, RB, DRB = kinematics.theta, kinematics.dtheta_dpsi, kinematics.rbar, \
    kinematics.drbar_dpsi
psi, eta, psidot = S.psi, S.eta, S.psidot


def _heaviside(x: sp.Expr) -> sp.Expr:
    return sp.Heaviside(x, 1)  # the paper's θ ≥ θ0 convention


def _carreau_at_sliding() -> sp.Expr:
    return rheology.carreau_viscosity(S.l * DRB * psidot)


def _rbar_of_s() -> Callable[[sp.Expr], sp.Expr]:
    return lambda arg: RB.subs(psi, arg)


def _fluid_dissipation_closed(viscosity_law) -> sp.Expr:
    """energies.fluid_dissipation with r̄(s) put in as the closed form (an Integral)."""
    expr = energies.fluid_dissipation(viscosity_law)
    expr = expr.replace(sp.Function("rbar"), _rbar_of_s())
    return expr.doit(deep=False).replace(
        lambda e: isinstance(e, sp.Derivative), lambda e: e.doit())


def _dr_integral_to_psi(expr: sp.Expr, mapping: dict[str, sp.Expr]) -> sp.Expr:
    """∫_{r_e}^{r} F dr → ∫_{ψ_e}^{ψ} F(s) r'(s) ds: the work along the loading path
    ψ_e → ψ with r = l r̄(ψ) (the substitution rule; F is given as a function of ψ)."""
    def repl(integral: sp.Integral) -> sp.Expr:
        (var, lo, hi), = integral.limits
        if var.name != "r":
            return integral
        r_of_s = S.l * RB.subs(psi, _s)
        force = mapping["F_{D}"].subs(psi, _s)
        return sp.Integral(force * sp.diff(r_of_s, _s), (_s, energies.psi_e, psi))
    return expr.replace(lambda e: isinstance(e, sp.Integral), repl)


def _rdot_by_chain_rule() -> sp.Expr:
    """ṙ computed as d/dt of r(ψ(t)) = l r̄(ψ(t)), then ψ(t), ψ'(t) → ψ, ψ̇."""
    f = sp.Function("f")(_t)
    r_t = S.l * RB.subs(psi, f)
    return sp.diff(r_t, _t).subs(sp.Derivative(f, _t), psidot).subs(f, psi)


def _energies_engaged_sum(H: sp.Expr) -> sp.Expr:
    th = energies.scale_energy().subs(energies.theta_of, TH)
    return energies.bending_energy() + th * H


def _omega_n_derived() -> sp.Expr:
    """First bending frequency of a pinned–pinned Euler–Bernoulli beam, derived here:
    w = sin(πx/L_B)cos(Ωt) in E I w'''' + ρ A ẅ = 0 gives Ω."""
    x, Om = sp.symbols("x Omega", positive=True)
    w = sp.sin(sp.pi * x / S.L_B) * sp.cos(Om * _t)
    resid = energies.E_B * energies.I_B * sp.diff(w, x, 4) + S.rho_B * A_free * sp.diff(w, _t, 2)
    sol = sp.solve(sp.simplify(resid / w), Om)
    return [s for s in sol if s.is_positive is not False][0]


def _mbar_derived() -> sp.Expr:
    """M̄ of the model (bending + scales + Carreau fluid), dimensional, closed form."""
    H = _heaviside(TH - S.theta0)
    total = mom.moment_term_dimensional("bending")
    total += mom.moment_term_dimensional("scales") * H
    total += mom.moment_term_dimensional("fluid_carreau") * H
    return mom.substitute_kinematics(total)


_ETA = (1.2, 12.0)
_POS = (0.2, 5.0)

_common_psi = Domain({eta: _ETA})
_geom = {S.l: (1e-3, 0.1), S.d: (1e-3, 0.02)}


def _symmap(**extra: sp.Expr) -> dict[str, sp.Expr]:
    base = {"psi": psi, "eta": eta, "psi_{dot}": psidot, "theta_{0}": S.theta0, "l": S.l,
            "d": S.d, "h": S.h, "a_{c}": S.a_c, "b": S.b, "H": S.H, "L": S.L, "D": S.D,
            "E_{B}": S.E_B, "C_{B}": S.C_B, "n": S.n, "m": S.m, "Lambda": S.Lambda,
            "mu_{0}": S.mu0, "mu_{oo}": S.mu_inf, "alpha_{L}": S.alpha_L,
            "delta_{L}": S.delta_L, "rho_{B}": S.rho_B, "L_{B}": S.L_B, "pi": sp.pi,
            "I_{B}": energies.I_B, "K_{theta}": energies.K_theta}
    base.update(extra)
    return base


def _build() -> list[Equation]:
    eqs: list[Equation] = []
    eqs.append(Equation(
        "theta", "scale angle θ(ψ)",
        "Sec. II, ¶1: \"We use a kinematic relationship among the scale angle θ, ...\"",
        r"\theta = \sin^{-1} \left( \eta \psi \cos \frac{\psi}{2} \right) - \frac{\psi}{2}",
        lambda: _symmap(theta=TH), lambda: TH, _common_psi,
        derivation="model.kinematics.theta (the literature relation the model adopts; the "
                   "check guards the transcription, it is not an independent derivation)"))
    eqs.append(Equation(
        "eq1", "angular velocity θ̇ = ψ̇ ∂θ/∂ψ (Eq. 1)",
        "Sec. II, Eq. (1): \"... yields the following angular velocity relationship\"",
        r"\dot{\theta} = \dot{\psi} \frac{\partial\theta}{\partial\psi} = \dot{\psi} \left( "
        r"\frac{\eta \left( \cos \frac{\psi}{2} - \frac{\psi}{2} \sin \frac{\psi}{2} \right)}"
        r"{\sqrt{1 - \eta^2 \psi^2 \cos^2 \frac{\psi}{2}} - \frac{1}{2}} \right)",
        lambda: _symmap(theta=TH, **{"theta_{dot}": psidot * DTH}),
        lambda: psidot * DTH,
        Domain({eta: _ETA, psidot: (-3.0, 3.0)}),
        derivation="ψ̇ · d/dψ of θ(ψ) by SymPy differentiation (model.kinematics.dtheta_dpsi)"))
    eqs.append(Equation(
        "point_E", "coordinates of point E",
        "Sec. II, ¶3: \"using the coordinates of point E = (...)\"",
        r"$\left(d - l \cos(\theta - \psi), \frac{\psi d}{2} + l \sin(\theta - \psi)\right)$",
        lambda: _symmap(theta=theta_free), lambda: sp.Integer(0),
        Domain({theta_free: (-1.5, 1.5), **_geom, psi: (-1.0, 1.0)}, psi_fraction=None),
        components=True,
        derived_components=lambda: kinematics.point_E(theta_free),
        name_sides=(),
        derivation="model.kinematics.point_E (adopted from the cited geometry; θ kept free)"))
    eqs.append(Equation(
        "r", "sliding distance r",
        "Sec. II, ¶3: \"we get, r = l sqrt(...), where η = l/d is the overlap ratio\"",
        r"r=l \sqrt{\left(\frac{1}{\eta} - \cos(\theta - \psi)\right)^2 + "
        r"\left(\frac{\psi}{2\eta} + \sin(\theta - \psi)\right)^2}",
        lambda: _symmap(theta=theta_free, d=S.l / eta),
        lambda: kinematics.sliding_distance(theta_free).subs(S.d, S.l / eta),
        Domain({eta: _ETA, theta_free: (-1.5, 1.5), S.l: (1e-3, 0.1), psi: (-1.0, 1.0)},
               psi_fraction=None),
        derivation="r = |E| from the coordinates of E (model.kinematics.sliding_distance), "
                   "d = l/η; θ kept free, so the identity is checked for every angle"))
    eqs.append(Equation(
        "v_rel", "sliding velocity v_rel = ṙ = (∂r/∂ψ) ψ̇",
        "Sec. II, ¶3: \"Taking derivative with time, we get the sliding velocity as ...\"",
        r"v_{rel}=\dot{r}=\frac{\partial r}{\partial \psi} \dot \psi",
        lambda: _symmap(r=S.l * RB, **{"v_{rel}": S.l * DRB * psidot,
                                        "r_{dot}": _rdot_by_chain_rule()}),
        lambda: S.l * DRB * psidot,
        Domain({eta: _ETA, psidot: (-3.0, 3.0), S.l: (1e-3, 0.1)}),
        name_sides=(0,),
        derivation="ṙ = d/dt l r̄(ψ(t)) computed by SymPy (chain rule), r̄ from point E"))
    eqs.append(Equation(
        "F_D", "Couette drag F_D = μ a_c v_rel / h",
        "Sec. III, ¶1: \"the trapped fluid generates a resistive force given by ...\"",
        r"F_D = \mu \frac{a_c}{h} v_{rel}",
        lambda: _symmap(mu=mu_free, **{"v_{rel}": v_free}),
        lambda: rheology.couette_drag(mu_free, v_free),
        Domain({mu_free: _POS, v_free: (-1.0, 1.0), S.a_c: (1e-6, 1e-3), S.h: (1e-7, 1e-4)},
               psi_fraction=None),
        derivation="model.rheology.couette_drag: plane Couette shear stress μ v/h over a_c"))
    eqs.append(Equation(
        "carreau", "Carreau viscosity law",
        "Sec. III, ¶1: \"we adopt the Carreau fluid model, expressed as: ...\"",
        r"\mu = \mu_\infty + (\mu_0 - \mu_\infty) \left( 1 + \frac{\Lambda^2}{h^2} \dot{r}^2 "
        r"\right)^{\frac{m-1}{2}}",
        lambda: _symmap(**{"r_{dot}": rdot_free}),
        lambda: rheology.carreau_viscosity(rdot_free),
        Domain({S.mu0: _POS, S.mu_inf: (0.0, 0.1), S.Lambda: (0.0, 1.0), S.h: (1e-7, 1e-4),
                rdot_free: (-1.0, 1.0), S.m: (0.5, 1.5)}, psi_fraction=None),
        derivation="model.rheology.carreau_viscosity with shear rate ṙ/h"))
    eqs.append(Equation(
        "F_D_psi", "drag with v_rel substituted",
        "Sec. III, ¶1: \"substituting the expression of v_rel into the flow equation, we get\"",
        r"F_D=\mu\frac{a_c}{h}\dot\psi\frac{\partial r}{\partial \psi}",
        lambda: _symmap(mu=mu_free, r=S.l * RB),
        lambda: rheology.couette_drag(mu_free, S.l * DRB * psidot),
        Domain({eta: _ETA, mu_free: _POS, psidot: (-3.0, 3.0), S.a_c: (1e-6, 1e-3),
                S.h: (1e-7, 1e-4), S.l: (1e-3, 0.1)}),
        derivation="couette_drag(μ, v_rel) with v_rel = l r̄' ψ̇"))
    eqs.append(Equation(
        "rbar_prime", "normalized sliding-rate factor r̄′",
        "Sec. III, ¶1: \"This can be non-dimensionalized as ...\"",
        r"\bar r'=\frac{1}{l}\frac{\partial r}{\partial \psi}",
        lambda: _symmap(r=S.l * RB, **{"r_{bar_prime}": DRB}),
        lambda: DRB, Domain({eta: _ETA, S.l: (1e-3, 0.1)}),
        derivation="d r̄/dψ of the model (r̄ = |E|/l)"))
    eqs.append(Equation(
        "F_D_normalized", "drag in r̄",
        "Sec. III, ¶1: \"and expressing the equation of dissipative force, ...\"",
        r"F_D=\mu\frac{a_c l}{h}\dot\psi\frac{\partial \bar{r}}{\partial \psi}",
        lambda: _symmap(mu=mu_free, **{"r_{bar}": RB}),
        lambda: rheology.couette_drag(mu_free, S.l * DRB * psidot),
        Domain({eta: _ETA, mu_free: _POS, psidot: (-3.0, 3.0), S.a_c: (1e-6, 1e-3),
                S.h: (1e-7, 1e-4), S.l: (1e-3, 0.1)}),
        derivation="couette_drag(μ, l r̄' ψ̇)"))
    eqs.append(Equation(
        "eq2", "energy balance (Eq. 2)",
        "Sec. III, Eq. (2): \"Thus, the balance of work-energies can be written as\"",
        "\\frac{1}{d} \\int_{0}^{\\psi} M \\, d\\psi = \\frac{1}{2} E_B I_B \\psi^2 \\frac{1}{d^2}"
        " + \\frac{1}{2d} K_{\\theta} (\\theta - \\theta_0)^2 \\cdot \\mathcal{H}(\\theta - "
        "\\theta_0) \\\\\n+ \\frac{1}{d} \\int_{r_e}^{r} F_{D} \\, dr \\cdot "
        "\\mathcal{H}(\\theta - \\theta_0).",
        lambda: _symmap(theta=TH, **{"F_{D}": _carreau_at_sliding() * S.a_c / S.h * S.l * DRB
                                     * psidot}),
        lambda: _energies_engaged_sum(_heaviside(TH - S.theta0))
        + _fluid_dissipation_closed(rheology.carreau_viscosity) * _heaviside(TH - S.theta0),
        Domain({eta: _ETA, psidot: (0.2, 3.0), S.E_B: (1e5, 1e7), S.b: (1e-3, 1e-2),
                S.H: (1e-3, 1e-2), S.d: (1e-3, 1e-2), S.l: (1e-3, 0.1), S.C_B: (0.1, 1.0),
                S.D: (1e-5, 1e-3), S.L: (1e-4, 1e-2), S.n: (1.0, 2.5), S.mu0: _POS,
                S.mu_inf: (0.0, 0.1), S.Lambda: (0.0, 0.2), S.m: (0.6, 1.4),
                S.a_c: (1e-6, 1e-4), S.h: (1e-7, 1e-5), energies.psi_e: (0.0, 0.0)},
               psi_fraction=(0.05, 0.9), theta0_fraction=(-0.5, 0.9)),
        name_sides=(0,),
        transform=_dr_integral_to_psi,
        derivation="sum of the model's energy terms (model.energies): bending, scale spring "
                   "and the dissipated work (1/d)∫F_D dr written over ψ; the left side "
                   "(external work) defines M and is checked through Eq. 5"))
    eqs.append(Equation(
        "eq3", "elastic energy U_el (Eq. 3)",
        "Sec. III, Eq. (3): \"The elastic energy of the system is\"",
        r"U_{\text{el}} = \frac{1}{2} E_BI \psi^2 \frac{1}{d^2} + \frac{1}{2d} K_{\theta} "
        r"(\theta - \theta_0)^2 \cdot \mathcal{H}(\theta - \theta_0).",
        lambda: _symmap(theta=TH, I=energies.I_B),
        lambda: _energies_engaged_sum(_heaviside(TH - S.theta0)),
        Domain({eta: _ETA, S.E_B: (1e5, 1e7), S.b: (1e-3, 1e-2), S.H: (1e-3, 1e-2),
                S.d: (1e-3, 1e-2), S.C_B: (0.1, 1.0), S.D: (1e-5, 1e-3), S.L: (1e-4, 1e-2),
                S.n: (1.0, 2.5), I_free: (1e-12, 1e-8)}, theta0_fraction=(-0.5, 0.9)),
        readings={"I read as a symbol of its own (not I_B)": {"I": I_free}},
        derivation="bending + scale-spring energies of the model; the printed \"E_BI\" is "
                   "read as E_B·I with I ≡ I_B, the only second moment the paper defines "
                   "(Eq. 2 prints E_B I_B in the same term)"))
    eqs.append(Equation(
        "eq4", "dissipated work W_D (Eq. 4)",
        "Sec. III, Eq. (4): \"The total dissipative work done due to Couette flow is\"",
        r"W_{\text{D}} = \frac{1}{d} \int_{r_e}^{r} F_{D} \, dr \cdot \mathcal{H}(\theta - "
        r"\theta_0).",
        lambda: _symmap(theta=TH, **{"F_{D}": _carreau_at_sliding() * S.a_c / S.h * S.l * DRB
                                     * psidot}),
        lambda: _fluid_dissipation_closed(rheology.carreau_viscosity)
        * _heaviside(TH - S.theta0),
        Domain({eta: _ETA, psidot: (0.2, 3.0), S.d: (1e-3, 1e-2), S.l: (1e-3, 0.1),
                S.mu0: _POS, S.mu_inf: (0.0, 0.1), S.Lambda: (0.0, 0.2), S.m: (0.6, 1.4),
                S.a_c: (1e-6, 1e-4), S.h: (1e-7, 1e-5), energies.psi_e: (0.0, 0.0)},
               psi_fraction=(0.05, 0.9), theta0_fraction=(-0.5, 0.0)),
        transform=_dr_integral_to_psi,
        derivation="model.energies.fluid_dissipation (Carreau), ∫F_D dr over ψ"))
    eqs.append(Equation(
        "W_sys", "total work W_sys = U_el + W_D",
        "Sec. III, ¶ after Eq. (2): \"... compared with the total work done on the system\"",
        r"W_{\text{sys}} = U_{\text{el}} + W_{\text{D}}",
        lambda: _symmap(**{"U_{el}": U_free, "W_{D}": W_free}),
        lambda: U_free + W_free, Domain({U_free: _POS, W_free: _POS}, psi_fraction=None),
        derivation="energy balance Eq. (2): external work = stored + dissipated"))
    eqs.append(Equation(
        "RED", "relative energy dissipation RED = W_D/W_sys",
        "Sec. III, ¶ after Eq. (4): \"We define the relative energy dissipation (RED) ...\"",
        r"\text{RED} = \frac{W_{\text{D}}}{W_{\text{sys}}}",
        lambda: _symmap(**{"W_{D}": W_free, "W_{sys}": U_free + W_free}),
        lambda: W_free / (U_free + W_free), Domain({U_free: _POS, W_free: _POS},
                                                   psi_fraction=None),
        derivation="W_D/(U_el + W_D)"))
    eqs.append(Equation(
        "RED_beta", "RED = 1/(1+β), β = U_el/W_D",
        "Sec. IV, ¶ on the RED factor: \"If the ratio of elastic to viscous work is denoted by "
        "β, we can see RED = 1/(1+β)\"",
        r"RED = 1/(1+$\beta$)",
        lambda: _symmap(beta=U_free / W_free),
        lambda: W_free / (U_free + W_free), Domain({U_free: _POS, W_free: _POS},
                                                   psi_fraction=None),
        derivation="W_D/(U_el + W_D) with β = U_el/W_D"))
    eqs.append(Equation(
        "I_B", "second moment of area I_B",
        "Sec. III, ¶ before Eq. (5): \"substituting the expressions of I_B = ...\"",
        r"I_B = \frac{1}{12} bH^3",
        lambda: _symmap(), lambda: energies.I_B,
        Domain({S.b: (1e-3, 1e-2), S.H: (1e-3, 1e-2)}, psi_fraction=None),
        derivation="model.energies.I_B (rectangle b × H bent about its width axis)"))
    eqs.append(Equation(
        "K_theta", "scale-base rotational stiffness K_θ",
        "Sec. III, ¶ before Eq. (5): \"spring constant K_θ = ...\"",
        r"$K_\theta$ = $C_B E_B b D^2 \left( \frac{L}{D} \right)^n$",
        lambda: _symmap(), lambda: energies.K_theta,
        Domain({S.C_B: (0.1, 1.0), S.E_B: (1e5, 1e7), S.b: (1e-3, 1e-2), S.D: (1e-5, 1e-3),
                S.L: (1e-4, 1e-2), S.n: (1.0, 2.5)}, psi_fraction=None),
        derivation="model.energies.K_theta (cited stiffness law)"))
    eqs.append(Equation(
        "eq5", "normalized moment M̄ (Eq. 5)",
        "Sec. III, Eq. (5): \"To derive the moment-curvature relationship, we differentiate "
        "Equation (2) with respect to ψ\"",
        "\\Bar{M} = \\psi + 12 C_B \\left( \\frac{L}{D} \\right)^n \\left( \\frac{D}{H} \\right)^2"
        " \\left( \\frac{d}{H} \\right) (\\theta - \\theta_0) \\frac{\\partial \\theta}{\\partial "
        "\\psi} \\cdot \\mathcal{H}(\\theta - \\theta_0)\\\\\n+ 12 \\left[ \\frac{\\mu}{E_B} "
        "\\dot{\\psi} \\right] \\left( \\frac{\\alpha_L}{\\delta_L} \\right) \\left( \\frac{l}{H} "
        "\\right)^3 \\left(\\frac{\\partial\\bar{r}}{\\partial\\psi}\\right)^2 \\cdot "
        "\\mathcal{H}(\\theta - \\theta_0).",
        lambda: _symmap(theta=TH, l=eta * S.d, mu=_carreau_at_sliding().subs(
            {S.h: S.delta_L * S.d, S.l: eta * S.d}), **{"r_{bar}": RB}),
        _mbar_derived,
        Domain({eta: _ETA, psidot: (-3.0, 3.0), S.E_B: (1e5, 1e7), S.H: (1e-3, 1e-2),
                S.d: (1e-3, 1e-2), S.C_B: (0.1, 1.0), S.D: (1e-5, 1e-3), S.L: (1e-4, 1e-2),
                S.n: (1.0, 2.5), S.mu0: _POS, S.mu_inf: (0.0, 0.1), S.Lambda: (0.0, 0.2),
                S.m: (0.6, 1.4), S.alpha_L: (1e-3, 0.1), S.delta_L: (1e-5, 1e-2)},
               theta0_fraction=(-0.5, 0.9)),
        derivation="d/dψ of the model's energy sum times d²/(E_B I_B) (model.moment), "
                   "Carreau fluid with ṙ = l ψ̇ r̄', a_c = α_L b l, h = δ_L d, l = η d"))
    eqs.append(Equation(
        "alpha_L", "lubrication area ratio α_L",
        "Sec. III, ¶ after Eq. (5): \"where α_L = a_c/(bl) is the ratio of lubrication area "
        "to scale area\"",
        r"\alpha_L = \frac{a_c}{bl}",
        lambda: _symmap(), lambda: sp.solve(sp.Eq(S.a_c, mom._TRIBOLOGY[S.a_c]), S.alpha_L)[0],
        Domain({S.a_c: (1e-6, 1e-3), S.b: (1e-3, 1e-2), S.l: (1e-3, 0.1)}, psi_fraction=None),
        derivation="the model's tribology substitution a_c = α_L b l (model.moment)"))
    eqs.append(Equation(
        "delta_L", "lubrication gap ratio δ_L",
        "Sec. III, ¶ after Eq. (5): \"and δ_L = h/d is the ratio of lubrication gap to scale "
        "spacing\"",
        r"\delta_L = \frac{h}{d}",
        lambda: _symmap(), lambda: sp.solve(sp.Eq(S.h, mom._TRIBOLOGY[S.h]), S.delta_L)[0],
        Domain({S.h: (1e-7, 1e-4), S.d: (1e-3, 1e-2)}, psi_fraction=None),
        derivation="the model's substitution h = δ_L d (model.moment)"))
    eqs.append(Equation(
        "alphaL_deltaL", "α_L δ_L as a lubricant volume fraction",
        "Sec. III, ¶ after Eq. (5): \"Note that this implies that α_L δ_L = ..., which is the "
        "volume fraction of the lubrication zone\"",
        r"\alpha_L\delta_L = \dfrac{a_c h}{b l d}",
        lambda: _symmap(**{"alpha_{L}": S.a_c / (S.b * S.l), "delta_{L}": S.h / S.d}),
        lambda: S.a_c * S.h / (S.b * S.l * S.d),
        Domain({S.a_c: (1e-6, 1e-3), S.b: (1e-3, 1e-2), S.l: (1e-3, 0.1), S.h: (1e-7, 1e-4),
                S.d: (1e-3, 1e-2)}, psi_fraction=None),
        name_sides=(),
        derivation="product of the two printed definitions (lubricant volume a_c h over "
                   "b·l·d)"))
    eqs.append(Equation(
        "Omega_n", "natural frequency Ω_n of the unscaled beam",
        "Sec. III, ¶ on loads: \"... natural frequency Ω_n, defined as ...\"",
        r"\Omega_n = \pi^2 \sqrt{\frac{E_B I_B}{\rho_B A L_B^4}}",
        lambda: _symmap(A=A_free), _omega_n_derived,
        Domain({S.E_B: (1e5, 1e7), S.b: (1e-3, 1e-2), S.H: (1e-3, 1e-2), S.rho_B: (1e2, 1e4),
                A_free: (1e-6, 1e-4), S.L_B: (1e-2, 1.0)}, psi_fraction=None),
        derivation="first mode of a pinned–pinned Euler–Bernoulli beam, derived here by "
                   "substituting w = sin(πx/L_B)cos(Ωt) (the paper states no boundary "
                   "conditions; a cantilever would give 1.875² instead of π²)"))
    return eqs


@lru_cache(maxsize=None)
def equations() -> tuple[Equation, ...]:
    """All printed equations, in the order they appear in the paper."""
    return tuple(_build())


def equation(eq_id: str) -> Equation:
    for e in equations():
        if e.id == eq_id:
            return e
    raise KeyError(f"unknown equation {eq_id!r}; valid: {', '.join(e.id for e in equations())}")
