"""The generated phase forms of the moment terms (derive.spec.phase_form) against the
moment composed with the phase in NumPy, and a sine load computed either way."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from scalebeam_sym.evaluators.backends import get_backend
from scalebeam_sym.numerics import damping, phase
from scalebeam_sym.evaluators.registry import effects
from scalebeam_sym.evaluators.model import Model, Overlay

from conftest import have_compiler
from samples import sample_values

BACKENDS = ["numpy"] + (["c"] if have_compiler() else [])
RNG = np.random.default_rng(5)
N = 400
#: values of the terms' other arguments (within the model's domain)
VALUES = {"eta": RNG.uniform(1.5, 8, N), "theta0": RNG.uniform(0, 0.3, N),
          "K_s": 10 ** RNG.uniform(-3, 1, N), "tau_f": 10 ** RNG.uniform(-4, 0, N),
          "tau_c": 10 ** RNG.uniform(-2, 3, N), "mu_ratio": RNG.uniform(0, 0.1, N),
          "m": RNG.uniform(0.3, 2.5, N), "tau_B": 10 ** RNG.uniform(-4, -1, N)}


def _inputs(info):
    """φ, A (below ψ_lock), Ω, the signs and weights, and the term's own arguments."""
    from scalebeam_sym.numerics.roots import psi_lock

    phi = RNG.uniform(0, np.pi / 2, N)
    A = 0.95 * psi_lock(VALUES["eta"]) * RNG.uniform(0.05, 1, N)
    lead = (phi, A, 10 ** RNG.uniform(-2, 2, N), RNG.choice([-1.0, 1.0], N),
            RNG.choice([-1.0, 1.0], N), RNG.uniform(-2, 2, N), RNG.uniform(-2, 2, N))
    rest = list(info.moment_args[1:])
    # an argument without a drawn range (a new constant or group): its table sample
    table = sample_values()
    pars = [np.zeros(N) if n == "psidot" else VALUES[n] if n in VALUES
            else np.full(N, table[n]) for n in rest]
    return lead, rest, pars


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", sorted(effects()))
def test_generated_phase_form_is_the_moment_in_the_phase(backend, name):
    be = get_backend(backend)
    info = effects()[name]
    assert info.phase and info.phase_args[:len(phase.LEADING)] == phase.LEADING
    lead, rest, pars = _inputs(info)
    got = phase.phase_integrand(be, info, rest)(*lead, *pars)
    composed = phase.phase_integrand(be, dataclasses.replace(info, phase=None), rest)
    want = composed(*lead, *pars)
    # the same mathematics in two orders of rounding, at 1 − ψ/ψ_lock ≥ 0.05 (condition
    # below ~1e2): a few hundred ulps of |M̄|·(|w_sin| sin φ + |w_cos| cos φ), the size of
    # the sum before the weights' two terms can cancel
    size = np.abs(composed(*lead[:5], np.abs(lead[5]), np.abs(lead[6]), *pars))
    assert np.all(np.isfinite(got)), name
    assert np.all(np.abs(got - want) <= 1e-13 * size), (name, np.max(np.abs(got - want) / size))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", sorted(effects()))
def test_fused_harmonic_is_the_phase_form_at_its_two_weights(backend, name):
    # (M̄ s_ψ sin φ, M̄ s_r cos φ) from one pass: the phase form at (w_sin, w_cos) =
    # (s_ψ, 0) and (0, s_r), to the rounding of the two orders of evaluation
    be = get_backend(backend)
    info = effects()[name]
    assert info.harmonic and info.harmonic_args[:5] == phase.HARMONIC_LEADING
    assert info.harmonic_args[5:] == info.phase_args[len(phase.LEADING):]
    lead, rest, pars = _inputs(info)
    phi, A, om, s_psi, s_rate = lead[:5]
    storage, loss = phase.harmonic_integrand(be, info, rest)(phi, A, om, s_psi, s_rate, *pars)
    form = phase.phase_integrand(be, info, rest)
    zero = np.zeros(N)
    for got, w in ((storage, (s_psi, zero)), (loss, (zero, s_rate))):
        want = form(phi, A, om, s_psi, s_rate, *w, *pars)
        size = np.abs(want)
        assert np.all(np.isfinite(got)), name
        assert np.all(np.abs(got - want) <= 1e-13 * size + 1e-300), (
            name, np.max(np.abs(got - want) / size))


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_harmonic_is_the_same_with_the_generated_forms_or_without(backend):
    kw = dict(values={"eta": 5.0, "theta0": 0.02, "K_s": 0.05, "tau_f": 0.02,
                      "tau_c": 5.0, "mu_ratio": 0.01, "m": np.array([0.6, 1.0, 1.6])},
              amplitude=0.15, omega=np.array([0.3, 1.0, 3.0]), rtol=1e-10)
    names = ["bending", "scales", "fluid_carreau"]
    fused = damping.harmonic(names, **kw, backend=backend)  # storage and loss in one pass
    reg = effects()

    def without_forms(**gone):
        # the same effects without some generated forms: a model of their own, an overlay
        # of the built-in one (the registry itself is never changed)
        changed = {n: dataclasses.replace(reg[n], **gone) for n in names}
        return Model((Overlay("test:" + ",".join(gone), {}, changed, {}, {}),)).backend(
            backend)

    # the phase form, one integral per row
    with_forms = damping.harmonic(names, **kw, backend=without_forms(harmonic=None))
    # composed here from the moment
    without = damping.harmonic(names, **kw, backend=without_forms(harmonic=None, phase=None))
    for got in (fused, with_forms):
        for a, b, e in [(got.M_storage, without.M_storage, without.M_storage_error),
                        (got.M_loss, without.M_loss, without.M_loss_error)]:
            assert np.all(np.abs(a - b) <= 2 * e + 1e-14 * np.abs(b))
        assert got.converged.all()
    assert without.converged.all()
    # the fused rows are not the separate ones reordered: storage and loss differ here
    assert np.all(np.abs(fused.M_storage - fused.M_loss) > 1e-3 * np.abs(fused.M_loss))


def test_the_runtime_splits_the_arguments_where_the_model_does():
    from scalebeam_sym.model.phase import HARMONIC_ARGS, PHASE_ARGS

    assert phase.LEADING == tuple(s.name for s in PHASE_ARGS)
    assert phase.HARMONIC_LEADING == tuple(s.name for s in HARMONIC_ARGS)
