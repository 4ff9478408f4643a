"""Sample argument values for every generated function, from the parameter table.

Tests take their sample points from here, so a new parameter (a row of symbols.PARAMS)
or a new group (model/groups.py) is covered without editing a test table: each value is
the parameter's default, the groups are computed from those by their generated
definitions, and the state (ψ, θ0, ψ̇, m) sits inside the valid domain.
"""
from __future__ import annotations

from scalebeam_sym.evaluators import registry
from scalebeam_sym.evaluators.backends import get_backend
from scalebeam_sym.symbols import PARAMS

#: the state and the parameters without a usable default; a sine load's phase (ψ =
#: s_ψ A sin φ = 0.064, below ψ_lock at the default η)
STATE = dict(psi=0.1, theta0=0.05, psidot=1.0, m=1.25, tau_B=0.05, k=3.0, phi=0.7, A=0.1,
             Omega=2.0, s_psi=1.0, s_rate=-1.0, w_sin=0.5, w_cos=0.25)


def sample_values(**override: float) -> dict[str, float]:
    """Every argument name of the generated functions → a valid sample value."""
    vals = {name: float(p.default) for name, p in PARAMS.items() if p.default is not None}
    vals.update(STATE)
    vals.update(override)
    be = get_backend("numpy")
    for g in registry.groups().values():
        if g.name not in override:
            vals[g.name] = float(registry.call(be, g.function, vals))
    return vals
