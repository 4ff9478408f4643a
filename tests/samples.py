"""Sample argument values for every generated function, from the parameter table.

Tests take their sample points from here, so a new parameter (a row of symbols.PARAMS)
or a new group (model/groups.py) is covered without editing a test table: each value is
the parameter's default (or, for one without, a point of its band: derive.lint's rule,
which ``python -m derive --lint`` holds every row to), the groups are computed from those
by their generated definitions, and the state (ψ, θ0, ψ̇, m) sits inside the valid domain.
"""
from __future__ import annotations

from derive.lint import band_sample, table_sample
from scalebeam_sym.evaluators import registry
from scalebeam_sym.evaluators.backends import get_backend, manifest
from scalebeam_sym.symbols import PARAMS

#: the state and the parameters without a usable default; a sine load's phase (ψ =
#: s_ψ A sin φ = 0.064, below ψ_lock at the default η)
STATE = dict(psi=0.1, theta0=0.05, psidot=1.0, m=1.25, tau_B=0.05, tau_film=2.0,
             lambda_s=0.7, k=3.0, phi=0.7, A=0.1,
             Omega=2.0, s_psi=1.0, s_rate=-1.0, w_sin=0.5, w_cos=0.25)


def sample_values(**override: float) -> dict[str, float]:
    """Every argument name of the generated functions → a valid sample value."""
    vals = {name: float(p.default) for name, p in PARAMS.items() if p.default is not None}
    vals.update(STATE)
    for name in sorted(_inputs() - set(vals)):
        vals[name] = band_sample(PARAMS[name])
    vals.update(override)
    be = get_backend("numpy")
    for g in registry.groups().values():
        if g.name not in override:
            vals[g.name] = float(registry.call(be, g.function, vals))
    return vals


def _inputs() -> set[str]:
    """The parameters some generated function takes, directly or through a group."""
    args = {a for e in manifest() for a in e["args"]}
    args |= {p for g in registry.groups().values() for p in g.params}
    return args & set(PARAMS)


def second_sample() -> dict[str, float]:
    """Another valid value of every parameter, for a second point of a test: the sample
    times 1.7 (or over 1.7) where the band holds it, else a point of the band."""
    out = {}
    for name, p in PARAMS.items():
        v = table_sample(p)
        for w in (v * 1.7, v / 1.7, band_sample(p)) if v else (band_sample(p),):
            if w is not None and p.contains(w):
                out[name] = w
                break
    return out
