"""A model change flows through by itself: docs/changing-the-model.md, end to end.

Each test changes the symbolic model in a temporary copy (tests/model_overlay.py) exactly
as that page says (a rheology: rheology.py + effects.py; an energy term: energies.py +
effects.py + a symbols.py row; a kinematic relation: kinematics.py + a symbols.py row),
runs ``python -m derive`` into the copy, and runs a ramp, a sine and a sweep scene on the
changed model with both backends.  Every dissipated work is compared with the 50-digit
reference of the *changed, unrewritten* model (scalebeam_sym.evaluators.reference, in the copy): the
true error must lie within the reported error estimate (which must itself meet rtol).
"""
from __future__ import annotations

import math

import pytest

from model_overlay import ROOT, Overlay, torsion_spring

pytestmark = pytest.mark.slow

EPS = 2.220446049250313e-16

#: run in the copy: every scene on both backends against the changed model's reference
CHECK = '''
import json
import numpy as np
from scalebeam_sym.evaluators import reference as R
from scalebeam_sym.sweeps.driver import sweep
from scalebeam_sym.scene.scene import load_scene
from scalebeam_sym.analysis.run import run

SCENES = {scenes!r}
SWEEP = {sweep!r}


def refs_of(sc, v):
    out = {{}}
    for info in sc.infos:
        if not info.dissipated:
            continue
        if sc.load == "ramp":
            w = R.ramp_work_reference(info.name, {{**v, "psidot": v.get("psidot", 1.0)}},
                                      v["psi_end"], engaged_only=info.engaged_only)
        else:
            w = R.sine_work_reference(info.name, v, v["amplitude"], v["omega"],
                                      engaged_only=info.engaged_only)[1]
        out[info.label] = float(w)
    return out


out = {{"scenes": {{}}}}
for label, raw in SCENES.items():
    sc = load_scene(raw)
    v = sc.resolve()
    runs = {{}}
    for b in ("numpy", "c"):
        r = run(sc, backend=b)
        runs[b] = {{"parts": r.scalars["W_D_parts"], "errors": r.scalars["errors"]["W_D_parts"],
                   "converged": r.scalars["converged"], "backend": r.meta["backend"],
                   "U_el": r.scalars["U_el"], "psi_engage": r.scalars.get("psi_engage")}}
    out["scenes"][label] = {{"ref": refs_of(sc, v), "runs": runs,
                            "model_effects": list(sc.model_effects),
                            "psi_engage_ref": (float(R.psi_engage_reference(v, v["theta0"]))
                                               if sc.engages else None)}}
raw, key, values = SWEEP
sc = load_scene(raw)
res = sweep(sc, {{key: values}}, backend="c")
refs = []
for x in values:
    one = load_scene({{**raw, **{{t: {{**raw.get(t, {{}}), k: x}} for t, k in
                                 [tuple(key.split("."))]}}}})
    refs.append(sum(refs_of(one, one.resolve()).values()))
W = res.results["W_D" if sc.load == "ramp" else "W_cycle"]
err = res.results["W_D_error" if sc.load == "ramp" else "RED_cycle_error"]
out["sweep"] = {{"W": [float(w) for w in W], "ref": refs,
                "converged": bool(np.all(res.results["converged"])),
                "W_error": [float(e) for e in res.results.get("W_D_error", W * 0)]}}
out["default_effects"] = list(load_scene(None).model_effects)
print(json.dumps(out))
'''


def _assert_within_estimate(got: float, err: float, ref: float, rtol: float = 1e-10):
    """The true error within the reported estimate (plus rounding of the sum), and the
    estimate within the tolerance asked."""
    assert math.isfinite(got) and math.isfinite(err)
    assert abs(got - ref) <= err + 8 * EPS * abs(ref), (got, ref, err)
    assert err <= rtol * abs(ref) + 1e-300, (err, ref)


def _check_results(out: dict, new_part: str):
    for label, sc in out["scenes"].items():
        assert new_part in sc["ref"], (label, sc["ref"])
        for b, r in sc["runs"].items():
            assert r["backend"] == b, f"{label}: ran {r['backend']}, asked {b}"
            assert r["converged"], label
            for part, ref in sc["ref"].items():
                _assert_within_estimate(r["parts"][part], r["errors"][part], ref)
            if sc["psi_engage_ref"] is not None and r["psi_engage"] is not None:
                assert r["psi_engage"] == pytest.approx(sc["psi_engage_ref"], rel=1e-13,
                                                        abs=1e-15)
        # both backends agree with each other far below the tolerance
        a, c = sc["runs"]["numpy"]["parts"], sc["runs"]["c"]["parts"]
        for part in a:
            assert a[part] == pytest.approx(c[part], rel=1e-12)
    sw = out["sweep"]
    assert sw["converged"]
    for w, e, ref in zip(sw["W"], sw["W_error"], sw["ref"]):
        assert abs(w - ref) <= max(e, 1e-10 * abs(ref)) + 8 * EPS * abs(ref), (w, ref, e)


