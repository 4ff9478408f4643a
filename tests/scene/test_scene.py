"""Scenes: defaults, composition, used/ignored keys, and one test per class of bad input."""
import math

import pytest

from scalebeam_sym import errors
from scalebeam_sym.errors import InputError
from scalebeam_sym.numerics.roots import psi_lock
from scalebeam_sym.scene.scene import SceneError, load_scene


def test_default_scene_is_the_papers_results_case():
    s = load_scene(None)
    v = s.resolve()
    assert s.effects == ("bending", "scales", "fluid")
    assert s.model_effects == ("bending", "scales", "fluid_newtonian")
    assert s.load == "ramp"
    assert v["eta"] == 5.0 and v["psi_end"] == pytest.approx(0.18)
    assert v["K_s"] == pytest.approx(0.1781497, rel=1e-6)
    assert v["tau_f"] == pytest.approx(0.2205882, rel=1e-6)
    assert issubclass(SceneError, InputError) and issubclass(SceneError, errors.UserError)


def test_dict_file_and_text_sources_agree(tmp_path):
    text = '[scales]\neta = 4.0\n[load]\nkind = "ramp"\npsidot = 0.5\n'
    p = tmp_path / "s.toml"
    p.write_text(text)
    a, b = load_scene(p), load_scene(text)
    c = load_scene({"scales": {"eta": 4.0}, "load": {"kind": "ramp", "psidot": 0.5}})
    assert a.resolve()["tau_f"] == b.resolve()["tau_f"] == c.resolve()["tau_f"]
    assert a.name == "s"


def test_only_called_effects_use_parameters():
    dry = load_scene({"effects": ["bending", "scales"],
                      "fluid": {"mu0": 2.0}, "beam": {"rho_B": 1000.0}})
    assert "fluid.mu0" in dry.ignored and "beam.rho_B" in dry.ignored
    assert "tau_f" not in dry.resolve()
    ramp = load_scene(None)
    assert not any(k in ramp.used for k in ("beam.rho_B", "beam.L_B"))  # ramp: no density
    newt = load_scene({"fluid": {"model": "newtonian", "m": 0.5}})
    assert "fluid.m" in newt.ignored and "tau_c" not in newt.resolve()
    bend = load_scene({"effects": ["bending"], "load": {"kind": "ramp", "psi_end": 0.1}})
    assert bend.used.keys() >= {"load.psi_end"} and "scales.d" not in bend.used


def test_defaults_and_assumptions_are_reported():
    sine = load_scene({"load": {"kind": "sine", "omega_ratio": 1.0}})
    text = " ".join(sine.assumptions())
    assert "rho_B" in text and "implausible" in text and "854" in text
    assert "beam.rho_B" in sine.defaults_applied()
    assert "H = 5 mm" in text
    assert "rho_B" not in " ".join(load_scene(None).assumptions())
    assert sine.resolve()["omega_n"] == pytest.approx(2.1945, abs=1e-4)


def test_eta_or_l():
    assert load_scene({"scales": {"l": 35e-3}}).resolve()["eta"] == pytest.approx(7.0)
    v = load_scene({"scales": {"eta": 7.0}}).resolve()
    assert v["l"] == pytest.approx(35e-3)
    load_scene({"scales": {"eta": 7.0, "l": 35e-3}})  # consistent: fine
    with pytest.raises(SceneError, match="inconsistent"):
        load_scene({"scales": {"eta": 7.0, "l": 30e-3}})


def test_never_engaging_scene_is_valid():
    s = load_scene({"scales": {"theta0_deg": 80.0}})
    assert s.resolve()["theta0"] == pytest.approx(math.radians(80))


