"""The published figure data: pointwise M̄ to near machine precision, RED within the error
of the published trapezoid method.

Pointwise (Figs. 2, 3a–3d): our scenes are run on the published grids (ψ̄ = ψ/3.1416, t on
uniform samples) and must agree to a few ulps of max|M̄|.  Integrated (Figs. 4a, 4c, 5a,
5b, 7a, 7c, reduced subsets): the published RED is trapz(ψ, M̄_fluid)/trapz(ψ, M̄_total)
on 100 (ramp) / 200 (sine quarter) uniform points.  We check (1) our port of that method
reproduces the published numbers to ~1e-12, so the comparison is about the method and not
the inputs, and (2) our accurate RED (rtol 1e-10, verified against mpmath in test_energy)
differs from the published one by exactly the trapezoid's own error, measured as
|accurate − port|, which is itself only ~1e-4–1e-3 relative.

The data directory is $SCALEBEAM_PAPER_DATA, else paper_check/published_data, else
../shared/paper-data beside the checkout.
"""
import os
from pathlib import Path

import numpy as np
import pytest

from scalebeam_sym.numerics import energy as en
from scalebeam_sym.loads.published import published_trapezoid_red
from scalebeam_sym.sweeps.driver import sweep
from scalebeam_sym.analysis.run import run

PI_PUBLISHED = 3.1416  # the scripts' ψ̄ = ψ/3.1416
ROOT = Path(__file__).resolve().parents[2]


def _data_dir() -> Path | None:
    env = os.environ.get("SCALEBEAM_PAPER_DATA")
    for cand in ([Path(env)] if env else []) + [ROOT / "paper_check" / "published_data",
                                                 ROOT.parent / "shared" / "paper-data"]:
        if (cand / "fig3a.csv").is_file():
            return cand
    return None


DATA = _data_dir()
pytestmark = [pytest.mark.paper,
              pytest.mark.skipif(DATA is None, reason="published figure data not found "
                                 "(set SCALEBEAM_PAPER_DATA)")]


def csv(name: str) -> np.ndarray:
    return np.genfromtxt(DATA / name, delimiter=",")


def close_pointwise(ours, published, ulps=64):
    scale = np.max(np.abs(published))
    err = np.max(np.abs(np.asarray(ours) - published)) / scale
    assert err <= ulps * np.finfo(float).eps, err


# ------------------------------------------------------------------ pointwise
def test_fig2_sliding_rate():
    from scalebeam_sym.evaluators.backends import get_backend

    be = get_backend()
    f = csv("fig2.csv")
    for k, eta in enumerate((3.0, 4.0, 5.0, 6.0, 7.0)):
        psi = np.linspace(0, 0.9 / eta, 100)
        np.testing.assert_allclose(psi / PI_PUBLISHED, f[:, 2 * k], rtol=0, atol=1e-16)
        close_pointwise(be.drbar_dpsi(psi, eta), f[:, 2 * k + 1])


@pytest.mark.parametrize("col,m,psidot", [(2, 0.75, 0.5), (3, 0.75, 1.0), (5, 1.0, 0.5),
                                          (6, 1.0, 1.0), (8, 1.25, 0.5), (9, 1.25, 1.0)])
def test_fig3a_ramp_moment(col, m, psidot):
    f = csv("fig3a.csv")
    r = run({"fluid": {"model": "carreau", "m": m},
             "load": {"kind": "ramp", "psidot": psidot}, "output": {"points": 100}})
    np.testing.assert_allclose(r.psi / PI_PUBLISHED, f[:, 0], rtol=0, atol=1e-16)
    close_pointwise(r.Mbar, f[:, col])


@pytest.mark.parametrize("group,m", [(0, 0.75), (1, 1.0), (2, 1.25)])
@pytest.mark.parametrize("off,eta", [(0, 5.0), (2, 7.0)])
def test_fig3b_ramp_moment_two_overlaps(group, m, off, eta):
    f = csv("fig3b.csv")
    col = 5 * group + off
    r = run({"scales": {"eta": eta}, "fluid": {"model": "carreau", "m": m},
             "load": {"kind": "ramp"}, "output": {"points": 100}})
    np.testing.assert_allclose(r.psi / PI_PUBLISHED, f[:, col], rtol=0, atol=1e-16)
    close_pointwise(r.Mbar, f[:, col + 1])


