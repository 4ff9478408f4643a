"""Generated NumPy and C against the independent 50-digit mpmath reference.

Bound: |generated − exact| ≤ C_ULP · eps · (|f| + Σ_i |x_i ∂f/∂x_i|) = C_ULP·eps·|f|(1 + cond).
The second term is what the unavoidable rounding of the inputs (and of the first operations
on them, e.g. ηψcos(ψ/2) before 1 − x near locking) costs any algorithm; the first is a few
roundings of the result.  A stable form therefore stays at a small multiple of eps; we use
C_ULP = 8 (measured worst case over this grid, both backends: 3.0, in `kinematics`), so a
form that loses one decimal digit more than the conditioning explains (≥ 10×) fails,
whatever η or ψ it happens at.  (The plain ∂r̄/∂ψ, before rewrites.hypot_gradient, is at
10 at η = 50 and 110 at η = 500: both in the grid.)

One term more for the η-derivatives of the gradient kernels (``d_eta``): the kinematics
form r̄ from A = 1/η − cos φ, which rounding leaves with an absolute error eps, a relative
eps·η/(η − 1).  r̄' → 0 with r̄ as η → 1 and its condition in η grows with it, so the values
carry that error inside their bound; ∂r̄'/∂η stays finite there, so the same error is not in
its condition number and is added as eps·|f|·η/(η − 1) (1.25 eps·|f| at η = 5; it matters
only at η = 1 + 1e-8, the grid's barely overlapping scales).
"""
from __future__ import annotations

from functools import lru_cache

import mpmath
import numpy as np
import pytest

from scalebeam_sym.evaluators import reference as ref
from scalebeam_sym.evaluators.backends import manifest
from scalebeam_sym.numerics.roots import psi_lock

from samples import sample_values, second_sample

pytestmark = pytest.mark.slow

EPS = np.finfo(np.float64).eps
C_ULP = 8.0

ETAS = (1.0 + 1e-8, 1.5, 5.0, 50.0, 500.0)
#: ψ as fractions of ψ_lock: both signs, the origin, and 1 − ψ/ψ_lock from 1e-3 to 1e-12
PSI_FRACTIONS = (0.0, 0.3, -0.5, 0.999, 1 - 1e-6, 1 - 1e-9, 1 - 1e-12, -(1 - 1e-12))
#: absolute tiny curvatures (ψ → 0)
PSI_TINY = (1e-12, -1e-12, 1e-6)

#: non-kinematic arguments chosen for two sets (engaged shear-thickening / thinning at
#: another rate)
_CHOSEN = (
    dict(theta0=0.05, psidot=1.0, K_s=0.1781497, tau_f=0.2205882, tau_c=1250.0,
         mu_ratio=0.01, m=1.25, tau_B=0.05, lambda_M=0.5, tau_film=2.0, t_b=2.0, k_b=0.5,
         lambda_s=0.7),
    dict(theta0=0.0, psidot=-0.3, K_s=2.5, tau_f=3.0, tau_c=20.0, mu_ratio=0.2, m=0.4,
         tau_B=3e-4, lambda_M=3e-3, tau_film=-40.0, t_b=1e-3, k_b=30.0, lambda_s=0.05),
)
#: dimensional inputs chosen for the same two sets
_CHOSEN_DIMENSIONAL = (
    dict(d=5e-3, L=1e-3, D=1e-4, H=5e-3, C_B=0.66, n=1.75, E_B=0.34e6, mu0=1.0,
         alpha_L=0.01, delta_L=2e-4, Lambda=0.05, mu_inf=0.01, eta=5.0, L_B=64e-3,
         rho_B=854e3, k=1.0),
    dict(d=2e-4, L=3e-3, D=7e-5, H=1e-2, C_B=1.3, n=-0.5, E_B=2e9, mu0=1e-3, alpha_L=0.3,
         delta_L=1e-6, Lambda=0.0, mu_inf=0.0, eta=1.0 + 1e-8, L_B=1.5, rho_B=1.2e3, k=5.0),
)
#: every argument the model has beyond the chosen ones (a new constant, a new group) from
#: the parameter table: its sample (the first set) or another valid value (the second),
#: groups computed from the set's dimensional inputs
_TABLE = (sample_values(**_CHOSEN_DIMENSIONAL[0]),
          sample_values(**{**second_sample(), **_CHOSEN_DIMENSIONAL[1]}))
PARAM_SETS = tuple({**t, **c} for t, c in zip(_TABLE, _CHOSEN))
#: dimensional inputs (and, for functions of the state alone, the state sets above)
DIMENSIONAL = tuple({**t, **c, **dim}
                    for t, c, dim in zip(_TABLE, _CHOSEN, _CHOSEN_DIMENSIONAL))

