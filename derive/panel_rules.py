"""Gauss–Kronrod panel kernels in C for the dissipation integrands.

The adaptive integrator (scalebeam_sym.numerics.quadrature) evaluates a 7–15 Gauss–Kronrod
pair on many panels per call.  Done in NumPy, each call builds a (panels × 15) node array,
gathers every per-point parameter to it and reduces with the weights; for a sweep of a few
hundred points that bookkeeping costs more than the integrand.  The kernel here does the
same in C, one cache-sized block of panels at a time, and calls the generated ``_array``
loop of the integrand on each block: no formula is written here, only the rule.

The nodes and weights come from scalebeam_sym.numerics.rules.gauss_kronrod (one source for both paths), printed
with repr() so the text is the same on every machine.
"""
from __future__ import annotations

from scalebeam_sym.numerics.rules.gauss_kronrod import GAUSS7_WEIGHTS, KRONROD_NODES, KRONROD_WEIGHTS

from .function_spec import FunctionSpec

#: panels per block: 17 × 15 = 255 nodes fill one SB_CHUNK (256) of the array loop
PANELS_PER_BLOCK = 17
NODES = len(KRONROD_NODES)
RULE = "gauss-kronrod 7-15"


def integrands(specs) -> list[FunctionSpec]:
    """The specs that get a panel kernel: the dissipated effects' M̄ terms (W = ∫ M̄ dψ),
    whose first argument is the integration variable ψ."""
    return [s for s in specs if s.integrand and s.args[0].name == "psi"]


def kernel_specs(specs) -> list[FunctionSpec]:
    """The specs that get a panel kernel: the integrands, their gradients (one K15 and
    |K15 − G7| per output) and their forms in a sine load's phase."""
    return [s for s in specs if ((s.integrand or s.gradient_integrand)
                                 and s.args[0].name == "psi") or s.phase_integrand]


def kernel_name(spec: FunctionSpec) -> str:
    return f"{spec.name}_gk15"


def _doubles(values) -> str:
    return ", ".join(repr(float(v)) for v in values)


def constants() -> list[str]:
    """The rule's nodes on [-1, 1] and its Kronrod and embedded Gauss weights."""
    gauss = [0.0] * NODES
    for k, w in zip(range(1, NODES, 2), GAUSS7_WEIGHTS):
        gauss[k] = float(w)  # the 7 Gauss nodes are the odd Kronrod nodes
    return [f"/* {RULE}: nodes on [-1, 1], Kronrod weights, embedded Gauss weights */",
            f"#define SB_GK_NODES {NODES}",
            f"#define SB_GK_PANELS {PANELS_PER_BLOCK}",
            f"static const double sb_gk_x[SB_GK_NODES] = {{{_doubles(KRONROD_NODES)}}};",
            f"static const double sb_gk_wk[SB_GK_NODES] = {{{_doubles(KRONROD_WEIGHTS)}}};",
            f"static const double sb_gk_wg[SB_GK_NODES] = {{{_doubles(gauss)}}};", ""]


def _pars(spec: FunctionSpec) -> str:
    # each parameter with a trailing ", ": none (an integrand of ψ alone) leaves no ", ,"
    return "".join(f"const double *{a.name}, long {a.name}_stride, " for a in spec.args[1:])


def signature(spec: FunctionSpec, prefix: str) -> str:
    return (f"void {prefix}{kernel_name(spec)}(long sb_panels, const double *lo, "
            f"const double *hi, const int64_t *owner, {_pars(spec)}double *k15, double *err)")


