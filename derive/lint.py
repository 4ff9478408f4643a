"""python -m derive --lint: what each effect and parameter still lacks, one line each.

A model change touches more places than its energy term: the parameter table (a meaning,
a unit, DIMENSIONS, a finite band, the sign SymPy may assume, a default or a scene key it
requires), the groups through which M̄ sees dimensional inputs, the effect's own entry,
and the units a result reports its groups in.  The tests find each omission, one
traceback at a time and after a full derive; this reads the symbolic model (never the
manifest, so it works before derive has run) and names every one at once, with the file
it goes in.  Its rules are the ones the tests hold the model to (tests/model/test_model.py,
tests/samples.py, the scene's validation); no C compiler, no code generation.
"""
from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import sympy as sp


@dataclass(frozen=True, order=True)
class Finding:
    """One thing missing: whose it is, what is missing, and the file it goes in."""

    subject: str
    missing: str
    where: str

    def line(self) -> str:
        return f"{self.subject}: {self.missing} ({self.where})"


def _where(module) -> str:
    """A module's file relative to the checkout (or the installed tree): where to edit."""
    path = Path(module.__file__).resolve()
    root = Path(sys.modules["scalebeam_sym"].__file__).resolve().parent.parent
    try:
        return path.relative_to(root).as_posix()
    except ValueError:
        return path.name


# --- units ------------------------------------------------------------------------------

#: (M, L, T) of the unit symbols the parameter table writes
_UNITS = {"1": (0, 0, 0), "rad": (0, 0, 0), "deg": (0, 0, 0), "m": (0, 1, 0), "s": (0, 0, 1),
          "kg": (1, 0, 0), "g": (1, 0, 0), "N": (1, 1, -2), "Pa": (1, -1, -2),
          "J": (1, 2, -2), "W": (1, 2, -3), "Hz": (0, 0, -1)}
_FACTOR = re.compile(r"^([A-Za-z]+|1)(?:\^(-?\d+))?$")


def unit_dimensions(unit: str) -> tuple[int, int, int] | None:
    """(M, L, T) of a unit written as the table writes them ("Pa s", "kg/m^3", "rad/s");
    None when it is not understood."""
    total = [0, 0, 0]
    for i, part in enumerate(unit.split("/")):
        factors = part.replace("*", " ").replace("·", " ").split()
        if not factors:
            return None
        for f in factors:
            match = _FACTOR.match(f)
            if not match or match.group(1) not in _UNITS:
                return None
            power = int(match.group(2) or 1) * (1 if i == 0 else -1)
            for k, dim in enumerate(_UNITS[match.group(1)]):
                total[k] += power * dim
    return tuple(total)


#: a unit factor raised to a name rather than an integer: "s^n", "s^(n-1)", "s^n_fl"
_NAMED_POWER = re.compile(r"^[A-Za-z]+\^\(?-?[A-Za-z_][^()]*\)?$")


def parameter_exponent(unit: str) -> bool:
    """Whether a factor of ``unit`` has a parameter for its exponent (a power law's
    consistency K in "Pa s^n")."""
    return any(_NAMED_POWER.match(f) for part in unit.split("/")
               for f in part.replace("*", " ").replace("·", " ").split())


def unit_problem(unit: str) -> str | None:
    """Why lint cannot give ``unit`` its dimensions, in one line; None when it can."""
    if unit_dimensions(unit) is not None:
        return None
    if parameter_exponent(unit):
        # the dimension of K would change with the value of n: no DIMENSIONS entry, no
        # group, no rescaling check can hold for it, whatever its value
        return (f"unit {unit!r} has a parameter for an exponent, and a dimension cannot "
                "depend on a value: reparametrize with fixed units, K γ̇^(n−1) = "
                "μ_K (Λ_K γ̇)^(n−1) with μ_K in Pa s and Λ_K in s; on the film's keys, "
                "μ0 (Λ γ̇)^(m−1) (docs/changing-the-model.md)")
    return (f"unit {unit!r} is not one lint understands (SI symbols {', '.join(_UNITS)}, "
            "with ^, spaces and /)")


_LAMBDA = sp.symbols("lambda_M lambda_L lambda_T", positive=True)