@pytest.mark.parametrize("k,ratio", [(0, 0.5), (1, 1.0), (2, 2.0)])
def test_fig3c_sine_moment(k, ratio):
    f = csv("fig3c.csv")
    r = run({"fluid": {"model": "carreau", "m": 1.0},
             "load": {"kind": "sine", "omega_ratio": ratio}, "output": {"points": 200}})
    close_pointwise(r.t, f[:, 3 * k])
    close_pointwise(r.t_over_Tn, f[:, 3 * k + 1])
    close_pointwise(r.Mbar, f[:, 3 * k + 2])
    close_pointwise(r.psi / PI_PUBLISHED, f[:, 16 + 3 * k + 2])  # the inset ψ̄(t)


@pytest.mark.parametrize("k,m", [(0, 0.75), (1, 1.0), (2, 1.25)])
def test_fig3d_sine_moment_rheologies(k, m):
    f = csv("fig3d.csv")
    r = run({"fluid": {"model": "carreau", "m": m},
             "load": {"kind": "sine", "omega_ratio": 1.0}, "output": {"points": 200}})
    close_pointwise(r.t, f[:, 0])
    close_pointwise(r.Mbar, f[:, 2 + 2 * k])
    # this sheet's t/T_n divides by a rounded T_n = 2.86 s (ours: 2.86319 s)
    np.testing.assert_allclose(f[:, 1 + 2 * k], r.t / 2.86, rtol=1e-12, atol=1e-15)


# ------------------------------------------------------------------ integrated RED
def check_red(accurate, port, published, port_tol=1e-12, trap_rel=2e-3):
    accurate, port, published = (np.asarray(x, float) for x in (accurate, port, published))
    # (1) the port is the published method
    np.testing.assert_allclose(port, published, rtol=port_tol, atol=0)
    # (2) published − accurate is the trapezoid's own error, and that error is small
    trap_err = np.abs(port - accurate)
    assert np.all(np.abs(published - accurate) <= trap_err * (1 + 1e-6) + 1e-14)
    assert np.all(trap_err <= trap_rel * accurate)
    assert np.all(trap_err > 1e4 * 1e-10 * accurate)  # the trapezoid, not us, dominates


def _rows(f, step):
    f = f[~np.isnan(f[:, 0])]
    return f[::step]


@pytest.fixture(scope="module")
def K_s():
    return run({"effects": ["bending", "scales"]}).parameters["K_s"]["value"]


def test_fig4a_red_vs_delta_L(K_s):
    f = _rows(csv("fig4a.csv"), 6)
    etas = (3.0, 5.0, 7.0, 10.0)
    res = sweep(None, {"delta_L": f[:, 0], "eta": etas})
    dl, eta = np.meshgrid(f[:, 0], etas, indexing="ij")
    tau_f = 12 * 1.0 / 0.34e6 * (0.01 / dl) * eta**3
    port = published_trapezoid_red(eta, 0.0, K_s, tau_f)
    check_red(res.results["RED"], port, f[:, 1:5])


def test_fig4c_red_vs_alpha_L(K_s):
    f = _rows(csv("fig4c.csv"), 6)
    etas = (3.0, 5.0, 7.0, 10.0)
    res = sweep(None, {"alpha_L": f[:, 0], "eta": etas})
    al, eta = np.meshgrid(f[:, 0], etas, indexing="ij")
    tau_f = 12 * 1.0 / 0.34e6 * (al / 2e-4) * eta**3
    port = published_trapezoid_red(eta, 0.0, K_s, tau_f)
    check_red(res.results["RED"], port, f[:, 1:5])


def test_fig5a_red_vs_delta_L_rheologies(K_s):
    f = _rows(csv("fig5a.csv"), 6)
    ms = (0.75, 1.0, 1.25)
    res = sweep({"fluid": {"model": "carreau", "m": 1.0}}, {"delta_L": f[:, 0], "m": ms})
    dl, m = np.meshgrid(f[:, 0], ms, indexing="ij")
    tau_f = 12 / 0.34e6 * (0.01 / dl) * 125.0
    port = published_trapezoid_red(5.0, 0.0, K_s, tau_f, fluid="carreau",
                                      tau_c=0.05 * 5 / dl, mu_ratio=0.01, m=m)
    check_red(res.results["RED"], port, f[:, 1:4], port_tol=1e-11)


