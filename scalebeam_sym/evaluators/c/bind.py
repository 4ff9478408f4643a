"""Bind a C library of generated functions with ctypes: one Python callable per function.

A library is described by a :class:`CLibrary`: its C source and header, and the manifest
entries of its evaluators (``<prefix><name>_array``), Gauss–Kronrod panel kernels and
graded-mesh drivers.  :func:`bind_library` loads a built library and returns a namespace
with one broadcasting callable per evaluator; an integrand carries its kernel as
``.gk15`` and its driver as ``.graded``.  Building, caching and checking the library are
:mod:`scalebeam_sym.evaluators.c.build` and :mod:`scalebeam_sym.evaluators.c.load`.
"""
from __future__ import annotations

import ctypes
import math
import os
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from .turns import handed_on


@dataclass(frozen=True)
class CLibrary:
    """What to build and bind: ``<stem>.c`` (including ``"<stem>.h"``) and its entries."""

    stem: str
    source: str = field(repr=False)
    header: str = field(repr=False)
    functions: tuple[dict, ...] = field(repr=False)
    panel_rules: tuple[dict, ...] = field(default=(), repr=False)
    graded_drivers: tuple[dict, ...] = field(default=(), repr=False)
    prefix: str = "sb_"
    #: functions of another library (at ``link_path``, bound and verified already) whose
    #: array loops this one calls: their addresses go to ``<prefix><link_setter>`` at bind
    links: tuple[str, ...] = ()
    link_path: str | None = None
    link_setter: str = ""

    def spec(self) -> dict:
        """The entries as JSON-ready data (what a child process needs to bind it)."""
        return {"functions": list(self.functions), "panel_rules": list(self.panel_rules),
                "graded_drivers": list(self.graded_drivers), "prefix": self.prefix,
                "links": list(self.links), "link_path": self.link_path,
                "link_setter": self.link_setter}


def _check_arity(name: str, expected, got: int, what: str = "arguments") -> None:
    if got != len(expected):
        raise TypeError(f"{name}() takes {len(expected)} {what} ({', '.join(expected)}), "
                        f"got {got}")


_F64 = np.dtype(np.float64)


def _marshal(values, points: bool, names=None, shape=None) -> tuple[int, list, list]:
    """(n, keep, [address, stride, ...]) of the arguments of one C call.

    Single values are packed into one shared buffer (stride 0): an array's address costs
    about a microsecond to look up, which on small batches was most of a call.  With
    ``points`` every other argument must hold the same number n of entries (stride 1);
    without, n is the largest size, and with ``shape`` an array of another shape is
    broadcast to it (arrays that have it are used in place).
    """
    singles: list[float] = []
    slots: list = []
    keep: list = []
    n = None  # entries of the arrays (0 for an empty sweep); 1 when all are single values
    for k, v in enumerate(values):
        if type(v) is float:
            slots.append(len(singles))
            singles.append(v)
            continue
        a = v if (type(v) is np.ndarray and v.dtype == _F64
                  and v.flags.c_contiguous) else np.ascontiguousarray(v, dtype=np.float64)
        if a.size == 1:
            slots.append(len(singles))
            singles.append(float(a.reshape(-1)[0]))
            continue
        if points and (a.ndim > 1 or (n is not None and a.size != n)):
            name = names[k] if names else f"argument {k}"
            raise ValueError(f"{name} has {a.size} entries; expected 1 or {n}")
        if shape is not None and a.shape != shape:
            a = np.ascontiguousarray(np.broadcast_to(a, shape))
        n = a.size if n is None else max(n, a.size)
        keep.append(a)
        slots.append(a)
    base = 0
    if singles:
        shared = np.array(singles)
        keep.append(shared)
        base = shared.ctypes.data
    out: list = []
    for sl in slots:
        out += [base + 8 * sl, 0] if type(sl) is int else [sl.ctypes.data, 1]
    return (1 if n is None else n), keep, out


