"""The methods the benchmark compares, each a small callable on a case.

Integration methods take an :class:`IntegrationCase` (one geometry and load, a sweep of
fluid parameters) and return the case's quantity (RED or W_D) per sweep point.
Evaluator methods take the nine ``state_carreau`` arguments and return the five outputs
(θ, θ', r̄, r̄', M̄).  Derivative methods return (θ', r̄') at ψ.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Callable, ClassVar

import numpy as np

from ..evaluators.backends import get_backend
from . import handwritten

# ---------------------------------------------------------------- integration cases



#: the film law of the integration cases and of the (α_L, δ_L) map: the paper's Carreau
#: and Newtonian variants, by their scene names (data: the registry says what they are)
FLUID = "carreau"
MAP_FLUID = "newtonian"

@dataclass(frozen=True)
class IntegrationCase:
    """One geometry and load with a sweep of P fluid-parameter points.

    :class:`RampCase` integrates in ψ from 0 to ``psi_end`` at ``psidot``;
    :class:`SineCase` follows ψ = A sin(Ωt) over the first quarter (``part`` "quarter") or
    one cycle ("cycle").  ``quantity`` is "RED" or "W_D".  Sweep arrays have one entry per
    point.  The methods ask the case for what differs between the two paths.
    """

    name: str
    quantity: str
    eta: float
    theta0: float
    K_s: float
    tau_f: np.ndarray
    tau_c: np.ndarray
    mu_ratio: np.ndarray
    m: np.ndarray
    psi_end: float = math.nan
    psidot: float = 1.0
    amplitude: float = math.nan
    omega: float = math.nan
    part: str = "quarter"
    description: str = ""
    #: sweep indices that carry a 50-digit reference (errors are measured there)
    ref_index: tuple[int, ...] = field(default=())

    @property
    def size(self) -> int:
        return int(np.size(self.tau_f))

    def subset(self, index) -> "IntegrationCase":
        """The same case restricted to the sweep points ``index``."""
        idx = np.asarray(index, dtype=int)
        return type(self)(**{**self.__dict__, "tau_f": self.tau_f[idx],
                                  "tau_c": self.tau_c[idx], "mu_ratio": self.mu_ratio[idx],
                                  "m": self.m[idx], "ref_index": tuple(range(idx.size))})

    #: the scripts' number of samples of the published method
    published_points: ClassVar[int] = 100

    @property
    def end(self) -> float:
        """ψ at the end of the load (ψ_end, or the amplitude of a sine)."""
        raise NotImplementedError

    def interval(self, pe: float) -> tuple[float, float]:
        """The engaged interval in the integration variable from ψ_e."""
        raise NotImplementedError

    def integrand(self, term, sign: float = 1.0) -> Callable:
        """x → M̄_fluid in the integration variable (× dψ/du for a sine)."""
        raise NotImplementedError

    def scalar_integrand(self, term, sign: float = 1.0) -> Callable:
        """The same integrand on one float, for scipy's quad."""
        raise NotImplementedError

    @property
    def arcs(self) -> tuple[float, ...]:
        """The signs of ψ̇ on the engaged arcs integrated (one, or rising and falling)."""
        return (1.0,)

    def default(self, rtol: float, backend: str) -> np.ndarray:
        """The project's tolerance-driven integrator (numerics.energy) on the case."""
        raise NotImplementedError

    def published_grid(self, N: int):
        """The scripts' uniform grid from ψ = 0 (ramp) or t = 0 (sine): (ψ, ψ̇)."""
        raise NotImplementedError

    #: whether the vectorized published port computes the case's quantity
    @property
    def vectorized_published(self) -> bool:
        return self.quantity == "RED"

    def published_vectorized(self, kw: dict) -> np.ndarray:
        raise NotImplementedError

    def reference(self, fluid) -> float:
        """The 50-digit value of the case's quantity for one fluid point."""
        raise NotImplementedError


@dataclass(frozen=True)
class RampCase(IntegrationCase):
    @property
    def end(self) -> float:
        return self.psi_end

    def interval(self, pe: float) -> tuple[float, float]:
        return pe, self.psi_end

    def integrand(self, term, sign: float = 1.0) -> Callable:
        return lambda x: term(x, self.psidot)

    def scalar_integrand(self, term, sign: float = 1.0) -> Callable:
        return lambda x: float(term(x, self.psidot))

    def default(self, rtol: float, backend: str) -> np.ndarray:
        from ..numerics import energy

        e = energy.ramp_energy(self.eta, self.theta0, self.psidot, self.psi_end, self.K_s,
                               **_fluid_kw(self, rtol, backend))
        return e.RED if self.quantity == "RED" else e.W_D

    def reference(self, fluid) -> float:
        from . import reference as R

        if self.quantity == "RED":
            return R.ramp_RED(self.eta, self.theta0, self.psi_end, self.psidot, self.K_s,
                              fluid)[0]
        return R.ramp_WD(self.eta, self.theta0, self.psi_end, self.psidot, fluid)[0]

    def published_grid(self, N: int):
        psi = np.linspace(0.0, self.psi_end, N)
        return psi, np.full(N, self.psidot)

    def published_vectorized(self, kw: dict) -> np.ndarray:
        from ..loads.published import published_trapezoid_red

        return published_trapezoid_red(self.eta, self.theta0, self.K_s, self.tau_f,
                                       kind="ramp", psidot=self.psidot,
                                       psi_end=self.psi_end, **kw)


