"""Adaptive Gauss–Kronrod for a fused integrand with several outputs (a gradient).

The gradient of an integral ∫ F(x; a) dx in n parameters is n integrals of ∂F/∂a_k whose
integrands share almost all their work: a generated gradient kernel returns all of them
from one evaluation.  :func:`integrate_many` integrates the outputs together: one call of
the kernel per refinement round on every node, the K15 and G7 sums of every output from
one product, and a panel is split while any output misses its tolerance.

Tolerance per output and point: ``rtol``·∫|f_k| (the L1 norm of the output, from the
panels): a derivative may cancel to a small or zero integral (∂W/∂θ0 of a film whose M̄
does not depend on θ0), which a tolerance relative to its own value could never meet.
The reported error is Σ|K15 − G7| plus the same conditioning floor as
quadrature.integrate, per output; ``converged`` says whether every output met its
tolerance.  The starting mesh is the caller's (the value integral's graded start).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .quadrature import (_KG_WEIGHTS_T, CHUNK, KRONROD_NODES, _per_row, conditioning,
                         graded_mesh, panel_share, refine, splittable)


@dataclass
class ManyResult:
    """Integrals of every output (n_out × P): value, error, whether all met rtol."""

    value: np.ndarray
    error: np.ndarray
    converged: np.ndarray
    n_calls: int
    n_evals: int


def _kronrod_many(f, n_out, lo, hi, pars, owner):
    if lo.size > CHUNK:
        parts = [_kronrod_many(f, n_out, lo[i:i + CHUNK], hi[i:i + CHUNK], pars,
                               owner[i:i + CHUNK]) for i in range(0, lo.size, CHUNK)]
        return (np.concatenate([p[0] for p in parts], axis=1),
                np.concatenate([p[1] for p in parts], axis=1))
    kernel = getattr(f, "gk15", None)
    if kernel is not None:
        # the generated C kernel: the same rule and error per output, without per-node
        # arrays (the parameters are read at each panel's owner)
        k15, err = (np.atleast_2d(v) for v in kernel(lo, hi, owner, *pars))
        if k15.shape[0] != n_out:
            raise ValueError(f"the integrand's kernel returned {k15.shape[0]} outputs, "
                             f"expected {n_out}")
        return k15, err
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    x = np.multiply.outer(half, KRONROD_NODES)
    x += mid[:, None]
    outs = f(x, *(_per_row(p, owner) for p in pars))
    vals = np.stack([np.broadcast_to(np.asarray(o, float), x.shape) for o in outs])
    if vals.shape[0] != n_out:
        raise ValueError(f"the integrand returned {vals.shape[0]} outputs, expected {n_out}")
    kg = np.einsum("oij,kj->oik", vals, _KG_WEIGHTS_T)
    k15 = half * kg[..., 0]
    with np.errstate(invalid="ignore"):
        err = np.abs(k15 - half * kg[..., 1])
    err[~np.isfinite(k15)] = np.inf
    return k15, err


def _sums(owner, rows, P):
    return np.stack([np.bincount(owner, r, minlength=P) for r in rows])


def integrate_many(f: Callable, n_out: int, a, b, *, args: tuple = (), rtol: float = 1e-10,
                   singular_distance=None, initial_intervals: int = 4, panels=None,
                   max_rounds: int = 40, max_intervals: int = 4000) -> ManyResult:
    """∫_a^b f_k(x, *args) dx for the ``n_out`` outputs of ``f`` (a tuple of arrays of the
    nodes' shape), for a flat batch of P intervals; ``panels`` = (lo, hi, owner) or a
    start graded toward ``b`` by ``singular_distance`` (as quadrature.integrate).  When
    ``f`` carries a panel kernel (``f.gk15(lo, hi, owner, *args)`` → K15 and |K15 − G7|,
    outputs × panels), every round uses it."""
    a = np.asarray(a, float).reshape(-1)
    b = np.broadcast_to(np.asarray(b, float).reshape(-1), a.shape)
    P = a.size
    pars = [p if isinstance(p, float) else np.broadcast_to(np.asarray(p, float).reshape(-1),
                                                           (P,)) for p in args]
    if panels is None:
        c = np.full(P, np.inf) if singular_distance is None else np.broadcast_to(
            np.asarray(singular_distance, float).reshape(-1), (P,))
        S = max(1, int(initial_intervals))
        mesh = graded_mesh(a, b, c, S)
        owner = np.repeat(np.arange(P), S)
        lo, hi = mesh[:, :-1].reshape(-1), mesh[:, 1:].reshape(-1)
    else:
        lo, hi, owner = (np.asarray(v) for v in panels)
        lo, hi, owner = lo.astype(float), hi.astype(float), owner.astype(np.intp)
    val, err = _kronrod_many(f, n_out, lo, hi, pars, owner)
    n_calls, n_evals = 1, lo.size * 15
    eps = np.finfo(float).eps
    length = np.abs(b - a)
    for _ in range(max_rounds):
        tol = rtol * _sums(owner, np.abs(val), P)
        miss = _sums(owner, err, P) > tol  # (n_out, P)
        if not miss.any() or lo.size >= max_intervals * max(P, 1):
            break
        share = panel_share(lo, hi, owner, length)
        split = np.any(miss[:, owner] & (err > 0.5 * tol[:, owner] * share), axis=0)
        split &= splittable(lo, hi)
        if not split.any():
            break
        (lo, hi, owner, val, err), added = refine(
            lo, hi, owner, val, err, split,
            lambda l, h, o: _kronrod_many(f, n_out, l, h, pars, o))
        n_calls += 1
        n_evals += added * 15
    total = _sums(owner, val, P)
    floor = conditioning(owner, lo, hi, val, P)  # one per output
    total_err = _sums(owner, err, P) + floor
    l1 = _sums(owner, np.abs(val), P)
    ok = (total_err <= np.maximum(rtol * l1, 50 * eps * l1)) & np.isfinite(total)
    return ManyResult(total, total_err, np.all(ok, axis=0), n_calls, n_evals)


__all__ = ["ManyResult", "integrate_many"]