def _derived(ov: Overlay):
    proc = ov.derive()
    assert proc.returncode == 0, proc.stderr[-3000:]
    check = ov.derive(check=True)
    assert check.returncode == 0 and "fresh" in check.stdout, check.stdout + check.stderr
    return ov.manifest()


def _effect(manifest: dict, name: str) -> dict:
    return next(e for e in manifest["model"]["effects"] if e["name"] == name)


def test_a_new_rheology_is_rheology_plus_effects(tmp_path):
    """A power-law film, μ = μ0 (Λ|γ̇|)^(m−1), singular at zero shear rate for m < 1."""
    ov = Overlay(tmp_path)
    ov.append("scalebeam_sym/model/rheology.py", '''
        def power_law_viscosity(rdot):
            """μ = μ0 (Λ |γ̇|)^(m−1), γ̇ = ṙ/h: shear thinning for m < 1 (infinite at rest)."""
            return mu0 * (Lambda * sp.Abs(rdot) / h) ** (m - 1)


        VISCOSITY_LAWS["power"] = power_law_viscosity
        ''')
    ov.add_effect('''_film("power", _FILM_PARAMS + ("Lambda", "m"), ("tau_f", "tau_c"),
                           "Couette drag of a power-law film", required_keys=("fluid.m",))''')
    man = _derived(ov)
    e = _effect(man, "fluid_power")
    assert e["token"] == "fluid" and e["variant"] == "power" and e["kind"] == "dissipated"
    assert e["odd_in"] == ["psidot"] and e["default"] is False
    film = {"model": "power", "m": 0.6}
    out = ov.run_json(CHECK.format(scenes={
        "ramp": {"fluid": film},
        "ramp_theta0": {"fluid": film, "scales": {"theta0_deg": 20.0}},
        "sine": {"fluid": film, "load": {"kind": "sine", "omega_ratio": 1.0}},
    }, sweep=({"fluid": film}, "fluid.delta_L", [1e-4, 2e-4, 1e-3])))
    _check_results(out, "fluid")
    assert out["default_effects"] == ["bending", "scales", "fluid_newtonian"]
    # the term is finite where the law is singular (zero shear rate): at ψ = 0 and ψ̇ = 0
    lim = ov.run_json('''
        import json
        from scalebeam_sym.evaluators.backends import get_backend
        from scalebeam_sym.evaluators.registry import call
        v = dict(eta=5.0, tau_f=0.22, tau_c=1250.0, m=0.6)
        out = {}
        for b in ("numpy", "c"):
            be = get_backend(b, fallback=False)
            out[b] = [float(call(be, "Mbar_fluid_power", v, psi=p, psidot=r))
                      for p, r in ((0.0, 1.0), (0.1, 0.0), (0.0, 0.0), (1e-300, 1e-300),
                                   (0.1, -1.0), (0.1, 1.0))]
        print(json.dumps(out))
        ''')
    for b, vals in lim.items():
        assert vals[:3] == [0.0, 0.0, 0.0], (b, vals)
        assert all(math.isfinite(x) for x in vals), (b, vals)
        assert vals[4] == -vals[5] and vals[5] > 0, (b, vals)


def test_an_energy_term_is_energies_plus_effects_plus_symbols(tmp_path):
    """Regularized Coulomb friction at the scale contact, F = b f_c tanh(ṙ/v_s): a
    dissipated effect with two new constants, not part of the default composition."""
    ov = Overlay(tmp_path)
    ov.add_param('''Param("f_c", "f_c", "contact friction force per width and length", "N/m^2",
                          0.0, INF, default=20.0, table="scales")''', dims="(1, -1, -2)")
    ov.add_param('''Param("v_s", "v_s", "friction regularization speed", "m/s", 0.0, INF,
                          default=5e-3, table="scales")''', dims="(0, 1, -1)")
    ov.append("scalebeam_sym/model/energies.py", '''
        def contact_friction() -> sp.Expr:
            """Work of a regularized Coulomb friction at the contact, (1/d)∫ b f_c tanh(ṙ/v_s) dr."""
            from ..symbols import f_c, v_s

            v = sliding_velocity()
            dr_dpsi = sp.diff(l * rbar, psi)
            integrand = (b * f_c * sp.tanh(v / v_s) * dr_dpsi).subs(psi, _s)
            return sp.Integral(integrand, (_s, psi_e, psi)) / d
        ''')
    ov.add_effect('''Effect("friction", energies.contact_friction, "dissipated", True,
                           ("f_c", "v_s", "E_B", "H", "d"), (), ("scales",),
                           "regularized Coulomb friction at the scale contact")''')
    man = _derived(ov)
    e = _effect(man, "friction")
    assert {"f_c", "v_s"} <= set(e["params"]) and e["odd_in"] == ["psidot"]
    dry = ["bending", "scales", "friction"]
    both = ["bending", "scales", "fluid", "friction"]
    out = ov.run_json(CHECK.format(scenes={
        "ramp": {"effects": dry},
        "ramp_film": {"effects": both, "scales": {"theta0_deg": 10.0}},
        "sine": {"effects": both, "load": {"kind": "sine", "omega_ratio": 0.5}},
    }, sweep=({"effects": dry}, "scales.v_s", [1e-3, 5e-3, 2e-2])))
    _check_results(out, "friction")
    # a new effect joins a scene only when the scene names it
    assert out["default_effects"] == ["bending", "scales", "fluid_newtonian"]


