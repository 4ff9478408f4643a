"""derive for a scene's law on demand: the law's own functions, and its film's composed.

The film's M̄ term is K·τ(γ̇) for any law (scalebeam_sym.model.film_lever), and the
built-in model already holds the lever K and the rate γ̇, their gradients and their
phase forms.  So a law's derivation is its own: μ(γ̇), τ(γ̇) = μγ̇ (both finite at rest
where their limits are), τ and its derivatives in γ̇ and in each constant, and the
rates where it may be singular, each put through the same stability rewrites, CSE and
printers as the built-in functions.  The film's functions (M̄, its gradient, its phase
and harmonic forms, μ/μ0 along the path) are composed of those and the built-in lever
(derive.law_compose), in NumPy by calls of the built-in module and in C by calls through
pointers the built-in library hands over when the law's library is bound.  A law finite
at rest also gets its film's memory, ``memory_<law>``: the built-in Maxwell state law
with the law's viscosity (model.memory.maxwell_of), checked and lowered like the
built-in films' (derive.state_spec).
"""
from __future__ import annotations

import sympy as sp

from scalebeam_sym.model.custom_law import CustomLaw
from scalebeam_sym.model.custom_slots import (CUSTOM_SLOTS, finite_law_expression,
                                              memory_viscosity, stress_expression)
from scalebeam_sym.model.law_forms import singular_points
from scalebeam_sym.model.phase import HARMONIC_ARGS, PHASE_ARGS

from . import law_compose, panel_rules
from .backends import (CBackend, CConfig, NumpyBackend, NumpyConfig, manifest_body,
                       manifest_file)
from .function_spec import _ARG_CANON, FunctionSpec, _args_of, _checked
from .gradients import closed_gradient, stable_derivative
from .law_compose import Composed
from .lowering import lower_named

NUMPY_MODULE = "numpy_law.py"
C_SOURCE, C_HEADER = "law.c", "law.h"


def _rate_spec(fname: str, token: str, law: CustomLaw, outputs, doc: str,
               name: str) -> FunctionSpec:
    """A function of the law's rate (first argument) and its parameters."""
    rate = sp.Symbol(CUSTOM_SLOTS[token].variable, real=True)
    outputs = tuple((n, e.xreplace({law.variable: rate})) for n, e in outputs)
    args = (rate,) + tuple(a for a in _args_of(sp.Add(*(e for _, e in outputs)))
                           if a != rate)
    return FunctionSpec(fname, args, outputs, doc, name)


def _law_specs(name: str, token: str, law: CustomLaw) -> list[FunctionSpec]:
    """The law itself, μ(rate; parameters), its stress τ = μ·rate (both finite at rest
    where their limits are), τ with ∂τ/∂rate and ∂τ/∂(each constant), and the rates where
    a denominator or a logarithm's argument of μ or τ vanishes, for the check of the
    rates a scene reaches."""
    slot = CUSTOM_SLOTS[token]
    mu, tau = finite_law_expression(law), stress_expression(law)
    text = law.text.strip()
    stress = _rate_spec(f"stress_{name}", token, law, ((f"stress_{name}", tau),),
                        f"the stress of the user's law, ({text})*{slot.variable} [Pa]", name)
    grad = closed_gradient(stress.outputs[0][1], stress.args, "stress")
    specs = [_rate_spec(f"law_{name}", token, law, ((f"law_{name}", mu),),
                        f"the user's law {text} [{slot.unit}]", name),
             stress,
             FunctionSpec(f"grad_stress_{name}", stress.args,
                          grad[:1] + tuple((n, stable_derivative(e)) for n, e in grad[1:]),
                          f"the stress of the user's law and its derivative in the rate and "
                          "in each constant", name)]
    points = list(dict.fromkeys(singular_points(mu, law.variable)
                                + singular_points(tau, law.variable)))
    if points:
        params = tuple(sorted(set().union(*(p.free_symbols for p in points)),
                              key=lambda s: s.name))
        args = _args_of(sp.Add(*points)) or params
        rate = sp.Symbol(slot.variable, real=True)
        # the rate is an argument (unused) so the function is called like the law
        specs.append(FunctionSpec(
            f"singular_{name}", (rate,) + args,
            tuple((f"singular_{name}_{k}", p + 0 * rate) for k, p in enumerate(points)),
            "rates [1/s] where a denominator or a logarithm's argument of the user's law "
            "vanishes (SymPy's solutions; a check samples them exactly)", name))
    return specs


