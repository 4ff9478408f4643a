"""A ModalModel's vibration in one compiled call: build, check and bind ``ringdown.c``.

:func:`integrate` hands a :class:`~scalebeam_sym.numerics.vibration.ModalModel` to the C
integrator: each called effect's M̄ (and Ū) term is the generated array loop of the
model's C backend, passed by address with its arguments bound by name (ψ, ψ̇ and the
model's values, read off the backend's argument list), so a new effect, a scene's law and
a model change need nothing here.  It returns None where the compiled path cannot run
the model (the NumPy backend, a term without a C loop, a value that is not one number,
no compiler): the caller then takes the Python path, which stays the reference.

The library is built once per source, compiler and flags into the C cache
(:mod:`scalebeam_sym.evaluators.c.build`) and, before it is cached, checked in a child
process on a linear oscillator with a known solution (:func:`selftest`); a cached copy
is loaded only when its record, size and hash verify.
"""
from __future__ import annotations

import ctypes
import math
import subprocess
import sys
import threading
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ...evaluators.c import build as cbuild
from ...evaluators.registry import args_of
from ...package_files import package_file
from ..rules.gauss_kronrod import GAUSS7_WEIGHTS, KRONROD_NODES, KRONROD_WEIGHTS

#: the most arguments a term's loop may take (ringdown.c's dispatch)
MAX_ARGS = 24
STEM = "sb_ringdown"
HEADER = "/* ringdown.c declares what it exports itself */\n"
#: status codes of sb_ringdown
END, DOMAIN, SMALL_STEP, BUDGET, ABORTED, EVENTS_FULL, NO_MEMORY, STUCK = range(8)
#: right-hand-side evaluations between two calls back into Python (progress, and a
#: chance for an interrupt to stop the run): about a millisecond of a run
CALLBACK_EVERY = 64

_G7 = np.zeros(15)
_G7[1::2] = GAUSS7_WEIGHTS


class _Call(ctypes.Structure):
    _fields_ = [("fn", ctypes.c_void_p), ("nargs", ctypes.c_int),
                ("src", ctypes.c_int * MAX_ARGS)]


class _Term(ctypes.Structure):
    _fields_ = [("moment", _Call), ("energy", _Call), ("engaged_only", ctypes.c_int),
                ("dissipated", ctypes.c_int), ("clipped", ctypes.c_int),
                ("stored", ctypes.c_int)]


class _Modal(ctypes.Structure):
    _fields_ = ([(n, ctypes.c_int) for n in ("modes", "panels", "engaged", "clip", "nterms",
                                               "harmonics", "progress_every", "forced",
                                               "rest_kink")]
                + [(n, ctypes.c_double) for n in ("omega_n", "psi_e", "clip_lo", "clip_hi",
                                                  "dom_lo", "dom_hi", "force", "ratio", "k1")]
                + [(n, ctypes.c_void_p) for n in ("k", "c", "s_mid", "pars", "terms")])


class _Tableau(ctypes.Structure):
    _fields_ = [(n, ctypes.c_void_p) for n in ("A", "B", "C", "E3", "E5", "D")]


class _Run(ctypes.Structure):
    _fields_ = [("tau_end", ctypes.c_double), ("rtol", ctypes.c_double),
                ("atol", ctypes.c_void_p), ("n_samples", ctypes.c_long),
                ("ts", ctypes.c_void_p), ("want_stored", ctypes.c_int),
                ("ev_cap", ctypes.c_long), ("cr_cap", ctypes.c_long),
                ("budget", ctypes.c_long)] + \
               [(n, ctypes.c_void_p) for n in ("ys", "stored_s", "te", "ye", "stored_e", "tc",
                                               "y_stop")] + \
               [(n, ctypes.c_long) for n in ("n_out", "n_ev", "n_cr", "segments", "n_rhs")] + \
               [("max_quad", ctypes.c_double), ("t_stop", ctypes.c_double)]


_CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double)
_LOOP1 = ctypes.CFUNCTYPE(None, ctypes.c_long, ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p)


def _address(a: np.ndarray) -> int:
    return a.ctypes.data


# ---------------------------------------------------------------- the library
_LOCK = threading.Lock()
_STATE: dict = {}


