"""Lowering: a function spec after the stability rewrites and the vectorizable forms,
through common-subexpression elimination, into branches the backends print.

The output is deterministic (canonical CSE order, numbered temporaries x0, x1, ...), so
the generated text is the same on every run and machine.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .fast_forms import FastCall, fast_calls, fast_forms
from .rewrites import stabilize
from .function_spec import FunctionSpec, ModelError


@dataclass(frozen=True)
class Branch:
    """One branch of a lowered function: its condition (None: unconditional), CSE
    temporaries and outputs."""

    condition: sp.Basic | None
    temps: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[tuple[str, sp.Expr], ...]


@dataclass(frozen=True)
class Lowered:
    """A spec after stabilization and CSE: branches, an op count and transcendentals.

    A function whose Piecewise parts all switch on one condition of the arguments (r̄'
    switches its form at η = 2) is lowered into one branch per side of it, so each
    evaluation computes one form only; ``temps``/``outputs`` are the first branch's.
    """

    spec: FunctionSpec
    branches: tuple[Branch, ...]
    ops: int
    transcendentals: int

    @property
    def temps(self) -> tuple[tuple[sp.Symbol, sp.Expr], ...]:
        return self.branches[0].temps

    @property
    def outputs(self) -> tuple[tuple[str, sp.Expr], ...]:
        return self.branches[0].outputs


_TRANSCENDENTAL = (sp.sin, sp.cos, sp.asin, sp.exp, sp.log)


def _count_transcendentals(exprs) -> int:
    from sympy.codegen.cfunctions import hypot

    n = 0
    for e in exprs:
        n += sum(1 for a in sp.preorder_traversal(e)
                 if isinstance(a, _TRANSCENDENTAL + (hypot, FastCall))
                 or (isinstance(a, sp.Pow) and not a.exp.is_Integer))
    return n


def _single_condition(exprs) -> sp.Basic | None:
    """The one condition every Piecewise in ``exprs`` switches on, as (e1, c), (e2, True)."""
    conds = set()
    for e in exprs:
        for pw in e.atoms(sp.Piecewise):
            if len(pw.args) != 2 or pw.args[1].cond != sp.true:
                return None
            conds.add(pw.args[0].cond)
    return conds.pop() if len(conds) == 1 else None


def _take_branch(e: sp.Expr, first: bool) -> sp.Expr:
    return e.replace(lambda x: isinstance(x, sp.Piecewise),
                     lambda pw: pw.args[0].expr if first else pw.args[1].expr)


def _cse(spec: FunctionSpec, exprs, condition) -> tuple[Branch, int, int]:
    temps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x"), order="canonical")
    ops = int(sum(sp.count_ops(e) for _, e in temps) + sum(sp.count_ops(e) for e in reduced))
    trans = _count_transcendentals([e for _, e in temps] + list(reduced))
    outs = tuple((name, e) for (name, _), e in zip(spec.outputs, reduced))
    return Branch(condition, tuple(temps), outs), ops, trans


def lower(spec: FunctionSpec) -> Lowered:
    exprs = [fast_calls(stabilize(fast_forms(e))) for _, e in spec.outputs]
    cond = _single_condition(exprs)
    if cond is None:
        br, ops, trans = _cse(spec, exprs, None)
        return Lowered(spec, (br,), ops, trans)
    b1, ops1, tr1 = _cse(spec, [_take_branch(e, True) for e in exprs], cond)
    b2, ops2, tr2 = _cse(spec, [_take_branch(e, False) for e in exprs], sp.Not(cond))
    # per evaluation one branch runs: report the costlier
    return Lowered(spec, (b1, b2), max(ops1, ops2), max(tr1, tr2))


def lower_named(spec: FunctionSpec) -> Lowered:
    """lower(spec), with a failure naming the function it happened in."""
    try:
        return lower(spec)
    except Exception as exc:  # any SymPy failure: say where, keep the cause
        raise ModelError(f"{spec.name}: cannot lower its expression "
                         f"({type(exc).__name__}: {str(exc).splitlines()[0][:200]})") from exc


__all__ = ["Branch", "Lowered", "lower", "lower_named"]
