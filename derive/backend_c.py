"""The C99 backend: a source and a header with a scalar function and a chunked array
loop per spec, the shared helpers, and the panel rules and graded drivers
(derive.panel_rules) of the dissipation integrands."""
from __future__ import annotations

from dataclasses import dataclass, replace

import sympy as sp

from scalebeam_sym.evaluators.c.build import UNIT_MARK

from . import panel_rules
from .emit import PREAMBLE, printing
from .fast_forms import Engaged, FastCall
from .lowering import Branch, Lowered
from .printers import C_HELPERS, LAW_C_HELPERS, ScalebeamC99Printer
from .function_spec import FunctionSpec


@dataclass(frozen=True)
class CConfig:
    source_name: str = "scalebeam.c"
    header_name: str = "scalebeam.h"
    prefix: str = "sb_"


class CBackend:
    def __init__(self, config: CConfig = CConfig()):
        self.config = config

    def _signature(self, s: FunctionSpec) -> tuple[str, str]:
        pre = self.config.prefix
        args = ", ".join(f"double {a.name}" for a in s.args)
        if len(s.outputs) == 1:
            scalar = f"double {pre}{s.name}({args})"
        else:
            outs = ", ".join(f"double *{n}" for n, _ in s.outputs)
            scalar = f"void {pre}{s.name}({args}, {outs})"
        arr_args = ", ".join(f"const double *{a.name}, long {a.name}_stride" for a in s.args)
        arr_outs = ", ".join(f"double *{n}" for n, _ in s.outputs)
        array = f"void {pre}{s.name}_array(long sb_count, {arr_args}, {arr_outs})"
        return scalar, array

    @staticmethod
    def _body(p, br: Branch, ind: str) -> list[str]:
        body = [f"{ind}const double {sym} = {p.doprint(e)};" for sym, e in br.temps]
        if len(br.outputs) == 1:
            body.append(f"{ind}return {p.doprint(br.outputs[0][1])};")
        else:
            body += [f"{ind}*{n} = {p.doprint(e)};" for n, e in br.outputs]
            body.append(f"{ind}return;")
        return body

    @staticmethod
    def _staged(plan: list[tuple[str, sp.Expr, str]], names: dict[str, str],
                outputs: dict[str, str], ind: str, count: str = "sb_n") -> list[str]:
        """One loop per run of statements of one kind over the chunk (see _plan):
        arithmetic loops vectorize, libm loops stay scalar (sin and cos of one argument
        pair into sincos there), and a run of fast calls is one vectorized loop followed
        by a scalar repair of the elements outside the fast forms' range."""
        names = dict(names)
        names.update({t: t for t, _, _ in plan if t not in outputs})
        p = _ChunkPrinter(names)
        loop = f"{ind}for (long sb_i = 0; sb_i < {count}; ++sb_i) {{"
        out: list[str] = []
        k = 0
        while k < len(plan):
            kind = plan[k][2]
            j = k + 1
            defined = {plan[k][0]}
            while j < len(plan) and plan[j][2] == kind and not (
                    kind == "fast" and {str(x) for x in plan[j][1].free_symbols} & defined):
                defined.add(plan[j][0])
                j += 1
            run = plan[k:j]
            target = {t: outputs.get(t, f"{t}[sb_i]") for t, _, _ in run}
            if kind != "fast":
                out.append(loop)
                out += [f"{ind}    {target[t]} = {p.doprint(e)};" for t, e, _ in run]
                out.append(f"{ind}}}")
            else:
                flags = [f"sb_out{q}" for q in range(len(run))]
                out.append(f"{ind}{{")
                out.append(f"{ind}    int " + ", ".join(f"{fl} = 0" for fl in flags) + ";")
                out.append("    " + loop)
                for (t, e, _), fl in zip(run, flags):
                    args = ", ".join(p.doprint(a) for a in e.args)
                    out.append(f"{ind}        {target[t]} = {e.c_fast}({args});")
                    out.append(f"{ind}        {fl} |= {e.c_out}({args});")
                out.append(f"{ind}    }}")
                for (t, e, _), fl in zip(run, flags):
                    args = ", ".join(p.doprint(a) for a in e.args)
                    out += [f"{ind}    if ({fl}) {{",
                            "        " + loop,
                            f"{ind}            if ({e.c_out}({args})) {target[t]} = "
                            f"{e.c_exact}({args});",
                            f"{ind}        }}",
                            f"{ind}    }}"]
                out.append(f"{ind}}}")
            k = j
        return out

    @staticmethod
    def _plan(br: Branch) -> tuple[list[tuple[str, sp.Expr, str]], int]:
        """(target, expression, kind) per statement of a branch, and the number of extra
        chunk arrays: every fast call becomes a statement of its own (kind "fast"), so
        its repair pass can follow it; other kinds are "libm" and "arith"."""
        plan: list[tuple[str, sp.Expr, str]] = []
        hoisted: dict[sp.Expr, sp.Symbol] = {}

        def call(c: FastCall) -> sp.Expr:
            # arguments first: a fast call inside another's arguments is a statement too
            return c.func(*(hoist(a) for a in c.args))

        def hoist(e: sp.Expr) -> sp.Expr:
            if isinstance(e, FastCall):
                c = call(e)
                if c not in hoisted:
                    hoisted[c] = sp.Symbol(f"sb_f{len(hoisted)}")
                    plan.append((str(hoisted[c]), c, "fast"))
                return hoisted[c]
            if not e.args or not e.has(FastCall):
                return e
            return e.func(*(hoist(a) for a in e.args))

        stmts = [(str(sym), e) for sym, e in br.temps] + list(br.outputs)
        for target, e in stmts:
            e = call(e) if isinstance(e, FastCall) else hoist(e)
            kind = ("fast" if isinstance(e, FastCall)
                    else "libm" if _calls_libm(e) else "arith")
            plan.append((target, e, kind))
        return _schedule_fast(plan), len(hoisted)

    def _array_body(self, lw: Lowered) -> list[str]:
        s = lw.spec
        plans = [self._plan(br) for br in lw.branches]
        ntemps = max(len(br.temps) for br in lw.branches)
        nfast = max(n for _, n in plans)
        decl = [f"    double sb_a_{a.name}[SB_CHUNK];" for a in s.args]
        if ntemps:
            decl.append("    double " + ", ".join(f"x{k}[SB_CHUNK]" for k in range(ntemps))
                        + ";")
        if nfast:
            decl.append("    double " + ", ".join(f"sb_f{k}[SB_CHUNK]" for k in range(nfast))
                        + ";")
        body = decl + [
            "    for (long sb_0 = 0; sb_0 < sb_count; sb_0 += SB_CHUNK) {",
            "        const long sb_n = sb_count - sb_0 < SB_CHUNK ? sb_count - sb_0 : SB_CHUNK;"]
        # contiguous and broadcast arguments (the common strides) load as one memcpy or
        # one fill, which vectorize; any other stride gathers element by element
        for a in s.args:
            n = a.name
            body += [f"        if ({n}_stride == 1) {{",
                     f"            memcpy(sb_a_{n}, {n} + sb_0, (size_t)sb_n*sizeof(double));",
                     f"        }} else if ({n}_stride == 0) {{",
                     f"            for (long sb_i = 0; sb_i < sb_n; ++sb_i) sb_a_{n}[sb_i] = {n}[0];",
                     "        } else {",
                     "            for (long sb_i = 0; sb_i < sb_n; ++sb_i) "
                     f"sb_a_{n}[sb_i] = {n}[(sb_0 + sb_i)*{n}_stride];",
                     "        }"]
        arg_names = {a.name: f"sb_a_{a.name}" for a in s.args}
        direct = {n: f"{n}[sb_0 + sb_i]" for n, _ in lw.outputs}
        if len(lw.branches) == 1:
            body += self._staged(plans[0][0], arg_names, direct,
                                 "        ")
        else:
            cond = _ChunkPrinter(arg_names).doprint(lw.branches[0].condition)
            body += ["        int sb_all = 1, sb_none = 1;",
                     "        for (long sb_i = 0; sb_i < sb_n; ++sb_i) {",
                     f"            const int sb_c = ({cond}) != 0;",
                     "            sb_all &= sb_c;",
                     "            sb_none &= !sb_c;",
                     "        }",
                     "        if (sb_all) {"]
            body += self._staged(plans[0][0], arg_names, direct,
                                 "            ")
            body.append("        } else if (sb_none) {")
            body += self._staged(plans[1][0], arg_names, direct,
                                 "            ")
            body.append("        } else {")
            body += self._partitioned(lw, plans, cond, "            ")
            body.append("        }")
        body.append("    }")
        return body

    def _partitioned(self, lw: Lowered, plans, cond: str, ind: str) -> list[str]:
        """A chunk with both sides of the condition: gather each side's elements into
        contiguous arrays, run that side's staged loops on them, scatter the outputs."""
        s = lw.spec
        gathered = {a.name: f"sb_g_{a.name}" for a in s.args}
        out = [f"{ind}long sb_idx[2][SB_CHUNK], sb_m[2] = {{0, 0}};",
               f"{ind}for (long sb_i = 0; sb_i < sb_n; ++sb_i) {{",
               f"{ind}    const int sb_side = ({cond}) == 0;",
               f"{ind}    sb_idx[sb_side][sb_m[sb_side]++] = sb_i;",
               f"{ind}}}",
               f"{ind}for (int sb_s = 0; sb_s < 2; ++sb_s) {{",
               f"{ind}    const long *sb_ix = sb_idx[sb_s], sb_k = sb_m[sb_s];"]
        out += [f"{ind}    double sb_g_{a.name}[SB_CHUNK];" for a in s.args]
        out += [f"{ind}    double " + ", ".join(f"sb_o_{n}[SB_CHUNK]" for n, _ in lw.outputs)
                + ";",
                f"{ind}    for (long sb_i = 0; sb_i < sb_k; ++sb_i) {{"]
        out += [f"{ind}        sb_g_{a.name}[sb_i] = sb_a_{a.name}[sb_ix[sb_i]];"
                for a in s.args]
        out.append(f"{ind}    }}")
        staged_out = {n: f"sb_o_{n}[sb_i]" for n, _ in lw.outputs}
        out.append(f"{ind}    if (sb_s == 0) {{")
        out += self._staged(plans[0][0], gathered, staged_out, ind + "        ", "sb_k")
        out.append(f"{ind}    }} else {{")
        out += self._staged(plans[1][0], gathered, staged_out, ind + "        ", "sb_k")
        out.append(f"{ind}    }}")
        out.append(f"{ind}    for (long sb_i = 0; sb_i < sb_k; ++sb_i) {{")
        out += [f"{ind}        {n}[sb_0 + sb_ix[sb_i]] = sb_o_{n}[sb_i];" for n, _ in lw.outputs]
        out.append(f"{ind}    }}")
        out.append(f"{ind}}}")
        return out

    def render(self, lowered: list[Lowered]) -> dict[str, str]:
        lowered = [_c_names(lw) for lw in lowered]
        p = ScalebeamC99Printer()
        guard = "SCALEBEAM_GENERATED_H"
        head = ["/* " + PREAMBLE.replace("\n", "\n * ") + "\n *",
                " * Each quantity: a scalar function and an array loop `<name>_array(n, arg,",
                " * arg_stride, ..., out...)`; a stride of 0 broadcasts a scalar argument. */",
                f"#ifndef {guard}", f"#define {guard}", "", "#include <stdint.h>", ""]
        src = ["/* " + PREAMBLE.replace("\n", "\n * ") + " */",
               "#include <math.h>", "#include <stdint.h>", "#include <string.h>",
               f'#include "{self.config.header_name}"', "",
               "/* elements per chunk of the array loops: the chunk's temporaries stay in",
               " * cache and every loop without a libm call vectorizes */",
               f"#define SB_CHUNK {C_CHUNK}", ""] + C_HELPERS.split("\n")
        specs = [lw.spec for lw in lowered]
        rules = panel_rules.by_spec(specs, self.config.prefix)
        # one unit per family (an effect, the kinematics, the groups, ...): its functions
        # with their kernels and drivers, built and cached on its own (c/build.py); what
        # every unit needs (helpers, the rule's nodes, the mesh of one point) is static
        # in the prologue before the first unit
        units: dict[str, list[str]] = {}
        for lw in lowered:
            with printing(lw.spec.name, "C"):
                h, c = self._function(p, lw)
            head += h
            units.setdefault(lw.spec.family, []).extend(c + rules.get(lw.spec.name, []))
        text = "\n".join("\n".join(u) for u in units.values())
        used = [h for name, h in LAW_C_HELPERS.items() if f"{name}(" in text]
        src += "\n".join(used + [""]).split("\n") if used else []
        if rules:
            src += panel_rules.constants() + panel_rules.mesh_static()
            units.setdefault("mesh", []).extend(panel_rules.mesh_array())
        for name, lines in units.items():
            src += [f"{UNIT_MARK}{name} */", ""] + lines
        head += panel_rules.header(specs, self.config.prefix) + [f"#endif /* {guard} */"]
        return {self.config.header_name: "\n".join(head) + "\n",
                self.config.source_name: "\n".join(src)}

    def _function(self, p, lw: Lowered) -> tuple[list[str], list[str]]:
        """(header lines, source lines) of one function: scalar form and array loop."""
        head: list[str] = []
        src: list[str] = []
        s = lw.spec
        scalar, array = self._signature(s)
        head += [f"/* {s.doc}. Ops after CSE: {lw.ops}. */", scalar + ";", array + ";", ""]
        src += [f"/* {s.doc}. Ops after CSE: {lw.ops}. */", scalar + " {"]
        if len(lw.branches) == 1:
            src += self._body(p, lw.branches[0], "    ")
        else:
            # one form per side of the condition: each evaluation computes one only
            src.append(f"    if ({p.doprint(lw.branches[0].condition)}) {{")
            src += self._body(p, lw.branches[0], "        ")
            src.append("    } else {")
            src += self._body(p, lw.branches[1], "        ")
            src.append("    }")
        src += ["}", ""]
        src += [array + " {"] + self._array_body(lw) + ["}", ""]
        return head, src


