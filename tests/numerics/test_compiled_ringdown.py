"""The compiled vibration (numerics/compiled) against the Python path it replaces.

The Python path (ModalModel in NumPy, scipy's DOP853) is the reference: the compiled
forces are the same arithmetic, so they agree to rounding; the compiled run takes the
same steps with the same tableau, so its samples, peaks and energy balance agree to the
run's own accuracy.  Its self-test must reject a library that computes something else.
"""
from __future__ import annotations

import shutil
import subprocess
import threading

import numpy as np
import pytest

import scalebeam_sym as sb
from conftest import need_c
from scalebeam_sym.loads import ringdown
from scalebeam_sym.numerics.compiled import modal as cm
from scalebeam_sym.numerics.vibration import ModalModel
from scalebeam_sym.package_files import package_file
from scalebeam_sym.scene.scene import load_scene

#: sums of a few hundred node terms in another order: a few ulps of the largest term,
#: relative to the result (|F| is not small against its terms at these states)
ROUNDING = 1e-13


def _scene(modes=1, periods=3, rtol=1e-8, **extra):
    return load_scene({"effects": ["bending", "scales", "fluid"], "rtol": rtol,
                       "load": {"kind": "free", "amplitude": 0.15, "periods": periods,
                                "modes": modes}, **extra})


def _model(scene, modes, panels=4):
    v = scene.resolve()
    m = ModalModel(scene.infos, v, modes, ringdown._engagement_curvature(scene, v), "c")
    m.set_panels(panels)
    return m


@pytest.fixture(autouse=True)
def _c():
    need_c()


CASES = {
    "one mode": dict(modes=1),
    "three modes": dict(modes=3),
    "engaged at zero (psi_e = 0)": dict(modes=3, scales={"theta0_deg": 0.0}),
    "Kelvin-Voigt": dict(modes=2, effects=["bending", "scales", "fluid", "kelvin_voigt"],
                         beam={"tau_B": 0.01}),
}


def _case(name):
    kw = dict(CASES[name])
    modes = kw.pop("modes")
    effects = kw.pop("effects", None)
    sc = _scene(modes, **kw)
    if effects:
        sc = sc.replace(effects=effects)
    return sc, modes


@pytest.mark.parametrize("name", CASES)
def test_the_compiled_forces_and_stored_energy_are_the_python_ones(name):
    sc, modes = _case(name)
    model = _model(sc, modes)
    rng = np.random.default_rng(7)
    k = 2.0 * np.arange(modes) + 1
    for _ in range(6):
        a = rng.normal(size=modes) * 0.12 / k**2
        adot = rng.normal(size=modes) * 0.2
        F, power, rel = model.forces(a, adot)
        Fc, pc, relc, Sc = cm.forces(model, a, adot)
        scale = np.max(np.abs(F))
        assert np.max(np.abs(Fc - F)) <= ROUNDING * scale, name
        assert abs(pc - power) <= ROUNDING * max(abs(power), 1e-300) + 1e-300, name
        # the estimate |K15 − G7| is itself a difference of sums: rounding of the sums
        assert abs(relc - rel) <= ROUNDING + 1e-3 * rel, name
        S = model.stored(a)
        assert abs(Sc - S) <= ROUNDING * S, name


@pytest.mark.slow
@pytest.mark.parametrize("name", CASES)
def test_the_compiled_ring_down_is_the_python_one(name):
    sc, modes = _case(name)
    v = sc.resolve()
    fast = ringdown.ring_down(sc, v, "c")
    ref = ringdown.ring_down(sc, v, "c", compiled=False)
    A = 0.15
    # both are DOP853 with one tableau and one step control; they differ by rounding in
    # the forces, which the step control amplifies at most to the runs' own error,
    # bounded by what the runs' convergence rule allows (ENERGY_ERROR_FACTOR x rtol)
    tol = ringdown.ENERGY_ERROR_FACTOR * sc.rtol
    assert fast.status == ref.status
    assert np.array_equal(fast.t, ref.t)
    assert np.max(np.abs(fast.psi_mid - ref.psi_mid)) <= tol * A
    assert fast.peak_t.size == ref.peak_t.size
    assert np.max(np.abs(fast.peak_t - ref.peak_t)) <= tol * float(v["T_n"])
    assert np.max(np.abs(fast.peak_psi - ref.peak_psi)) <= tol * A
    assert fast.crossings.size == ref.crossings.size
    assert np.max(np.abs(fast.stored - ref.stored)) <= tol * fast.energy0
    assert abs(fast.energy_error - ref.energy_error) <= tol
    assert ringdown.balanced(fast, sc.rtol) == ringdown.balanced(ref, sc.rtol)


def test_the_numpy_backend_has_no_compiled_path():
    sc = _scene()
    v = sc.resolve()
    model = ModalModel(sc.infos, v, 1, ringdown._engagement_curvature(sc, v), "numpy")
    assert cm.forces(model, np.array([0.1]), np.array([0.0])) is None
    y0 = model.initial_state(0.1)
    assert cm.integrate(model, y0, 1.0, np.array([1.0]), 1e-8, 1e-9, 1e6) is None


