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


def manifest() -> list[dict]:
    """The generated functions: name, family, args, outputs, doc, op counts."""
    text = resources.files("scalebeam_generated").joinpath("manifest.json").read_text("utf-8")
    return json.loads(text)["functions"]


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
        if len(args) != nargs:
            raise TypeError(f"{entry['name']}() takes {nargs} arguments "
                            f"({', '.join(entry['args'])}), got {len(args)}")
        arrs = [_as_double(a) for a in args]
        shape = np.broadcast_shapes(*(a.shape for a in arrs))
        size = math.prod(shape)
        c_args: list = [size]
        keep = []  # the arrays behind the addresses stay alive until the call returns
        for a in arrs:
            if a.size == 1:
                a = np.ascontiguousarray(a.reshape(1))
                stride = 0
            elif a.shape == shape and a.flags.c_contiguous:
                stride = 1
            else:
                a = np.ascontiguousarray(np.broadcast_to(a, shape))
                stride = 1
            keep.append(a)
            c_args += [a.ctypes.data, stride]
        outs = [np.empty(shape, dtype=np.float64) for _ in range(nouts)]
        c_args += [o.ctypes.data for o in outs]
        fn(*c_args)
        return outs[0] if nouts == 1 else tuple(outs)

    call.__name__ = entry["name"]
    call.__doc__ = entry["doc"] + f" (generated C; outputs: {', '.join(entry['outputs'])})"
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