def _schedule_fast(plan: list[tuple[str, sp.Expr, str]]) -> list[tuple[str, sp.Expr, str]]:
    """Move each fast call up to just after what it depends on, next to the fast calls
    already there: sin and cos of ψ/2 then share one vectorized loop and one repair."""
    out: list[tuple[str, sp.Expr, str]] = []
    for st in plan:
        if st[2] != "fast":
            out.append(st)
            continue
        deps = {str(x) for x in st[1].free_symbols}
        pos = 1 + max((k for k, (t, _, _) in enumerate(out) if t in deps), default=-1)
        while pos < len(out) and out[pos][2] == "fast":
            pos += 1
        out.insert(pos, st)
    return out


def _calls_libm(e: sp.Expr) -> bool:
    """Whether printing ``e`` calls libm (a loop that cannot vectorize without libmvec);
    sqrt is an instruction and integer powers are products."""
    for a in sp.preorder_traversal(e):
        if isinstance(a, sp.Function) and not isinstance(a, (sp.Piecewise, sp.Heaviside,
                                                             Engaged, FastCall)):
            return True
        if a.is_Pow and not a.exp.is_Integer and a.exp not in (sp.S.Half, -sp.S.Half):
            return True
    return False


#: elements per chunk of the C array loops
C_CHUNK = 256