def _scaling(names, dims: dict) -> dict:
    """Each symbol of ``names`` with known dimensions times λ_M^a λ_L^b λ_T^c."""
    from scalebeam_sym.symbols import SYMBOLS

    out = {}
    for n in names:
        if n in dims and n in SYMBOLS and any(dims[n]):
            factor = sp.Mul(*(lam ** p for lam, p in zip(_LAMBDA, dims[n])))
            out[SYMBOLS[n]] = SYMBOLS[n] * factor
    return out


def expression_dimensions(expr: sp.Expr, dims: dict) -> tuple[int, int, int] | None:
    """(M, L, T) of a monomial in the table's parameters; None if it has none (a sum of
    terms of different dimensions, or a symbol without DIMENSIONS)."""
    if any(s.name not in dims for s in expr.free_symbols):
        return None
    scaled = expr.xreplace(_scaling({s.name for s in expr.free_symbols}, dims))
    ratio = sp.powsimp(sp.simplify(scaled / expr), force=True)
    powers = ratio.as_powers_dict()
    if ratio.free_symbols - set(_LAMBDA) or sp.Mul(*(b ** e for b, e in powers.items()
                                                    if b in _LAMBDA)) != ratio:
        return None
    out = tuple(powers.get(lam, 0) for lam in _LAMBDA)
    return tuple(int(p) for p in out) if all(p.is_Integer for p in map(sp.S, out)) else None


# --- the sample a test draws for a parameter --------------------------------------------

def band_sample(p) -> float | None:
    """A valid value of parameter row ``p`` from its band alone (the geometric middle of a
    positive band, the middle of one that spans zero); None without a finite band.
    tests/samples.py draws it for a parameter that has no default."""
    if not (math.isfinite(p.lower) and math.isfinite(p.upper)) or p.lower >= p.upper:
        return None
    if p.lower >= 0:
        lo = p.lower if p.lower > 0 else p.upper * 1e-6
        value = math.sqrt(lo * p.upper)
    else:
        value = 0.5 * (p.lower + p.upper) + 0.3 * (p.upper - p.lower) / 2
    return value if p.contains(value) else None


def table_sample(p) -> float | None:
    """The value a test takes for ``p``: its default when valid, else :func:`band_sample`."""
    if p.default is not None and p.contains(p.default):
        return float(p.default)
    return band_sample(p)


# --- the checks -------------------------------------------------------------------------

class _Model:
    """The symbolic model as lint reads it, with the files each part is written in."""

    def __init__(self):
        from scalebeam_sym import symbols
        from scalebeam_sym.scene import keys as scene_keys, scene
        from scalebeam_sym.model import effects, energies, groups, moment

        self.symbols, self.effects, self.groups, self.moment = symbols, effects, groups, moment
        self.scene, self.scene_keys = scene, scene_keys
        self.files = {"symbols": _where(symbols), "effects": _where(effects),
                      "groups": _where(groups), "energies": _where(energies),
                      "scene": _where(scene)}
        self.PARAMS = symbols.PARAMS
        self.DIMENSIONS = symbols.DIMENSIONS
        self.EFFECTS = dict(effects.EFFECTS)
        self.GROUPS = dict(groups.GROUPS)
        from .spec import KIN_ARGS

        self.kinematic = {a.name for a in KIN_ARGS} - {"psi"}
        self.placeholders = {moment.TH, moment.DTH, moment.RB, moment.DRB}
        self.keys = {k.path: k for k in scene_keys._param_keys()}


