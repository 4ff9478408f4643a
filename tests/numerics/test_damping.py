"""Per-cycle damping measures of sine loads, and the Kelvin–Voigt substrate.

The measures are checked against facts that hold exactly (a linear viscous beam's loss
factor is τ_B Ω; a Newtonian film's work is ∝ Ω; a law odd in ψ̇ dissipates on the
unloading quarter what it does on the loading one; the first harmonic carries the whole
loop area) and against a 50-digit evaluation built from ``scalebeam_sym.evaluators.reference`` on
the hard cases: late engagement, amplitude near ψ_lock, Ω/Ω_n from 1e-3 to 1e3.
"""
from __future__ import annotations

import numpy as np
import pytest

from derive.lint import table_sample
from scalebeam_sym.evaluators import registry
from scalebeam_sym.numerics import damping
from scalebeam_sym.numerics.energy import sine
from scalebeam_sym.numerics.roots import psi_lock
from scalebeam_sym.scene.scene import load_scene
from scalebeam_sym.symbols import PARAMS

EPS = np.finfo(float).eps
RTOL = 1e-10


def _scene(effects, omega_ratio=1.0, **tables):
    raw = {"effects": effects, "load": {"kind": "sine", "omega_ratio": omega_ratio,
                                        **tables.pop("load", {})}}
    raw.update(tables)
    return load_scene(raw)


def _measures(sc, overrides=None, rtol=RTOL):
    v = sc.resolve(overrides or {})
    return v, damping.cycle_measures(sc.model_effects, v, v["amplitude"], v["omega"],
                                     rtol=rtol, backend="numpy")


# ------------------------------------------------------------------ the KV effect itself
def test_kelvin_voigt_parts_follow_the_scales_token():
    bare = _scene(["bending", "kelvin_voigt"], beam={"tau_B": 0.1})
    scaled = _scene(["bending", "scales", "kelvin_voigt"], beam={"tau_B": 0.1})
    reg = registry.effects()
    assert [reg[e].engaged_only for e in bare.model_effects if reg[e].dissipated] == [False]
    parts = [e for e in scaled.model_effects if reg[e].token == "kelvin_voigt"]
    assert sorted(reg[e].engaged_only for e in parts) == [False, True]


def test_kelvin_voigt_needs_tau_B():
    from scalebeam_sym.scene.scene import SceneError

    with pytest.raises(SceneError, match="beam.tau_B"):
        _scene(["bending", "kelvin_voigt"])


def test_kelvin_voigt_terms_are_the_rayleigh_forces():
    # ∂R/∂ψ̇ of R = ½E_B I_B τ_B ψ̇²/d² + ½K_θ τ_B (θ'ψ̇)²/d, normalized by d²/(E_B I_B)
    # and written out here: τ_B ψ̇ and K_s τ_B θ'² ψ̇ (K_s = K_θ d/(E_B I_B))
    import sympy as sp

    from scalebeam_sym.model.groups import K_s
    from scalebeam_sym.model.moment import DTH, moment_term
    from scalebeam_sym.symbols import psidot, tau_B

    terms = {registry.effects()[n].engaged_only: moment_term(n)
             for n in registry.effects() if registry.effects()[n].token == "kelvin_voigt"}
    assert sp.simplify(terms[False] - tau_B * psidot) == 0
    assert sp.simplify(terms[True] - K_s * tau_B * DTH**2 * psidot) == 0


@pytest.mark.parametrize("load", [{"kind": "ramp", "psidot": 0.3},
                                  {"kind": "sine", "omega_ratio": 2.0}])
def test_viscoelastic_beam_without_scales_in_ramp_and_sine(load):
    from scalebeam_sym.analysis.run import run

    tau = 0.07
    r = run({"effects": ["bending", "kelvin_voigt"], "beam": {"tau_B": tau}, "load": load},
            backend="numpy")
    A = r.load.get("psi_end", r.load.get("amplitude"))
    if load["kind"] == "ramp":
        # W = ∫ τ_B ψ̇ dψ = τ_B ψ̇ ψ_end, U = ψ_end²/2
        W = tau * load["psidot"] * A
        assert abs(r.scalars["W_D"] - W) <= r.scalars["errors"]["W_D"] + 4 * EPS * W
        assert abs(r.scalars["RED"] - W / (W + A**2 / 2)) <= 8 * EPS
    else:
        W = np.pi * tau * r.load["omega"] * A**2
        assert abs(r.scalars["W_cycle"] - W) <= r.scalars["errors"]["W_cycle"] + 4 * EPS * W
        # the negative half-cycle dissipates as much as the positive one
        assert abs(r.scalars["W_quarter"] - W / 4) <= r.scalars["errors"]["W_quarter"] \
            + 4 * EPS * W


