"""The NumPy backend: one module of vectorized evaluators (every argument broadcasts;
large inputs are evaluated in cache-sized chunks), with a fixed runtime preamble."""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .emit import PREAMBLE, printing
from .lowering import Branch, Lowered
from .printers import ScalebeamNumPyPrinter
from .function_spec import FunctionSpec


@dataclass(frozen=True)
class NumpyConfig:
    module_name: str = "numpy_backend.py"
    #: first arguments that are sampled (ψ of an integrand, the rate of a scene's law): an
    #: output without them is broadcast to their shape, one value per sample
    sampled: tuple[str, ...] = ("psi",)


#: elements per chunk of the NumPy evaluators: the temporaries of one chunk stay in cache
NUMPY_CHUNK = 8192

_NUMPY_HELPERS = '''

def _arr(x):
    a = numpy.asarray(x)
    return a if a.dtype.kind == 'f' else a.astype(numpy.float64)


def _norm2(a, b):
    """hypot(a, b) as sqrt(a*a + b*b) (SIMD in NumPy, hypot is not) where the sum of
    squares is far from over- and underflow; hypot elsewhere (also NaN, inf)."""
    s = a*a + b*b
    r = numpy.sqrt(s)
    fi = numpy.finfo(r.dtype)
    bad = ~((s >= fi.tiny / fi.eps) & (s <= fi.max * fi.eps))
    return numpy.where(bad, numpy.hypot(a, b), r) if bad.any() else r


def _pow_1p2(z, k):
    """hypot(1, z)**k = (1 + z*z)**(k/2), one power and no hypot; |z|**k where z*z
    would overflow (there 1 + z*z rounds to z*z), and for NaN."""
    r = (1 + z*z) ** (0.5*k)
    fi = numpy.finfo(numpy.result_type(r))
    bad = ~(numpy.abs(z) <= 0.25 * numpy.sqrt(fi.max))
    return numpy.where(bad, numpy.abs(z) ** k, r) if numpy.any(bad) else r


def _branched(condition, first, second, args):
    """Evaluate only the branch(es) ``condition`` needs, in chunks.  Mixed: the branch of
    the majority on every element (no gathering), then the other on its own elements only
    (gathered from the whole input at once, so its per-call cost is paid once, not once
    per chunk), written over the first's results there."""
    cond = numpy.asarray(condition(*args))
    if numpy.all(cond):
        return _chunked(first, args)
    if not numpy.any(cond):
        return _chunked(second, args)
    shape = numpy.broadcast_shapes(cond.shape, *(x.shape for x in args))
    mask = numpy.broadcast_to(cond, shape).reshape(-1)
    major, minor = (first, second) if 2 * numpy.count_nonzero(mask) >= mask.size else (
        second, first)
    idx = numpy.flatnonzero(~mask if major is first else mask)
    whole = _chunked(major, args)
    sub = [x.reshape(()) if x.size == 1 else
           (x if x.shape == shape else numpy.broadcast_to(x, shape)).reshape(-1).take(idx)
           for x in args]
    part = _chunked(minor, sub)
    single = not isinstance(whole, tuple)
    whole, part = ((whole,), (part,)) if single else (whole, part)
    outs = []
    for w, q in zip(whole, part):
        dtype = numpy.result_type(w, q)
        if not (w.shape == shape and w.dtype == dtype and w.flags.c_contiguous
                and w.flags.writeable and not any(numpy.may_share_memory(w, x) for x in args)):
            w = numpy.broadcast_to(w, shape).astype(dtype)  # a fresh copy to write into
        w.reshape(-1)[idx] = q
        outs.append(w)
    return outs[0] if single else tuple(outs)


def _chunked(kernel, args):
    """kernel(*args) in blocks of about NUMPY_CHUNK elements along the leading axis, so
    temporaries stay in cache; arguments are sliced, never broadcast into copies."""
    shape = numpy.broadcast_shapes(*(a.shape for a in args))
    size = 1
    for n in shape:
        size *= n
    if size <= 2 * NUMPY_CHUNK:
        return kernel(*args)
    nd = len(shape)
    args = [a.reshape((1,) * (nd - a.ndim) + a.shape) for a in args]
    inner = size // shape[0]
    rows = max(1, NUMPY_CHUNK // max(inner, 1))
    outs = None
    for start in range(0, shape[0], rows):
        stop = min(shape[0], start + rows)
        part = kernel(*(a if a.shape[0] == 1 else a[start:stop] for a in args))
        single = not isinstance(part, tuple)
        part = (part,) if single else part
        if outs is None:
            outs = [numpy.empty(shape, dtype=numpy.result_type(q)) for q in part]
        for o, q in zip(outs, part):
            o[start:stop] = q
    return outs[0] if single else tuple(outs)
'''


