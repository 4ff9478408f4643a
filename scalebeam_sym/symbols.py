"""One table of the model's parameters: symbol, meaning, SI unit, valid range, default.

Everything else (the symbolic model, scenes, the CLI, paper_check) reads this table, so a
parameter is described in exactly one place.  The table itself needs no SymPy: the
symbols (``SYMBOLS`` and the module attributes ``psi``, ``eta``, ...) are made on first
access, so the numeric path (scenes, generated code) never imports SymPy.  Defaults are the paper's Results-section
values converted to SI; where the paper prints none, the value of the authors' published
scripts is used and ``source`` says so.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Param:
    """A model parameter: its SymPy symbol and what a user may set it to."""

    name: str
    latex: str
    meaning: str
    unit: str
    lower: float
    upper: float
    lower_open: bool = True
    upper_open: bool = True
    default: float | None = None
    source: str = "paper"
    #: the scene table whose key sets it (None: not a scene key, e.g. ψ or a derived area)
    table: str | None = None

    @property
    def symbol(self):
        """The SymPy symbol (imports SymPy)."""
        return _symbols()[self.name]

    def range_text(self) -> str:
        return interval_text(self.lower, self.upper, self.lower_open, self.upper_open)

    def contains(self, value: float) -> bool:
        return bool(in_interval(value, self.lower, self.upper, self.lower_open,
                                self.upper_open))


def _fmt(x: float) -> str:
    if x == math.inf:
        return "inf"
    if x == -math.inf:
        return "-inf"
    return f"{x:g}"


def interval_text(lower: float, upper: float, lower_open: bool, upper_open: bool) -> str:
    """The interval as users read it in error messages: "(0, inf)", "[0, 1.5708]"."""
    return (f"{'(' if lower_open else '['}{_fmt(lower)}, {_fmt(upper)}"
            f"{')' if upper_open else ']'}")


def in_interval(value, lower: float, upper: float, lower_open: bool, upper_open: bool):
    """Elementwise: value finite and within the interval (open or closed at each end)."""
    v = np.asarray(value, float)
    ok = np.isfinite(v)
    with np.errstate(invalid="ignore"):
        ok &= (v > lower) if lower_open else (v >= lower)
        ok &= (v < upper) if upper_open else (v <= upper)
    return ok


@dataclass(frozen=True)
class Key:
    """One scene key: its table, type, unit, valid range and default (the scene's tables
    are built of these: the parameters' rows, the registry's variants, each load's keys)."""

    table: str
    name: str
    kind: str  # "float" | "int" | "str" | "strlist" | "range" ([lower, upper] numbers)
    unit: str = "1"
    lower: float = -math.inf
    upper: float = math.inf
    lower_open: bool = True
    upper_open: bool = True
    choices: tuple[str, ...] = ()
    default: Any = None
    source: str = "paper"
    meaning: str = ""

    @property
    def path(self) -> str:
        return f"{self.table}.{self.name}" if self.table else self.name

    def range_text(self) -> str:
        if self.kind in ("str", "strlist"):
            return "one of " + ", ".join(repr(c) for c in self.choices)
        return interval_text(self.lower, self.upper, self.lower_open, self.upper_open)

    def contains(self, value) -> np.ndarray:
        return in_interval(value, self.lower, self.upper, self.lower_open, self.upper_open)


INF = math.inf
# (lower, upper, lower_open, upper_open) of the bands below
_LENGTH = (1e-9, 1e3, False, False)
_MODULUS = (1e-3, 1e15, False, False)
_VISCOSITY = (1e-6, 1e15, False, False)
_RATIO = (1e-12, 1e3, False, False)

# Valid ranges: wide but finite bands of physically meaningful values.  Far outside them
# the model's arithmetic leaves float64 (a modulus of 1e-320 Pa or a spacing of 1e308 m
# gives inf/NaN, reported as a number), so a value outside its band is refused at input.
# Each band is set by what exists, with decades of margin on both sides:
#   lengths      1 nm (a molecule) .. 1 km; beams, scales and gaps are all far inside
#   gap h        0.1 nm .. 1 m (a lubricating film is thinner than the scale spacing)
#   moduli       1e-3 Pa (softer than any gel, ~1e2 Pa) .. 1e15 Pa (diamond is ~1.2e12)
#   viscosity    1e-6 Pa s (below any gas, ~1e-5) .. 1e15 Pa s (pitch ~1e8, ice, glass)
#   density      1e-2 kg/m^3 (rarefied gas) .. 1e7 kg/m^3 (osmium is 2.3e4; the scripts'
#                default 8.54e5, read in the wrong units, must stay valid)
#   rates        |psidot| <= 1e6 rad/s (a beam bending at ultrasonic speed is out of scope)
#   time Lambda  0 .. 1e6 s (polymer melts relax in up to ~1e3 s)
#   flow index m (0, 10]: measured indices lie in 0.1..3; (τ_c ψ̇ r̄′)^(m−1) overflows
#                float64 much sooner for m beyond 10
#   ratios       alpha_L, delta_L in [1e-12, 1e3]; C_B in [1e-9, 1e9]; |n| <= 10
#                ((L/D)^n with L/D up to 1e12 stays below 1e120)
#   eta          (1, 1e3]: l/d beyond 1000 would mean scales a thousand spacings long
#   psi          (-pi, pi): psi_lock < 1.1 rad for every eta > 1
PARAMS: dict[str, Param] = {
    p.name: p
    for p in [
        Param("psi", r"\psi", "substrate curvature angle per scale spacing", "rad", -math.pi,
              math.pi),
        Param("psidot", r"\dot{\psi}", "curvature rate", "rad/s", -1e6, 1e6, False, False,
              default=1.0),
        Param("eta", r"\eta", "overlap ratio l/d", "1", 1.0, 1e3, upper_open=False,
              default=5.0),
        Param("theta0", r"\theta_0", "initial scale inclination", "rad", -math.pi / 2, math.pi / 2,
              lower_open=False, default=0.0),
        Param("d", "d", "scale spacing", "m", *_LENGTH, default=5e-3),
        Param("l", "l", "exposed scale length", "m", *_LENGTH, default=25e-3),
        Param("L", "L", "embedded scale length", "m", *_LENGTH, default=1e-3),
        Param("D", "D", "scale thickness", "m", *_LENGTH, default=0.1e-3),
        Param("H", "H", "beam height", "m", *_LENGTH, default=5e-3, source="authors' scripts"),
        Param("b", "b", "beam (and scale) width", "m", *_LENGTH, default=7e-3,
              source="authors' scripts"),
        Param("E_B", "E_B", "substrate Young's modulus", "Pa", *_MODULUS, default=0.34e6),
        Param("E_sc", "E_{sc}", "scale Young's modulus", "Pa", *_MODULUS, default=1e9),
        Param("C_B", "C_B", "scale-base stiffness coefficient", "1", 1e-9, 1e9, False, False,
              default=0.66),
        Param("n", "n", "scale-base stiffness exponent", "1", -10.0, 10.0, False, False,
              default=1.75),
        Param("mu0", r"\mu_0", "zero-shear viscosity", "Pa s", *_VISCOSITY, default=1.0),
        Param("mu_inf", r"\mu_\infty", "infinite-shear viscosity", "Pa s", 0.0, 1e15,
              lower_open=False, upper_open=False, default=0.01),
        Param("Lambda", r"\Lambda", "time constant of a rate-dependent viscosity law", "s",
              0.0, 1e6, lower_open=False, upper_open=False, default=0.05),
        Param("m", "m", "power index of a rate-dependent viscosity law (m<1 thinning, "
              "m>1 thickening)", "1", 0.0, 10.0, upper_open=False, default=1.0),
        Param("a_c", "a_c", "fluid contact area", "m^2", 1e-18, 1e6, False, False),
        Param("h", "h", "lubrication gap", "m", 1e-10, 1.0, False, False, default=1e-6),
        Param("alpha_L", r"\alpha_L", "lubrication area ratio a_c/(b l)", "1", *_RATIO,
              default=0.01),
        Param("delta_L", r"\delta_L", "lubrication gap ratio h/d", "1", *_RATIO,
              default=2e-4),
        Param("L_B", "L_B", "beam length", "m", *_LENGTH, default=64e-3),
        Param("rho_B", r"\rho_B", "substrate density", "kg/m^3", 1e-2, 1e7, False, False,
              default=854e3, source="authors' scripts (854e-9 read in mm-MPa-s units)"),
        Param("tau_B", r"\tau_B", "substrate retardation time (its viscosity over its "
              "modulus, eta_B/E_B)", "s", 0.0, 1e6, False, False, source="scene (no paper value)",
              table="beam"),
        Param("lambda_M", r"\lambda_M", "relaxation time of the film's memory (a Maxwell "
              "film, modulus mu0/lambda_M; 0: no memory)", "s", 0.0, 1e6, False, False,
              default=0.0, source="scene (no paper value)", table="fluid"),
        Param("t_b", "t_b", "rebuilding time of the film's structure (a Moore film; 0: no "
              "structure)", "s", 0.0, 1e6, False, False, default=0.0,
              source="scene (no paper value)", table="fluid"),
        Param("k_b", "k_b", "breakdown coefficient of the film's structure (its rate is "
              "k_b |rate| per unit structure)", "1", 0.0, 1e6, False, False, default=1.0,
              source="scene (no paper value)", table="fluid"),
    ]
}

@dataclass(frozen=True)
class Choice:
    """A scene key that chooses a part of the model by name and, with it, the keys of
    its parameters: they are valid only where it is chosen, the first required there."""

    table: str
    name: str
    off: str
    on: str
    params: tuple[str, ...]
    meaning: str

    @property
    def path(self) -> str:
        return f"{self.table}.{self.name}"


#: the scene's choices of the model's parts with parameters of their own
CHOICES = (
    Choice("fluid", "structure", "none", "moore", ("t_b", "k_b"),
           "the film's structure: none, or moore: a Moore structure rebuilt in t_b and "
           "broken down by k_b |rate| (t_b required; t_b = 0 is the structure-free film)"),
)


#: the parameters a scene may set, by scene table, the tables in the order their keys are
#: listed (a new parameter's row may say its own table instead)
_TABLES = {"beam": ("H", "b", "E_B", "E_sc", "L_B", "rho_B"),
           "scales": ("d", "l", "eta", "L", "D", "C_B", "n", "theta0"),
           "fluid": ("mu0", "mu_inf", "Lambda", "m", "alpha_L", "delta_L"),
           "load": ("psidot",)}
#: the scene tables of the model's parameters (every parameter's table is one of these or
#: the load's)
PARAM_TABLES = tuple(t for t in _TABLES if t != "load")
for _table, _names in _TABLES.items():
    for _name in _names:
        if PARAMS[_name].table is None:
            PARAMS[_name] = replace(PARAMS[_name], table=_table)


# Real, and positive where the physics says so, so SymPy can simplify sqrt and powers.
_POSITIVE = {"eta", "d", "l", "L", "D", "H", "b", "E_B", "E_sc", "C_B", "mu0", "a_c", "h",
             "alpha_L", "delta_L", "L_B", "rho_B", "m"}
_NONNEGATIVE = {"mu_inf", "Lambda", "tau_B", "lambda_M", "t_b", "k_b"}
_SYMBOLS: dict = {}


def _symbols() -> dict:
    """name → SymPy symbol of every parameter, made once (imports SymPy)."""
    if not _SYMBOLS:
        import sympy as sp

        for name in PARAMS:
            if name in _POSITIVE:
                _SYMBOLS[name] = sp.Symbol(name, positive=True)
            elif name in _NONNEGATIVE:
                _SYMBOLS[name] = sp.Symbol(name, nonnegative=True)
            else:
                _SYMBOLS[name] = sp.Symbol(name, real=True)
    return _SYMBOLS


def __getattr__(name: str):
    # PEP 562: `from scalebeam_sym.symbols import psi, SYMBOLS` makes the symbols lazily
    if name == "SYMBOLS":
        return _symbols()
    if name in PARAMS:
        return _symbols()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# SI base dimensions (M, L, T) of each parameter: the dimensional-consistency checks use them.
DIMENSIONS: dict[str, tuple[int, int, int]] = {
    "psi": (0, 0, 0), "psidot": (0, 0, -1), "eta": (0, 0, 0), "theta0": (0, 0, 0),
    "d": (0, 1, 0), "l": (0, 1, 0), "L": (0, 1, 0), "D": (0, 1, 0), "H": (0, 1, 0),
    "b": (0, 1, 0), "E_B": (1, -1, -2), "E_sc": (1, -1, -2), "C_B": (0, 0, 0), "n": (0, 0, 0),
    "mu0": (1, -1, -1), "mu_inf": (1, -1, -1), "Lambda": (0, 0, 1), "m": (0, 0, 0),
    "a_c": (0, 2, 0), "h": (0, 1, 0), "alpha_L": (0, 0, 0), "delta_L": (0, 0, 0),
    "L_B": (0, 1, 0), "rho_B": (1, -3, 0), "tau_B": (0, 0, 1),
    "lambda_M": (0, 0, 1), "t_b": (0, 0, 1), "k_b": (0, 0, 0),
}


def param(name: str) -> Param:
    """The table entry for ``name`` (KeyError names the valid keys)."""
    try:
        return PARAMS[name]
    except KeyError:
        raise KeyError(f"unknown parameter {name!r}; valid: {', '.join(PARAMS)}") from None