#: identifiers of the generated C an argument may not take (a scene's law names its own
#: constants): keywords, the library calls, the panel kernels' and drivers' parameters
C_RESERVED = frozenset("""
    auto break case char const continue default do double else enum extern float for goto
    if inline int long register restrict return short signed sizeof static struct switch
    typedef union unsigned void volatile while _Bool _Complex _Imaginary bool
    sin cos tan asin acos atan atan2 sinh cosh tanh asinh acosh atanh exp exp2 expm1 log
    log2 log10 log1p sqrt cbrt pow hypot fabs floor ceil round trunc fmod erf erfc tgamma
    lgamma copysign fmin fmax fma isnan isfinite isinf signbit sincos memcpy memset
    NAN INFINITY int64_t uint64_t int32_t size_t
    lo hi owner k15 err a b near far opt value error abs_value panels
    """.split())


def _c_names(lw: Lowered) -> Lowered:
    """``lw`` with every argument that could clash in C renamed sb_p<k>_<name>: a name of
    :data:`C_RESERVED`, the code's own prefix, a name the code derives from another
    argument (<name>_stride) or an output's name.  Callers bind arguments by position, so
    the name in C is free; the built-in model's arguments need no renaming.  k keeps two
    renamed names apart (a and a_stride); no name left as it is starts with sb_."""
    outputs = {n for n, _ in lw.spec.outputs}
    clash = [a for a in lw.spec.args if a.name in C_RESERVED or a.name in outputs
             or a.name.lower().startswith("sb_") or a.name.endswith("_stride")]
    if not clash:
        return lw
    ren = {a: sp.Symbol(f"sb_p{k}_{a.name}", **a.assumptions0) for k, a in enumerate(clash)}

    def branch(br: Branch) -> Branch:
        cond = None if br.condition is None else br.condition.xreplace(ren)
        return replace(br, condition=cond,
                       temps=tuple((t, e.xreplace(ren)) for t, e in br.temps),
                       outputs=tuple((n, e.xreplace(ren)) for n, e in br.outputs))

    spec = replace(lw.spec, args=tuple(ren.get(a, a) for a in lw.spec.args),
                   outputs=tuple((n, e.xreplace(ren)) for n, e in lw.spec.outputs))
    return replace(lw, spec=spec, branches=tuple(branch(br) for br in lw.branches))


class _ChunkPrinter(ScalebeamC99Printer):
    """C99 printer for the chunked loops: symbols become chunk arrays at sb_i."""

    def __init__(self, names: dict[str, str]):
        super().__init__()
        self._names = names

    def _print_Symbol(self, expr):
        name = self._names.get(expr.name)
        return f"{name}[sb_i]" if name else super()._print_Symbol(expr)


__all__ = ["CBackend", "CConfig", "C_CHUNK"]
