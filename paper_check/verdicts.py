"""Printed vs derived: exact SymPy difference where decidable, random high-precision
evaluation always, and a search over plausible misprints when they disagree.

Verdicts: ``agrees``, ``disagrees`` (counterexample point and both values) or
``not checkable`` (why).  The numerical test draws random points over the equation's valid
domain and evaluates both sides with mpmath at ``DPS`` digits; "agree" means a relative
difference below ``10**-(DPS-10)`` at every point (ten digits of headroom for cancellation
in the closed forms), so a disagreement is a difference in the formula, not round-off.
"""
from __future__ import annotations

import math
import random
import signal
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Iterator

import mpmath
import sympy as sp

from scalebeam_sym import symbols as S

from . import latex as L
from .equations import Domain, Equation

DPS = 40
REL_TOL = mpmath.mpf(10) ** (-(DPS - 10))
N_POINTS = 12


@dataclass
class Comparison:
    verdict: str                      # "agrees" | "disagrees" | "not checkable"
    symbolic: str                     # "zero" | "nonzero" | "undecided"
    max_rel_diff: float
    n_points: int
    counterexample: dict | None = None
    detail: str = ""


@dataclass
class EquationResult:
    id: str
    title: str
    where: str
    printed: str
    normalized: str
    printed_sympy: list[str]
    derived_sympy: str
    derivation: str
    verdict: str
    detail: str
    comparisons: list[Comparison] = field(default_factory=list)
    correction: dict | None = None
    readings: dict[str, str] = field(default_factory=dict)

    @property
    def measured(self) -> dict:
        worst = max((c.max_rel_diff for c in self.comparisons), default=float("nan"))
        out = {"max_rel_diff": worst, "points": sum(c.n_points for c in self.comparisons),
               "symbolic": [c.symbolic for c in self.comparisons]}
        if self.correction:
            out["correction"] = self.correction
        cex = next((c.counterexample for c in self.comparisons if c.counterexample), None)
        if cex:
            out["counterexample"] = cex
        return out


# --------------------------------------------------------------------------- sampling
def _psi_lock_mp(eta_v: mpmath.mpf) -> mpmath.mpf:
    return mpmath.findroot(lambda x: eta_v * x * mpmath.cos(x / 2) - 1, 1 / eta_v)


def sample_points(domain: Domain, free: set[sp.Symbol], n: int, seed: int = 1) -> list[dict]:
    """``n`` random points (mpmath values) over ``domain`` for the symbols in ``free``."""
    rng = random.Random(seed)
    pts = []
    for _ in range(n):
        p: dict[sp.Symbol, mpmath.mpf] = {}
        for sym, (lo, hi) in domain.ranges.items():
            if sym in domain.log or (lo > 0 and hi / lo >= 100):
                v = math.exp(rng.uniform(math.log(lo), math.log(hi)))
            else:
                v = rng.uniform(lo, hi)
            p[sym] = mpmath.mpf(v)
        eta_v = p.get(S.eta, mpmath.mpf(5))
        pl = None
        if domain.psi_fraction is not None:
            pl = _psi_lock_mp(eta_v)
            p[S.psi] = mpmath.mpf(rng.uniform(*domain.psi_fraction)) * pl
        if domain.theta0_fraction is not None:
            pl = pl if pl is not None else _psi_lock_mp(eta_v)
            th_lock = mpmath.pi / 2 - pl / 2
            p[S.theta0] = mpmath.mpf(rng.uniform(*domain.theta0_fraction)) * th_lock
        for sym in free:
            if sym not in p:
                raise ValueError(f"no sampling range for symbol {sym}")
        pts.append(p)
    return pts


# --------------------------------------------------------------------------- evaluation
def _for_mpmath(expr: sp.Expr) -> sp.Expr:
    return expr.replace(sp.Heaviside, lambda x, *h: sp.Piecewise((1, x >= 0), (0, True)))


def _evaluator(expr: sp.Expr, syms: list[sp.Symbol]):
    return sp.lambdify(syms, _for_mpmath(expr), modules="mpmath")