_CANON = [a.name for a in _ARG_CANON]


def _ordered(names, lead=()) -> tuple[str, ...]:
    """``lead`` first, then the generated functions' order: canonical, then by name."""
    rest = set(names) - set(lead)
    return tuple(lead) + tuple(sorted(rest, key=lambda n: (
        _CANON.index(n) if n in _CANON else len(_CANON), n)))


def _composed(name: str, law_specs: list[FunctionSpec], levers: dict) -> list[Composed]:
    """The film's functions of the law's effect, from the built-in lever entries
    ``levers`` (name → manifest entry: args, outputs) and the model's lever names."""
    info = levers["model"]
    law, stress, grad = (law_specs[0], law_specs[1], law_specs[2])
    consts = tuple(a.name for a in stress.args[1:])
    law_consts = tuple(a.name for a in law.args[1:])

    def entry(fn: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
        e = levers[fn]
        return tuple(e["args"]), tuple(e["outputs"])

    v_args, v_outs = entry(info["value"])
    g_args, g_outs = entry(info["gradient"])
    p_args, p_outs = entry(info["phase"])
    h_args, h_outs = entry(info["harmonic"])
    r_args, r_outs = entry(info["rate"])
    s_args = (stress.args[0].name,) + consts
    args = _ordered(v_args + consts, ("psi",))
    phase_lead = tuple(a.name for a in PHASE_ARGS)
    harm_lead = tuple(a.name for a in HARMONIC_ARGS)
    what = "the user's law's film"
    out = [
        Composed(f"Mbar_{name}", args, (f"Mbar_{name}",),
                 f"{what}: its M̄ term when engaged (θ ≥ θ0); the caller applies engagement",
                 "product", info["value"], v_args, v_outs, stress.name, s_args),
        Composed(f"grad_Mbar_{name}", args, ("Mbar",) + tuple(f"d_{a}" for a in args),
                 f"{what}: its M̄ term and ∂M̄/∂(each argument) at fixed ψ, kinematics "
                 "included (engaged form)", "gradient", info["gradient"], g_args, g_outs,
                 grad.name, s_args, tuple(n for n, _ in grad.outputs)),
        Composed(f"Mphase_{name}", _ordered(p_args + consts, phase_lead),
                 (f"Mphase_{name}",),
                 f"{what}: M̄ at ψ = s_ψ A sin φ, ψ̇ = s_r A Ω cos φ, weighted by "
                 "w_sin sin φ + w_cos cos φ", "product", info["phase"], p_args, p_outs,
                 stress.name, s_args),
        Composed(f"Mharmonic_{name}", _ordered(h_args + consts, harm_lead),
                 (f"Mharmonic_{name}_storage", f"Mharmonic_{name}_loss"),
                 f"{what}: M̄ s_ψ sin φ and M̄ s_r cos φ at ψ = s_ψ A sin φ, "
                 "ψ̇ = s_r A Ω cos φ", "product", info["harmonic"], h_args, h_outs,
                 stress.name, s_args),
        Composed("viscosity_ratio_custom", _ordered(r_args + law_consts + ("mu0",), ("psi",)),
                 ("viscosity_ratio_custom",),
                 "the user's law's μ/μ0 at the sliding rate ṙ = l ψ̇ ∂r̄/∂ψ", "ratio",
                 info["rate"], r_args, r_outs, law.name,
                 (law.args[0].name,) + law_consts)]
    return out


def numpy_config(token: str) -> NumpyConfig:
    """The NumPy module of a law: the law's rate is sampled like ψ (one value per rate)."""
    return NumpyConfig(module_name=NUMPY_MODULE, sampled=("psi", CUSTOM_SLOTS[token].variable))


def _facts(info: dict, c: Composed) -> dict[str, list[str]]:
    """What derive showed of the lever (odd in ψ̇, plain factors) that holds for the
    law's M̄ too: each fact about an argument the law's constants do not include."""
    consts = set(c.law_args[1:])
    return {k: [a for a in info[k] if a not in consts] for k in ("odd_in", "linear_in")}


def _entries(composed: list[Composed], name: str, levers: dict) -> list[dict]:
    out = []
    for c in composed:
        facts = (_facts(levers["model"], c) if c.name.startswith("Mbar_")
                 else {"odd_in": [], "linear_in": []})
        out.append({"name": c.name, "family": name, "args": list(c.args),
                    "outputs": list(c.outputs), "doc": c.doc,
                    "ops": levers[c.lever]["ops"] + 1, "transcendentals":
                    levers[c.lever]["transcendentals"], "composed_of": [c.lever, c.law],
                    **facts})
    return out


def _panel_specs(composed: list[Composed]) -> list[FunctionSpec]:
    """Shells of the composed functions for the panel kernels and drivers (their names,
    arguments and outputs; the kernels call each one's array loop)."""
    kinds = {"Mbar_": dict(integrand=True), "grad_Mbar_": dict(gradient_integrand=True),
             "Mphase_": dict(phase_integrand=True), "Mharmonic_": dict(phase_integrand=True)}
    out = []
    for c in composed:
        flags = next((f for p, f in kinds.items() if c.name.startswith(p)), None)
        if flags is None:
            continue
        out.append(FunctionSpec(c.name, tuple(sp.Symbol(a, real=True) for a in c.args),
                                tuple((o, sp.Integer(0)) for o in c.outputs), c.doc, "law",
                                **flags))
    return out


def _memory(name: str, law: CustomLaw) -> list[tuple[str, object, FunctionSpec]]:
    """(form, state law, its spec) of the law's film with memory (Maxwell, the same
    form as a built-in film's, model.memory.maxwell_of), its energy balance checked;
    none where the law is not finite at rest (memory_viscosity)."""
    viscosity = memory_viscosity(law)
    if viscosity is None:
        return []
    from scalebeam_sym.model.memory import maxwell_of

    from .spec import _with_psi, substitute_kinematics
    from .state_spec import checked_law, state_spec

    state = checked_law(maxwell_of(name, viscosity, own_modulus=True))
    spec = state_spec("memory", state, substitute_kinematics, _with_psi,
                      f"Couette drag of a film with mu = {law.text.strip()}")
    return [("memory", state, spec)]


def _effect_row(name: str, token: str, law: CustomLaw, composed: list[Composed],
                levers: dict, states: list[dict]) -> dict:
    info = levers["model"]
    mbar, grad, phase, harmonic, ratio = composed
    return {
        "name": name, "kind": "dissipated", "engaged_only": True, "token": token,
        "variant": CUSTOM_SLOTS[token].variant, "default": False, "always": False,
        "conditional": False, "requires": ["scales"], "required_keys": [],
        # its memory's parameters (λ_M) too: a scene's law has no form chosen by a key
        "params": list(dict.fromkeys([a for a in mbar.args if a not in ("psi", "psidot")]
                                     + [p for st in states for p in st["params"]])),
        "energy_params": list(dict.fromkeys(tuple(info["energy_params"]) + law.parameters)),
        "groups": [],
        "description": f"Couette drag of a film with mu = {law.text.strip()}",
        "moment": mbar.name, "moment_args": list(mbar.args), "energy": None,
        "moment_gradient": grad.name, "phase": phase.name, "phase_args": list(phase.args),
        "harmonic": harmonic.name, "harmonic_args": list(harmonic.args),
        "energy_gradient": None, **_facts(info, mbar),
        "bounded_by_lock": bool(info["bounded_by_lock"]), "branch": None,
        "viscosity_ratio": ratio.name, "states": states,
        "stateless_why": ("structure is the built-in laws' only (mu_inf + (mu(0) - mu_inf)"
                          "*lambda_s)" + ("" if states else "; memory needs a viscosity "
                                          "finite at rest as written (its stress relaxes "
                                          "at tau/mu(0))"))}


def render_custom(name: str, token: str, law: CustomLaw, stem: str,
                  levers: dict) -> dict[str, str]:
    """Files (name → text) of the effect ``name`` built from ``law``; the C source
    includes ``<stem>.h``, the name its build gives the header.  ``levers``: the built-in
    manifest's lever entries by function name, and its model's ``film_lever`` section
    as ``"model"``."""
    specs = [_checked(s) for s in _law_specs(name, token, law)]
    memory = _memory(name, law)
    lowered = [lower_named(s) for s in specs + [_checked(m[2]) for m in memory]]
    composed = _composed(name, specs, levers)
    files = NumpyBackend(numpy_config(token)).render(lowered)
    text = files[NUMPY_MODULE]
    names = [lw.spec.name for lw in lowered] + [c.name for c in composed]
    head, _, tail = text.partition("__all__ = [")
    tail = tail.partition("]")[2]
    files[NUMPY_MODULE] = (head + "__all__ = [" + ", ".join(map(repr, names)) + "]" + tail
                           + "\n".join(law_compose.numpy_module(composed)))
    cfg = CConfig(source_name=C_SOURCE, header_name=f"{stem}.h")
    c = CBackend(cfg).render(lowered)
    arity = {fn: (len(levers[fn]["args"]), len(levers[fn]["outputs"]))
             for fn in law_compose.c_links(composed)}
    source, header = c[C_SOURCE], c[f"{stem}.h"]
    shells = _panel_specs(composed)
    h_rules, s_rules = panel_rules.render(shells, cfg.prefix)
    guard = "#endif /* SCALEBEAM_GENERATED_H */"
    decl = ["/* the film's functions, composed of the built-in lever and the law's stress;",
            " * arguments sb_a<k> and outputs sb_o<k> in the manifest's order */"]
    decl += [law_compose.c_signature(cf, cfg.prefix) + ";" for cf in composed]
    decl += [f"void {cfg.prefix}{law_compose.LINK_FUNCTION}(const void *const *sb_fns);", ""]
    header = header.replace(guard, "\n".join(decl + h_rules + [guard]))
    body = law_compose.c_link_source(composed, arity, cfg.prefix)
    for cf in composed:
        body += law_compose.c_function(cf, cfg.prefix)
    files.update({C_SOURCE: source + "\n".join(body + s_rules) + "\n", C_HEADER: header})
    from .state_spec import memory_entry

    states = memory_entry(name, {m[2].name: m[2] for m in memory},
                          [(form, state) for form, state, _ in memory])
    model = {"effects": [_effect_row(name, token, law, composed, levers, states)],
             "laws": {name: {"function": f"law_{name}", "stress": f"stress_{name}",
                             "singular": (f"singular_{name}" if len(specs) > 3 else None),
                             "token": token, "variable": CUSTOM_SLOTS[token].variable}},
             "links": {"functions": law_compose.c_links(composed),
                       "setter": law_compose.LINK_FUNCTION}}
    body = manifest_body(lowered, model)
    body["functions"] += _entries(composed, name, levers)
    body["panel_rules"] = panel_rules.manifest_entries(shells)
    body["graded_drivers"] = panel_rules.driver_manifest_entries(shells)
    files.update(manifest_file(body))
    return files


__all__ = ["render_custom", "numpy_config", "NUMPY_MODULE", "C_SOURCE", "C_HEADER"]