def test_fig5b_red_vs_delta_L_rates(K_s):
    f = _rows(csv("fig5b.csv"), 6)
    rates = (0.5, 0.75, 1.0, 1.25)
    res = sweep(None, {"delta_L": f[:, 0], "psidot": rates})
    dl, pd = np.meshgrid(f[:, 0], rates, indexing="ij")
    tau_f = 12 / 0.34e6 * (0.01 / dl) * 125.0
    port = published_trapezoid_red(5.0, 0.0, K_s, tau_f, psidot=pd)
    check_red(res.results["RED"], port, f[:, 1:5])


def test_fig7a_red_vs_E_B_and_eta(K_s):
    f = csv("fig7a.csv")
    etas, E_B = f[0, 1::6], f[1::6, 0] * 1e6  # MPa → Pa
    pub = f[1::6, 1::6]
    res = sweep(None, {"E_B": E_B, "eta": etas})
    E, eta = np.meshgrid(E_B, etas, indexing="ij")
    tau_f = 12 / E * (0.01 / 2e-4) * eta**3
    port = published_trapezoid_red(eta, 0.0, K_s, tau_f)
    check_red(res.results["RED"], port, pub)


def test_fig7c_red_first_quarter_vs_frequency_and_eta(K_s):
    f = csv("fig7c.csv")
    etas, ratios = f[0, 1::3], f[1::6, 0]
    pub = f[1::6, 1::3]
    scene = {"load": {"kind": "sine", "omega_ratio": 1.0}}
    res = sweep(scene, {"omega_ratio": ratios, "eta": etas})
    R, eta = np.meshgrid(ratios, etas, indexing="ij")
    om = R * res.results["omega_n"]
    tau_f = 12 / 0.34e6 * (0.01 / 2e-4) * eta**3
    port = published_trapezoid_red(eta, 0.0, K_s, tau_f, kind="sine", omega=om)
    check_red(res.results["RED_quarter"], port, pub)


@pytest.mark.parametrize("name,key", [("fig4b.csv", "delta_L"), ("fig4d.csv", "alpha_L")])
def test_fig4bd_red_vs_tribology_and_theta0(K_s, name, key):
    f = csv(name)
    th_deg = f[0, 1:7]
    body = _rows(f[1:], 6)
    x = body[:, 0]
    res = sweep(None, {key: x, "theta0_deg": th_deg})
    X, th = np.meshgrid(x, np.radians(th_deg), indexing="ij")
    ratio = (0.01 / X) if key == "delta_L" else (X / 2e-4)
    tau_f = 12 / 0.34e6 * ratio * 125.0
    port = published_trapezoid_red(5.0, th, K_s, tau_f)
    # For θ0 > 0 the uniform grid straddles the engagement jump: the published method is
    # then only first order, with errors up to 7% at θ0 = 58° (measured); at θ0 = 0 they
    # stay below 5e-4.
    check_red(res.results["RED"], port, body[:, 1:7], trap_rel=0.1)
    acc, pub = res.results["RED"], body[:, 1:7]
    assert np.all(np.abs(pub[:, 0] - acc[:, 0]) <= 2e-3 * acc[:, 0])
    assert np.max(np.abs(pub[:, 1:] - acc[:, 1:]) / acc[:, 1:]) > 1e-2


def test_fig7d_red_first_quarter_vs_frequency_and_theta0(K_s):
    f = csv("fig7d.csv")
    th_deg, ratios = f[0, 1::4], f[1::10, 0]
    pub = f[1::10, 1::4]
    res = sweep({"load": {"kind": "sine", "omega_ratio": 1.0}},
                {"omega_ratio": ratios, "theta0_deg": th_deg})
    R, th = np.meshgrid(ratios, np.radians(th_deg), indexing="ij")
    tau_f = 12 / 0.34e6 * (0.01 / 2e-4) * 125.0
    port = published_trapezoid_red(5.0, th, K_s, tau_f, kind="sine",
                                      omega=R * res.results["omega_n"])
    # Late engagement again straddles the jump with the uniform t grid: the published
    # values carry errors up to ~30% at θ0 = 58.5° (RED ~ 5e-6), all of it the method's.
    check_red(res.results["RED_quarter"], port, pub, port_tol=1e-11, trap_rel=0.5)