@dataclass(frozen=True)
class SineCase(IntegrationCase):
    part: str = "quarter"
    published_points: ClassVar[int] = 200

    @property
    def end(self) -> float:
        return self.amplitude

    def interval(self, pe: float) -> tuple[float, float]:
        return math.asin(min(1.0, pe / self.amplitude)), math.pi / 2

    def integrand(self, term, sign: float = 1.0) -> Callable:
        A, W = self.amplitude, self.omega

        def f(u):
            c = np.cos(u)
            return term(A * np.sin(u), sign * A * W * c) * (sign * A * c)
        return f

    def scalar_integrand(self, term, sign: float = 1.0) -> Callable:
        A, W = self.amplitude, self.omega

        def f(u):
            c = math.cos(u)
            return float(term(A * math.sin(u), sign * A * W * c)) * sign * A * c
        return f

    @property
    def arcs(self) -> tuple[float, ...]:
        return (1.0, -1.0) if self.part == "cycle" else (1.0,)

    def default(self, rtol: float, backend: str) -> np.ndarray:
        from ..numerics import energy

        e = energy.sine_energy(self.eta, self.theta0, self.amplitude, self.omega, self.K_s,
                               **_fluid_kw(self, rtol, backend))
        if self.part == "quarter":
            return e.RED_quarter if self.quantity == "RED" else e.W_quarter
        return e.RED_cycle if self.quantity == "RED" else e.W_cycle

    def reference(self, fluid) -> float:
        from . import reference as R

        if self.quantity == "RED" and self.part == "quarter":
            return R.sine_RED_quarter(self.eta, self.theta0, self.amplitude, self.omega,
                                      self.K_s, fluid)[0]
        return R.sine_WD(self.eta, self.theta0, self.amplitude, self.omega, fluid,
                         self.part)[0]

    def published_grid(self, N: int):
        T = 2 * math.pi / self.omega
        t = np.linspace(0.0, T / 4 if self.part == "quarter" else T, N)
        return (self.amplitude * np.sin(self.omega * t),
                self.amplitude * self.omega * np.cos(self.omega * t))

    @property
    def vectorized_published(self) -> bool:
        return self.quantity == "RED" and self.part == "quarter"

    def published_vectorized(self, kw: dict) -> np.ndarray:
        from ..loads.published import published_trapezoid_red

        return published_trapezoid_red(self.eta, self.theta0, self.K_s, self.tau_f,
                                       kind="sine", amplitude=self.amplitude,
                                       omega=np.full(self.size, self.omega), **kw)


def _fluid_kw(case: IntegrationCase, rtol: float, backend: str) -> dict:
    return dict(fluid=FLUID, tau_f=case.tau_f, tau_c=case.tau_c, mu_ratio=case.mu_ratio,
                m=case.m, rtol=rtol, backend=backend)


@lru_cache(maxsize=256)
def _psi_engage(eta: float, theta0: float, end: float) -> float:
    """ψ_e of the case, or +inf when θ0 ≥ θ(end) (the scales never engage)."""
    from ..numerics.roots import psi_engage

    be = get_backend("numpy")
    if not theta0 < float(be.theta(end, eta)):
        return math.inf
    return float(psi_engage(eta, theta0))


def engaged_interval(case: IntegrationCase) -> tuple[float, float] | None:
    """The engaged interval in the integration variable (ψ for a ramp, u = Ωt for a sine,
    first quarter), or None when the scales never engage."""
    pe = _psi_engage(case.eta, case.theta0, case.end)
    if not math.isfinite(pe):
        return None
    return case.interval(pe)


def _film_term(be, values: dict) -> Callable:
    """The benchmark's film term (the case's fluid, a registry variant) as f(ψ, ψ̇), every
    other argument bound by name."""
    from ..evaluators import registry
    from ..numerics.energy import paper_effects

    info = registry.effects()[paper_effects(FLUID)[-1]]
    return registry.bind(be, info.moment, values, free=("psi", "psidot"))


def _case_values(case: IntegrationCase, index=None) -> dict:
    cols = {"tau_f": case.tau_f, "tau_c": case.tau_c, "mu_ratio": case.mu_ratio, "m": case.m}
    if index is None:
        vals = {k: np.asarray(v, float)[:, None] for k, v in cols.items()}
    else:
        vals = {k: float(np.asarray(v)[index]) for k, v in cols.items()}
    return {"eta": case.eta, **vals}


