"""run(): composition per effect, engagement, ramp and sine results, field presence."""
import json
import math

import numpy as np
import pytest

from scalebeam_sym.evaluators import registry
from scalebeam_sym.evaluators.backends import get_backend
from scalebeam_sym.scene.scene import load_scene
from scalebeam_sym.analysis.run import run


def _boom(*_a, **_k):
    raise AssertionError("an effect that was not called got evaluated")


@pytest.mark.parametrize("scene,forbidden", [
    ({"fluid": {"model": "newtonian"}}, ["Mbar_fluid_carreau", "viscosity_ratio_carreau",
                                          "Mbar_total_carreau", "state_carreau"]),
    ({"fluid": {"model": "carreau", "m": 0.75}}, ["Mbar_fluid_newtonian",
                                                   "Mbar_total_newtonian"]),
    ({"effects": ["bending", "scales"]}, ["Mbar_fluid_newtonian", "Mbar_fluid_carreau"]),
    ({"effects": ["bending"]}, ["Mbar_scales", "U_scales", "Mbar_fluid_newtonian",
                                "Mbar_fluid_carreau", "theta"]),
])
@pytest.mark.parametrize("load", [{"kind": "ramp"}, {"kind": "sine", "omega_ratio": 1.0}])
def test_effects_not_called_are_never_evaluated(monkeypatch, backend, scene, forbidden, load):
    for name in forbidden:
        monkeypatch.setattr(backend, name, _boom)
    res = run({**scene, "load": load, "output": {"points": 20}}, backend=backend.name)
    assert res.scalars["converged"] and res.meta["backend"] == backend.name


def test_ramp_fields_and_parts():
    r = run(None)
    d = r.to_dict()
    for k in ("effects", "load", "assumptions", "parameters", "psi", "Mbar", "U_el", "W_D",
              "RED", "beta", "psi_engage", "error_estimate"):
        assert k in d
    np.testing.assert_allclose(r.Mbar, r.Mbar_bending + r.Mbar_scales + r.Mbar_fluid,
                               rtol=1e-15)
    np.testing.assert_array_equal(r.Mbar_bending, r.psi)
    assert r.error_estimate <= 1e-10 and r.converged
    assert d["parameters"]["tau_f"]["source"] == "derived"
    assert d["parameters"]["mu0"]["source"] == "default"


def test_keys_of_uncalled_effects_are_absent():
    d = run({"effects": ["bending", "scales"]}).to_dict()
    for k in ("W_D", "RED", "beta", "Mbar_fluid", "tau_f", "mu0"):
        assert k not in d and k not in d["parameters"]
    d = run({"effects": ["bending"], "load": {"kind": "ramp", "psi_end": 0.1}}).to_dict()
    assert "Mbar_scales" not in d and "psi_engage" not in d and "K_s" not in d["parameters"]
    assert d["U_el"] == pytest.approx(0.005, rel=1e-15)
    d = run({"load": {"kind": "sine", "omega_ratio": 1.0}, "effects": ["bending", "scales"]}
            ).to_dict()
    assert "RED_quarter" not in d and "W_D_t" not in d and "t_over_Tn" in d


def test_carreau_with_m_equal_1_is_newtonian():
    a = run({"fluid": {"model": "carreau", "m": 1.0}})
    b = run(None)
    np.testing.assert_allclose(a.Mbar, b.Mbar, rtol=1e-14)
    assert a.RED == pytest.approx(b.RED, rel=1e-12)


def test_scales_that_never_engage_give_zero_dissipation_and_a_note():
    r = run({"scales": {"theta0_deg": 80.0}})
    assert r.W_D == 0.0 and r.RED == 0.0 and r.psi_engage is None
    assert any("never engage" in n for n in r.notes)
    np.testing.assert_array_equal(r.Mbar, r.psi)  # bending only, exactly
    assert r.to_dict()["beta"] is None


def test_engagement_starts_at_psi_e():
    raw = {"scales": {"theta0_deg": 30.0}, "output": {"points": 400}}
    r = run(raw)
    be = get_backend()
    on = r.psi >= r.psi_engage
    assert np.all(r.Mbar_fluid[~on] == 0) and np.all(r.Mbar_fluid[on][1:] > 0)
    theta = registry.call(be, "theta", load_scene(raw).resolve(), psi=r.psi_engage)
    assert float(theta) == pytest.approx(math.radians(30), rel=1e-14)


def test_sine_whole_cycles_and_disengaged_half():
    r = run({"load": {"kind": "sine", "omega_ratio": 2.0, "cycles": 2},
             "output": {"points": 801}})
    neg = r.psi < 0
    np.testing.assert_array_equal(r.Mbar[neg], r.psi[neg])  # M̄ = ψ exactly for ψ < 0
    assert r.t_over_Tn[-1] == pytest.approx(2 / 2.0)  # two periods of Ω = 2Ω_n
    # dissipation accumulates, never decreases (positive on unloading too)
    assert np.all(np.diff(r.W_D_t) >= 0)
    assert r.W_D_t[-1] == pytest.approx(2 * r.W_cycle, rel=1e-10)
    i = 100  # t = T/4 of the first cycle on this grid (801 points over 2 periods)
    assert r.t[i] == pytest.approx(r.load["period"] / 4)
    assert r.W_D_t[i] == pytest.approx(r.W_quarter, rel=1e-10)
    assert r.RED_quarter == pytest.approx(r.W_quarter / (r.U_el + r.W_quarter), rel=1e-14)
    assert r.RED_cycle == pytest.approx(r.W_cycle / (r.U_el + r.W_cycle), rel=1e-14)
    assert any("RED_cycle" in a for a in r.assumptions)


def test_sine_with_late_engagement():
    r = run({"scales": {"theta0_deg": 40.0}, "load": {"kind": "sine", "omega_ratio": 1.0},
             "output": {"points": 401}})
    assert 0 < r.t_engage < r.load["period"] / 4
    assert r.W_D_t[-1] == pytest.approx(r.W_cycle, rel=1e-10)
    assert r.converged


def test_c_backend_agrees(backend):
    a = run(None, backend=backend.name)
    b = run(None)
    np.testing.assert_allclose(a.Mbar, b.Mbar, rtol=1e-13)
    assert a.RED == pytest.approx(b.RED, rel=1e-12)


@pytest.mark.parametrize("cycles,points", [(5, 3), (3, 4), (4, 2), (2, 1001)])
def test_dissipation_history_for_sparse_and_dense_sampling(cycles, points):
    r = run({"scales": {"theta0_deg": 10.0},
             "load": {"kind": "sine", "omega_ratio": 1.5, "cycles": cycles},
             "output": {"points": points}})
    assert r.W_D_t[-1] == pytest.approx(cycles * r.W_cycle, rel=1e-10)
    assert np.all(np.diff(r.W_D_t) >= 0)


def test_a_builtin_run_never_imports_sympy():
    """The numeric path reads the manifest, not the symbolic model: SymPy stays unloaded
    (it loads only to derive, or for a law written in a scene that is not cached yet)."""
    import subprocess
    import sys

    code = ("import sys, json\n"
            "from scalebeam_sym.analysis.run import run\n"
            "from scalebeam_sym.sweeps.driver import sweep\n"
            "r = run(); s = run('sine'); w = sweep(None, {'delta_L': [1e-4, 5.5e-4, 1e-3]})\n"
            "print(json.dumps({'sympy': 'sympy' in sys.modules, 'RED': r.scalars['RED']}))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.splitlines()[-1])
    assert out["sympy"] is False and 0 < out["RED"] < 1