def _as_double(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def _c_function(lib: ctypes.CDLL, entry: dict, prefix: str = "sb_"):
    fn = getattr(lib, f"{prefix}{entry['name']}_array")
    nargs, nouts = len(entry["args"]), len(entry["outputs"])
    # Pointers travel as plain addresses (c_void_p): ndarray.ctypes.data_as costs
    # microseconds per argument, which dominated calls on a few hundred points.
    fn.argtypes = [ctypes.c_long] + [ctypes.c_void_p, ctypes.c_long] * nargs \
        + [ctypes.c_void_p] * nouts
    fn.restype = None

    def call(*args):
        if len(args) != nargs:
            _check_arity(entry["name"], entry["args"], len(args))
        # the result's shape without broadcast_shapes in the common cases (one shape, or
        # one shape and single values): on a few hundred points the bookkeeping of a call
        # is most of its cost
        vals = [v if type(v) is float or (type(v) is np.ndarray and v.dtype == _F64)
                else _as_double(v) for v in args]
        shapes = {v.shape for v in vals if type(v) is not float and v.ndim}
        shape = (shapes.pop() if len(shapes) == 1 else
                 np.broadcast_shapes(*shapes) if shapes else ())
        size = math.prod(shape)
        # keep: the arrays behind the addresses stay alive until the call returns
        _, keep, c_args = _marshal(vals, False, shape=shape)
        block = np.empty((nouts,) + shape, dtype=np.float64)  # one address for all outputs
        out, step = block.ctypes.data, 8 * size
        fn(size, *c_args, *(out + k * step for k in range(nouts)))
        return block[0] if nouts == 1 else tuple(block)

    call.__name__ = entry["name"]
    call.__doc__ = entry["doc"] + f" (generated C; outputs: {', '.join(entry['outputs'])})"
    # the loop's address, for compiled drivers that call it themselves (numerics.compiled);
    # the library stays loaded while this callable lives
    call.c_array = ctypes.cast(fn, ctypes.c_void_p).value
    return call


def _c_panel_rule(lib: ctypes.CDLL, entry: dict, prefix: str = "sb_"):
    """The Gauss–Kronrod kernel of one integrand: (lo, hi, owner, *parameters) → (K15, err)
    per panel (arrays of outputs × panels when the integrand has several outputs); each
    parameter is a float (shared) or an array with one entry per point, read at owner[p]
    (no per-node copies)."""
    fn = getattr(lib, f"{prefix}{entry['name']}")
    npar = len(entry["parameters"])
    n_out = len(entry.get("outputs", ())) or 1
    fn.argtypes = [ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p] \
        + [ctypes.c_void_p, ctypes.c_long] * npar + [ctypes.c_void_p] * 2
    fn.restype = None

    def call(lo, hi, owner, *pars):
        _check_arity(entry["name"], entry["parameters"], len(pars), "parameters")
        lo, hi = (np.ascontiguousarray(v, dtype=np.float64) for v in (lo, hi))
        owner = np.ascontiguousarray(owner, dtype=np.int64)
        n = lo.size
        if hi.size != n or owner.size != n:
            raise ValueError("lo, hi and owner must have one entry per panel")
        top = int(owner.max()) if n else -1
        if n and int(owner.min()) < 0:
            raise ValueError("owner must be non-negative")
        for name, p in zip(entry["parameters"], pars):
            if np.size(p) != 1 and np.size(p) <= top:  # an empty array too: no bad reads
                raise ValueError(f"parameter {name} has {np.size(p)} entries; owners reach "
                                 f"{top}")
        _, keep, c_pars = _marshal([np.ravel(p) if np.ndim(p) > 1 else p for p in pars],
                                   False)
        out = np.empty((2, n_out, n))  # output o of panel p at o·n + p
        with handed_on():  # 15 integrand evaluations a panel: the other threads' turn
            fn(n, lo.ctypes.data, hi.ctypes.data, owner.ctypes.data, *c_pars,
               out.ctypes.data, out.ctypes.data + 8 * n_out * n)
        return (out[0, 0], out[1, 0]) if n_out == 1 else (out[0], out[1])

    call.__name__ = entry["name"]
    call.__doc__ = (f"{entry['rule']} on panels of ∫ {entry['integrand']} d{entry['variable']}"
                    " (generated C): (K15, |K15 − G7|) per panel")
    return call


def _c_graded(lib: ctypes.CDLL, entry: dict, prefix: str = "sb_"):
    """Per-point integrals on graded meshes: (a, b, near, far, options, *parameters) →
    (value, error, abs_value, floor, panels); panels −1 marks a point whose mesh did not
    fit."""
    fn = getattr(lib, f"{prefix}{entry['name']}")
    npar = len(entry["parameters"])
    fn.argtypes = [ctypes.c_long] + [ctypes.c_void_p, ctypes.c_long] * 4 + [ctypes.c_void_p] \
        + [ctypes.c_void_p, ctypes.c_long] * npar + [ctypes.c_void_p] * 5
    fn.restype = None
    names = ("a", "b", "near", "far", *entry["parameters"])
    options = entry["options"]

    def call(a, b, near, far, opt, *pars):
        _check_arity(entry["name"], entry["parameters"], len(pars), "parameters")
        values = (a, b, near, far, *pars)
        if len(opt) != len(options):
            raise ValueError(f"options must be ({', '.join(options)})")
        # the options travel in the shared buffer of single values, after the arguments
        n, keep, c_args = _marshal((*values, *map(float, opt)), True, names)
        opt_ptr = c_args[2 * len(values)]
        c_args = c_args[:8] + [opt_ptr] + c_args[8:2 * len(values)]
        out = np.empty((4, n))
        panels = np.empty(n, np.int64)
        with handed_on():  # a whole chunk's integrals: the other threads' turn
            fn(n, *c_args, *(out.ctypes.data + 8 * k * n for k in range(4)),
               panels.ctypes.data)
        return out[0], out[1], out[2], out[3], panels

    call.__name__ = entry["name"]
    call.__doc__ = (f"∫ {entry['integrand']} d{entry['variable']} per point on graded "
                    f"meshes, {entry['rule']} (generated C), with the round-off floor of its "
                    "end values")
    return call


def _c_graded_mesh(lib: ctypes.CDLL, mesh_max: int, prefix: str = "sb_"):
    """(a, b, near, far, options) → (breakpoints table (P × mesh_max), panels per point)."""
    fn = getattr(lib, f"{prefix}graded_mesh_array")
    fn.argtypes = [ctypes.c_long] + [ctypes.c_void_p, ctypes.c_long] * 4 + [ctypes.c_void_p] * 3
    fn.restype = None

    def call(a, b, near, far, options):
        n, keep, c_args = _marshal((a, b, near, far), True, ("a", "b", "near", "far"))
        opt = np.ascontiguousarray(options, dtype=np.float64)
        bp = np.full((n, mesh_max), np.nan)
        panels = np.empty(n, np.int64)
        fn(n, *c_args, opt.ctypes.data, bp.ctypes.data, panels.ctypes.data)
        return bp, panels
    return call


def _link(lib: ctypes.CDLL, spec: dict, prefix: str) -> None:
    """Hand ``lib`` the addresses of the array loops it calls in the library at
    ``spec["link_path"]`` (the same process's copy: loading a path again shares it)."""
    if not spec.get("link_path"):
        raise OSError("the library calls another one, and none is given")
    base = ctypes.CDLL(spec["link_path"])
    names = spec["links"]
    fns = (ctypes.c_void_p * len(names))(*(
        ctypes.cast(getattr(base, f"{prefix}{n}_array"), ctypes.c_void_p).value for n in names))
    setter = getattr(lib, f"{prefix}{spec['link_setter']}")
    setter.argtypes, setter.restype = [ctypes.c_void_p], None
    setter(ctypes.cast(fns, ctypes.c_void_p))


def bind_library(path: str | os.PathLike, library: CLibrary | dict) -> SimpleNamespace:
    """Load the library at ``path`` and bind every function, kernel and driver that
    ``library`` (a :class:`CLibrary` or its :meth:`~CLibrary.spec`) lists; raises OSError
    when it does not load and AttributeError for a missing symbol."""
    spec = library.spec() if isinstance(library, CLibrary) else library
    prefix = spec["prefix"]
    lib = ctypes.CDLL(str(path))
    if spec.get("links"):
        _link(lib, spec, prefix)
    ns = SimpleNamespace(**{e["name"]: _c_function(lib, e, prefix)
                            for e in spec["functions"]})
    for rule in spec["panel_rules"]:
        # the integrand carries its kernel: quadrature.integrate uses it when present
        getattr(ns, rule["integrand"]).gk15 = _c_panel_rule(lib, rule, prefix)
    drivers = spec["graded_drivers"]
    for drv in drivers:
        getattr(ns, drv["integrand"]).graded = _c_graded(lib, drv, prefix)
    if drivers:
        # one mesh builder serves every driver
        ns.graded_mesh = _c_graded_mesh(lib, drivers[0]["mesh_max"], prefix)
    ns.name = "c"
    ns.path = str(path)
    # the integrators' calls run without the GIL and hand a sweep thread's turn on
    # (turns.py): threads of a sweep on this backend take turns at their Python
    ns.gil_free = True
    return ns


__all__ = ["CLibrary", "bind_library"]
