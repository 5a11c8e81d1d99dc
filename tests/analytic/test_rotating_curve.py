"""The rotating-curve bead of analytic/rotating_curve.py against DOP853, mpmath and §4."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from mechval.analytic import rotating_curve as Rc

G = 9.81


def bead_ode(n, lam, omega):
    """(1 + z'²) ẍ + z' z'' ẋ² = −g z' + ω² x for z = λ|x|ⁿ; state (x, ẋ)."""

    def rhs(t, y):
        x, v = y
        dz = math.copysign(n * lam * abs(x) ** (n - 1), x)
        d2z = n * (n - 1) * lam * abs(x) ** (n - 2)
        return [v, (-G * dz + omega**2 * x - dz * d2z * v * v) / (1 + dz * dz)]

    return rhs


def dop853_period(n, lam, omega, x0):
    """Period from rest at x0: the next time ẋ crosses 0 from above at x0 (DOP853, 1e-12)."""

    def back(t, y):
        return y[1]

    back.direction = -1 if x0 > 0 else 1
    sol = solve_ivp(
        bead_ode(n, lam, omega), (0, 30), [x0, 0.0], method="DOP853", rtol=1e-12, atol=1e-12,
        events=back,
    )  # fmt: skip
    return next(t for t in sol.t_events[0] if t > 1e-3)


def test_parabola_check_value_against_mpmath():
    # docs/physics.md §9 check value. Frozen: mp.dps = 40, lam = mpf('0.8'), A = mpf('0.7'),
    # 4*ellipe(-4*lam**2*A**2)/sqrt(2*mpf('9.81')*lam - 4): a large amplitude (4λ²A² = 1.25),
    # where the metric 1 + 4λ²x² matters.
    expected = 2.321016917967320356179535393181411
    assert_allclose(Rc.parabola_period(0.8, 2.0, 0.7, g=G), expected, rtol=1e-14, atol=0)


@settings(max_examples=30, deadline=None)
@given(lam=st.floats(0.1, 3.0), omega_fraction=st.floats(0.0, 0.95), amplitude=st.floats(1e-3, 3.0))
def test_parabola_quadrature_equals_ellipe(lam, omega_fraction, amplitude):
    omega = omega_fraction * math.sqrt(2 * lam * G)
    result = Rc.oscillation_period(2, lam, omega, amplitude, g=G)
    expected = Rc.parabola_period(lam, omega, amplitude, g=G)
    assert_allclose(result.period, expected, rtol=1e-12, atol=0)


@pytest.mark.parametrize(
    ("n", "lam", "omega", "x0"),
    [(2, 0.8, 2.0, 0.7), (4, 0.5, 3.0, 0.9), (1.5, 0.5, 3.0, 0.3), (3, 0.5, 0.0, 0.4)],
    ids=["parabola", "quartic-about-xbar", "n=1.5-about-0", "cubic-no-rotation"],
)
def test_period_against_dop853(n, lam, omega, x0):
    result = Rc.oscillation_period(n, lam, omega, x0, g=G)
    # DOP853 at 1e-12 with event location; for n = 1.5 z'' is singular at 0, which the
    # solver crosses with a few rejected steps: 1e-9.
    assert_allclose(result.period, dop853_period(n, lam, omega, x0), rtol=1e-9, atol=0)


@pytest.mark.parametrize(
    ("n", "omega", "stabilities"),
    [
        (4, 3.0, ("unstable", "stable", "stable")),
        (3, 3.0, ("unstable", "stable", "stable")),
        (1.5, 3.0, ("stable", "unstable", "unstable")),
        (2, 2.0, ("stable",)),
        (2, math.sqrt(2 * 0.5 * G), ("neutral",)),
        (2, 4.0, ("unstable",)),
    ],
    ids=["n=4", "n=3", "n=1.5", "n=2-stable", "n=2-neutral", "n=2-unstable"],
)
def test_equilibria_and_stability(n, omega, stabilities):
    lam = 0.5
    found = Rc.equilibria(n, lam, omega, g=G)
    assert tuple(e.stability for e in found) == stabilities
    if n != 2:
        x_bar = (omega**2 / (n * lam * G)) ** (1 / (n - 2))
        assert_allclose([found[1].x, found[2].x], [-x_bar, x_bar], rtol=1e-15)
        # F'(x̄) = 0 indeed
        slope = G * n * lam * x_bar ** (n - 1) - omega**2 * x_bar
        assert abs(slope) <= 1e-14 * omega**2 * x_bar


@pytest.mark.parametrize("n", [3, 4, 6], ids=["n=3", "n=4", "n=6"])
def test_small_oscillation_about_xbar_is_the_quadrature_limit(n):
    lam, omega = 0.5, 3.0
    stable = Rc.equilibria(n, lam, omega, g=G)[2]
    # ω_s² = (n − 2) ω² / (1 + z'(x̄)²), from d²F/ds². The quadrature period at amplitude
    # 1e-4 is within O(amplitude²) (observed 1.3e-8 to 4.7e-8, scaling as A²) of 2π/ω_s.
    # (Smaller amplitudes hit the rounding of F' = g z' − ω² x near x̄, which cancels.)
    small = Rc.oscillation_period(n, lam, omega, stable.x + 1e-4, g=G).period
    assert_allclose(small, 2 * math.pi / stable.omega, rtol=1e-7, atol=0)


def test_parabola_small_oscillation():
    (vertex,) = Rc.equilibria(2, 0.8, 2.0, g=G)
    assert_allclose(vertex.omega, math.sqrt(2 * 0.8 * G - 4.0), rtol=1e-15)
    assert_allclose(Rc.parabola_period(0.8, 2.0, 1e-6, g=G), 2 * math.pi / vertex.omega, rtol=1e-11)


@pytest.mark.parametrize(
    ("x0", "x_dot0"), [(0.3, -1.0), (0.0, 2.0), (-1.0, 0.5)], ids=["towards-0", "from-0", "left"]
)
def test_critical_uniform_motion_against_dop853(x0, x_dot0):
    lam = 0.8
    t = np.linspace(0, 3, 7)

    def rhs(t, y):
        x, v = y
        return [v, -4 * lam**2 * x * v * v / (1 + 4 * lam**2 * x * x)]

    sol = solve_ivp(rhs, (0, 3), [x0, x_dot0], method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t)
    motion = Rc.critical_uniform_motion(lam, x0, x_dot0, t)
    assert_allclose(motion.x, sol.y[0], rtol=1e-10, atol=1e-11)
    assert_allclose(motion.x_dot, sol.y[1], rtol=1e-10, atol=1e-11)
    # the speed along the curve is constant, and it is the flat-potential energy
    speed = np.sqrt(1 + 4 * lam**2 * motion.x**2) * motion.x_dot
    assert_allclose(speed, motion.s_dot, rtol=1e-14, atol=1e-15)


def test_critical_is_neutral_and_full_system_is_uniform():
    # With the full bead ODE at ω² = 2λg (not the reduced one) the speed stays put.
    lam = 0.8
    omega = math.sqrt(2 * lam * G)
    sol = solve_ivp(
        bead_ode(2, lam, omega), (0, 2), [0.3, -1.0], method="DOP853", rtol=1e-12, atol=1e-12,
        t_eval=[2.0],
    )  # fmt: skip
    motion = Rc.critical_uniform_motion(lam, 0.3, -1.0, 2.0)
    assert_allclose(sol.y[0][-1], motion.x, rtol=1e-10)
    assert Rc.equilibria(2, lam, omega, g=G)[0].stability == "neutral"


def test_arc_length_against_quad():
    from scipy.integrate import quad

    lam = 0.8
    for x in (-2.0, 0.3, 5.0):
        expected, _ = quad(lambda u: math.sqrt(1 + 4 * lam**2 * u * u), 0, x, epsrel=1e-14)
        assert_allclose(Rc.parabola_arc_length(lam, x), expected, rtol=1e-14)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        pytest.param(lambda: Rc.equilibria(1.0, 0.5, 1.0), "n", id="n=1"),
        pytest.param(lambda: Rc.equilibria(3, -0.5, 1.0), "lam", id="lam"),
        pytest.param(lambda: Rc.equilibria(3, 0.5, -1.0), "omega", id="omega"),
        pytest.param(lambda: Rc.equilibria(3, 0.5, 1.0, g=0.0), "g", id="g"),
        pytest.param(lambda: Rc.parabola_period(0.5, 4.0, 0.3), "omega", id="unstable-vertex"),
        pytest.param(lambda: Rc.parabola_period(0.5, 1.0, 0.0), "amplitude", id="amplitude"),
        pytest.param(lambda: Rc.oscillation_period(4, 0.5, 3.0, math.nan), "x0", id="x0"),
        pytest.param(lambda: Rc.effective_potential(math.inf, 2, 0.5, 1.0), "x", id="x"),
        pytest.param(lambda: Rc.critical_uniform_motion(0.8, 0.0, math.nan, 1.0), "x_dot0", id="v"),
        pytest.param(lambda: Rc.critical_uniform_motion(0.8, 0.0, 1.0, math.nan), "t", id="t"),
        pytest.param(lambda: Rc.parabola_arc_length(0.0, 1.0), "lam", id="arc-lam"),
    ],
)
def test_invalid_inputs_raise(call, match):
    with pytest.raises(ValueError, match=match):
        call()