def _param_findings(m: _Model) -> list[Finding]:
    """What a row of the parameter table lacks, whichever effect uses it."""
    f, sym = [], m.files["symbols"]
    for name, p in m.PARAMS.items():
        who = f"parameter {name!r}"
        if not p.meaning.strip():
            f.append(Finding(who, "no meaning (its documentation)", sym))
        if not p.latex.strip():
            f.append(Finding(who, "no LaTeX name", sym))
        dims = m.DIMENSIONS.get(name)
        if dims is None:
            f.append(Finding(who, "no DIMENSIONS entry", sym))
        ud = unit_dimensions(p.unit)
        if ud is None:
            f.append(Finding(who, unit_problem(p.unit), sym))
        elif dims is not None and tuple(dims) != ud:
            f.append(Finding(who, f"unit {p.unit!r} is (M, L, T) = {ud}, DIMENSIONS says "
                             f"{tuple(dims)}", sym))
        finite = math.isfinite(p.lower) and math.isfinite(p.upper) and p.lower < p.upper
        if not finite:
            f.append(Finding(who, f"no finite valid range ({p.range_text()}): the table's "
                             "bands are wide but finite", sym))
        if p.default is not None and not p.contains(p.default):
            f.append(Finding(who, f"default {p.default!r} outside its range {p.range_text()}",
                             sym))
        if table_sample(p) is None:
            f.append(Finding(who, "no sample value for the tests (tests/samples.py takes "
                             "the default, or a point of a finite band)", sym))
        f += _sign_findings(who, p, sym)
    for name in m.DIMENSIONS:
        if name not in m.PARAMS:
            f.append(Finding(f"parameter {name!r}", "a DIMENSIONS entry but no PARAMS row",
                             sym))
    return f


def _sign_findings(who: str, p, sym: str) -> list[Finding]:
    """The SymPy sign (_POSITIVE, _NONNEGATIVE or real) against what the band admits."""
    s = p.symbol
    positive_band = p.lower > 0 or (p.lower == 0 and p.lower_open)
    nonnegative_band = p.lower >= 0
    if positive_band and not (s.is_positive or s.is_nonnegative):
        return [Finding(who, f"its range {p.range_text()} is positive but it is in neither "
                        "_POSITIVE nor _NONNEGATIVE (SymPy cannot use its sign)", sym)]
    if nonnegative_band and not positive_band and not s.is_nonnegative:
        return [Finding(who, f"its range {p.range_text()} is nonnegative but it is not in "
                        "_NONNEGATIVE (SymPy cannot use its sign)", sym)]
    if s.is_positive and not positive_band:
        return [Finding(who, f"in _POSITIVE, but its range {p.range_text()} admits "
                        "values that are not", sym)]
    if s.is_nonnegative and not nonnegative_band:
        return [Finding(who, f"in _NONNEGATIVE, but its range {p.range_text()} admits "
                        "negative values", sym)]
    return []


def _group_findings(m: _Model) -> list[Finding]:
    f, grp = [], m.files["groups"]
    for name, g in m.GROUPS.items():
        who = f"group {name!r}"
        if g.symbol.name != name:
            f.append(Finding(who, f"its symbol is named {g.symbol.name!r}", grp))
        if not g.meaning.strip():
            f.append(Finding(who, "no meaning (its documentation)", grp))
        definition = g.definition.subs(m.symbols.l, m.symbols.eta * m.symbols.d)
        unknown = sorted(s.name for s in definition.free_symbols if s.name not in m.PARAMS)
        for u in unknown:
            f.append(Finding(who, f"its definition uses {u!r}, which has no PARAMS row",
                             m.files["symbols"]))
        if g.solves_for not in definition.free_symbols:
            f.append(Finding(who, f"solves_for {g.solves_for} is not in its definition", grp))
        ud = unit_dimensions(g.unit)
        dims = expression_dimensions(definition, m.DIMENSIONS) if not unknown else None
        if ud is None:
            f.append(Finding(who, unit_problem(g.unit), grp))
        elif not unknown and dims != ud:
            f.append(Finding(who, f"unit {g.unit!r} is (M, L, T) = {ud}, its definition's "
                             f"DIMENSIONS give {dims}", grp))
        s = g.symbol
        if definition.is_nonnegative and not s.is_nonnegative:
            f.append(Finding(who, "its definition is "
                             f"{'positive' if definition.is_positive else 'nonnegative'} "
                             "but its symbol is declared without that sign", grp))
        elif s.is_nonnegative and not definition.is_nonnegative:
            f.append(Finding(who, "its symbol is declared "
                             f"{'positive' if s.is_positive else 'nonnegative'}, which its "
                             "definition is not shown to be", grp))
        # a result reports a group in its unit from the manifest; a name the scene
        # derives for itself would be reported twice, in two meanings
        if name in m.scene.DERIVED_UNITS:
            f.append(Finding(who, "named like a value the scene derives "
                             f"({', '.join(m.scene.DERIVED_UNITS)}); rename it",
                             m.files["scene"]))
    return f