def evaluate(expr: sp.Expr, points: list[dict], dps: int = DPS) -> list:
    syms = sorted(expr.free_symbols, key=lambda s: s.name)
    f = _evaluator(expr, syms)
    out = []
    with mpmath.workdps(dps):
        for p in points:
            try:
                out.append(f(*[p[s] for s in syms]))
            except (ZeroDivisionError, ValueError) as exc:
                out.append(exc)
    return out


def _rel(a, b) -> mpmath.mpf:
    a, b = mpmath.mpmathify(a), mpmath.mpmathify(b)
    scale = max(abs(a), abs(b))
    return abs(a - b) / scale if scale != 0 else mpmath.mpf(0)


@contextmanager
def _time_limit(seconds: int) -> Iterator[None]:
    """Give up on a symbolic simplification after ``seconds`` (main thread only)."""
    try:
        old = signal.signal(signal.SIGALRM, _raise_timeout)
    except ValueError:  # not in the main thread: no limit
        yield
        return
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


class _Timeout(Exception):
    pass


def _raise_timeout(signum, frame):
    raise _Timeout()


def symbolic_difference(a: sp.Expr, b: sp.Expr, seconds: int = 20) -> str:
    """'zero' if SymPy proves a − b = 0, 'nonzero' if it proves it is not, else 'undecided'."""
    diff = a - b
    if diff == 0:
        return "zero"
    try:
        with _time_limit(seconds):
            simp = sp.simplify(sp.expand_trig(diff)) if not diff.has(sp.Integral) else \
                sp.simplify(diff)
            if simp == 0:
                return "zero"
            if simp.is_number and simp != 0:
                return "nonzero"
    except _Timeout:
        return "undecided"
    return "undecided"


def compare(printed: sp.Expr, derived: sp.Expr, domain: Domain, *, n: int = N_POINTS,
            seed: int = 1, symbolic: bool = True) -> Comparison:
    """Compare two model-level expressions: symbolic difference and random mp evaluation."""
    free = printed.free_symbols | derived.free_symbols
    pts = sample_points(domain, free, n, seed)
    va, vb = evaluate(printed, pts), evaluate(derived, pts)
    worst, worst_i = mpmath.mpf(0), None
    for i, (a, b) in enumerate(zip(va, vb)):
        if isinstance(a, Exception) or isinstance(b, Exception):
            continue
        if not (mpmath.isfinite(a) and mpmath.isfinite(b)):
            continue
        r = _rel(a, b)
        if r > worst or worst_i is None:
            worst, worst_i = r, i
    if worst_i is None:
        return Comparison("not checkable", "undecided", float("nan"), 0,
                          detail="no point of the domain gave finite values on both sides")
    sym = symbolic_difference(printed, derived) if symbolic else "undecided"
    if worst <= REL_TOL and sym != "nonzero":
        return Comparison("agrees", sym, float(worst), len(pts))
    p = pts[worst_i]
    cex = {"point": {s.name: float(v) for s, v in sorted(p.items(), key=lambda kv: kv[0].name)
                     if s in free},
           "printed": float(mpmath.re(va[worst_i])), "derived": float(mpmath.re(vb[worst_i]))}
    return Comparison("disagrees", sym, float(worst), len(pts), counterexample=cex)


# --------------------------------------------------------------------------- misprints
def _add_terms(e: sp.Expr) -> list[sp.Expr]:
    return list(e.args) if isinstance(e, sp.Add) else [e]


def _without(add: sp.Add, term: sp.Expr) -> sp.Expr:
    rest = list(add.args)
    rest.remove(term)
    return sp.Add(*rest)