MANIFEST = {e["name"]: e for e in manifest()}
#: functions of the curvature, on the ψ grid; the rest (groups, rates of rate laws, the
#: natural frequency) at the dimensional sets
STATE_FUNCTIONS = [n for n, e in MANIFEST.items() if "psi" in e["args"]]
#: the terms in a sine load's phase: on a grid of phases and amplitudes of their own
PHASE_FUNCTIONS = [n for n, e in MANIFEST.items() if e["args"][:1] == ["phi"]]
GROUP_FUNCTIONS = [n for n, e in MANIFEST.items()
                   if "psi" not in e["args"] and n not in PHASE_FUNCTIONS]
#: (φ, A/ψ_lock) of the phase grid: the start, the middle and the end of a quarter (cos φ
#: = 0 exactly at the float π/2 only to 6e-17), at moderate and near-locking amplitudes
PHASE_GRID = [(phi, a) for phi in (0.0, 0.4, 1.2, np.pi / 2) for a in (0.3, -0.7, 1 - 1e-9)]
#: (s_ψ, s_r) and the weight (w_sin, w_cos) as functions of them and A: a quarter's
#: work, the storage part and the loss part of the first harmonic
PHASE_ROWS = [(1.0, 1.0, lambda sp_, sr, A: (0.0, sr * A)),
              (1.0, -1.0, lambda sp_, sr, A: (sp_, 0.0)),
              (-1.0, -1.0, lambda sp_, sr, A: (0.0, sr))]


def _points(name: str) -> list[tuple[float, ...]]:
    args = MANIFEST[name]["args"]
    pts = []
    for eta in ETAS:
        pl = psi_lock(eta)
        psis = [f * pl for f in PSI_FRACTIONS] + list(PSI_TINY)
        for i, params in enumerate(PARAM_SETS):
            # the second parameter set on a thinner ψ grid keeps the test fast
            for psi in psis if i == 0 else psis[::3]:
                vals = dict(params, psi=psi, eta=eta)
                pts.append(tuple(float(vals[a]) for a in args))
    return sorted(set(pts))


@lru_cache(maxsize=None)
def _exact(name: str, args: tuple[float, ...]):
    """(values, sensitivities) of the reference, as tuples over outputs."""
    v = ref.reference(name, *args)
    s = ref.sensitivity(name, *args)
    return (v if isinstance(v, tuple) else (v,)), (s if isinstance(s, tuple) else (s,))


def _near_engagement(name: str, args: tuple[float, ...]) -> bool:
    # M̄_total jumps at θ = θ0: a point within rounding of the switch is ill-posed.
    a = MANIFEST[name]["args"]
    if "theta0" not in a or "eta" not in a:
        return False
    th = ref.reference("theta", args[a.index("psi")], args[a.index("eta")])
    return abs(th - args[a.index("theta0")]) < 1e-9 and th != args[a.index("theta0")]


def _overlap_term(name: str, out: str, args: tuple[float, ...], v) -> float:
    """|f|·η/(η − 1) for an η-derivative (see the module docstring), else 0."""
    a = MANIFEST[name]["args"]
    if not (out == "d_eta" or out.endswith("_d_eta")) or "eta" not in a:
        return 0.0
    eta = args[a.index("eta")]
    return abs(v) * eta / (eta - 1.0)


def _check(backend, name: str, points) -> float:
    fn = getattr(backend, name)
    worst = 0.0
    failures = []
    for args in points:
        got = fn(*args)
        got = got if isinstance(got, tuple) else (got,)
        vals, sens = _exact(name, args)
        for out, g, v, s in zip(MANIFEST[name]["outputs"], got, vals, sens):
            g = float(g)
            if mpmath.isnan(v):
                if not np.isnan(g):
                    failures.append(f"{out}{args}: reference undefined, generated {g!r}")
                continue
            if mpmath.isinf(v):
                # a true infinity (a power-law viscosity at rest): the same one, signed
                if g != float(v):
                    failures.append(f"{out}{args}: reference {v}, generated {g!r}")
                continue
            bound = C_ULP * EPS * (abs(v) + s + _overlap_term(name, out, args, v))
            err = abs(mpmath.mpf(g) - v)
            if not np.isfinite(g) or err > bound:
                failures.append(f"{out}{args}: generated {g!r}, exact {mpmath.nstr(v, 17)}, "
                                f"error/bound = {float(err / bound) if bound else np.inf:.3g}")
            elif bound:
                worst = max(worst, float(err / bound) * C_ULP)
    assert not failures, f"{len(failures)} of {len(points)} points fail:\n" + "\n".join(
        failures[:10])
    return worst


@pytest.mark.parametrize("name", STATE_FUNCTIONS)
def test_state_functions_match_reference(backend, name):
    pts = [p for p in _points(name) if not _near_engagement(name, p)]
    assert len(pts) >= 20
    _check(backend, name, pts)