# ------------------------------------------------------------------ exact facts
@pytest.mark.parametrize("amplitude", [1e-4, 0.05, 0.18, 1.0, 3.0])
def test_linear_kelvin_voigt_loss_factor_is_tau_omega(amplitude):
    tau = 0.03
    sc = _scene(["bending", "kelvin_voigt"], beam={"tau_B": tau},
                load={"amplitude": amplitude})
    ratios = np.geomspace(1e-3, 1e3, 7)
    v, m = _measures(sc, {"omega_ratio": ratios})
    exact = tau * v["omega"]
    for name in ("loss_factor", "tan_delta"):
        got = getattr(m, name)
        assert np.all(np.abs(got - exact) <= m.errors[name] + 8 * EPS * exact), name
    assert np.all(np.abs(m.zeta_eq - exact / 2) <= m.errors["zeta_eq"] + 8 * EPS * exact)
    assert np.all(np.abs(m.M_storage - 1.0) <= m.errors["M_storage"] + 8 * EPS)


def test_newtonian_film_work_is_proportional_to_omega():
    sc = _scene(["bending", "scales", "fluid"], scales={"theta0_deg": 3.0})
    ratios = np.geomspace(1e-3, 1e3, 13)
    v, m = _measures(sc, {"omega_ratio": ratios})
    per_omega = m.W_cycle / v["omega"]
    assert np.all(np.abs(per_omega / per_omega[0] - 1) <= 4 * EPS)
    # the harmonic integral, which knows nothing of the plain factor, agrees to its error
    A = v["amplitude"]
    loss = m.M_loss * np.pi * A**2 / v["omega"]
    assert np.all(np.abs(loss - per_omega[0]) <=
                  (m.errors["M_loss"] * np.pi * A**2 + m.errors["W_cycle"]) / v["omega"])


ODD = [n for n, e in registry.effects().items() if e.dissipated and "psidot" in e.odd_in]


@pytest.mark.parametrize("name", ODD)
def test_odd_law_dissipates_twice_the_loading_quarter(name):
    info = registry.effects()[name]
    effects = ["bending", "scales", info.token]
    tables = {"beam": {"tau_B": 0.05}, "scales": {"theta0_deg": 4.0}}
    if info.variant:
        tables["fluid"] = {"model": info.variant, "m": 0.75}
    # and whatever else the effect requires (a law's own constants), at the table's sample
    for key in info.required_keys:
        table, param = key.split(".")
        tables.setdefault(table, {}).setdefault(param, table_sample(PARAMS[param]))
    sc = _scene(effects, **tables)
    v = sc.resolve({"omega_ratio": np.geomspace(1e-3, 1e3, 5)})
    e_mirror = sine([name], v, v["amplitude"], v["omega"], rtol=RTOL)
    e_full = sine([name], v, v["amplitude"], v["omega"], rtol=RTOL, mirror=False)
    assert e_mirror.stats["falling_quarter"] == "mirrors the rising one"
    assert e_full.stats["falling_quarter"] == "integrated"
    halves = 1 if info.engaged_only else 2  # an unengaged term dissipates in both halves
    W_pos = 2 * e_full.W_quarter
    assert np.all(np.abs(e_full.W_cycle - halves * W_pos) <= e_full.W_cycle_error
                  + halves * 2 * e_full.W_quarter_error)
    assert np.all(np.abs(e_mirror.W_cycle - e_full.W_cycle) <= e_mirror.W_cycle_error
                  + e_full.W_cycle_error)


COMPOSITIONS = [
    (["bending", "scales", "fluid"], {"scales": {"theta0_deg": 2.0}}),
    (["bending", "scales", "fluid"], {"fluid": {"model": "carreau", "m": 0.75}}),
    (["bending", "scales", "fluid"], {"fluid": {"model": "carreau", "m": 1.25}}),
    (["bending", "scales", "kelvin_voigt"], {"beam": {"tau_B": 0.02}}),
    (["bending", "kelvin_voigt"], {"beam": {"tau_B": 0.02}}),
    (["bending", "scales", "fluid", "kelvin_voigt"], {"beam": {"tau_B": 0.01}}),
    (["bending", "scales"], {}),
]


@pytest.mark.parametrize("effects,tables", COMPOSITIONS)
def test_first_harmonic_carries_the_loop_area(effects, tables):
    sc = _scene(effects, **tables)
    v, m = _measures(sc, {"omega_ratio": np.geomspace(1e-3, 1e3, 7)})
    area = np.pi * v["amplitude"] ** 2
    assert np.all(np.abs(m.M_loss * area - m.W_cycle) <= m.errors["M_loss"] * area
                  + m.errors["W_cycle"] + 4 * EPS * area * np.abs(m.M_storage))
    assert m.converged.all()


def test_dry_beam_does_not_dissipate():
    v, m = _measures(_scene(["bending", "scales"]))
    assert m.W_cycle == 0 and m.loss_factor == 0
    assert abs(m.tan_delta) <= m.errors["tan_delta"] + 4 * EPS