def kernel(spec: FunctionSpec, prefix: str) -> list[str]:
    """C text of the kernel: k15[p] = ∫_{lo[p]}^{hi[p]} f by Kronrod-15 and err[p] =
    |K15 − G7| (inf where K15 is not finite), parameters of point owner[p] read at
    owner[p]·stride (stride 0: shared by every point).  A function of n outputs writes
    output o of panel p at o·panels + p."""
    pars = [a.name for a in spec.args[1:]]
    n_out = len(spec.outputs)
    # one output keeps the plain names (its text is the kernel's since the start)
    bufs = ["sb_f"] if n_out == 1 else [f"sb_f{o}" for o in range(n_out)]
    at = ["sb_0 + sb_j"] if n_out == 1 else [f"{o}*sb_panels + sb_0 + sb_j"
                                              for o in range(n_out)]
    lines = [f"/* {RULE} on panels of ∫ {spec.name} d{spec.args[0].name}: K15 and |K15 − G7|",
             " * per panel" + ("" if n_out == 1 else f" and output ({n_out} outputs)")
             + "; the parameters of panel p are those of point owner[p]. */",
             signature(spec, prefix) + " {",
             "    double sb_x[SB_GK_PANELS*SB_GK_NODES], "
             + ", ".join(f"{b}[SB_GK_PANELS*SB_GK_NODES]" for b in bufs) + ";"]
    lines += [f"    double sb_p_{p}[SB_GK_PANELS*SB_GK_NODES];" for p in pars]
    lines += [f"    const double *sb_q_{p} = {p}_stride ? sb_p_{p} : {p};" for p in pars]
    lines += [f"    const long sb_s_{p} = {p}_stride ? 1 : 0;" for p in pars]
    lines += ["    for (long sb_0 = 0; sb_0 < sb_panels; sb_0 += SB_GK_PANELS) {",
              "        const long sb_n = sb_panels - sb_0 < SB_GK_PANELS ? sb_panels - sb_0"
              " : SB_GK_PANELS;",
              "        for (long sb_j = 0; sb_j < sb_n; ++sb_j) {",
              "            const double sb_mid = 0.5*(lo[sb_0 + sb_j] + hi[sb_0 + sb_j]);",
              "            const double sb_half = 0.5*(hi[sb_0 + sb_j] - lo[sb_0 + sb_j]);",
              "            const int64_t sb_o = owner[sb_0 + sb_j];",
              "            for (int sb_k = 0; sb_k < SB_GK_NODES; ++sb_k) {",
              "                sb_x[sb_j*SB_GK_NODES + sb_k] = sb_mid + sb_half*sb_gk_x[sb_k];",
              "            }"]
    for p in pars:
        lines += [f"            if ({p}_stride) {{",
                  f"                const double sb_v = {p}[sb_o*{p}_stride];",
                  "                for (int sb_k = 0; sb_k < SB_GK_NODES; ++sb_k) "
                  f"sb_p_{p}[sb_j*SB_GK_NODES + sb_k] = sb_v;",
                  "            }"]
    call_args = ", ".join(["sb_x, 1"] + [f"sb_q_{p}, sb_s_{p}" for p in pars])
    lines += ["        }",
              f"        {prefix}{spec.name}_array(sb_n*SB_GK_NODES, {call_args}, "
              f"{', '.join(bufs)});",
              "        for (long sb_j = 0; sb_j < sb_n; ++sb_j) {",
              "            const double sb_half = 0.5*(hi[sb_0 + sb_j] - lo[sb_0 + sb_j]);"]
    for buf, pos in zip(bufs, at):
        ind = "            " if n_out == 1 else "                "
        if n_out > 1:
            lines.append("            {")
        lines += [f"{ind}double sb_k15 = 0.0, sb_g7 = 0.0;",
                  f"{ind}for (int sb_k = 0; sb_k < SB_GK_NODES; ++sb_k) {{",
                  f"{ind}    sb_k15 += sb_gk_wk[sb_k]*{buf}[sb_j*SB_GK_NODES + sb_k];",
                  f"{ind}    sb_g7 += sb_gk_wg[sb_k]*{buf}[sb_j*SB_GK_NODES + sb_k];",
                  f"{ind}}}",
                  f"{ind}sb_k15 *= sb_half;",
                  f"{ind}k15[{pos}] = sb_k15;"]
        if n_out == 1:
            lines += [f"{ind}/* a non-finite value is an unbounded error: the panel keeps",
                      f"{ind} * splitting, and its owner is reported unconverged if it stays */"]
        lines.append(f"{ind}err[{pos}] = isfinite(sb_k15) ? fabs(sb_k15 - sb_half*sb_g7)"
                     " : INFINITY;")
        if n_out > 1:
            lines.append("            }")
    lines += ["        }",
              "    }",
              "}", ""]
    return lines


def manifest_entries(specs) -> list[dict]:
    """Manifest rows of the kernels: name, integrand, parameters (after the variable) and
    the integrand's outputs (one K15 and error each)."""
    return [{"name": kernel_name(s), "integrand": s.name, "variable": s.args[0].name,
             "parameters": [a.name for a in s.args[1:]], "rule": RULE,
             "outputs": [n for n, _ in s.outputs]}
            for s in kernel_specs(specs)]


