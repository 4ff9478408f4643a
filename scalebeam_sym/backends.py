"""Load the generated evaluators: NumPy always, C when a compiler is present.

Both backends expose the same functions with the same broadcasting signatures (the
manifest written by derive lists them).  The C source is compiled once per source hash
into a user cache directory and loaded with ctypes; without a compiler, get_backend("c")
falls back to NumPy with a one-line notice on stderr.
"""
from __future__ import annotations

import ctypes
import hashlib
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from functools import lru_cache
from importlib import resources
from pathlib import Path
from types import SimpleNamespace

import numpy as np

CFLAGS = ("-O3", "-fno-math-errno", "-fPIC", "-shared")
#: tried first: the host's vector width for the loops the generated source vectorizes (its
#: polynomial sin/cos and sqrt-hypot loops need packed 64-bit compares, absent from SSE2);
#: no -ffast-math anywhere, NaN/inf semantics are part of the evaluators' contract
NATIVE_FLAGS = ("-march=native",)


def _host_id() -> str:
    """What -march=native depends on: a cached library built for one CPU is not reused on
    another (a shared home directory on a cluster)."""
    ident = [platform.machine()]
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.startswith(("model name", "flags", "Features", "CPU part")):
                    ident.append(line.strip())
                if line.strip() == "":
                    break  # the first processor describes them all
    except OSError:
        ident.append(platform.processor())
    return "\n".join(ident)


@lru_cache(maxsize=None)
def _manifest() -> dict:
    text = resources.files("scalebeam_generated").joinpath("manifest.json").read_text("utf-8")
    return json.loads(text)


def manifest() -> list[dict]:
    """The generated functions: name, family, args, outputs, doc, op counts."""
    return _manifest()["functions"]


def model_section() -> dict:
    """The manifest's model section (effects, groups, kinematics), see registry.py."""
    return _manifest().get("model", {})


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


def cache_dir() -> Path:
    base = os.environ.get("SCALEBEAM_CACHE") or os.environ.get("XDG_CACHE_HOME")
    root = Path(base) if base else Path.home() / ".cache"
    return (root / "scalebeam_sym") if not os.environ.get("SCALEBEAM_CACHE") else root


def _compiler() -> str | None:
    """The C compiler: $CC when set (and then only it), else cc, gcc or clang on PATH."""
    requested = os.environ.get("CC")
    if requested:
        # An explicit choice is honoured or reported, never silently replaced.
        return requested if shutil.which(requested) else None
    for cc in ("cc", "gcc", "clang"):
        if shutil.which(cc):
            return cc
    return None


def compile_c(extra_flags: tuple[str, ...] = (), native: bool = True) -> Path:
    """Compile generated/scalebeam.c (cached by source, flags and host); returns the
    library path.  With ``native`` the host's instruction set is used when the compiler
    accepts -march=native, else the portable flags alone."""
    if native:
        try:
            return compile_c(NATIVE_FLAGS + tuple(extra_flags), native=False)
        except RuntimeError:
            pass
    pkg = resources.files("scalebeam_generated")
    source = pkg.joinpath("scalebeam.c").read_text("utf-8")
    header = pkg.joinpath("scalebeam.h").read_text("utf-8")
    cc = _compiler()
    if cc is None:
        cc_env = os.environ.get("CC")
        raise RuntimeError(f"CC={cc_env} not found" if cc_env else "no C compiler found (set CC)")
    flags = CFLAGS + tuple(extra_flags)
    host = _host_id() if any(f.startswith(("-march=", "-mcpu=")) for f in flags) else ""
    key = hashlib.sha256("\0".join((source, header, cc, host) + flags).encode()).hexdigest()[:16]
    out_dir = cache_dir() / key
    lib = out_dir / "libscalebeam.so"
    if lib.is_file():
        return lib
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out_dir) as tmp:
        (Path(tmp) / "scalebeam.c").write_text(source, "utf-8")
        (Path(tmp) / "scalebeam.h").write_text(header, "utf-8")
        tmp_lib = Path(tmp) / "libscalebeam.so"
        cmd = [cc, *flags, "-o", str(tmp_lib), str(Path(tmp) / "scalebeam.c"), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            errors = [ln for ln in proc.stderr.splitlines() if "error" in ln] or [proc.stderr]
            raise RuntimeError(f"C compile failed: {errors[0].strip()[:200]}")
        os.replace(tmp_lib, lib)  # atomic: a concurrent loader sees all or nothing
    return lib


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


@lru_cache(maxsize=None)
def _c_backend() -> SimpleNamespace:
    lib = ctypes.CDLL(str(compile_c()))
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


def get_backend(name: str = "numpy", fallback: bool = True) -> SimpleNamespace:
    """The generated evaluators of one backend ("numpy" or "c") as a namespace.

    With ``fallback``, a C backend that cannot be built gives NumPy and a one-line notice.
    """
    if name == "numpy":
        return _numpy_backend()
    if name == "c":
        try:
            return _c_backend()
        except (RuntimeError, OSError) as exc:
            if not fallback:
                raise
            print(f"scalebeam: C backend unavailable ({exc}); using NumPy", file=sys.stderr)
            return _numpy_backend()
    raise ValueError(f"backend must be 'numpy' or 'c', got {name!r}")


BACKEND_NAMES = ("numpy", "c")