def _runtime_params(m: _Model, term: sp.Expr) -> set[str]:
    """The dimensional inputs a term's evaluation needs: its parameters, each group
    replaced by the parameters it is made of, and the kinematics' when it has θ or r̄."""
    out = set()
    for s in term.free_symbols - m.placeholders:
        if s.name in m.GROUPS:
            g = m.GROUPS[s.name]
            out |= {x.name for x in g.definition.subs(m.symbols.l, m.symbols.eta * m.symbols.d)
                    .free_symbols}
        else:
            out.add(s.name)
    if term.free_symbols & m.placeholders:
        out |= m.kinematic
    return out


def _effect_findings(m: _Model, name: str, eff) -> list[Finding]:
    who, eff_file, sym = f"effect {name!r}", m.files["effects"], m.files["symbols"]
    f = []
    if eff.kind not in ("stored", "dissipated"):
        f.append(Finding(who, f"kind {eff.kind!r} is neither 'stored' nor 'dissipated'",
                         eff_file))
    if not eff.description.strip():
        f.append(Finding(who, "no description (its documentation)", eff_file))
    tokens = {e.scene_token for e in m.EFFECTS.values()}
    for r in eff.requires:
        if r not in tokens:
            f.append(Finding(who, f"requires {r!r}, which is no effect's token", eff_file))
    for k in eff.required_keys:
        if k not in m.keys:
            f.append(Finding(who, f"required key {k!r} is not the scene key of a parameter "
                             "(a PARAMS row with table=)", sym))
    for g in eff.groups:
        if g not in m.GROUPS:
            f.append(Finding(who, f"names group {g!r}, which GROUPS does not define",
                             m.files["groups"]))
    for p in eff.params:
        if p not in m.PARAMS:
            f.append(Finding(who, f"lists parameter {p!r}, which has no PARAMS row", sym))
    try:
        dimensional = m.moment.moment_term_dimensional(name)
        term = m.moment.moment_term(name)
        energy = m.moment.energy_term(name) if eff.kind == "stored" else sp.Integer(0)
    except Exception as exc:  # any SymPy failure: the rest cannot be judged
        return f + [Finding(who, f"its M̄ cannot be derived ({type(exc).__name__}: "
                            f"{str(exc).splitlines()[0][:160] if str(exc) else ''})",
                            m.files["energies"])]
    state = {"psi", "psidot"} | m.kinematic
    raw = {s.name for s in dimensional.free_symbols - m.placeholders}
    for p in sorted(raw - state - set(m.GROUPS)):
        if p not in m.PARAMS:
            if p not in eff.params:  # a listed one is reported above
                f.append(Finding(f"{who}, parameter {p!r}", "no PARAMS row", sym))
        elif p not in eff.params:
            f.append(Finding(f"{who}, parameter {p!r}", "its M̄ uses it but its params do "
                             "not list it", eff_file))
    f += _group_use(m, name, eff, term, who)
    f += _dimensionless(m, name, dimensional, who)
    needed = _runtime_params(m, term) | _runtime_params(m, energy)
    for p in sorted(needed - {"psi", "psidot"}):
        row = m.PARAMS.get(p)
        if row is None:
            continue  # reported above, or by its group
        if row.table is None:
            f.append(Finding(f"{who}, parameter {p!r}", "not a scene key (give its row "
                             "table='beam'|'scales'|'fluid')", sym))
            continue
        path = f"{row.table}.{p}"
        key = m.keys.get(path)
        default = key.default if key is not None else row.default
        if default is None and path not in m.scene_keys.GEOMETRY \
                and path not in eff.required_keys:
            f.append(Finding(f"{who}, parameter {p!r}", f"no default ({sym}) and "
                             f"{path!r} not in the effect's required_keys", eff_file))
    return f