# ---------------------------------------------------------------- graded starting mesh
#
# A sweep's default integral is one graded starting mesh per point (graded_panels), which
# meets the tolerance without refinement on the published sweeps.  Building that mesh in
# NumPy costs a few dozen small array operations per call, as much as the integrand on a
# few hundred points; the driver below builds it point by point in C and feeds the panels
# to the kernel above.  graded_panels stays the reference (and the NumPy path); tests hold
# the two meshes equal.  Points whose mesh does not fit MESH_MAX are returned with
# panels = −1 for the caller to integrate on its own path.

#: breakpoints per point the C mesh holds (graded_panels needs at most ~170 at rtol 1e-15)
MESH_MAX = 512
#: panels per kernel call inside the driver (bounds its stack arrays to ~40 KB)
DRIVER_BLOCK = 1024
#: order of the grading options array passed to the C mesh (see quadrature.grading)
MESH_OPTIONS = ("q", "r", "first", "split", "share")
#: a driver's options: the mesh's, then the factor of the round-off floor from the end
#: values (the runtime's COND_FACTOR·eps, so the constant has one home)
DRIVER_OPTIONS = MESH_OPTIONS + ("floor",)
#: points per block of the end values (two stack buffers of this many doubles)
FLOOR_BLOCK = 256


#: the exported mesh table function (the header declares it with the same text)
MESH_ARRAY_SIGNATURE = (
    "void sb_graded_mesh_array(long P, const double *a, long a_stride, const double *b, "
    "long b_stride, const double *near, long near_stride, const double *far, "
    "long far_stride, const double *opt, double *bp, int64_t *panels)")


def mesh_source() -> list[str]:
    """C of the graded mesh (the rule of quadrature.graded_panels, one point at a time)
    and of its exported table function."""
    return mesh_static() + mesh_array()


def mesh_array() -> list[str]:
    """C of the exported mesh table (one definition in a library)."""
    return [
        "/* The mesh of P points into a (P x SB_MESH_MAX) table (for tests and inspection). */",
        MESH_ARRAY_SIGNATURE + " {",
        "    for (long p = 0; p < P; ++p) {",
        "        panels[p] = sb_graded_mesh(a[p*a_stride], b[p*b_stride], near[p*near_stride],",
        "                                   far[p*far_stride], opt, bp + p*SB_MESH_MAX);",
        "    }",
        "}",
        ""]


def mesh_static() -> list[str]:
    """C of the graded mesh of one point (static: every unit that builds meshes has it)."""
    return [
        "/* Graded starting mesh of one interval [a, b], as quadrature.graded_panels builds",
        " * it: opt = (q, r, first, split, share).  Writes the breakpoints to bp and returns",
        " * the panel count, or -1 when they exceed SB_MESH_MAX. */",
        f"#define SB_MESH_MAX {MESH_MAX}",
        "static long sb_graded_mesh(double a, double b, double near, double far,",
        "                           const double *opt, double *bp) {",
        "    const double q = opt[0], r = opt[1], first = opt[2], split = opt[3];",
        "    const double share = opt[4];",
        "    const double L = b - a, abs_L = fabs(L), z = a + split*L;",
        "    const int positive = L > 0;",
        "    const double first_near = first*near;",
        "    long n_left = 0;",
        "    double x0 = 0.0, log_ratio = 0.0;",
        "    /* comparisons are false for NaN and for near = inf: ungraded, as in NumPy */",
        "    if (first_near < split*abs_L && positive) {",
        "        const double lower = abs_L*share > near ? abs_L*share : near;",
        "        x0 = lower < first_near ? lower : first_near;",
        "        if (x0 < split*1e-10*abs_L) x0 = split*1e-10*abs_L;",
        "        const double log_span = log(split*L/x0);",
        "        n_left = (long)ceil(log_span*(1.0/log(q)));",
        "        log_ratio = log_span/(double)(n_left > 1 ? n_left : 1);",
        "    }",
        "    const double s = b - z + far, t = far/s;",
        "    const int to_lock = far > 0 && t < 0.5 && positive;",
        "    long n_right = 1;",
        "    if (to_lock) {",
        "        const double c = ceil(log(t)*(1.0/log(r)));",
        "        if (!(c < SB_MESH_MAX)) return -1;",
        "        n_right = c > 1 ? (long)c : 1;",
        "    }",
        "    const long n_l = n_left + 1, n_p = n_l + n_right;",
        "    if (n_p + 1 > SB_MESH_MAX) return -1;",
        "    bp[0] = a;",
        "    for (long k = 1; k < n_l; ++k) bp[k] = a + x0*exp(log_ratio*(double)(k - 1));",
        "    bp[n_l] = z;",
        "    const double log_t = log(t);",
        "    for (long i = 1; i < n_right; ++i) {",
        "        const double frac = (double)i/(double)n_right;",
        "        bp[n_l + i] = to_lock ? (b + far) - s*exp(log_t*frac) : z + (b - z)*frac;",
        "    }",
        "    bp[n_p] = b;",
        "    return n_p;",
        "}",
        ""]