def misprint_candidates(expr: sp.Expr) -> Iterator[tuple[str, sp.Expr]]:
    """Single edits of a printed expression: a term moved across a fraction bar, a sign,
    a factor 2 or 1/2 (each yields (description, edited expression))."""
    for node in sp.preorder_traversal(expr):
        if isinstance(node, sp.Mul):
            num, den = sp.fraction(node, exact=True)
            if isinstance(den, sp.Add):
                for t in den.args:
                    yield (f"term {sp.sstr(t)} moved from the denominator out of the fraction",
                           expr.xreplace({node: num / _without(den, t) + t}))
            if isinstance(num, sp.Add) and den != 1:
                for t in num.args:
                    yield (f"term {sp.sstr(t)} moved from the numerator out of the fraction",
                           expr.xreplace({node: _without(num, t) / den + t}))
        if isinstance(node, sp.Add):
            for t in node.args:
                # a term outside a fraction that belongs inside (the reverse slip)
                others = _without(node, t)
                for o in _add_terms(others):
                    num, den = sp.fraction(o, exact=True)
                    if den != 1:
                        yield (f"term {sp.sstr(t)} moved into the denominator",
                               expr.xreplace({node: others - o + num / (den + t)}))
                yield (f"sign of term {sp.sstr(t)}", expr.xreplace({node: node - 2 * t}))
                for fac in (2, sp.Rational(1, 2)):
                    yield (f"term {sp.sstr(t)} times {fac}",
                           expr.xreplace({node: node + (fac - 1) * t}))


# --------------------------------------------------------------------------- equations
def _display(expr: sp.Expr) -> sp.Expr:
    """Placeholders renamed for printing (``psi_{dot}`` → ψ̇ in LaTeX)."""
    ren = {}
    for name, sym in L.symbols_of(expr).items():
        base, _, sub = name.partition("_{")
        sub = sub.rstrip("}")
        accents = {"dot": r"\dot", "bar": r"\bar"}
        if sub in accents:
            b = "\\" + base if len(base) > 1 else base
            ren[sym] = sp.Symbol(accents[sub] + "{" + b + "}")
        elif sub == "bar_prime":
            ren[sym] = sp.Symbol(r"\bar{" + base + "}'")
        elif name != sym.name:
            ren[sym] = sp.Symbol(name)
    return expr.xreplace(ren)


def _printed_sides(eq: Equation) -> list[str]:
    text = eq.latex
    if eq.components:
        inner = L.normalize(text)
        inner = inner.strip()
        if inner.startswith(r"\left(") and inner.endswith(r"\right)"):
            inner = inner[len(r"\left("):-len(r"\right)")]
        depth, cur, parts = 0, [], []
        for ch in inner:
            depth += ch in "{([" 
            depth -= ch in "})]"
            if ch == "," and depth == 0:
                parts.append("".join(cur))
                cur = []
            else:
                cur.append(ch)
        parts.append("".join(cur))
        return parts
    return L.split_relation(L.normalize(text))