def _bind(path) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(path))
    lib.sb_ringdown.argtypes = [ctypes.POINTER(_Modal), ctypes.POINTER(_Tableau),
                                ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p,
                                ctypes.c_void_p, ctypes.c_int, ctypes.POINTER(_Run),
                                _CALLBACK]
    lib.sb_ringdown.restype = ctypes.c_int
    lib.sb_modal_forces.argtypes = [ctypes.POINTER(_Modal)] + [ctypes.c_void_p] * 7
    lib.sb_modal_forces.restype = ctypes.c_int
    return lib


def library() -> ctypes.CDLL:
    """The verified integrator library, built into the C cache on first use; raises
    :class:`~scalebeam_sym.evaluators.c.build.BuildError` (the same one again later)."""
    with _LOCK:
        known = _STATE.get("lib")
        if isinstance(known, cbuild.BuildError):
            raise known
        if known is not None:
            return known
        try:
            lib = _load()
        except cbuild.BuildError as exc:
            _STATE["lib"] = exc
            raise
        except OSError as exc:
            _STATE["lib"] = cbuild.BuildError(f"the integrator library does not load: {exc}")
            raise _STATE["lib"] from None
        _STATE["lib"] = lib
        return lib


def _load() -> ctypes.CDLL:
    cc = cbuild.compiler_command()
    if cc is None:
        raise cbuild.BuildError(cbuild.missing_compiler_reason(), retry=False)
    timeout = cbuild.build_timeout()
    source = package_file("scalebeam_sym", "numerics", "compiled", "ringdown.c").read_text(
        "utf-8")
    entry = cbuild.entry(cc, cbuild.CFLAGS, source, HEADER, STEM)
    path, reason = entry.verified()
    if path is None:
        if reason:
            entry.discard()
        known = None if cbuild.retry_requested() else entry.remembered_failure(timeout)
        if known is not None:
            raise known
        try:
            path = entry.build(timeout, check=lambda p: _child_check(p, timeout))
        except cbuild.BuildError as exc:
            entry.remember_failure(exc)
            raise
    return _bind(path)


def _child_check(path, timeout: float) -> None:
    """:func:`selftest` of a new build in a child process (a crash there is a failed
    check, not the end of this process)."""
    code = (f"import sys; sys.path[:0] = {sys.path!r}; "
            "from scalebeam_sym.numerics.compiled.modal import selftest; "
            "sys.exit(selftest(sys.argv[1]))")
    try:
        proc = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                              text=True, errors="replace", timeout=timeout)
    except subprocess.TimeoutExpired:
        raise cbuild.BuildError("the integrator library hangs in its self-test") from None
    except OSError as exc:
        raise cbuild.BuildError(f"cannot run the self-test: {exc.strerror or exc}",
                                remember=False) from None
    if proc.returncode != 0:
        why = (proc.stderr.strip().splitlines() or [f"exit status {proc.returncode}"])[-1]
        raise cbuild.BuildError(f"the integrator library failed its self-test: {why[:200]}")


def _notice_once(exc: cbuild.BuildError) -> None:
    """One line, once a process, where the compiled path cannot be had."""
    with _LOCK:
        if _STATE.get("noticed"):
            return
        _STATE["noticed"] = True
    from ...evaluators.c.load import notice

    again = (f"; remembered, {cbuild.RETRY_ENV}=1 builds again" if exc.remembered else "")
    notice(f"the compiled ring-down is unavailable ({exc}{again}); vibrations run on the "
           "Python path, about 40 to 100 times slower")


def _tableau() -> tuple[_Tableau, list]:
    """scipy's Dormand–Prince 8(5,3) coefficients (one source for both integrators)."""
    from scipy.integrate._ivp import dop853_coefficients as d

    keep = [np.ascontiguousarray(x, dtype=np.float64) for x in
            (d.A, d.B, d.C, d.E3, d.E5, d.D)]
    if keep[0].shape != (16, 16) or keep[5].shape != (4, 16):
        raise cbuild.BuildError("scipy's DOP853 tableau has an unexpected shape")
    return _Tableau(*(_address(x) for x in keep)), keep


_RULE = [np.ascontiguousarray(x, dtype=np.float64) for x in
         (KRONROD_NODES, KRONROD_WEIGHTS, _G7)]


# ---------------------------------------------------------------- the model
@dataclass
class _Bound:
    """A model's description for the C side, with the arrays it points into."""

    modal: _Modal
    keep: list