def _phase_points(name: str) -> list[tuple[float, ...]]:
    args = MANIFEST[name]["args"]
    pts = []
    for eta in ETAS[1:]:  # η = 1 + 1e-8 leaves ψ_lock too small for a phase grid of use
        pl = psi_lock(eta)
        for i, params in enumerate(PARAM_SETS):
            for phi, frac in PHASE_GRID[i::2]:
                for s_psi, s_rate, weight in PHASE_ROWS:
                    A = frac * pl
                    w_sin, w_cos = weight(s_psi, s_rate, A)
                    vals = dict(params, eta=eta, phi=phi, A=A, Omega=params["psidot"] + 2.0,
                                s_psi=s_psi, s_rate=s_rate, w_sin=w_sin, w_cos=w_cos)
                    pts.append(tuple(float(vals[a]) for a in args))
    return sorted(set(pts))


@pytest.mark.parametrize("name", PHASE_FUNCTIONS)
def test_phase_forms_match_reference(backend, name):
    pts = _phase_points(name)
    assert len(pts) >= 40
    _check(backend, name, pts)


def test_every_term_has_a_phase_form():
    # and its fused first harmonic: both are functions of the phase, checked above
    from scalebeam_sym.evaluators.backends import model_section

    rows = model_section()["effects"]
    lever = model_section()["film_lever"]  # a scene's law's film is composed of these
    assert {e["phase"] for e in rows} | {e["harmonic"] for e in rows} \
        | {lever["phase"], lever["harmonic"]} == set(PHASE_FUNCTIONS)
    assert all(MANIFEST[e["harmonic"]]["outputs"] == [f"{e['harmonic']}_storage",
                                                      f"{e['harmonic']}_loss"] for e in rows)


@pytest.mark.parametrize("name", GROUP_FUNCTIONS)
def test_group_functions_match_reference(backend, name):
    args = MANIFEST[name]["args"]
    pts = [tuple(float(p[a]) for a in args) for p in DIMENSIONAL]
    _check(backend, name, pts)


def test_grid_reaches_the_locking_edge():
    # The grid really probes 1 − ψ/ψ_lock = 1e-12, where θ' has condition ~1e12.
    eta = 5.0
    pl = psi_lock(eta)
    psi = (1 - 1e-12) * pl
    assert 0.5e-12 < (pl - psi) / pl < 2e-12
    assert ref.condition_number("dtheta_dpsi", psi, eta) > 1e11


def test_reference_is_nan_beyond_locking(backend):
    eta = 5.0
    psi = psi_lock(eta) * (1 + 1e-9)
    assert mpmath.isnan(ref.reference("dtheta_dpsi", psi, eta))
    assert np.isnan(backend.dtheta_dpsi(psi, eta)) and np.isnan(backend.theta(psi, eta))


def test_reference_covers_the_manifest():
    assert set(ref.names()) == set(MANIFEST)
    for name, e in MANIFEST.items():
        assert ref.arguments(name) == tuple(e["args"])
        assert len(ref.outputs(name)) == len(e["outputs"])


def test_reference_array_matches_scalar_reference():
    psi = np.array([[0.0, 0.05], [-0.1, 0.2]])
    got = ref.reference_array("theta", psi, 5.0)
    assert got.shape == (2, 2) and got.dtype == np.float64
    for idx in np.ndindex(psi.shape):
        assert got[idx] == float(ref.reference("theta", psi[idx], 5.0))
    th, dth, rb, drb = ref.reference_array("kinematics", psi[0], 5.0)
    assert th.shape == (2,) and drb[0] == 0.0


def test_condition_number_is_the_relative_sensitivity():
    # θ = asin(ηψcos(ψ/2)) − ψ/2 near ψ = 0 is ≈ (η − 1/2)ψ: linear in ψ and in η.
    eta, psi = 5.0, 1e-9
    c = ref.condition_number("theta", psi, eta)
    exact = (abs(psi * ref.reference_derivative("theta", psi, eta, wrt=0))
             + abs(eta * ref.reference_derivative("theta", psi, eta, wrt=1))) / abs(
        ref.reference("theta", psi, eta))
    assert c == pytest.approx(float(exact), rel=1e-12)
    assert c == pytest.approx(1 + eta / (eta - 0.5), rel=1e-6)


def worst_ratios(backend_name: str = "numpy") -> dict[str, float]:
    """error/(eps·(|f| + Σ|x ∂f/∂x|)) per function over the grid (for reports, not a test)."""
    from scalebeam_sym.evaluators.backends import get_backend

    be = get_backend(backend_name)
    return {n: _check(be, n, [p for p in _points(n) if not _near_engagement(n, p)])
            for n in STATE_FUNCTIONS}