def test_a_kinematic_relation_with_a_new_parameter_reaches_every_caller(tmp_path):
    """θ(ψ) = asin(ηψcos(ψ/2)) − ψ/2 + θ_r: a rest inclination θ(0) = θ_r ≠ 0, a new
    parameter every kinematic function (and so every caller) must take."""
    ov = Overlay(tmp_path)
    ov.add_param('''Param("theta_r", r"\\theta_r", "rest inclination of the scales", "rad",
                          -0.5, 0.5, lower_open=False, upper_open=False, default=0.02,
                          table="scales")''', dims="(0, 0, 0)")
    ov.replace("scalebeam_sym/model/kinematics.py", "from ..symbols import d, eta, l, psi",
               "from ..symbols import d, eta, l, psi, theta_r")
    ov.replace("scalebeam_sym/model/kinematics.py",
               "theta = sp.asin(lock_argument) - psi / 2",
               "theta = sp.asin(lock_argument) - psi / 2 + theta_r")
    man = _derived(ov)
    fns = {f["name"]: f for f in man["functions"]}
    for name in ("theta", "kinematics", "drbar_dpsi", "Mbar_scales", "Mbar_fluid_carreau"):
        assert "theta_r" in fns[name]["args"], (name, fns[name]["args"])
    assert man["model"]["kinematics"]["theta_at_zero_is_zero"] is False
    carreau = {"model": "carreau", "m": 0.75}
    out = ov.run_json(CHECK.format(scenes={
        "ramp": {"scales": {"theta0_deg": 8.0}},
        "ramp_carreau": {"scales": {"theta0_deg": 8.0}, "fluid": carreau},
        "sine": {"scales": {"theta0_deg": 8.0}, "fluid": carreau,
                 "load": {"kind": "sine", "omega_ratio": 1.0}},
    }, sweep=({"scales": {"theta0_deg": 8.0}}, "scales.theta_r", [0.0, 0.02, 0.1])))
    _check_results(out, "fluid")
    # θ0 below the computed θ(0) is refused with the reason, not integrated off the path
    msg = ov.run_json('''
        import json
        from scalebeam_sym.errors import UserError
        from scalebeam_sym.scene.scene import load_scene
        try:
            load_scene({"scales": {"theta0_deg": 0.5}})
            from scalebeam_sym.analysis.run import run
            run({"scales": {"theta0_deg": 0.5}})
            print(json.dumps({"error": None}))
        except UserError as exc:
            print(json.dumps({"error": str(exc)}))
        ''')
    assert msg["error"] and "below theta(0)" in msg["error"], msg


#: the consistency suite: the 50-digit references, the finite-difference gradients, the
#: model's identities (M̄ = dŪ/dψ, group forms, unit scalings) and the symmetries, all
#: parametrized from the registry and the parameter table
CONSISTENCY = ("tests/evaluators/test_generated_accuracy.py",
               "tests/evaluators/test_gradient_kernels.py", "tests/model/test_model.py",
               "tests/model/test_symmetry.py")


@pytest.mark.slow  # a model copy derived and compiled, and its suite run: a minute or two
def test_the_consistency_suite_covers_a_new_term_without_an_edit(tmp_path):
    """The recipe's torsional spring (a stored term with a new constant k_pt and a group
    K_pt), and the checkout's consistency tests copied unchanged beside it: they collect
    cases of the new term and its group, and pass."""
    import shutil
    import subprocess
    import sys

    ov = torsion_spring(tmp_path)
    _derived(ov)
    # a result reports the new group in the unit groups.py gives it, with no other edit
    reported = ov.run_json('''
        import json
        from scalebeam_sym.analysis.run import run
        r = run({"effects": ["bending", "scales", "planted_torsion"]})
        print(json.dumps(r["parameters"]["K_pt"]))
        ''')
    assert reported["unit"] == "1" and reported["source"] == "derived" and reported["value"] > 0
    shutil.copytree(ROOT / "tests", ov.root / "tests",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", ov.root / "pyproject.toml")

    def pytest_run(*args):
        return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                               *args, *CONSISTENCY], cwd=ov.root, env=ov.env,
                              capture_output=True, text=True, timeout=1800)

    listed = pytest_run("--collect-only").stdout
    new = [ln for ln in listed.splitlines() if "planted_torsion" in ln or "K_pt" in ln]
    # the new term's reference, gradient and identity cases on both backends, its group's
    assert any("test_state_functions_match_reference[c-Mbar_planted_torsion]" in ln for ln in new)
    assert any("test_gradient_is_the_derivative_of_the_value[numpy-grad_Mbar_planted_torsion]" in ln
               for ln in new)
    assert any("test_stored_moment_is_psi_derivative_of_normalized_energy[planted_torsion]" in ln
               for ln in new)
    assert any("group_K_pt" in ln for ln in new) and len(new) >= 20, new
    proc = pytest_run()
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
