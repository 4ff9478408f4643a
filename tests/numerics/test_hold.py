"""The plug's intervals on synthetic moments with known answers: a stored moment ψ and a
film that carries ±c from an engagement ψ_e on (held on [ψ_e, c]), and one whose interval
closes again (two ends by root, one at a jump)."""
import numpy as np
import pytest

from scalebeam_sym.numerics.hold import held_intervals, margin


def _film(psi_e, c):
    def at(psi):
        psi = np.asarray(psi, float)
        up = np.where(psi >= psi_e, c, 0.0)
        return margin(psi, up, -up)
    return at


@pytest.mark.parametrize("n", [11, 101, 2001])
def test_a_constant_yield_moment_holds_from_engagement_to_where_the_spring_exceeds_it(n):
    psi = np.linspace(0.0, 1.0, n)
    got = held_intervals(_film(0.123456789, 0.6180339887), psi)
    assert len(got) == 1
    lo, hi = got[0]
    # the jump at engagement is found to the bisection's tolerance, the root to Brent's
    assert lo == pytest.approx(0.123456789, abs=2e-12)
    assert hi == pytest.approx(0.6180339887, abs=2e-12)


def test_intervals_that_open_and_close_and_one_that_reaches_the_end():
    # the film carries c(ψ) = 0.5 + 0.3 cos(8ψ) and the spring pushes ψ: held where
    # c(ψ) ≥ ψ, whose roots are found by a fine bisection below
    def at(psi):
        psi = np.asarray(psi, float)
        up = 0.5 + 0.3 * np.cos(8 * psi)
        return margin(psi, up, -up)

    f = lambda x: 0.5 + 0.3 * np.cos(8 * x) - x  # noqa: E731

    def root(a, b):
        sa = np.sign(f(a))
        for _ in range(200):
            m = 0.5 * (a + b)
            a, b = (m, b) if np.sign(f(m)) == sa else (a, m)
        return 0.5 * (a + b)

    # the sign changes of f on a grid 1000 times finer, each refined by bisection
    x = np.linspace(0.0, 1.2, 300_001)
    k = np.flatnonzero(np.diff(np.sign(f(x))))
    roots = [root(x[i], x[i + 1]) for i in k]
    assert len(roots) == 3
    got = held_intervals(at, np.linspace(0.0, 1.2, 301))
    assert len(got) == 2
    assert got[0][0] == 0.0
    assert got[0][1] == pytest.approx(roots[0], abs=1e-12)
    assert got[1][0] == pytest.approx(roots[1], abs=1e-12)
    assert got[1][1] == pytest.approx(roots[2], abs=1e-12)


def test_a_point_where_nothing_pushes_is_no_interval():
    # no film at all: only ψ = 0 balances, which is no stretch of the path
    at = lambda psi: margin(np.asarray(psi, float), np.zeros(np.shape(psi)),  # noqa: E731
                            np.zeros(np.shape(psi)))
    assert held_intervals(at, np.linspace(0.0, 1.0, 51)) == []
    assert held_intervals(at, np.linspace(-1.0, 1.0, 51)) == []


def test_the_held_side_is_where_the_push_lies_inside_the_films_interval():
    # an interval [−0.1, 0.4] (not symmetric) and a spring pushing −ψ... +ψ:
    # held where −0.1 ≤ −ψ ≤ 0.4, i.e. ψ ∈ [−0.4, 0.1]
    at = lambda psi: margin(np.asarray(psi, float), np.full(np.shape(psi), 0.4),  # noqa: E731
                            np.full(np.shape(psi), -0.1))
    got = held_intervals(at, np.linspace(-1.0, 1.0, 41))
    assert len(got) == 1
    assert got[0][0] == pytest.approx(-0.4, abs=1e-12)
    assert got[0][1] == pytest.approx(0.1, abs=1e-12)