BAD = [
    # unknown / misspelt keys: name the key and the nearest valid one
    ({"scales": {"theta_0_deg": 5}}, "scales.theta_0_deg.*theta0_deg"),
    ({"fluid": {"delta_l": 1e-4}}, "delta_L"),
    ({"beam": {"mu0": 1.0}}, "fluid.mu0"),
    ({"effect": ["bending"]}, "'effects'"),
    ({"scale": {"eta": 5}}, "'scales'"),
    # missing required keys for a called effect / load
    ({"load": {"psidot": 1.0}}, "missing required key 'load.kind'"),
    ({"load": {"kind": "sine"}}, "missing required key 'load.omega_ratio'"),
    ({"fluid": {"model": "carreau"}}, "missing required key 'fluid.m'"),
    # wrong types
    ({"beam": {"E_B": "0.34e6"}}, "beam.E_B = '0.34e6' has the wrong type"),
    ({"output": {"points": 10.5}}, "output.points = 10.5 has the wrong type"),
    ({"effects": "fluid"}, "effects = 'fluid' has the wrong type"),
    ({"fluid": {"mu0": True}}, "fluid.mu0 = True has the wrong type"),
    ({"scales": 5}, "scales = 5 has the wrong type"),
    # non-finite / out of range
    ({"scales": {"eta": 1.0}}, r"scales.eta = 1.0 is out of range: valid range \(1, 1000\]"),
    ({"scales": {"l": 4e-3}}, r"scales.l = 0.004 gives eta = l/d = 0.8: valid range l/d > 1"),
    ({"fluid": {"model": "carreau", "m": 0.0}}, r"fluid.m = 0.0 is out of range"),
    ({"fluid": {"model": "carreau", "m": -1.0}}, r"fluid.m = -1.0 is out of range"),
    ({"fluid": {"mu0": -1.0}}, r"fluid.mu0 = -1.0 is out of range"),
    ({"fluid": {"model": "carreau", "m": 1.0, "mu_inf": -0.01}}, r"fluid.mu_inf = -0.01"),
    ({"fluid": {"delta_L": 0.0}}, r"fluid.delta_L = 0.0 is out of range"),
    ({"beam": {"E_B": math.inf}}, r"beam.E_B = inf is out of range"),
    ({"beam": {"E_B": math.nan}}, r"beam.E_B = nan is out of range"),
    ({"scales": {"theta0_deg": 95.0}}, r"theta0_deg = 95.0 is out of range: valid range \[0, 90\]"),
    ({"load": {"kind": "ramp", "psi_end": 0.25}}, r"load.psi_end = 0.25 is out of range.*psi_lock"),
    ({"load": {"kind": "sine", "omega_ratio": 1.0, "amplitude": 0.21}},
     r"load.amplitude = 0.21 is out of range.*psi_lock"),
    ({"load": {"kind": "ramp", "psidot": 0.0}}, r"load.psidot = 0.0 is out of range"),
    ({"load": {"kind": "sine", "omega_ratio": -1.0}}, r"load.omega_ratio = -1.0"),
    ({"load": {"kind": "swing"}}, r"load.kind = 'swing' is not valid.*'ramp', 'sine'"),
    ({"rtol": 1e-20}, r"rtol = 1e-20 is out of range"),
    # effect lists that make no sense
    ({"effects": ["bending", "fluid"]}, "makes no sense: 'fluid' needs 'scales'"),
    ({"effects": ["bending", "scale"]}, r"'scale'.*did you mean 'scales'"),
    ({"effects": []}, r"effects = \[\] is not valid"),
]


@pytest.mark.parametrize("raw,pattern", BAD, ids=[p for _, p in BAD])
def test_bad_input_is_one_line_naming_key_value_range(raw, pattern):
    with pytest.raises(SceneError, match=pattern) as info:
        load_scene(raw)
    assert "\n" not in str(info.value)


def test_psi_end_exactly_at_lock_is_rejected():
    pl = psi_lock(5.0)
    with pytest.raises(SceneError, match="psi_lock"):
        load_scene({"load": {"kind": "ramp", "psi_end": pl}})


def test_invalid_toml_and_missing_file():
    with pytest.raises(SceneError, match="not valid TOML"):
        load_scene("effects = [\n")
    with pytest.raises(SceneError, match="not found"):
        load_scene("no_such_scene.toml")


def test_resolve_overrides_are_checked_elementwise():
    import numpy as np
    s = load_scene(None)
    v = s.resolve({"delta_L": np.array([1e-4, 2e-4])})
    assert v["tau_f"].shape == (2,)
    with pytest.raises(SceneError, match="fluid.delta_L = -1"):
        s.resolve({"delta_L": np.array([1e-4, -1.0])})


def test_fuzzed_scenes_are_valid_or_one_line_scene_errors():
    """Any scene is either accepted (and then runs) or rejected with one SceneError line."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    from scalebeam_sym.errors import UserError
    from scalebeam_sym.scene.scene import KEYS
    from scalebeam_sym.analysis.run import run

    values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 300),
                       st.booleans(), st.sampled_from(["ramp", "sine", "carreau", "newtonian",
                                                       "x", ""]),
                       st.lists(st.sampled_from(["bending", "scales", "fluid", "fluids"]),
                                max_size=3))
    paths = st.sampled_from(sorted(KEYS) + ["scales.theta0", "beam.mu0", "bogus"])

    @settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(st.dictionaries(paths, values, max_size=6))
    def check(entries):
        raw: dict = {}
        for path, val in entries.items():
            table, _, key = path.rpartition(".")
            (raw.setdefault(table, {}) if table else raw)[key] = val
        raw.setdefault("output", {})["points"] = 5  # keep accepted scenes cheap to run
        try:
            scene = load_scene(raw)
        except SceneError as exc:
            assert "\n" not in str(exc) and str(exc)
            return
        try:
            res = run(scene)
        except UserError as exc:
            # a value the scene's ranges admit but the model cannot take (d = 5e-253
            # overflows τ_f): one line, the CLI's exit code 2
            assert "\n" not in str(exc) and str(exc)
            return
        assert res.scalars["converged"]

    check()


def test_every_parameter_and_variant_key_has_its_scene_table():
    # a key whose table is not a scene table would be left out of KEYS without a word
    from scalebeam_sym.evaluators import registry
    from scalebeam_sym.scene.keys import KEYS, TABLES
    from scalebeam_sym.symbols import PARAMS

    tables = {p.table for p in PARAMS.values() if p.table}
    tables |= {registry.variant_key(t).partition(".")[0] for t in registry.tokens()
               if registry.variants(t)}
    assert tables <= set(TABLES), tables - set(TABLES)
    assert {k.table for k in KEYS.values() if k.table} == tables | {"load", "output"}