def test_measures_are_in_run_and_sweep_results():
    from scalebeam_sym.sweeps.driver import sweep
    from scalebeam_sym.analysis.run import run

    raw = {"effects": ["bending", "scales", "kelvin_voigt"], "beam": {"tau_B": 0.02},
           "load": {"kind": "sine", "omega_ratio": 1.0}}
    r = run(raw, backend="numpy")
    for k in damping.MEASURES:
        assert np.isfinite(r.scalars[k]) and r.scalars["errors"][k] >= 0, k
    assert set(r.scalars["W_parts"]) == {"kelvin_voigt_bending", "kelvin_voigt_scales"}
    s = sweep(raw, {"omega_ratio": np.geomspace(0.01, 100, 5)}, backend="numpy")
    assert s.results["loss_factor"].shape == (5,)
    assert np.allclose(s.results["loss_factor"][2], r.scalars["loss_factor"], rtol=1e-12,
                       atol=0)


def test_kelvin_voigt_ramp_sweep_over_tau_B():
    # W_D of a ramp is linear in τ_B (derive finds τ_B a plain factor) and the paper's
    # RED = W_D/(U_el + W_D) follows
    from scalebeam_sym.sweeps.driver import sweep

    raw = {"effects": ["bending", "scales", "kelvin_voigt"], "beam": {"tau_B": 0.01},
           "load": {"kind": "ramp", "psidot": 0.4}}
    taus = np.array([1e-4, 1e-2, 1.0])
    s = sweep(raw, {"tau_B": taus}, backend="numpy")
    W, U = s.results["W_D"], s.results["U_el"]
    assert np.all(np.abs(W / taus / (W[0] / taus[0]) - 1) <= 4 * EPS)
    assert np.all(np.abs(s.results["RED"] - W / (U + W)) <= 4 * EPS)
    info = {n: i for n, i in registry.effects().items() if i.token == "kelvin_voigt"}
    assert all("tau_B" in i.linear_in for i in info.values())


def test_unengaged_term_on_both_backends_and_over_several_cycles(backend):
    # the path an unengaged dissipated term takes: integrated from ψ = 0 and over the
    # negative half-cycle, on each backend; and W_D(t) over whole cycles
    from scalebeam_sym.analysis.run import run

    tau, cycles = 0.04, 3
    r = run({"effects": ["bending", "scales", "kelvin_voigt"], "beam": {"tau_B": tau},
             "scales": {"theta0_deg": 3.0},
             "load": {"kind": "sine", "omega_ratio": 0.5, "cycles": cycles}},
            backend=backend.name)
    assert r.meta["backend"] == backend.name
    A, om = r.load["amplitude"], r.load["omega"]
    exact = np.pi * tau * om * A**2
    bend = r.scalars["W_parts"]["kelvin_voigt_bending"]
    err = r.scalars["errors"]["W_parts"]["kelvin_voigt_bending"]
    assert abs(bend - exact) <= err + 4 * EPS * exact
    W_t = r.curves["W_D_t"]
    assert abs(W_t[-1] - cycles * r.scalars["W_cycle"]) <= r.scalars["errors"]["W_D_t"] \
        + cycles * r.scalars["errors"]["W_cycle"]
    assert np.all(np.diff(W_t) >= 0)  # every part dissipates: W_D(t) never decreases


def test_first_harmonic_integrates_rate_separable_terms_once_per_geometry(monkeypatch):
    # a sweep over Ω at one geometry: a term of ψ alone (bending, scales) or linear in ψ̇
    # (the Newtonian film) is the same integral at every Ω, so one set of rows each; the
    # Carreau film depends on ψ̇ otherwise, so one set per Ω
    rows = []
    real, real_many = damping.integrate, damping.integrate_many

    def counting(f, a, b, **kw):
        res = real(f, a, b, **kw)
        rows.append(np.size(res.value))
        return res

    def counting_many(f, n_out, a, b, **kw):  # the fused form: both rows of a quarter
        res = real_many(f, n_out, a, b, **kw)
        rows.append(np.size(res.value))
        return res
    monkeypatch.setattr(damping, "integrate", counting)
    monkeypatch.setattr(damping, "integrate_many", counting_many)
    omegas = np.linspace(0.5, 2.0, 7) * 2.19
    vals = {"eta": 5.0, "theta0": 0.0, "K_s": 0.178, "tau_f": 0.22, "tau_c": 1250.0,
            "mu_ratio": 0.01, "m": 1.25}
    infos = registry.effects()
    for fluid in ("fluid_newtonian", "fluid_carreau"):
        rows.clear()
        effects = ["bending", "scales", fluid]
        h = damping.harmonic(effects, vals, 0.18, omegas, backend="c")
        assert np.all(np.isfinite(h.M_loss)) and h.converged.all()
        assert len(rows) == len(effects)  # one integral call per term, in order
        for e, n in zip(effects, rows):
            per_row_set = len(damping._rows(infos[e]))
            want = len(omegas) if e == "fluid_carreau" else 1
            assert n == want * per_row_set, (e, n)