def _group_use(m: _Model, name: str, eff, term: sp.Expr, who: str) -> list[Finding]:
    """Every dimensional input reaches M̄ through a group the effect declares (the rule
    of tests/model/test_model.py: what is left is the state, the kinematics' parameters, and
    the effect's own dimensionless parameters or time scales no group absorbs)."""
    f = []
    absorbed = set()
    for g in eff.groups:
        if g in m.GROUPS:
            absorbed |= {s.name for s in m.GROUPS[g].definition.subs(
                m.symbols.l, m.symbols.eta * m.symbols.d).free_symbols}
    own = {p for p in eff.params if p not in absorbed and p in m.DIMENSIONS
           and tuple(m.DIMENSIONS[p]) in ((0, 0, 0), (0, 0, 1))}
    allowed = {"psi", "psidot"} | m.kinematic | own | set(m.GROUPS)
    outside = sorted(s.name for s in term.free_symbols - m.placeholders
                     if s.name not in allowed and s.name in eff.params
                     # a missing DIMENSIONS entry is reported; a group cannot be judged
                     and s.name in m.DIMENSIONS)
    if outside:
        f.append(Finding(who, f"its M̄ depends on {', '.join(outside)} outside any group "
                         "(define a dimensionless group or time scale of them in GROUPS and "
                         "name it in the effect's groups)", m.files["groups"]))
    used = {g for g, grp in m.GROUPS.items() if grp.symbol in term.free_symbols}
    for g in sorted(used - set(eff.groups)):
        f.append(Finding(who, f"its M̄ uses group {g!r} but its groups do not name it",
                         m.files["effects"]))
    for g in sorted(set(eff.groups) & set(m.GROUPS) - used):
        f.append(Finding(who, f"names group {g!r}, which its M̄ does not use",
                         m.files["effects"]))
    return f


def _dimensionless(m: _Model, name: str, dimensional: sp.Expr, who: str) -> list[Finding]:
    """M̄ is a pure number: rescaling the units (by DIMENSIONS) leaves it unchanged, at a
    point of the table's samples (30 digits; a wrong DIMENSIONS entry moves it by a
    power of 7/3, 5/11 or 13/4)."""
    names = {s.name for s in dimensional.free_symbols - m.placeholders}
    if any(n not in m.PARAMS or n not in m.DIMENSIONS for n in names):
        return []  # reported as a missing row or DIMENSIONS entry
    values = {}
    for n in names:
        v = table_sample(m.PARAMS[n])
        values[m.PARAMS[n].symbol] = sp.Rational(repr(v if v else 0.37))
    values.update(dict(zip(sorted(m.placeholders, key=lambda s: s.name),
                           (sp.Rational(61, 100), sp.Rational(31, 10), sp.Rational(87, 100),
                            sp.Rational(23, 100)))))
    lam = dict(zip(_LAMBDA, (sp.Rational(7, 3), sp.Rational(5, 11), sp.Rational(13, 4))))
    scaled = dimensional.xreplace(_scaling(names, m.DIMENSIONS)).xreplace(lam)
    try:
        a = sp.N(dimensional.xreplace(values), 30)
        b = sp.N(scaled.xreplace(values), 30)
    except Exception:  # noqa: BLE001 (not evaluable at the sample: no verdict)
        return []
    if not (a.is_number and b.is_number) or a == 0 or not a.is_finite:
        return []
    if abs(a - b) > sp.Float("1e-20") * abs(a):
        return [Finding(who, "its M̄ is not dimensionless with the DIMENSIONS of "
                        f"{', '.join(sorted(names))}", m.files["symbols"])]
    return []


def lint() -> tuple[list[Finding], int, int]:
    """(findings, number of effects, number of parameters) of the model as imported."""
    m = _Model()
    findings = _param_findings(m) + _group_findings(m)
    for name, eff in m.EFFECTS.items():
        findings += _effect_findings(m, name, eff)
    return sorted(set(findings), key=lambda x: (x.where, x.subject, x.missing)), \
        len(m.EFFECTS), len(m.PARAMS)


def main() -> int:
    """Print one line per finding and a summary; 0 when nothing is missing, else 1."""
    findings, n_effects, n_params = lint()
    for x in findings:
        print(x.line())
    if findings:
        print(f"lint: {n_effects} effects, {n_params} parameters, {len(findings)} missing")
        return 1
    print(f"lint: {n_effects} effects, {n_params} parameters, nothing missing")
    return 0
