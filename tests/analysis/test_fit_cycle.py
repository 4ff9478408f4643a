"""A fit to loops of a sine whose film has state: M̄ on the periodic cycle at the data's
times and frequencies (the film's relaxation time λ_M from loops at two frequencies, the
use case), and the data such a fit takes."""
from __future__ import annotations

import numpy as np
import pytest

import scalebeam_sym as sb
from scalebeam_sym.errors import InputError

LAM = 0.2
RATIOS = (0.5, 2.0)


def _scene(lam: float, ratio: float = 1.0, points: int = 9) -> dict:
    return {"load": {"kind": "sine", "omega_ratio": ratio}, "fluid": {"lambda_M": lam},
            "output": {"points": points}}


@pytest.fixture(scope="module")
def loops():
    """Two measured loops: each a run's cycle curve (M̄ at its sample times) at λ_M."""
    t, om, m = [], [], []
    for ratio in RATIOS:
        r = sb.run(_scene(LAM, ratio))
        c = r.curves
        n = len(c["t"]) - 1  # t = T is t = 0 again
        t.append(np.asarray(c["t"], float)[:n])
        om.append(np.full(n, ratio * r.scalars["omega_n"]))
        m.append(np.asarray(c["Mbar"], float)[:n])
    return {"t": np.concatenate(t), "omega": np.concatenate(om), "Mbar": np.concatenate(m)}


@pytest.mark.slow
def test_loops_at_two_frequencies_give_back_the_relaxation_time(loops):
    r = sb.fit(_scene(0.05), loops, free=["lambda_M"])
    assert r.converged and r.model == "cycle" and r.measured == "Mbar"
    assert r.jacobian.startswith("forward differences")
    # the data and each trial are cycles at rtol 1e-10; the loops' sensitivity to λ_M is
    # of order M̄ itself (De = λ_M Ω is of order one at both frequencies): the estimate
    # is good to a few rtol over it, far inside 1e-7
    assert abs(r.estimates["lambda_M"] - LAM) < 1e-7 * LAM
    np.testing.assert_allclose(r.fitted, loops["Mbar"], rtol=1e-7,
                               atol=1e-9 * np.max(np.abs(loops["Mbar"])))


def test_at_its_own_values_the_cycle_model_is_the_runs_loop(loops):
    """The problem's model (a cycle per frequency, the other effects at the path's ψ, ψ̇)
    against the run's curves: the same periodic cycle to its estimate."""
    from scalebeam_sym.analysis.fit_problems import CycleProblem

    prob = CycleProblem(sb.load_scene(_scene(LAM)), loops, ["lambda_M"])
    m = prob.model(prob.x0)
    scale = np.max(np.abs(loops["Mbar"]))
    np.testing.assert_allclose(m, loops["Mbar"], rtol=0, atol=1e-8 * scale)
    # and the loops do tell λ_M: a tenth more moves them by far more than that
    far = prob.model(1.1 * prob.x0)
    assert np.max(np.abs(far - m)) > 1e-3 * scale


def test_cycle_data_need_their_frequency_and_a_positive_one(loops):
    with pytest.raises(InputError, match="missing column 'omega'"):
        sb.fit(_scene(LAM), {"t": loops["t"], "Mbar": loops["Mbar"]}, free=["lambda_M"])
    bad = {**loops, "omega": -loops["omega"]}
    with pytest.raises(InputError, match=r"omega = -.* data row 1 .*omega > 0"):
        sb.fit(_scene(LAM), bad, free=["lambda_M"])
    # without state the sine's loop is M̄ at (ψ, ψ̇): its data are those columns
    with pytest.raises(InputError, match="unknown column"):
        sb.fit(_scene(0.0), loops, free=["mu0"])
