"""A scene's law's film functions, composed from the built-in lever and the law's stress.

The film's M̄ term is K·τ(γ̇) for any law (scalebeam_sym.model.film_lever): the lever K
and the rate γ̇ are generated once with the built-in model, so a law's M̄, its gradient
and its phase forms are products of those with the law's own τ and ∂τ (derive/custom.py
derives only these).  This module holds the composition rules and prints them, for
NumPy (calls of the built-in module by keyword) and for C (array loops calling the
built-in library's lever through pointers it is given once, at load: see
``sb_link_lever``).  No formula of the model is written here: only the product rule and
the chain rule of a product.
"""
from __future__ import annotations

from dataclasses import dataclass

#: the C function a law's library exports to receive the lever functions' addresses
LINK_FUNCTION = "link_lever"


@dataclass(frozen=True)
class Composed:
    """One composed function: ``outputs[k] = lever_outputs[k]·τ`` (``kind`` "product"),
    the value and d_<arg> of K·τ by the chain rule ("gradient"), or the law's μ at the
    rate over μ0 ("ratio")."""

    name: str
    args: tuple[str, ...]
    outputs: tuple[str, ...]
    doc: str
    kind: str
    #: the built-in function giving the lever(s) and the rate (its output "rate")
    lever: str
    lever_args: tuple[str, ...]
    lever_outputs: tuple[str, ...]
    #: the law's function of the rate and its constants, and those constants
    law: str
    law_args: tuple[str, ...]
    law_outputs: tuple[str, ...] = ()


def _local(base: str, taken) -> str:
    """``base`` made distinct from every name in ``taken`` (a law's constant may be named
    anything)."""
    name = base
    while name in taken:
        name += "_"
    return name


# ---------------------------------------------------------------------------- NumPy

def numpy_function(c: Composed, module: str = "sb_kin") -> list[str]:
    """Python text of one composed function (the built-in module imported as ``module``)."""
    taken = set(c.args) | {module, "numpy"}
    lever = [_local(f"sb_{o}", taken) for o in c.lever_outputs]
    law = [_local(f"sb_law_{o}", taken) for o in (c.law_outputs or ("value",))]
    rate = lever[c.lever_outputs.index("rate")]
    kw = ", ".join(f"{a}={a}" for a in c.lever_args)
    law_kw = ", ".join([f"{c.law_args[0]}={rate}"] + [f"{a}={a}" for a in c.law_args[1:]])
    lines = [f"def {c.name}({', '.join(c.args)}):",
             f'    """{c.doc}.', "",
             f"    Outputs: {', '.join(c.outputs)}; composed of {c.lever} and {c.law}.",
             '    """',
             f"    {', '.join(lever)}{',' if len(lever) == 1 else ''} = "
             f"_tuple({module}.{c.lever}({kw}))",
             f"    {', '.join(law)}{',' if len(law) == 1 else ''} = _tuple({c.law}({law_kw}))"]
    if c.kind == "product":
        outs = [f"{k} * {law[0]}" for k, o in zip(lever, c.lever_outputs) if o != "rate"]
    elif c.kind == "ratio":
        outs = [f"{law[0]} / mu0"]
    else:
        outs = _gradient_terms(c, lever, law, "*")
    lines.append(f"    return {', '.join(outs)}" if len(outs) > 1 else f"    return {outs[0]}")
    return lines + ["", ""]


def _gradient_terms(c: Composed, lever: list[str], law: list[str], times: str) -> list[str]:
    """The value K·τ and, per argument a, ∂K/∂a·τ + K·∂τ/∂γ̇·∂γ̇/∂a + K·∂τ/∂a (each term
    where a is an argument of its factor), as expressions in the given local names."""
    lev = dict(zip(c.lever_outputs, lever))
    tau = dict(zip(c.law_outputs, law))
    k, t = lev["lever"], tau["stress"]
    out = [f"{k} {times} {t}"]
    for a in c.args:
        terms = []
        if a in c.lever_args:
            terms += [f"{lev['d_' + a]} {times} {t}",
                      f"{k} {times} {tau['d_' + c.law_args[0]]} {times} {lev['rate_d_' + a]}"]
        if a in c.law_args[1:]:
            terms.append(f"{k} {times} {tau['d_' + a]}")
        out.append(" + ".join(f"({x})" for x in terms) if terms else "0.0")
    return out


