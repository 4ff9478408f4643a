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

from ..registry import EffectInfo

#: the form's leading arguments, before the term's own (derive.spec.PHASE_ARGS)
LEADING = ("phi", "A", "Omega", "s_psi", "s_rate", "w_sin", "w_cos")
#: the fused harmonic's leading arguments (model.phase.HARMONIC_ARGS): no weights
HARMONIC_LEADING = LEADING[:5]


def phase_integrand(be, info: EffectInfo, rest: Sequence[str]) -> Callable:
    """f(φ, A, Ω, s_ψ, s_r, w_sin, w_cos, *pars) of the term on backend ``be``, with
    ``pars`` in the order of ``rest`` (the moment's arguments after ψ; ψ̇ among them is a
    placeholder, ignored); it carries the C panel kernel as ``f.gk15`` when there is one."""
    rest = list(rest)
    if not info.phase:
        return _composed(getattr(be, info.moment), rest)
    fn = getattr(be, info.phase)
    pick = [rest.index(n) for n in info.phase_args[len(LEADING):]]

    def f(phi, A, om, s_psi, s_rate, w_sin, w_cos, *pars):
        return fn(phi, A, om, s_psi, s_rate, w_sin, w_cos, *(pars[i] for i in pick))
    kernel = getattr(fn, "gk15", None)
    if kernel is not None:
        def gk15(lo, hi, owner, *args):
            lead, pars = args[:len(LEADING) - 1], args[len(LEADING) - 1:]
            return kernel(lo, hi, owner, *lead, *(pars[i] for i in pick))
        f.gk15 = gk15
    return f


def harmonic_integrand(be, info: EffectInfo, rest: Sequence[str]) -> Callable | None:
    """f(φ, A, Ω, s_ψ, s_r, *pars) → (M̄ s_ψ sin φ, M̄ s_r cos φ), the first harmonic's
    storage and loss integrands of the term from one evaluation of M̄ (``pars`` in the
    order of ``rest``), with its two-output C panel kernel as ``f.gk15`` when there is
    one; None for a manifest without the fused form."""
    if not info.harmonic:
        return None
    rest = list(rest)
    fn = getattr(be, info.harmonic)
    pick = [rest.index(n) for n in info.harmonic_args[len(HARMONIC_LEADING):]]

    def f(phi, A, om, s_psi, s_rate, *pars):
        return fn(phi, A, om, s_psi, s_rate, *(pars[i] for i in pick))
    kernel = getattr(fn, "gk15", None)
    if kernel is not None:
        def gk15(lo, hi, owner, *args):
            lead, pars = args[:len(HARMONIC_LEADING) - 1], args[len(HARMONIC_LEADING) - 1:]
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