def check_equation(eq: Equation, *, n: int = N_POINTS, seed: int = 1,
                   search_misprints: bool = True) -> EquationResult:
    """Parse the printed equation, map it to the model and compare every side."""
    sides = _printed_sides(eq)
    normalized = " = ".join(sides) if not eq.components else ", ".join(sides)
    mapping = eq.mapping()
    try:
        parsed = [L.parse(s, normalized=True) for s in sides]
    except Exception as exc:  # the parser cannot read it: say so, never guess
        return EquationResult(eq.id, eq.title, eq.where, eq.latex, normalized, [], "",
                              eq.derivation, "not checkable", f"LaTeX parse failed: {exc}")
    derived_list = (list(eq.derived_components()) if eq.components
                    else [eq.derived()] * len(parsed))
    comparisons, printed_sympy, corr = [], [], None
    details = []
    for i, (side, der) in enumerate(zip(parsed, derived_list)):
        printed_sympy.append(sp.sstr(_display(side)))
        if i in eq.name_sides:
            continue
        raw = eq.transform(side, mapping) if eq.transform else side
        try:
            model_expr = L.to_model(raw, mapping)
        except KeyError as exc:
            comparisons.append(Comparison("not checkable", "undecided", float("nan"), 0,
                                          detail=str(exc)))
            continue
        c = compare(model_expr, der, eq.domain, n=n, seed=seed)
        label = f"component {i + 1}" if eq.components else f"side {i + 1}"
        c.detail = c.detail or label
        comparisons.append(c)
        if c.verdict == "disagrees" and search_misprints and corr is None:
            corr = find_correction(side, der, mapping, eq, seed=seed)
    verdicts = [c.verdict for c in comparisons]
    if "disagrees" in verdicts:
        verdict = "disagrees"
    elif verdicts and all(v == "agrees" for v in verdicts):
        verdict = "agrees"
    else:
        verdict = "not checkable"
    for c in comparisons:
        if c.verdict == "agrees":
            details.append(f"{c.detail}: agrees at {c.n_points} random points to "
                           f"{c.max_rel_diff:.1e} relative (mpmath, {DPS} digits); symbolic "
                           f"difference {c.symbolic}")
        elif c.verdict == "disagrees":
            cex = c.counterexample
            pt = ", ".join(f"{k}={v:.6g}" for k, v in cex["point"].items())
            details.append(f"{c.detail}: disagrees, largest relative difference "
                           f"{c.max_rel_diff:.3g}; at {pt}: printed {cex['printed']:.12g}, "
                           f"derived {cex['derived']:.12g}")
        else:
            details.append(f"{c.detail}: not checkable ({c.detail})")
    if corr:
        details.append(f"nearest corrected form ({corr['edit']}): {corr['latex']} — agrees "
                       f"({corr['max_rel_diff']:.1e} relative)")
    elif verdict == "disagrees" and search_misprints:
        details.append("no single edit (term across a fraction bar, sign, factor 2) agrees")
    readings = {}
    for label, override in eq.readings.items():
        m2 = dict(mapping)
        m2.update(override)
        res = []
        for i, side in enumerate(parsed):
            if i in eq.name_sides:
                continue
            raw = eq.transform(side, m2) if eq.transform else side
            c = compare(L.to_model(raw, m2),
                        derived_list[i], eq.domain, n=n, seed=seed,
                        symbolic=False)
            res.append(c.verdict)
        readings[label] = "disagrees" if "disagrees" in res else res[0] if res else "—"
        details.append(f"reading '{label}': {readings[label]}")
    if eq.components:
        printed_sympy = ["(" + ", ".join(printed_sympy) + ")"]
    derived_str = "; ".join(sp.sstr(d) for d in derived_list) if eq.components \
        else sp.sstr(derived_list[0]) if derived_list else ""
    return EquationResult(eq.id, eq.title, eq.where, eq.latex, normalized, printed_sympy,
                          derived_str, eq.derivation, verdict, "; ".join(details),
                          comparisons, corr, readings)


def find_correction(printed: sp.Expr, derived: sp.Expr, mapping: dict, eq: Equation, *,
                    seed: int = 1) -> dict | None:
    """The first single-edit variant of the printed expression that agrees everywhere."""
    for desc, cand in misprint_candidates(printed):
        try:
            raw = eq.transform(cand, mapping) if eq.transform else cand
            model_expr = L.to_model(raw, mapping)
        except Exception:
            continue
        quick = compare(model_expr, derived, eq.domain, n=4, seed=seed + 7, symbolic=False)
        if quick.verdict != "agrees":
            continue
        full = compare(model_expr, derived, eq.domain, n=N_POINTS, seed=seed + 11)
        if full.verdict == "agrees":
            return {"edit": desc, "latex": sp.latex(_display(cand)),
                    "sympy": sp.sstr(_display(cand)), "max_rel_diff": full.max_rel_diff,
                    "symbolic": full.symbolic}
    return None


def check_all(ids: list[str] | None = None, *, progress=None, n: int = N_POINTS
              ) -> list[EquationResult]:
    from .equations import equations

    eqs = [e for e in equations() if ids is None or e.id in ids]
    out = []
    for k, e in enumerate(eqs, 1):
        if progress:
            progress(k, len(eqs), "equation", e.id)
        out.append(check_equation(e, n=n))
    return out


__all__ = ["compare", "check_equation", "check_all", "misprint_candidates",
           "find_correction", "symbolic_difference", "EquationResult", "Comparison"]
