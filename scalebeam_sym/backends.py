"""Load the generated evaluators: NumPy always, C when a compiler is present.

Both backends expose the same functions with the same broadcasting signatures (the
manifest written by derive lists them).  The C source is compiled once per source hash
into a user cache directory (:mod:`scalebeam_sym.c_build`) and loaded with ctypes only
after its size and SHA-256 match its build record; once loaded it must pass a
known-answer self-test against NumPy (:mod:`scalebeam_sym.c_selftest`).  A cached library
that fails either check is discarded and rebuilt once; if that fails too, or there is no
compiler, get_backend("c") and get_backend("auto") give NumPy with one notice on stderr,
and the failure is remembered for the rest of the process.
"""
from __future__ import annotations

import ctypes
import json
import math
import os
import subprocess
import sys
from functools import lru_cache
from importlib import resources
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from . import c_build
from .c_build import CFLAGS, NATIVE_FLAGS, BuildError, cache_dir  # noqa: F401  (re-exported)


@lru_cache(maxsize=None)
def _manifest() -> dict:
    text = resources.files("scalebeam_generated").joinpath("manifest.json").read_text("utf-8")
    return json.loads(text)


def manifest() -> list[dict]:
    """The generated functions: name, family, args, outputs, doc, op counts."""
    return _manifest()["functions"]


def panel_rules() -> list[dict]:
    """The generated C panel kernels: name, integrand, variable, parameters, rule."""
    return _manifest().get("panel_rules", [])


def graded_drivers() -> list[dict]:
    """The generated C drivers that integrate on graded starting meshes, per point."""
    return _manifest().get("graded_drivers", [])


def _check_arity(name: str, expected, got: int, what: str = "arguments") -> None:
    if got != len(expected):
        raise TypeError(f"{name}() takes {len(expected)} {what} ({', '.join(expected)}), "
                        f"got {got}")


