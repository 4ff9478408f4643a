"""Extreme values inside the accepted ranges: every result is finite, or flagged.

Each numeric scene key is set to both ends of its valid range, one at a time, from the
built-in scene (ramp and sine, Newtonian and Carreau film).  The promise checked is
that of docs/reliability.md: a result is either finite with ``converged: true``, or ``converged: false`` with
a note saying why, or a one-line :class:`UserError` naming the cause; never a NaN, an
infinity or a null reported as converged.  The only nulls allowed in a converged result
are the documented ones, each with its note: ``psi_engage`` where the scales never engage
and ``beta`` where W_D = 0.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from scalebeam_sym.analysis import run as simulate
from scalebeam_sym.errors import ModelDomainError, UserError
from scalebeam_sym.numerics.roots import psi_lock
from scalebeam_sym.sweeps.driver import sweep
from scalebeam_sym.scene.scene import KEYS, NUMERIC_KEYS

#: keys whose range is set relative to ψ_lock (their scene range is open above)
_END_KEYS = ("load.psi_end", "load.amplitude")
#: the documented nulls of a converged result, and a word of the note that explains each
_NULLS = {"psi_engage": "never engage", "beta": "beta"}


def _ends(path: str) -> list[float]:
    """Both ends of the key's valid range (the end itself where it is closed, the nearest
    valid float inside where it is open: 1e-300 above an open 0)."""
    k = KEYS[path]
    if path in _END_KEYS:
        pl = psi_lock(5.0)
        # subnormal and tiny ends, and 1e-13 of ψ_lock below it (the limit the error
        # message states); one ulp below ψ_lock is its own test below
        return [5e-324, 1e-300, (1 - 1e-13) * pl]
    out = []
    if math.isfinite(k.lower):
        out.append(k.lower if not k.lower_open else
                   (1e-300 if k.lower == 0 else float(np.nextafter(k.lower, math.inf))))
    if math.isfinite(k.upper):
        out.append(k.upper if not k.upper_open else float(np.nextafter(k.upper, -math.inf)))
    return out


def _scene(load: str, fluid: str) -> dict:
    fl = {"model": fluid, **({"m": 1.25} if fluid == "carreau" else {})}
    ld = {"kind": load, **({"omega_ratio": 0.5} if load == "sine" else {})}
    return {"effects": ["bending", "scales", "fluid"], "fluid": fl, "load": ld}


def _applies(path: str, load: str, fluid: str) -> bool:
    name = path.partition(".")[2]
    if load == "ramp" and name in ("omega_ratio", "amplitude"):
        return False
    if load == "sine" and name in ("psi_end", "psidot"):
        return False
    return not (fluid == "newtonian" and name in ("mu_inf", "Lambda", "m"))


CASES = [(path, x, load, fluid) for load in ("ramp", "sine")
         for fluid in ("newtonian", "carreau") for path in NUMERIC_KEYS
         if _applies(path, load, fluid) for x in _ends(path)]


def _numbers(tree, prefix=""):
    """(dotted name, value) of every leaf of the scalars."""
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _numbers(v, f"{prefix}{k}.")
    else:
        yield prefix[:-1], tree


def _assert_one_line(err: UserError) -> None:
    msg = str(err)
    assert msg and "\n" not in msg, f"not one line: {msg!r}"


def _check_result(r) -> None:
    s = r.scalars
    notes = " ".join(r.notes)
    bad = [(k, v) for k, v in _numbers(s) if v is None or
           (isinstance(v, float) and not math.isfinite(v))]
    curves = [k for k, c in r.curves.items() if not np.all(np.isfinite(c))]
    if s["converged"]:
        assert not curves, f"non-finite curves {curves} in a converged result"
        for k, v in bad:
            word = _NULLS.get(k.rpartition(".")[2])
            assert v is None and word is not None and word in notes, (
                f"{k} = {v!r} in a converged result (notes: {notes!r})")
    else:
        assert "did not meet rtol" in notes, f"flagged without a note: {notes!r}"


#: a sine whose amplitude sits at the top of its band integrates next to locking, the
#: costliest of these cases (seconds each): in the full run only
_COSTLY = {"load.amplitude"}
_PARAMS = [pytest.param(*c, marks=[pytest.mark.slow] if c[0] in _COSTLY and c[2] == "sine"
                        else []) for c in CASES]


@pytest.mark.parametrize("path,x,load,fluid", _PARAMS,
                         ids=[f"{l}-{f}-{p.partition('.')[2]}={x:g}" for p, x, l, f in CASES])
def test_every_key_at_both_ends_is_finite_or_flagged(path, x, load, fluid):
    r = _run_at(_scene(load, fluid), path, x)
    if r is not None:
        _check_result(r)


def _run_at(scene: dict, path: str, x: float):
    """The run of ``scene`` with ``path`` = x, or None when it is refused in one line."""
    table, _, name = path.partition(".")
    scene.setdefault(table, {})[name] = x
    try:
        return simulate.run(scene, backend="numpy")
    except UserError as e:
        _assert_one_line(e)
        return None


@pytest.mark.parametrize("load", ("ramp", "sine"))
@pytest.mark.parametrize("fluid", ("newtonian", "carreau"))
def test_sweep_over_each_range_is_finite_or_flagged(load, fluid):
    # one sweep per key over both ends of its range: each result array finite wherever
    # the point is converged (a flagged point may carry its NaN; a note counts them)
    sc = _scene(load, fluid)
    checked = 0
    for path in NUMERIC_KEYS:
        if not _applies(path, load, fluid) or path in _END_KEYS:
            continue
        try:
            res = sweep(sc, {path.partition(".")[2]: _ends(path)}, backend="numpy")
        except UserError as e:
            _assert_one_line(e)
            continue
        conv = res.results.get("converged", np.ones(res.shape, bool))
        for k, v in res.results.items():
            if k in ("converged", "psi_engage", "beta"):
                continue
            v = np.asarray(v, float)
            assert np.all(np.isfinite(v) | ~conv), f"{path}: {k} = {v} with converged {conv}"
        if not conv.all():
            assert any("did not meet rtol" in n for n in res.notes)
        checked += 1
    assert checked >= 10  # most keys sweep (the others are one-line errors, checked above)


@pytest.mark.slow
@pytest.mark.parametrize("key", ("psi_end", "amplitude"))
@pytest.mark.parametrize("fluid", ("newtonian", "carreau"))
def test_one_ulp_below_the_lock_is_an_error_naming_it(key, fluid, backend):
    # float64 cannot resolve 1 − ψ/ψ_lock = 1e-16.  Where the integrand is not finite at
    # the end nodes (NumPy) that is a one-line error naming psi_lock; where the evaluator
    # stays finite (C) the result is flagged with its huge estimate.  Never a null, an
    # infinity or a NaN reported as converged.
    load = "ramp" if key == "psi_end" else "sine"
    sc = _scene(load, fluid)
    sc["load"][key] = float(np.nextafter(psi_lock(5.0), 0.0))
    try:
        r = simulate.run(sc, backend=backend.name)
    except ModelDomainError as e:
        assert "within rounding of psi_lock" in str(e)
        _assert_one_line(e)
        return
    # finite evaluators there (which backend depends on the last ulp of ψ_lock): flagged
    _check_result(r)
    assert not r.scalars["converged"]


@pytest.mark.parametrize("load", ("ramp", "sine"))
def test_strongest_carreau_thickening_is_finite_or_an_overflow_error(load):
    # m = 10 with Λ, μ0, α_L and ψ̇ at their maxima and E_B, δ_L at their minima: W_D
    # reaches ~1e265, inside float64; a larger one must be an error saying "overflow"
    sc = _scene(load, "carreau")
    sc["fluid"].update(m=10.0, Lambda=KEYS["fluid.Lambda"].upper, mu0=1e15, mu_inf=1e13,
                       alpha_L=1e3, delta_L=1e-12)
    sc["beam"] = {"E_B": 1e-3}
    sc["load"].update({"psidot": 1e6} if load == "ramp" else {"omega_ratio": 1e6})
    try:
        r = simulate.run(sc, backend="numpy")
    except ModelDomainError as e:
        assert "overflow" in str(e)
        _assert_one_line(e)
        return
    _check_result(r)
    W = r.scalars["W_D" if load == "ramp" else "W_cycle"]
    assert math.isfinite(W) and W > 1e200


def test_negative_dissipation_is_an_error_not_a_converged_number():
    # μ∞ > μ0 with m > 1: the Carreau viscosity turns negative at high rates and the
    # integral is negative; that is no dissipation, so a one-line error
    sc = _scene("ramp", "carreau")
    sc["fluid"].update(mu0=1e-6)
    with pytest.raises(ModelDomainError, match="negative") as exc:
        simulate.run(sc, backend="numpy")
    _assert_one_line(exc.value)


# ----------------------------------------------------------------------------- free load
def _applies_free(path: str) -> bool:
    name = path.partition(".")[2]
    return (path.partition(".")[0] != "load" or name == "amplitude") and \
        name not in ("mu_inf", "Lambda", "m")


FREE_CASES = [(path, x) for path in NUMERIC_KEYS if _applies_free(path) for x in _ends(path)]


@pytest.mark.slow
@pytest.mark.parametrize("path,x", FREE_CASES,
                         ids=[f"free-{p.partition('.')[2]}={x:g}" for p, x in FREE_CASES])
def test_a_free_vibration_at_both_ends_of_every_key_is_finite_flagged_or_refused(path, x,
                                                                                monkeypatch):
    """As above, for a ring-down of two periods: a converged result holds only finite
    numbers, or nulls a note names; one that is not converged says why; or one line.
    The ring-down's budget is cut to 1e5 evaluations (two periods of the built-in scene
    take about 3e3): an extreme that makes the run stiff is then a one-line stop in
    seconds rather than at the 15-minute budget."""
    from scalebeam_sym.loads import ringdown

    monkeypatch.setattr(ringdown, "MAX_RHS_EVALUATIONS", 1e5)
    r = _run_at({"effects": ["bending", "scales", "fluid"], "fluid": {"model": "newtonian"},
                 "load": {"kind": "free", "periods": 2}}, path, x)
    if r is None:
        return
    notes = " ".join(r.notes)
    d = r.to_dict()
    bad = [k for k, v in _numbers({k: d[k] for k in r.scalars if k in d})
           if v is None or (isinstance(v, float) and not math.isfinite(v))]
    if r.scalars["converged"]:
        curves = [k for k, c in r.curves.items() if not np.all(np.isfinite(c))]
        assert not curves, f"non-finite curves {curves} in a converged result"
        for k in bad:
            assert k.rpartition(".")[2] in _NULLS or k in notes, (k, notes)
    else:
        assert notes, "flagged without a note"
