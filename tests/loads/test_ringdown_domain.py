"""A term's domain in ψ is part of the model: the terms that use the scales' kinematics
are defined for |ψ| < ψ_lock only (found by derive from the term), and a free vibration
that swings to the bound of an active term stops there with a flagged result and a note,
instead of integrating outside the domain."""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

import scalebeam_sym as sb
from samples import sample_values
from scalebeam_sym.evaluators import registry
from scalebeam_sym.evaluators.backends import get_backend
from scalebeam_sym.loads import ringdown
from scalebeam_sym.scene.scene import Scene


@pytest.mark.parametrize("info", registry.effects().values(), ids=lambda i: i.name)
def test_the_declared_domain_is_where_the_generated_term_is_finite(info):
    # independent of how derive found it: the NumPy term itself, just inside and just
    # beyond the lock (where asin of the lock argument has no real value)
    be = get_backend("numpy")
    v = sample_values()
    lock = sb.psi_lock(v["eta"])
    at = lambda p: np.asarray(registry.call(be, info.moment, v, psi=p, psidot=1.0),  # noqa: E731
                              float)
    with np.errstate(all="ignore"):
        inside = at(np.array([-0.999 * lock, 0.999 * lock]))
        beyond = at(np.array([-1.001 * lock, 1.001 * lock]))
    assert np.all(np.isfinite(inside)), info.name
    assert bool(info.bounded_by_lock) == (not np.all(np.isfinite(beyond))), info.name


SCENE = sb.Scene.load("free").replace(**{"load.periods": 3})


@pytest.fixture
def unbounded_film(monkeypatch):
    """The scene's dissipated terms acting on both sides of zero (as a term of the
    kinematics that is not engaged would): the swing to ψ ≈ −0.35, which the soft side
    reaches, passes −ψ_lock ≈ −0.20, where they are not defined."""
    infos = [dataclasses.replace(i, engaged_only=False) if i.dissipated else i
             for i in SCENE.infos]
    assert any(i.bounded_by_lock and not i.engaged_only for i in infos)
    monkeypatch.setattr(Scene, "infos", property(lambda self: infos))


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_a_swing_past_the_lock_stops_there_flagged(unbounded_film, backend):
    v = SCENE.resolve()
    lock = float(v["psi_lock"])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning of a term beyond its domain
        rd = ringdown.ring_down(SCENE, v, backend)
    assert not ringdown.integrated(rd)
    assert "stopped at t =" in rd.status and f"psi_lock = {lock:.6g} rad" in rd.status
    assert np.all(np.isfinite(rd.psi_mid)) and rd.psi_mid.min() >= -lock
    assert rd.t[-1] < 3 * float(v["T_n"])  # stopped before the end of the run
    r = sb.run(SCENE, backend=backend)
    assert r.scalars["converged"] is False
    assert any("stopped at t =" in n and "psi_lock" in n for n in r.notes)


def test_without_the_stop_the_run_goes_past_the_lock(unbounded_film, monkeypatch):
    # the tamper check: the run above stops because of the domain's event
    monkeypatch.setattr(ringdown, "_domain_event", lambda model: None)
    v = SCENE.resolve()
    rd = ringdown.ring_down(SCENE, v, "c")
    assert "stopped at t =" not in rd.status
    # the integrator grinds to a halt at the bound, where θ' is infinite, or runs past it
    assert not ringdown.integrated(rd) or rd.psi_mid.min() < -float(v["psi_lock"])


def test_the_built_in_free_scene_swings_past_minus_lock_where_nothing_needs_it():
    # its terms of the kinematics act on the engaged side only: the soft side's swing
    # beyond -psi_lock is inside every active term's domain
    r = sb.run(SCENE)
    v = SCENE.resolve()
    assert r.scalars["converged"] is True
    assert np.min(r.curves["psi_mid"]) < -float(v["psi_lock"])


@pytest.mark.slow  # a model copy derived, its library compiled: about 20 s
def test_a_torsion_spring_acting_on_both_sides_is_flagged_not_integrated_past_the_lock(
        tmp_path):
    # the model change of the recipe (a stored term with a new constant), made to act on
    # both sides of zero: the soft side's swing past -psi_lock leaves its domain
    from model_overlay import torsion_spring

    ov = torsion_spring(tmp_path, engaged="False")
    proc = ov.derive()
    assert proc.returncode == 0, proc.stderr[-3000:]
    man = ov.manifest()
    torsion = next(e for e in man["model"]["effects"] if e["name"] == "planted_torsion")
    assert torsion["bounded_by_lock"] is True and torsion["engaged_only"] is False
    out = ov.run_json('''
        import json, warnings
        import scalebeam_sym as sb
        warnings.simplefilter("error")
        s = sb.load_scene({"effects": ["bending", "scales", "planted_torsion"],
                           "load": {"kind": "free", "amplitude": 0.15, "periods": 3}})
        r = sb.run(s)
        print(json.dumps({"converged": r.scalars["converged"], "notes": r.notes,
                          "psi_min": float(min(r.curves["psi_mid"])),
                          "lock": float(s.resolve()["psi_lock"])}))
        ''')
    assert out["converged"] is False
    assert any("stopped at t =" in n and "planted_torsion" in n for n in out["notes"])
    assert out["psi_min"] >= -out["lock"]