def _integrand(case: IntegrationCase, backend: str, sign: float = 1.0) -> Callable:
    """x (points × nodes) → M̄_fluid (× dψ/du for a sine), parameters broadcast per row."""
    return case.integrand(_film_term(get_backend(backend), _case_values(case)), sign)


def _segments(case: IntegrationCase):
    """(lo, hi, sign) segments to integrate: one for a ramp or sine quarter, the rising and
    falling arcs for a full cycle (the falling one in u' = π − u with ψ̇ < 0)."""
    iv = engaged_interval(case)
    if iv is None:
        return []
    return [(iv[0], iv[1], sign) for sign in case.arcs]


def elastic_energy(case: IntegrationCase) -> float:
    """U_el at the end of the load (peak for a sine) from the generated energies."""
    from ..numerics.energy import stored_energy

    return float(stored_energy(case.end, case.eta, case.theta0, case.K_s))


def _finish(case: IntegrationCase, W: np.ndarray) -> np.ndarray:
    if case.quantity == "W_D":
        return W
    U = elastic_energy(case)
    return W / (U + W)


def _nodes_rule(case: IntegrationCase, rule: Callable[[Callable, float, float], np.ndarray],
                backend: str) -> np.ndarray:
    W = np.zeros(case.size)
    for lo, hi, sign in _segments(case):
        W = W + rule(_integrand(case, backend, sign), lo, hi)
    return _finish(case, W)


def gauss_legendre(case: IntegrationCase, n: int, backend: str = "c") -> np.ndarray:
    """n-point Gauss–Legendre on the engaged interval (one panel), all points at once."""
    x, w = np.polynomial.legendre.leggauss(n)

    def rule(f, lo, hi):
        half = 0.5 * (hi - lo)
        return half * (f(0.5 * (lo + hi) + half * x[None, :]) @ w)
    return _nodes_rule(case, rule, backend)


def trapezoid(case: IntegrationCase, N: int, backend: str = "c") -> np.ndarray:
    """Composite trapezoid on N uniform points of the engaged interval."""
    def rule(f, lo, hi):
        x = np.linspace(lo, hi, N)
        return np.trapezoid(f(x[None, :]), x, axis=-1)
    return _nodes_rule(case, rule, backend)


def simpson(case: IntegrationCase, N: int, backend: str = "c") -> np.ndarray:
    """Composite Simpson (scipy.integrate.simpson) on N uniform points of the engaged
    interval (N odd)."""
    from scipy.integrate import simpson as _simpson

    def rule(f, lo, hi):
        x = np.linspace(lo, hi, N)
        return _simpson(f(x[None, :]), x=x, axis=-1)
    return _nodes_rule(case, rule, backend)


def default(case: IntegrationCase, rtol: float = 1e-10, backend: str = "c") -> np.ndarray:
    """The project's tolerance-driven integrator (numerics.energy), vectorized over points."""
    return case.default(rtol, backend)


def scipy_quad(case: IntegrationCase, epsrel: float = 1e-10) -> np.ndarray:
    """scipy.integrate.quad per parameter point on the engaged interval (scalar calls)."""
    from scipy.integrate import quad

    be = get_backend("numpy")
    out = np.zeros(case.size)
    for i in range(case.size):
        term = _film_term(be, _case_values(case, i))
        for lo, hi, sign in _segments(case):
            f = case.scalar_integrand(term, sign)
            out[i] += quad(f, lo, hi, epsabs=0.0, epsrel=epsrel, limit=200)[0]
    return _finish(case, out)


def published(case: IntegrationCase, N: int | None = None) -> np.ndarray:
    """The authors' method as a user would port it: for each parameter point, the hand-
    written NumPy on a uniform grid from 0, MATLAB heaviside (H(0) = 0.5) and trapz;
    RED = trapz(ψ, M̄_fluid)/trapz(ψ, M̄_total)."""
    N = N or case.published_points
    psi, psidot = case.published_grid(N)
    out = np.empty(case.size)
    for i in range(case.size):
        th, dth, rb, drb = handwritten.kinematics(psi, case.eta)
        Hv = np.heaviside(th - case.theta0, 0.5)
        Mf = (case.tau_f[i] * psidot * drb**2
              * handwritten.carreau_factor(drb, psidot, case.tau_c[i], case.mu_ratio[i],
                                           case.m[i]) * Hv)
        Mt = psi + case.K_s * (th - case.theta0) * dth * Hv + Mf
        wd = np.trapezoid(Mf, psi)
        out[i] = wd if case.quantity == "W_D" else wd / np.trapezoid(Mt, psi)
    return out