def _loop(fn) -> int | None:
    return getattr(fn, "c_array", None)


def _describe(model, force: float = 0.0, ratio: float = 0.0, harmonics: int = 0,
              k1: float = 0.0, domain: tuple[float, float] | None = None) -> _Bound | None:
    """The model as ringdown.c reads it, or None where a term has no C loop or a value
    is not one number.  ``domain``: the ψ bounds of the terminal event (default the
    model's domain, less DOMAIN_MARGIN)."""
    be = model.be
    pars: list[float] = []
    index: dict[str, int] = {}

    def call(name: str) -> _Call | None:
        fn = getattr(be, name, None)
        addr = _loop(fn)
        if addr is None:
            return None
        names = list(args_of(name, be))
        if len(names) > MAX_ARGS:
            return None
        src = []
        for a in names:
            if a == "psi":
                src.append(-1)
            elif a == "psidot":
                src.append(-2)
            else:
                if a not in index:
                    v = np.asarray(model.values[a], dtype=float)
                    if v.size != 1:
                        return None
                    index[a] = len(pars)
                    pars.append(float(v.reshape(())))
                src.append(index[a])
        c = _Call(addr, len(names))
        c.src[:len(src)] = src
        return c

    terms = (_Term * max(1, len(model.infos)))()
    clip = model.clip
    for t, info in zip(terms, model.infos):
        moment = call(info.moment)
        if moment is None:
            return None
        t.moment = moment
        stores = bool(info.stored and info.energy)
        if stores:
            energy = call(info.energy)
            if energy is None:
                return None
            t.energy = energy
        t.engaged_only, t.dissipated = int(info.engaged_only), int(bool(info.dissipated))
        t.clipped = int(bool(info.bounded_by_lock) and not info.engaged_only)
        t.stored = int(stores)
    from ..vibration import DOMAIN_MARGIN

    lower, upper = model.domain() if domain is None else domain

    arrays = [np.ascontiguousarray(x, dtype=np.float64) for x in
              (model.k, model.c, model.s_mid, np.array(pars + [0.0]))]
    psi_e = model.psi_e if model.psi_e is not None else math.inf
    md = _Modal(modes=model.modes, panels=model.panels, engaged=int(model.engaged_terms),
                clip=int(clip is not None), nterms=len(model.infos), harmonics=harmonics,
                progress_every=CALLBACK_EVERY, forced=int(force != 0.0 or harmonics > 0),
                rest_kink=int(model.nonlinear_rate),
                omega_n=model.omega_n, psi_e=float(psi_e),
                clip_lo=clip[0] if clip else 0.0, clip_hi=clip[1] if clip else 0.0,
                dom_lo=lower * (1 - DOMAIN_MARGIN), dom_hi=upper * (1 - DOMAIN_MARGIN),
                force=force, ratio=ratio, k1=k1,
                k=_address(arrays[0]), c=_address(arrays[1]), s_mid=_address(arrays[2]),
                pars=_address(arrays[3]), terms=ctypes.addressof(terms))
    return _Bound(md, [terms, *arrays])


def runs_compiled(be, infos) -> bool:
    """Whether a ring-down of the effects ``infos`` on the evaluators ``be`` takes the
    compiled path (every term has its C loop, and the integrator library loads): what a
    budget is chosen by before a model is built."""
    for info in infos:
        names = [info.moment] + ([info.energy] if info.stored and info.energy else [])
        for name in names:
            if _loop(getattr(be, name, None)) is None or len(args_of(name, be)) > MAX_ARGS:
                return False
    return _loads()


def available(model) -> bool:
    """Whether :func:`integrate` can run ``model`` (its terms have C loops and the
    integrator library builds)."""
    return _describe(model) is not None and _loads()


def _loads() -> bool:
    """Whether the integrator library can be had."""
    try:
        library()
    except cbuild.BuildError:
        return False
    return True


def forces(model, a: np.ndarray, adot: np.ndarray):
    """(F per mode, dissipated power, relative quadrature estimate, stored energy) at one
    state, computed by ringdown.c (what its right-hand side uses); None where the
    compiled path cannot run the model."""
    bound = _describe(model)
    if bound is None:
        return None
    lib = library()
    m = model.modes
    a = np.ascontiguousarray(a, dtype=np.float64)
    adot = np.ascontiguousarray(adot, dtype=np.float64)
    out = np.empty(m + 2)
    stored = np.empty(1)
    lib.sb_modal_forces(ctypes.byref(bound.modal), *(_address(x) for x in _RULE),
                        _address(a), _address(adot), _address(out), _address(stored))
    return out[:m].copy(), float(out[m]), float(out[m + 1]), float(stored[0])