def test_a_budget_stops_the_compiled_run():
    sc = _scene()
    model = _model(sc, 1)
    y0 = model.initial_state(0.15)
    run = cm.integrate(model, y0, 2 * np.pi * 3, np.array([0.0]), 1e-8,
                       np.full(y0.size, 1e-9), budget=500)
    assert run.status == cm.BUDGET and run.n_rhs == 500
    assert 0 < run.t_stop < 2 * np.pi * 3


def test_an_exception_in_the_callback_stops_the_run_and_is_raised():
    sc = _scene()
    model = _model(sc, 1)
    y0 = model.initial_state(0.15)
    seen = []

    def stop(tau):
        seen.append(tau)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        cm.integrate(model, y0, 2 * np.pi * 50, np.array([0.0]), 1e-8,
                     np.full(y0.size, 1e-9), 1e7, on_time=stop)
    assert len(seen) == 1  # the run stopped at the first call back


def test_threads_get_the_serial_answer():
    sc = _scene(modes=2)
    v = sc.resolve()
    serial = ringdown.ring_down(sc, v, "c").psi_mid
    out = [None, None]

    def run(i):
        out[i] = ringdown.ring_down(sc, v, "c").psi_mid

    threads = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(np.array_equal(o, serial) for o in out)


def _compile(source: str, where) -> str:
    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    (where / "rd.c").write_text(source)
    lib = where / "librd.so"
    subprocess.run([cc, "-O1", "-fPIC", "-shared", "-o", str(lib), str(where / "rd.c"),
                    "-lm"], check=True, capture_output=True)
    return str(lib)


def test_the_self_test_passes_the_source_and_rejects_a_tampered_one(tmp_path, capfd):
    source = package_file("scalebeam_sym", "numerics", "compiled", "ringdown.c").read_text()
    good = tmp_path / "good"
    good.mkdir()
    assert cm.selftest(_compile(source, good)) == 0
    # the restoring force with the wrong sign: a'' = +a
    flipped = "F[j] = md->c[j] * F[j];"
    assert "F[j] = -md->c[j] * F[j];" in source
    bad = tmp_path / "bad"
    bad.mkdir()
    assert cm.selftest(_compile(source.replace("F[j] = -md->c[j] * F[j];", flipped),
                                bad)) == 1
    assert "not cos(tau)" in capfd.readouterr().err


def test_a_run_on_the_compiled_path_converges_with_its_energy_balance():
    r = sb.run(_scene(periods=4), backend="c")
    assert r.scalars["converged"] is True
    assert r.scalars["energy_error"] <= ringdown.ENERGY_ERROR_FACTOR * 1e-8


@pytest.mark.parametrize("ratio", [0.95, 1.1, 1.3])
def test_a_forced_period_compiled_is_the_python_one(ratio):
    from scalebeam_sym.loads import forced

    sc = load_scene({"effects": ["bending", "scales", "fluid"],
                     "load": {"kind": "forced", "force": 0.005,
                              "omega_ratio_range": [0.9, 1.2]}})
    model = _model(sc, 1)
    z = np.array([0.03, 0.01])
    y, extra = forced.ForcedFlow(model, 0.005, 1e-10)(z, ratio)
    y_ref, extra_ref = forced.ForcedFlow(model, 0.005, 1e-10, compiled=False)(z, ratio)
    # one period at rtol 1e-10: both keep the step error below 1e-10 of the state; they
    # differ by the forces' rounding carried through the period's steps
    assert np.max(np.abs(y - y_ref)) <= 1e-10 * np.max(np.abs(y_ref))
    for k, x in extra_ref.items():
        scale = max(abs(x), abs(extra_ref["amplitude"]) if k != "phase" else 1.0,
                    abs(extra_ref["W_input"]) if k.startswith("W") else 0.0)
        assert abs(extra[k] - x) <= 1e-9 * scale, k


def test_without_the_integrator_library_the_python_path_runs_and_says_so_once(
        monkeypatch, capsys):
    from scalebeam_sym.evaluators.c.build import BuildError

    def broken():
        raise BuildError("cc: no such compiler")

    monkeypatch.setattr(cm, "library", broken)
    monkeypatch.setitem(cm._STATE, "noticed", False)
    sc = _scene()
    v = sc.resolve()
    rd = ringdown.ring_down(sc, v, "c")
    again = ringdown.ring_down(sc, v, "c")
    err = capsys.readouterr().err
    assert err.count("the compiled ring-down is unavailable (cc: no such compiler)") == 1
    assert ringdown.balanced(rd, sc.rtol) and np.array_equal(rd.psi_mid, again.psi_mid)
    ref = ringdown.ring_down(sc, v, "c", compiled=False)
    assert np.array_equal(rd.psi_mid, ref.psi_mid)  # the Python path itself
