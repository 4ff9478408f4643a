"""The manifest's view of the model: effects, groups and kinematics, for the runtime.

The numeric code never imports the symbolic model (nor SymPy); everything it needs to
know about an effect comes from here: its kind, engagement, scene naming, parameters,
the generated functions that evaluate it, and the facts derive has shown about it
(odd in ψ̇, plain factors, branch points of its rate law).
"""
from __future__ import annotations

import sympy as sp

from scalebeam_sym.model import kinematics as kin
from scalebeam_sym.model.effects import COMPOSITIONS, EFFECTS
from scalebeam_sym.model.groups import GROUPS
from scalebeam_sym.model.moment import bounded_by_lock
from scalebeam_sym.symbols import CHOICES, SYMBOLS, d, eta, l, psi

from .spec import KIN_ARGS, FunctionSpec
from .state_spec import memory_entry


def _order(names) -> list[str]:
    canon = list(SYMBOLS)
    return sorted(set(names), key=lambda n: (canon.index(n) if n in canon else len(canon), n))


def _group_params(group: str) -> set[str]:
    return {s.name for s in GROUPS[group].definition.subs(l, eta * d).free_symbols}


def effect_entries(specs: list[FunctionSpec], names=None) -> list[dict]:
    """One manifest row per registry effect (or per effect of ``names``)."""
    by_name = {s.name: s for s in specs}
    rows = []
    for name, eff in EFFECTS.items():
        if names is not None and name not in names:
            continue
        moment = by_name[f"Mbar_{name}"]
        # the dimensional inputs its evaluation needs: the normalized functions' arguments,
        # each group replaced by the parameters it is made of (bending needs none)
        args = {a.name for s in specs if s.family == name and s.name.startswith(("Mbar_", "U_"))
                for a in s.args} - {"psi", "psidot"}
        states = memory_entry(name, by_name)
        gated = {p for c in CHOICES for p in c.params}
        for form in states:
            # its state's parameters (λ_M) too, but those of a form a scene chooses by a
            # key (a structure's t_b, k_b, μ∞): they are used where it is chosen
            if not set(form["switches"]) & gated:
                args |= set(form["params"])
        params = set()
        for a in args:
            params |= _group_params(a) if a in GROUPS else {a}
        branch = None
        if f"branch_rate_{name}" in by_name:
            branch = {"rate": f"branch_rate_{name}", "exponent": f"branch_exponent_{name}"}
        label = eff.variant or name
        phase, phase_args = _emitted(by_name, f"Mphase_{name}")
        harmonic, harmonic_args = _emitted(by_name, f"Mharmonic_{name}")
        rows.append({
            "name": name, "kind": eff.kind, "engaged_only": eff.engaged_only,
            "token": eff.scene_token, "variant": eff.variant, "default": eff.default,
            "always": eff.always, "conditional": eff.conditional,
            "requires": list(eff.requires), "required_keys": list(eff.required_keys),
            "params": _order(params), "energy_params": list(eff.params),
            "groups": list(eff.groups),
            "description": eff.description,
            "moment": moment.name, "moment_args": [a.name for a in moment.args],
            "energy": f"U_{name}" if f"U_{name}" in by_name else None,
            # value and d_<arg> for every argument, in one pass (derive.gradients)
            "moment_gradient": f"grad_Mbar_{name}",
            # M̄ in a sine load's phase, weighted (derive.spec.phase_form)
            "phase": phase, "phase_args": phase_args,
            # its storage and loss integrands fused (derive.spec, Mharmonic_<effect>)
            "harmonic": harmonic, "harmonic_args": harmonic_args,
            "energy_gradient": f"grad_U_{name}" if f"grad_U_{name}" in by_name else None,
            "odd_in": list(moment.odd_in), "linear_in": list(moment.linear_in),
            # its domain in ψ: the kinematics' |ψ| < ψ_lock where it uses them
            "bounded_by_lock": bounded_by_lock(name),
            "branch": branch,
            "viscosity_ratio": (f"viscosity_ratio_{label}"
                                if f"viscosity_ratio_{label}" in by_name else None),
            # its state's forms, where it has one (derive.state_spec: a film's memory,
            # its structure, both), each chosen by its switches
            "states": states,
        })
    return rows


def _emitted(by_name: dict, fname: str) -> tuple[str | None, list[str]]:
    """(name, argument names) of an emitted function, (None, []) where none is."""
    spec = by_name.get(fname)
    return (fname, [a.name for a in spec.args]) if spec is not None else (None, [])


def group_entries() -> list[dict]:
    return [{"name": g, "function": f"group_{g}", "gradient": f"grad_group_{g}",
             "unit": grp.unit, "meaning": grp.meaning,
             "params": _order(_group_params(g))} for g, grp in GROUPS.items()]


def kinematics_entry() -> dict:
    """The kinematics' arguments, and θ(0) as derived (engagement at ψ = 0 is decided
    from it, never assumed)."""
    theta_at_zero = sp.simplify(kin.theta.subs(psi, 0))
    return {"args": [a.name for a in KIN_ARGS], "theta_gradient": "grad_theta",
            "theta_at_zero": sp.sstr(theta_at_zero),
            "theta_at_zero_is_zero": bool(theta_at_zero == 0)}


def custom_entries() -> dict:
    """Where scenes may write their own laws (model/custom_effects.py)."""
    from scalebeam_sym.model.custom_slots import CUSTOM_SLOTS

    return {t: {"key": s.key, "variant": s.variant, "variable": s.variable, "unit": s.unit,
                "meaning": s.meaning} for t, s in CUSTOM_SLOTS.items()}


def lever_entry() -> dict:
    """The film's lever functions (spec.lever_specs) and what derive shows of M̄ = K·τ(γ̇)
    for any law: odd in ψ̇ (K odd, γ̇ even), plain factors of K that γ̇ does not use, and
    its domain in ψ (|ψ| < ψ_lock where K or γ̇ uses the kinematics)."""
    from scalebeam_sym.model.film_lever import film_lever, uses_kinematics
    from scalebeam_sym.model.moment import is_odd_in
    from scalebeam_sym.symbols import psidot

    from .spec import LEVER, LEVER_GRADIENT, LEVER_HARMONIC, LEVER_PHASE, RATE, linear_factors

    lever, rate = film_lever()
    odd = is_odd_in(lever, psidot) and sp.expand(rate.subs(psidot, -psidot) - rate) == 0
    linear = [a for a in linear_factors(lever, sorted(lever.free_symbols, key=str))
              if a not in {s.name for s in rate.free_symbols}]
    from scalebeam_sym.model.effects import _FILM_PARAMS

    return {"value": LEVER, "gradient": LEVER_GRADIENT, "phase": LEVER_PHASE,
            "harmonic": LEVER_HARMONIC, "rate": RATE,
            # the parameters of every film's energy, a scene's law's with its own
            "energy_params": list(_FILM_PARAMS),
            "odd_in": ["psidot"] if odd else [], "linear_in": sorted(linear),
            "bounded_by_lock": uses_kinematics(lever) or uses_kinematics(rate)}


def model_manifest(specs: list[FunctionSpec]) -> dict:
    """The manifest's model section."""
    from scalebeam_sym.model.custom_effects import CUSTOM_SLOTS  # noqa: F401 (registers)

    return {"effects": effect_entries(specs), "groups": group_entries(),
            "kinematics": kinematics_entry(),
            "compositions": {k: list(v) for k, v in COMPOSITIONS.items()},
            "custom": custom_entries(), "film_lever": lever_entry()}