def driver_name(spec: FunctionSpec) -> str:
    return f"{spec.name}_graded"


def driver_signature(spec: FunctionSpec, prefix: str) -> str:
    return (f"void {prefix}{driver_name(spec)}(long sb_points, const double *a, long a_stride, "
            "const double *b, long b_stride, const double *near, long near_stride, "
            "const double *far, long far_stride, const double *opt, "
            f"{_pars(spec)}double *value, double *error, double *abs_value, double *floor, "
            "int64_t *panels)")


def driver(spec: FunctionSpec, prefix: str) -> list[str]:
    """C of the driver: per point, the graded mesh, then K15 sums and |K15 − G7| sums of
    its panels through the kernel, in blocks of panels of many points."""
    pars = [a.name for a in spec.args[1:]]
    par_args = "".join(f"{p}, {p}_stride, " for p in pars)

    def flush(ind: str) -> list[str]:
        # the block's panels through the kernel, summed into their points
        return [f"{ind}{prefix}{kernel_name(spec)}(sb_n, sb_lo, sb_hi, sb_own, {par_args}"
                "sb_k15, sb_err);",
                f"{ind}for (long sb_j = 0; sb_j < sb_n; ++sb_j) {{",
                f"{ind}    value[sb_own[sb_j]] += sb_k15[sb_j];",
                f"{ind}    error[sb_own[sb_j]] += sb_err[sb_j];",
                f"{ind}    abs_value[sb_own[sb_j]] += fabs(sb_k15[sb_j]);",
                f"{ind}}}",
                f"{ind}sb_n = 0;"]
    ends = "".join(f"{p} + sb_0*{p}_stride, {p}_stride, " for p in pars)
    floor_at = len(MESH_OPTIONS)
    return [
        f"/* ∫_a^b {spec.name} d{spec.args[0].name} per point on its graded starting mesh",
        " * (sb_graded_mesh): sums of K15 (value), of |K15 − G7| (error) and of |K15|",
        " * (abs_value); floor = opt[floor]·max(|a|, |b|)·(|f(a)| + |f(b)|), the round-off",
        " * floor of the end values (through the array loop, as the kernel evaluates f);",
        " * panels = the point's panel count, or -1 (value NaN) when its mesh exceeds",
        " * SB_MESH_MAX. */",
        driver_signature(spec, prefix) + " {",
        f"    double sb_fa[{FLOOR_BLOCK}], sb_fb[{FLOOR_BLOCK}];",
        f"    for (long sb_0 = 0; sb_0 < sb_points; sb_0 += {FLOOR_BLOCK}) {{",
        f"        const long sb_m = sb_points - sb_0 < {FLOOR_BLOCK} ? sb_points - sb_0 : "
        f"{FLOOR_BLOCK};",
        f"        {prefix}{spec.name}_array(sb_m, a + sb_0*a_stride, a_stride, {ends}sb_fa);",
        f"        {prefix}{spec.name}_array(sb_m, b + sb_0*b_stride, b_stride, {ends}sb_fb);",
        "        for (long sb_j = 0; sb_j < sb_m; ++sb_j) {",
        "            const double sb_xa = fabs(a[(sb_0 + sb_j)*a_stride]);",
        "            const double sb_xb = fabs(b[(sb_0 + sb_j)*b_stride]);",
        "            /* the larger end, NaN if either is (as numpy.maximum) */",
        "            const double sb_x = (sb_xa >= sb_xb || isnan(sb_xa)) ? sb_xa : sb_xb;",
        f"            floor[sb_0 + sb_j] = opt[{floor_at}]*sb_x*(fabs(sb_fa[sb_j]) + "
        "fabs(sb_fb[sb_j]));",
        "        }",
        "    }",
        f"    double sb_lo[{DRIVER_BLOCK}], sb_hi[{DRIVER_BLOCK}], sb_k15[{DRIVER_BLOCK}], "
        f"sb_err[{DRIVER_BLOCK}];",
        f"    int64_t sb_own[{DRIVER_BLOCK}];",
        "    double sb_bp[SB_MESH_MAX];",
        "    long sb_n = 0;",
        "    for (long sb_p = 0; sb_p < sb_points; ++sb_p) {",
        "        value[sb_p] = 0.0;",
        "        error[sb_p] = 0.0;",
        "        abs_value[sb_p] = 0.0;",
        "        const long sb_np = sb_graded_mesh(a[sb_p*a_stride], b[sb_p*b_stride],",
        "                                          near[sb_p*near_stride], far[sb_p*far_stride],",
        "                                          opt, sb_bp);",
        "        panels[sb_p] = sb_np;",
        "        if (sb_np < 0) {",
        "            value[sb_p] = NAN;",
        "            error[sb_p] = INFINITY;",
        "            continue;",
        "        }",
        f"        if (sb_n + sb_np > {DRIVER_BLOCK}) {{"] + flush(" " * 12) + [
        "        }",
        "        for (long sb_k = 0; sb_k < sb_np; ++sb_k) {",
        "            sb_lo[sb_n] = sb_bp[sb_k];",
        "            sb_hi[sb_n] = sb_bp[sb_k + 1];",
        "            sb_own[sb_n] = sb_p;",
        "            ++sb_n;",
        "        }",
        "    }",
        "    if (sb_n > 0) {"] + flush(" " * 8) + [
        "    }",
        "}", ""]


