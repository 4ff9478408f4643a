"""A Maxwell ramp against a 50-digit reference integration: mpmath's Taylor-series ODE
solver on the reference's own closed forms of the film (evaluators.reference, which
builds the lever from the viscous film's M̄ and writes the Maxwell element plainly)."""
from __future__ import annotations

import functools

import mpmath
import pytest

import scalebeam_sym as sb
from scalebeam_sym.evaluators import reference as ref
from scalebeam_sym.numerics import energy as en

NAME = "memory_fluid_newtonian"


def _reference(values, psi_end, psidot, dps=50):
    """(W, U_film) of a ramp from rest, engaged from ψ = 0 (θ0 = 0), at ``dps`` digits."""
    names = ref.arguments(NAME)
    outs = ref.outputs(NAME)
    rate, dissipation, stored = (outs.index(k) for k in ("dtau_film_dt", "dissipation",
                                                          "stored"))
    with mpmath.workdps(dps):
        fixed = {k: mpmath.mpf(float(values[k])) for k in names
                 if k not in ("psi", "psidot", "tau_film")}
        w = mpmath.mpf(psidot)

        def f(t, y):
            a = dict(fixed, psi=w * t, psidot=w, tau_film=y[0])
            out = ref.reference_mp(NAME, *(a[k] for k in names))
            return [out[rate], out[dissipation]]

        y = mpmath.odefun(f, 0, [mpmath.mpf(0), mpmath.mpf(0)])(mpmath.mpf(psi_end) / w)
        a = dict(fixed, psi=mpmath.mpf(psi_end), psidot=mpmath.mpf(0), tau_film=y[0])
        return y[1], ref.reference_mp(NAME, *(a[k] for k in names))[stored]


SCENE = sb.load_scene({})   # the Newtonian film alone dissipates; θ0 = 0
VALUES = {**SCENE.resolve(), "lambda_M": 0.05}
PSI_END = 0.06   # De = λ_M/(ψ_end/ψ̇) ≈ 0.8: memory matters


@pytest.fixture(scope="module")
def exact():
    return _exact()


@functools.lru_cache(maxsize=None)
def _exact():
    # once per session: the backends' parameters would set the module's fixture up twice
    return _reference(VALUES, PSI_END, VALUES["psidot"])


@pytest.mark.slow
def test_a_maxwell_ramp_matches_the_50_digit_integration(backend, exact):
    rtol = 1e-11
    e = en.ramp(SCENE.model_effects, VALUES, PSI_END, rtol=rtol, backend=backend)
    W_ref, U_ref = exact
    W, U = float(e.W_D), float(e.U_film)
    # the estimates bound the true errors, and are within 10 × rtol
    assert abs(mpmath.mpf(W) - W_ref) <= float(e.W_D_error), (W, W_ref, e.W_D_error)
    assert abs(mpmath.mpf(U) - U_ref) <= float(e.U_film_error), (U, U_ref, e.U_film_error)
    assert float(e.W_D_error) <= 10 * rtol * W
    assert bool(e.converged)