def numpy_module(functions: list[Composed], module: str = "sb_kin") -> list[str]:
    """The composed functions' text, after the law's own (their module's tail)."""
    lines = ["", f"from scalebeam_generated import numpy_backend as {module}", "", "",
             "def _tuple(x):",
             "    return x if isinstance(x, tuple) else (x,)", "", ""]
    for c in functions:
        lines += numpy_function(c, module)
    return lines


# ---------------------------------------------------------------------------- C

def _c_type(c_lever_args: int, n_out: int) -> str:
    args = ", ".join(["long"] + ["const double *", "long"] * c_lever_args
                     + ["double *"] * n_out)
    return f"void (*)({args})"


def c_signature(c: Composed, prefix: str) -> str:
    """Arguments and outputs are sb_a<k> and sb_o<k> (bound by position; a law's
    constant may be named anything, also like an output)."""
    args = ", ".join(f"const double *sb_a{k}, long sb_a{k}_stride" for k in range(len(c.args)))
    outs = ", ".join(f"double *sb_o{k}" for k in range(len(c.outputs)))
    return f"void {prefix}{c.name}_array(long sb_count, {args}, {outs})"


def c_links(functions: list[Composed]) -> list[str]:
    """The built-in lever functions the composed ones call, in link order."""
    return list(dict.fromkeys(c.lever for c in functions))


def c_link_source(functions: list[Composed], lever_arity: dict[str, tuple[int, int]],
                  prefix: str) -> list[str]:
    """The pointers to the built-in lever functions and the function that sets them (once,
    when the library is bound, before any call)."""
    links = c_links(functions)
    lines = ["/* the built-in library's lever functions, set once by "
             f"{prefix}{LINK_FUNCTION} when the library is bound */"]
    for name in links:
        n_args, n_out = lever_arity[name]
        lines.append(f"static {_c_type(n_args, n_out).replace('(*)', f'(*sb_{name})')} = 0;")
    lines += ["", f"void {prefix}{LINK_FUNCTION}(const void *const *sb_fns) {{"]
    lines += [f"    sb_{name} = ({_c_type(*lever_arity[name])})sb_fns[{k}];"
              for k, name in enumerate(links)]
    return lines + ["}", ""]


def c_function(c: Composed, prefix: str) -> list[str]:
    """C text of one composed function's array loop."""
    index = {a: k for k, a in enumerate(c.args)}

    def at(a: str) -> str:
        k = index[a]
        return f"sb_a{k} + sb_0*sb_a{k}_stride, sb_a{k}_stride"

    lever = [f"sb_l{k}" for k in range(len(c.lever_outputs))]
    law = [f"sb_t{k}" for k in range(len(c.law_outputs) or 1)]
    lines = [f"/* {c.doc}: {c.name}({', '.join(c.args)}) -> {', '.join(c.outputs)},",
             f" * composed of {c.lever} and {c.law} */",
             c_signature(c, prefix) + " {",
             "    double " + ", ".join(f"{b}[SB_CHUNK]" for b in lever + law) + ";",
             "    for (long sb_0 = 0; sb_0 < sb_count; sb_0 += SB_CHUNK) {",
             "        const long sb_n = sb_count - sb_0 < SB_CHUNK ? sb_count - sb_0 : SB_CHUNK;",
             f"        sb_{c.lever}(sb_n, {', '.join(at(a) for a in c.lever_args)}, "
             f"{', '.join(lever)});",
             f"        {prefix}{c.law}_array(sb_n, {lever[c.lever_outputs.index('rate')]}, 1, "
             + "".join(f"{at(a)}, " for a in c.law_args[1:]) + f"{', '.join(law)});",
             "        for (long sb_i = 0; sb_i < sb_n; ++sb_i) {"]
    elem = {o: f"{b}[sb_i]" for o, b in zip(c.lever_outputs, lever)}
    if c.kind == "product":
        outs = [f"{b}[sb_i]*{law[0]}[sb_i]" for b, o in zip(lever, c.lever_outputs)
                if o != "rate"]
    elif c.kind == "ratio":
        outs = [f"{law[0]}[sb_i]/sb_a{index['mu0']}[(sb_0 + sb_i)*sb_a{index['mu0']}_stride]"]
    else:
        outs = _gradient_terms(c, [elem[o] for o in c.lever_outputs],
                               [f"{b}[sb_i]" for b in law], "*")
    lines += [f"            sb_o{k}[sb_0 + sb_i] = {e};" for k, e in enumerate(outs)]
    return lines + ["        }", "    }", "}", ""]


__all__ = ["Composed", "LINK_FUNCTION", "numpy_module", "c_function", "c_signature",
           "c_link_source", "c_links"]