def driver_manifest_entries(specs) -> list[dict]:
    return [{"name": driver_name(s), "integrand": s.name, "variable": s.args[0].name,
             "parameters": [a.name for a in s.args[1:]], "rule": RULE,
             "mesh_options": list(MESH_OPTIONS), "options": list(DRIVER_OPTIONS),
             "mesh_max": MESH_MAX}
            for s in integrands(specs)]


def render(specs: list[FunctionSpec], prefix: str) -> tuple[list[str], list[str]]:
    """(header lines, source lines) of every kernel, the mesh and every driver."""
    rules = integrands(specs)
    if not rules:
        return [], []
    src = constants()
    for s in kernel_specs(specs):
        src += kernel(s, prefix)
    src += mesh_source()
    for s in rules:
        src += driver(s, prefix)
    return header(specs, prefix), src


def by_spec(specs: list[FunctionSpec], prefix: str) -> dict[str, list[str]]:
    """Source lines of each spec's kernel and driver (if it has them), by spec name."""
    kernels = {s.name for s in kernel_specs(specs)}
    rules = {s.name for s in integrands(specs)}
    return {s.name: (kernel(s, prefix) if s.name in kernels else [])
            + (driver(s, prefix) if s.name in rules else [])
            for s in specs if s.name in kernels or s.name in rules}


def header(specs: list[FunctionSpec], prefix: str) -> list[str]:
    """Header lines of every kernel, the mesh and every driver."""
    rules = integrands(specs)
    if not rules:
        return []
    head = ["/* Gauss-Kronrod 7-15 panel kernels of the dissipation integrands and their",
            " * gradients: <integrand>_gk15(panels, lo, hi, owner, par, par_stride, ...,",
            " * k15, err), output o of panel p at o*panels + p */"]
    for s in kernel_specs(specs):
        head += [signature(s, prefix) + ";", ""]
    head += ["/* Graded starting meshes (quadrature.graded_panels) and the per-point",
             " * integrals on them: <integrand>_graded(points, a, b, near, far, opt,",
             " * par, par_stride, ..., value, error, abs_value, floor, panels) */",
             MESH_ARRAY_SIGNATURE + ";", ""]
    for s in rules:
        head += [driver_signature(s, prefix) + ";", ""]
    return head