def published_vectorized(case: IntegrationCase, N: int | None = None,
                         backend: str = "c") -> np.ndarray:
    """The same published method vectorized over the sweep (numerics.energy's port)."""
    if not case.vectorized_published:
        raise ValueError("the vectorized published port computes RED of a ramp or quarter")
    return case.published_vectorized(dict(fluid=FLUID, tau_c=case.tau_c,
                                          mu_ratio=case.mu_ratio, m=case.m, points=N,
                                          backend=backend))


# ---------------------------------------------------------------- Newtonian map (Fig. 6)


def newtonian_map_separable(eta: float, theta0: float, psi_end: float, psidot: float,
                            K_s: float, tau_f: np.ndarray) -> np.ndarray:
    """RED on a (α_L, δ_L) map: one geometry integral, then τ_f ψ̇ G per point."""
    from ..numerics.energy import ramp_energy

    e = ramp_energy(eta, theta0, psidot, psi_end, K_s, fluid=MAP_FLUID, tau_f=tau_f)
    return e.RED


def newtonian_map_pointwise(eta: float, theta0: float, psi_end: float, psidot: float,
                            K_s: float, tau_f: np.ndarray) -> np.ndarray:
    """The same map point by point: the adaptive integral of M̄_fluid at every point."""
    from ..numerics.energy import ramp_energy

    flat = np.ravel(tau_f)
    out = np.empty(flat.size)
    for i, tf in enumerate(flat):
        # the Carreau integrand with m = 1 is the Newtonian one, without the separable path
        out[i] = ramp_energy(eta, theta0, psidot, psi_end, K_s, fluid=FLUID, tau_f=tf,
                             tau_c=0.0, mu_ratio=0.0, m=1.0).RED
    return out.reshape(np.shape(tau_f))


# ---------------------------------------------------------------- evaluators

STATE_OUTPUTS = ("theta", "dtheta_dpsi", "rbar", "drbar_dpsi", "Mbar")


def generated(backend: str) -> Callable:
    """The generated fused state_carreau of ``backend``."""
    return get_backend(backend, fallback=False).state_carreau


def handwritten_state() -> Callable:
    return handwritten.state_carreau


@lru_cache(maxsize=None)
def _sympy_state_exprs():
    from ..evaluators.reference import expressions

    return expressions("state_carreau")


def _state_symbols():
    from ..evaluators.reference import arguments
    from ..model.groups import GROUPS
    from ..symbols import SYMBOLS

    table = {**SYMBOLS, **{k: g.symbol for k, g in GROUPS.items()}}
    return [table[a] for a in arguments("state_carreau")]


@lru_cache(maxsize=None)
def lambdified(cse: bool) -> Callable:
    """sympy.lambdify of the unsimplified, unrewritten state expressions (NumPy)."""
    import sympy as sp

    fn = sp.lambdify(_state_symbols(), list(_sympy_state_exprs()), modules="numpy", cse=cse)

    def call(*args):
        with np.errstate(all="ignore"):
            return tuple(np.broadcast_to(v, np.broadcast_shapes(*map(np.shape, args)))
                         for v in fn(*args))
    return call


def sympy_evalf() -> Callable:
    """SymPy subs/evalf per point (15 digits): the slowest thing a user might do."""
    exprs = _sympy_state_exprs()
    syms = _state_symbols()

    def call(*args):
        arrs = np.broadcast_arrays(*(np.asarray(a, float) for a in args))
        out = [np.empty(arrs[0].shape) for _ in exprs]
        for idx in np.ndindex(arrs[0].shape):
            subs = {s: a[idx] for s, a in zip(syms, arrs)}
            for o, e in zip(out, exprs):
                o[idx] = float(e.evalf(15, subs=subs))
        return tuple(out)
    return call


def float32(fn: Callable) -> Callable:
    """``fn`` fed float32 arrays (what a user choosing single precision would do)."""
    def call(*args):
        return fn(*(np.asarray(a, np.float32) for a in args))
    return call


# ---------------------------------------------------------------- derivatives


def derivatives_generated(backend: str = "numpy") -> Callable:
    """θ' and r̄' from the generated symbolic derivatives."""
    be = get_backend(backend)
    return lambda psi, eta: (be.dtheta_dpsi(psi, eta), be.drbar_dpsi(psi, eta))


def derivatives_fd(step: float, backend: str = "numpy") -> Callable:
    """θ' and r̄' by central differences of the generated θ and r̄ with a relative step."""
    be = get_backend(backend)

    def call(psi, eta):
        h = step * np.maximum(np.abs(psi), 1e-300)
        hp, hm = psi + h, psi - h
        dx = hp - hm  # the step actually taken in binary
        return ((be.theta(hp, eta) - be.theta(hm, eta)) / dx,
                (be.rbar(hp, eta) - be.rbar(hm, eta)) / dx)
    return call