@dataclass
class Run:
    """What a compiled run returns (times in τ = Ω_n t)."""

    t: np.ndarray
    y: np.ndarray  # (states, samples)
    stored: np.ndarray  # the stored energy at the samples
    t_events: np.ndarray
    y_events: np.ndarray  # (events, states)
    stored_events: np.ndarray
    crossings: np.ndarray
    segments: int
    status: int
    #: where a terminal event (a bound of the domain) or the budget stopped the run
    t_stop: float
    y_stop: np.ndarray
    n_rhs: int
    max_quad: float


def integrate(model, y0: np.ndarray, tau_end: float, t_eval: np.ndarray, rtol: float,
              atol: np.ndarray, budget: float, on_time: Callable[[float], None] | None = None,
              want_stored: bool = True, force: float = 0.0, ratio: float = 0.0,
              harmonics: int = 0, k1: float = 0.0,
              domain: tuple[float, float] | None = None) -> Run | None:
    """The run of loads.ringdown._integrate in C: DOP853 from rest, extrema of mid-span
    ψ as events, restarts at the switches, a stop at a bound of the domain; the stored
    energy at every sample and event with ``want_stored``.  With ``force``/``ratio``:
    f cos(rτ) on the first mode and the cycle's integrals (loads.forced.ForcedFlow's
    state).  ``on_time(τ)`` is called about every millisecond of the run.  ``domain``:
    the bounds of ψ where the run stops (default the model's; infinite: no stop).  None
    where the compiled path cannot run the model."""
    if not float(tau_end) > 0.0:  # forward in time only; the Python path takes the rest
        return None
    bound = _describe(model, force, ratio, harmonics, k1, domain)
    if bound is None:
        return None
    try:
        lib = library()
    except cbuild.BuildError as exc:
        _notice_once(exc)
        return None
    tab, tab_keep = _tableau()
    y0 = np.ascontiguousarray(y0, dtype=np.float64)
    ny = y0.size
    ts = np.ascontiguousarray(t_eval, dtype=np.float64)
    atol = np.ascontiguousarray(np.broadcast_to(atol, (ny,)), dtype=np.float64)
    # extrema of ψ_mid: at most about 2 per period of the highest mode; crossings of
    # ψ_e about 2 per period of the first
    periods = tau_end / (2 * np.pi)
    cap = int(4 * (periods + 1) * (2 * model.modes - 1)) + 64
    failure: list[BaseException] = []

    def told(tau: float) -> int:
        try:
            if on_time is not None:
                on_time(tau)
        except BaseException as exc:  # an interrupt too: the C side stops, it is re-raised
            failure.append(exc)
            return 1
        return 0

    callback = _CALLBACK(told)
    while True:
        ys = np.empty((ts.size, ny))
        sto_s = np.empty(ts.size)
        te, ye, sto_e = np.empty(cap), np.empty((cap, ny)), np.empty(cap)
        tc, y_stop = np.empty(cap), np.full(ny, np.nan)
        io = _Run(tau_end=float(tau_end), rtol=float(rtol), atol=_address(atol),
                  n_samples=ts.size, ts=_address(ts), want_stored=int(want_stored),
                  ev_cap=cap, cr_cap=cap, budget=int(min(budget, 2**62)),
                  ys=_address(ys), stored_s=_address(sto_s), te=_address(te),
                  ye=_address(ye), stored_e=_address(sto_e), tc=_address(tc),
                  y_stop=_address(y_stop))
        status = lib.sb_ringdown(ctypes.byref(bound.modal), ctypes.byref(tab),
                                 *(_address(x) for x in _RULE), _address(y0), ny,
                                 ctypes.byref(io), callback)
        if failure:
            raise failure[0]
        if status == EVENTS_FULL:
            cap *= 4
            continue
        if status == NO_MEMORY:
            raise MemoryError("the compiled ring-down could not allocate its workspace")
        break
    del tab_keep, bound
    n, e = int(io.n_out), int(io.n_ev)
    return Run(ts[:n].copy(), ys[:n].T.copy(), sto_s[:n].copy(), te[:e].copy(), ye[:e].copy(),
               sto_e[:e].copy(), tc[:int(io.n_cr)].copy(), int(io.segments), int(status),
               float(io.t_stop), y_stop, int(io.n_rhs), float(io.max_quad))