class NumpyBackend:
    def __init__(self, config: NumpyConfig = NumpyConfig()):
        self.config = config

    def _body(self, p, s: FunctionSpec, br: Branch) -> list[str]:
        lines = []
        with numpy_errstate(lines):
            for sym, e in br.temps:
                lines.append(f"        {sym} = {p.doprint(e)}")
            outs = [p.doprint(e) for _, e in br.outputs]
            outs = [_shaped(o, e, s.args, self.config.sampled)
                    for o, (_, e) in zip(outs, br.outputs)]
            lines.append("        return " + (outs[0] if len(outs) == 1
                                              else "(" + ", ".join(outs) + ")"))
        return lines

    def _function(self, p, lw: Lowered) -> list[str]:
        """The kernel(s) and the public wrapper of one function."""
        lines: list[str] = []
        s = lw.spec
        args = ", ".join(a.name for a in s.args)
        if len(lw.branches) == 1:
            lines += ["", "", f"def _{s.name}_kernel({args}):"]
            lines += self._body(p, s, lw.branches[0])
        else:
            for k, br in enumerate(lw.branches):
                lines += ["", "", f"def _{s.name}_branch{k}({args}):",
                          f"    # where {br.condition}"]
                lines += self._body(p, s, br)
            cond = p.doprint(lw.branches[0].condition)
            lines += ["", "", f"def _{s.name}_condition({args}):",
                      f"    return {cond}"]
        lines += ["", "", f"def {s.name}({args}):",
                  f'    """{s.doc}.', "",
                  f"    Outputs: {', '.join(n for n, _ in lw.outputs)}. "
                  f"Ops after CSE: {lw.ops}; transcendental calls: {lw.transcendentals}.",
                  '    """']
        arrs = "(" + ", ".join(f"_arr({a.name})" for a in s.args) + ",)"
        if len(lw.branches) == 1:
            lines.append(f"    return _chunked(_{s.name}_kernel, {arrs})")
        else:
            lines.append(f"    return _branched(_{s.name}_condition, _{s.name}_branch0, "
                         f"_{s.name}_branch1, {arrs})")
        return lines

    def render(self, lowered: list[Lowered]) -> dict[str, str]:
        p = ScalebeamNumPyPrinter({"fully_qualified_modules": True, "inline": True,
                                   "allow_unknown_functions": False})
        lines = ['"""' + PREAMBLE + "\n\nVectorized NumPy evaluators: every argument broadcasts;"
                 " float32 inputs stay float32.\nLarge inputs are evaluated in chunks of "
                 "NUMPY_CHUNK elements.\n" + '"""', "import numpy", "",
                 "__all__ = [" + ", ".join(repr(lw.spec.name) for lw in lowered) + "]", "",
                 f"NUMPY_CHUNK = {NUMPY_CHUNK}"] + _NUMPY_HELPERS.rstrip("\n").split("\n")
        for lw in lowered:
            with printing(lw.spec.name, "NumPy"):
                lines += self._function(p, lw)
        # every module a printed function names (scipy.special for a law's erf), so no
        # function can fail on a missing import
        extra = sorted(m for m in p.module_imports if m != "numpy")
        at = lines.index("import numpy") + 1
        lines[at:at] = [f"import {m}" for m in extra]
        return {self.config.module_name: "\n".join(lines) + "\n"}


class numpy_errstate:
    """Emit the body under numpy.errstate: the evaluators return NaN/inf silently where
    the mathematics says so (ψ ≥ ψ_lock), and callers check, not warnings."""

    def __init__(self, lines):
        self.lines = lines

    def __enter__(self):
        self.lines.append("    with numpy.errstate(invalid='ignore', divide='ignore',"
                          " over='ignore'):")

    def __exit__(self, *exc):
        return False


def _shaped(out: str, e: sp.Expr, args, sampled=("psi",)) -> str:
    """The printed output, broadcast to ψ's shape when it does not depend on ψ (τ_B ψ̇ of
    a viscous substrate: the quadrature needs one value per node)."""
    first = args[0].name
    if not _mentions_args(e, args):
        return f"numpy.full_like({first}, {out})"
    if first in sampled and args[0] not in e.free_symbols and not any(
            str(s).startswith("x") for s in e.free_symbols):
        return f"({out}) + numpy.zeros_like({first})"
    return out


def _mentions_args(e: sp.Expr, args) -> bool:
    return bool(e.free_symbols & set(args)) or bool(
        any(str(s).startswith("x") for s in e.free_symbols))


__all__ = ["NumpyBackend", "NumpyConfig", "NUMPY_CHUNK"]
