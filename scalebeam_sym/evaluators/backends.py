"""Load the generated evaluators: NumPy always, C when a compiler is present.

Both backends expose the same functions with the same broadcasting signatures (the
manifest written by derive lists them).  The C source is compiled once per source hash
into a user cache directory (:mod:`scalebeam_sym.evaluators.c.build`) and loaded with ctypes only
after its size and SHA-256 match its build record; once loaded it must pass a
known-answer self-test against NumPy (:mod:`scalebeam_sym.evaluators.c.selftest`).  A cached library
that fails either check is discarded and rebuilt once; if that fails too, or there is no
compiler, get_backend("c") and get_backend("auto") give NumPy with one notice on stderr,
and the failure is remembered for the rest of the process and, in the cache, for later
ones: they fall back at once, without compiling, until the source, the flags or the
compiler change, ``SCALEBEAM_C_RETRY=1`` is set or :func:`retry_c_backend` is called.
"""
from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from types import SimpleNamespace

from .c import build as cbuild, load as cload
from .c.bind import CLibrary
from .c.build import CFLAGS, NATIVE_FLAGS, BuildError, cache_dir  # noqa: F401  (re-exported)
from ..package_files import package_file


@lru_cache(maxsize=None)
def _manifest() -> dict:
    text = package_file("scalebeam_generated", "manifest.json").read_text("utf-8")
    return json.loads(text)


def manifest() -> list[dict]:
    """The generated functions: name, family, args, outputs, doc, op counts.

    ``args`` are the model's arguments by name; their SI units are those of
    :data:`~scalebeam_sym.symbols.PARAMS` (ψ in rad, ψ̇ in rad/s; the groups' in
    ``GROUPS``).  Some ``doc`` texts end with the output's unit in brackets (θ [rad], Ω_n
    [rad/s], the groups'); M̄, the normalized energies Ū and r̄ are dimensionless.

    >>> f = {e["name"]: e for e in manifest()}
    >>> f["theta"]["args"], f["theta"]["doc"]
    (['psi', 'eta'], 'scale angle θ(ψ) [rad]')
    >>> f["omega_n"]["doc"]
    'natural frequency Ω_n of the unscaled simply supported beam [rad/s]'
    """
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


def _compiler() -> list[str] | None:
    """The C compiler command (``$CC``, which may carry flags, else cc, gcc or clang)."""
    return cbuild.compiler_command()


@lru_cache(maxsize=None)
def builtin_library() -> CLibrary:
    """The generated ``scalebeam.c`` with its manifest's functions, kernels and drivers."""
    source, header = cbuild.sources()
    return CLibrary("scalebeam", source, header, tuple(manifest()), tuple(panel_rules()),
                    tuple(graded_drivers()))


def compile_c(extra_flags: tuple[str, ...] = (), native: bool = True) -> Path:
    """A verified cached build of generated/scalebeam.c (built if need be), not loaded;
    with ``native`` -march=native is tried first.  Raises :class:`BuildError`."""
    return cload.build_library(builtin_library(), _numpy_backend(), extra_flags, native)


@lru_cache(maxsize=None)
def _numpy_backend() -> SimpleNamespace:
    from scalebeam_generated import numpy_backend as mod

    ns = SimpleNamespace(**{e["name"]: getattr(mod, e["name"]) for e in manifest()})
    ns.name = "numpy"
    return ns


#: this process's C backend, or why there is none (get_backend is called in inner loops)
_C_RESULT: list[SimpleNamespace | BuildError] = []


def _c_backend() -> SimpleNamespace:
    if not _C_RESULT:
        try:
            _C_RESULT.append(cload.load_c(builtin_library(), _numpy_backend()))
        except BuildError as exc:
            _C_RESULT.append(exc)
    if isinstance(_C_RESULT[0], BuildError):
        raise _C_RESULT[0]
    return _C_RESULT[0]


def forget_c_backend() -> None:
    """Forget this process's C backend or build failure (the next request checks the cache
    and, if need be, builds again); the fallback notice is printed again too."""
    cload.forget()
    _C_RESULT.clear()
    _NOTICED.clear()


def retry_c_backend() -> None:
    """Forget a failed build of the C backend, in this process and in the cache: the next
    request builds again (the Python form of ``SCALEBEAM_C_RETRY=1``)."""
    cload.forget_failures(builtin_library())
    forget_c_backend()


#: whether the fallback notice was printed in this process (once is enough)
_NOTICED: list[bool] = []


def get_backend(name: str = "auto", fallback: bool = True) -> SimpleNamespace:
    """The generated evaluators of one backend as a namespace; ``.name`` says which ran.

    ``"numpy"``; ``"c"``, which with ``fallback`` gives NumPy and a one-line notice when
    the C library cannot be built or fails its checks (without, raises BuildError); or
    ``"auto"`` (the default): C when it can be had, else NumPy with the notice.  A
    model's evaluators (``Model.backend``, a scene's own law included) are passed through.
    Its functions take their arguments by position in the order of :func:`manifest`'s
    ``args``, in SI units (ψ in rad, lengths in m, E_B in Pa), and return SI values or
    dimensionless ones (M̄, Ū).

    >>> be = get_backend("numpy")
    >>> be.name
    'numpy'
    >>> round(float(be.omega_n(0.005, 3.4e5, 0.064, 854000.0)), 4)   # H, E_B, L_B, rho_B
    2.1945
    """
    if not isinstance(name, str):
        return name
    if name == "numpy":
        return _numpy_backend()
    if name in ("c", "auto"):
        try:
            return _c_backend()
        except BuildError as exc:
            if not fallback and name == "c":
                raise
            if not _NOTICED:
                _NOTICED.append(True)
                hint = cbuild.retry_hint(exc)
                cload.notice(f"C backend unavailable ({exc}{'; ' + hint if hint else ''}); "
                             "using NumPy")
            return _numpy_backend()
    raise ValueError(f"backend must be one of {', '.join(BACKEND_NAMES)}; got {name!r}")


def backend_name(name: str = "auto") -> str:
    """The backend that ``name`` gives in this process ("numpy" or "c"); a model's
    evaluators are passed through (they carry their model)."""
    if not isinstance(name, str):
        return name
    return get_backend(name).name


BACKEND_NAMES = ("auto", "numpy", "c")
