"""A dissipated term of a sine load written in the load's phase, as one integrand.

ψ = s_ψ A sin φ and ψ̇ = s_r A Ω cos φ put into the term's M̄, weighted by
w_sin sin φ + w_cos cos φ: with w_cos = s_r A it is M̄ ψ̇ dt of a quarter's work, with
w_sin = s_ψ or w_cos = s_r the storage or loss part of the first harmonic.  derive emits
the form (``Mphase_<effect>``, the manifest's ``phase``) with a C panel kernel, so the
integrator evaluates it node by node in C; a manifest without it (a law derived before
the form existed) gets the same mathematics composed here from the moment.  The storage
and loss parts also come fused (``Mharmonic_<effect>``, the manifest's ``harmonic``): two
outputs from one evaluation of M̄, with a two-output C panel kernel.
"""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from ..evaluators.registry import EffectInfo

#: the form's leading arguments, before the term's own (derive.spec.PHASE_ARGS)
LEADING = ("phi", "A", "Omega", "s_psi", "s_rate", "w_sin", "w_cos")
#: the fused harmonic's leading arguments (model.phase.HARMONIC_ARGS): no weights
HARMONIC_LEADING = LEADING[:5]


def phase_integrand(be, info: EffectInfo, rest: Sequence[str]) -> Callable:
    """f(φ, A, Ω, s_ψ, s_r, w_sin, w_cos, *pars) of the term on backend ``be``, with
    ``pars`` in the order of ``rest`` (the moment's arguments after ψ; ψ̇ among them is a
    placeholder, ignored); it carries the C panel kernel as ``f.gk15`` when there is one."""
    if not info.phase:
        return _composed(getattr(be, info.moment), list(rest))
    return _picked(getattr(be, info.phase), len(LEADING), info.phase_args, rest)


def harmonic_integrand(be, info: EffectInfo, rest: Sequence[str]) -> Callable | None:
    """f(φ, A, Ω, s_ψ, s_r, *pars) → (M̄ s_ψ sin φ, M̄ s_r cos φ), the first harmonic's
    storage and loss integrands of the term from one evaluation of M̄ (``pars`` in the
    order of ``rest``), with its two-output C panel kernel as ``f.gk15`` when there is
    one; None for a manifest without the fused form."""
    if not info.harmonic:
        return None
    return _picked(getattr(be, info.harmonic), len(HARMONIC_LEADING), info.harmonic_args,
                   rest)


def _picked(fn, n_lead: int, fn_args: Sequence[str], rest: Sequence[str]) -> Callable:
    """``fn`` (its first ``n_lead`` arguments leading, then some of ``rest`` by name)
    called as f(*leading, *pars) with ``pars`` in the order of ``rest``, and its panel
    kernel (the integration variable first) the same way."""
    rest = list(rest)
    pick = [rest.index(n) for n in fn_args[n_lead:]]

    def f(*args):
        lead, pars = args[:n_lead], args[n_lead:]
        return fn(*lead, *(pars[i] for i in pick))
    kernel = getattr(fn, "gk15", None)
    if kernel is not None:
        def gk15(lo, hi, owner, *args):
            lead, pars = args[:n_lead - 1], args[n_lead - 1:]
            return kernel(lo, hi, owner, *lead, *(pars[i] for i in pick))
        f.gk15 = gk15
    return f


def _composed(fn, rest: list[str]) -> Callable:
    k_rate = rest.index("psidot") if "psidot" in rest else None

    def f(phi, A, om, s_psi, s_rate, w_sin, w_cos, *pars):
        sn, cs = np.sin(phi), np.cos(phi)
        args = list(pars)
        if k_rate is not None:
            args[k_rate] = s_rate * A * om * cs
        return fn(s_psi * A * sn, *args) * (w_sin * sn + w_cos * cs)
    return f


__all__ = ["phase_integrand", "harmonic_integrand", "LEADING", "HARMONIC_LEADING"]