def _marshal(values, points: bool, names=None) -> tuple[int, list, list]:
    """(n, keep, [address, stride, ...]) of the arguments of one C call.

    Single values are packed into one shared buffer (stride 0): an array's address costs
    about a microsecond to look up, which on small batches was most of a call.  With
    ``points`` every other argument must hold the same number n of entries (stride 1);
    without, the caller has made them contiguous already and n is the largest size.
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
        a = v if (type(v) is np.ndarray and v.dtype == np.float64
                  and v.flags.c_contiguous) else np.ascontiguousarray(v, dtype=np.float64)
        if a.size == 1:
            slots.append(len(singles))
            singles.append(float(a.reshape(-1)[0]))
            continue
        if points and (a.ndim > 1 or (n is not None and a.size != n)):
            name = names[k] if names else f"argument {k}"
            raise ValueError(f"{name} has {a.size} entries; expected 1 or {n}")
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


def _compiler() -> list[str] | None:
    """The C compiler command (``$CC``, which may carry flags, else cc, gcc or clang)."""
    return c_build.compiler_command()


def compile_c(extra_flags: tuple[str, ...] = (), native: bool = True) -> Path:
    """Build (or find, verified, in the cache) generated/scalebeam.c; returns the library
    path.  With ``native`` the host's instruction set is used when the compiler accepts
    -march=native, else the portable flags alone.  Raises :class:`BuildError`."""
    cc = _compiler()
    if cc is None:
        raise BuildError(c_build.missing_compiler_reason(), retry=False)
    flag_sets = ([NATIVE_FLAGS] if native else []) + [()]
    for k, first in enumerate(flag_sets):
        entry = c_build.entry(cc, CFLAGS + tuple(first) + tuple(extra_flags))
        lib, reason = entry.verified()
        if lib is not None:
            return lib
        try:
            if reason:
                entry.discard()
            return entry.build(c_build.build_timeout(), check=_check_in_child)
        except BuildError as exc:
            if not exc.retry or k == len(flag_sets) - 1:
                raise
    raise AssertionError("unreachable")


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
        _check_arity(entry["name"], entry["args"], len(args))
        arrs = [_as_double(a) for a in args]
        shape = np.broadcast_shapes(*(a.shape for a in arrs))
        size = math.prod(shape)
        arrs = [a if a.size == 1 or (a.shape == shape and a.flags.c_contiguous)
                else np.broadcast_to(a, shape) for a in arrs]
        # keep: the arrays behind the addresses stay alive until the call returns
        _, keep, c_args = _marshal(arrs, False)
        block = np.empty((nouts,) + shape, dtype=np.float64)  # one address for all outputs
        base, step = block.ctypes.data, 8 * size
        fn(size, *c_args, *(base + k * step for k in range(nouts)))
        return block[0] if nouts == 1 else tuple(block)

    call.__name__ = entry["name"]
    call.__doc__ = entry["doc"] + f" (generated C; outputs: {', '.join(entry['outputs'])})"
    return call


def _c_panel_rule(lib: ctypes.CDLL, entry: dict, prefix: str = "sb_"):
    """The Gauss–Kronrod kernel of one integrand: (lo, hi, owner, *parameters) → (K15, err)
    per panel; each parameter is a float (shared) or an array with one entry per point,
    read at owner[p] (no per-node copies)."""
    fn = getattr(lib, f"{prefix}{entry['name']}")
    npar = len(entry["parameters"])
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
        out = np.empty((2, n))
        fn(n, lo.ctypes.data, hi.ctypes.data, owner.ctypes.data, *c_pars,
           out.ctypes.data, out.ctypes.data + 8 * n)
        return out[0], out[1]

    call.__name__ = entry["name"]
    call.__doc__ = (f"{entry['rule']} on panels of ∫ {entry['integrand']} d{entry['variable']}"
                    " (generated C): (K15, |K15 − G7|) per panel")
    return call


def _c_graded(lib: ctypes.CDLL, entry: dict, prefix: str = "sb_"):
    """Per-point integrals on graded meshes: (a, b, near, far, options, *parameters) →
    (value, error, abs_value, panels); panels −1 marks a point whose mesh did not fit."""
    fn = getattr(lib, f"{prefix}{entry['name']}")
    npar = len(entry["parameters"])
    fn.argtypes = [ctypes.c_long] + [ctypes.c_void_p, ctypes.c_long] * 4 + [ctypes.c_void_p] \
        + [ctypes.c_void_p, ctypes.c_long] * npar + [ctypes.c_void_p] * 4
    fn.restype = None
    names = ("a", "b", "near", "far", *entry["parameters"])
    n_opt = len(entry["mesh_options"])

    def call(a, b, near, far, options, *pars):
        _check_arity(entry["name"], entry["parameters"], len(pars), "parameters")
        values = (a, b, near, far, *pars)
        if len(options) != n_opt:
            raise ValueError(f"options must be ({', '.join(entry['mesh_options'])})")
        # the options travel in the shared buffer of single values, after the arguments
        n, keep, c_args = _marshal((*values, *map(float, options)), True, names)
        opt = c_args[2 * len(values)]
        c_args = c_args[:8] + [opt] + c_args[8:2 * len(values)]
        out = np.empty((3, n))
        panels = np.empty(n, np.int64)
        fn(n, *c_args, out.ctypes.data, out.ctypes.data + 8 * n, out.ctypes.data + 16 * n,
           panels.ctypes.data)
        return out[0], out[1], out[2], panels

    call.__name__ = entry["name"]
    call.__doc__ = (f"∫ {entry['integrand']} d{entry['variable']} per point on graded "
                    f"meshes, {entry['rule']} (generated C)")
    return call


def _c_graded_mesh(lib: ctypes.CDLL, mesh_max: int):
    """(a, b, near, far, options) → (breakpoints table (P × mesh_max), panels per point)."""
    fn = lib.sb_graded_mesh_array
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


@lru_cache(maxsize=None)
def _numpy_backend() -> SimpleNamespace:
    from scalebeam_generated import numpy_backend as mod

    ns = SimpleNamespace(**{e["name"]: getattr(mod, e["name"]) for e in manifest()})
    ns.name = "numpy"
    return ns


def bind_library(path: str | os.PathLike) -> SimpleNamespace:
    """Load the library at ``path`` and bind every generated function, kernel and driver
    (raises OSError when it does not load, AttributeError for a missing symbol)."""
    lib = ctypes.CDLL(str(path))
    ns = SimpleNamespace(**{e["name"]: _c_function(lib, e) for e in manifest()})
    for rule in panel_rules():
        # the integrand carries its kernel: quadrature.integrate uses it when present
        getattr(ns, rule["integrand"]).gk15 = _c_panel_rule(lib, rule)
    drivers = graded_drivers()
    for drv in drivers:
        getattr(ns, drv["integrand"]).graded = _c_graded(lib, drv)
    if drivers:
        # one mesh builder serves every driver
        ns.graded_mesh = _c_graded_mesh(lib, drivers[0]["mesh_max"])
    ns.name = "c"
    return ns


def _notice(text: str) -> None:
    print(f"scalebeam: {text}", file=sys.stderr)


def _checked(path: Path) -> SimpleNamespace:
    """The library at ``path`` loaded, bound and through the known-answer self-test."""
    from .c_selftest import failure

    try:
        ns = bind_library(path)
    except (OSError, AttributeError) as exc:
        raise BuildError(f"{path.name} does not load: {exc}") from None
    msg = failure(ns, _numpy_backend())
    if msg is not None:
        raise BuildError(f"self-test failed: {msg}")
    return ns


def _check_in_child(path: Path) -> None:
    """Self-test a freshly built library in a child process, so that one which crashes
    when called never enters the cache."""
    code = (f"import sys; sys.path[:0] = {sys.path!r}; "
            "from scalebeam_sym.c_selftest import main; sys.exit(main(sys.argv[1:]))")
    try:
        proc = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                              text=True, errors="replace", stdin=subprocess.DEVNULL,
                              timeout=c_build.build_timeout())
    except subprocess.TimeoutExpired:
        raise BuildError("the built library hangs in its self-test") from None
    except OSError as exc:
        raise BuildError(f"cannot run the self-test: {exc.strerror or exc}") from None
    if proc.returncode < 0:
        raise BuildError(f"the built library crashes in its self-test (signal "
                         f"{-proc.returncode})")
    if proc.returncode != 0:
        why = (proc.stderr.strip().splitlines() or ["no message"])[-1][:200]
        raise BuildError(f"the built library fails its self-test: {why}")


def _load_entry(entry: c_build.Entry, timeout: float) -> SimpleNamespace:
    """Load a verified cached library; anything else is discarded and rebuilt once."""
    lib, reason = entry.verified()
    if lib is not None:
        try:
            return _checked(lib)
        except BuildError as exc:
            reason = str(exc)
    if reason:
        entry.discard()
        _notice(f"discarded the cached C library in {entry.directory} ({reason}); "
                "rebuilding it")
    lib = entry.build(timeout, check=_check_in_child)
    try:
        return _checked(lib)
    except BuildError:
        entry.discard()
        raise


def _load_c() -> SimpleNamespace:
    cc = _compiler()
    if cc is None:
        raise BuildError(c_build.missing_compiler_reason(), retry=False)
    timeout = c_build.build_timeout()
    failed: BuildError | None = None
    for flags in (CFLAGS + NATIVE_FLAGS, CFLAGS):
        try:
            return _load_entry(c_build.entry(cc, flags), timeout)
        except BuildError as exc:
            if not exc.retry:
                raise
            failed = failed or exc  # the native build's reason is the informative one
    assert failed is not None
    raise failed


#: the C backend of this process, or why it could not be had: a failed build is never
#: retried within a process, and its notice is printed once
_C_STATE: dict[str, object] = {}


def _c_backend() -> SimpleNamespace:
    if "backend" in _C_STATE:
        return _C_STATE["backend"]  # type: ignore[return-value]
    if "error" in _C_STATE:
        raise _C_STATE["error"]  # type: ignore[misc]
    try:
        ns = _load_c()
    except BuildError as exc:
        _C_STATE["error"] = exc
        raise
    except OSError as exc:  # the cache's location itself is unusable
        _C_STATE["error"] = BuildError(f"{exc.strerror or exc}", retry=False)
        raise _C_STATE["error"] from None  # type: ignore[misc]
    _C_STATE["backend"] = ns
    return ns


def forget_c_backend() -> None:
    """Forget this process's C backend or build failure (the next request builds again)."""
    _C_STATE.clear()


def get_backend(name: str = "auto", fallback: bool = True) -> SimpleNamespace:
    """The generated evaluators of one backend as a namespace; ``.name`` says which ran.

    ``"numpy"``; ``"c"``, which with ``fallback`` gives NumPy and a one-line notice when
    the C library cannot be built or fails its checks (without, raises BuildError); or
    ``"auto"`` (the default): C when it can be had, else NumPy with the notice.
    """
    if name == "numpy":
        return _numpy_backend()
    if name in ("c", "auto"):
        try:
            return _c_backend()
        except BuildError as exc:
            if not fallback and name == "c":
                raise
            if not _C_STATE.get("noticed"):
                _C_STATE["noticed"] = True
                _notice(f"C backend unavailable ({exc}); using NumPy")
            return _numpy_backend()
    raise ValueError(f"backend must be one of {', '.join(BACKEND_NAMES)}; got {name!r}")


def backend_name(name: str = "auto") -> str:
    """The backend that ``name`` gives in this process ("numpy" or "c")."""
    return get_backend(name).name


BACKEND_NAMES = ("auto", "numpy", "c")