# ---------------------------------------------------------------- the self-test
#: the self-test's tolerance: DOP853 at rtol 1e-10 on the oscillator is good to ~1e-9
SELFTEST_RTOL = 1e-10
SELFTEST_ERROR = 1e-7


def selftest(path) -> int:
    """Known answer of a built library: a'' = −a (M̄ = ψ, c₁ = 2, ∫₀¹ sin² = ½) from a = 1
    at rest is cos τ; its samples, its extrema at τ = jπ and its stored energy
    ∫ ψ²/2 = a²/4 must agree.  0 when they do; 1 with the reason on stderr."""
    lib = _bind(path)

    def moment(n, p, s, out):
        src = (ctypes.c_double * n).from_address(p)
        dst = (ctypes.c_double * n).from_address(out)
        for i in range(n):
            dst[i] = src[i]

    def energy(n, p, s, out):
        src = (ctypes.c_double * n).from_address(p)
        dst = (ctypes.c_double * n).from_address(out)
        for i in range(n):
            dst[i] = 0.5 * src[i] * src[i]

    loops = [_LOOP1(moment), _LOOP1(energy)]
    terms = (_Term * 1)()
    for field, fn in (("moment", loops[0]), ("energy", loops[1])):
        c = _Call(ctypes.cast(fn, ctypes.c_void_p).value, 1)
        c.src[0] = -1
        setattr(terms[0], field, c)
    terms[0].stored = 1
    arrays = [np.array([1.0]), np.array([2.0]), np.array([1.0]), np.array([0.0])]
    md = _Modal(modes=1, panels=2, nterms=1, progress_every=0, omega_n=1.0,
                psi_e=math.inf, dom_lo=-math.inf, dom_hi=math.inf,
                k=_address(arrays[0]), c=_address(arrays[1]), s_mid=_address(arrays[2]),
                pars=_address(arrays[3]), terms=ctypes.addressof(terms))
    tab, keep = _tableau()
    ts = np.linspace(0.0, 4 * np.pi, 9)
    y0 = np.array([1.0, 0.0, 0.0])
    atol = np.full(3, SELFTEST_RTOL)
    ys, sto = np.empty((9, 3)), np.empty(9)
    te, ye, se, tc, yst = (np.empty(64), np.empty((64, 3)), np.empty(64), np.empty(64),
                           np.empty(3))
    io = _Run(tau_end=4 * np.pi, rtol=SELFTEST_RTOL, atol=_address(atol), n_samples=9,
              ts=_address(ts), want_stored=1, ev_cap=64, cr_cap=64, budget=10**7,
              ys=_address(ys), stored_s=_address(sto), te=_address(te), ye=_address(ye),
              stored_e=_address(se), tc=_address(tc), y_stop=_address(yst))
    status = lib.sb_ringdown(ctypes.byref(md), ctypes.byref(tab),
                             *(_address(x) for x in _RULE), _address(y0), 3,
                             ctypes.byref(io), _CALLBACK(lambda tau: 0))
    problems = []
    if status != END or io.n_out != 9:
        problems.append(f"status {status}, {io.n_out} samples")
    else:
        if np.max(np.abs(ys[:, 0] - np.cos(ts))) > SELFTEST_ERROR:
            problems.append("the samples are not cos(tau)")
        if np.max(np.abs(sto - ys[:, 0] ** 2 / 4)) > SELFTEST_ERROR:
            problems.append("the stored energy is not a^2/4")
        found = te[:io.n_ev]
        found = found[found > 1e-9][:3]  # the one at the end may or may not be seen
        if found.size != 3 or np.max(np.abs(found - np.pi * np.arange(1, 4))) > SELFTEST_ERROR:
            problems.append(f"extrema at {found.tolist()}, expected j pi")
    if problems:
        print("; ".join(problems), file=sys.stderr)
        return 1
    return 0


__all__ = ["integrate", "forces", "available", "runs_compiled", "library", "selftest", "Run",
           "MAX_ARGS"]
