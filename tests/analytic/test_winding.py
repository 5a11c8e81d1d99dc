"""analytic/winding.py against a Cartesian DOP853 solve and its own identities (§10)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from mechval.analytic import winding as W


def _string_ode(radius):
    """The particle in Cartesian coordinates, pulled along the string by τ = m|v|²/L.

    The tangent point and L come from the position alone (L² = |p|² − R², the tangent
    point at polar angle atan2(y, x) − atan2(L, R) for counter-clockwise winding), not from
    the closed-form φ(t): the centripetal pull about the tangent point keeps the string
    taut and does no work.
    """

    def rhs(t, state):
        x, y, vx, vy = state
        length = np.sqrt(x * x + y * y - radius**2)
        phi = np.arctan2(y, x) - np.arctan2(length, radius)
        # Unit vector from the particle towards the tangent point: (sin φ, −cos φ).
        pull = (vx * vx + vy * vy) / length
        return [vx, vy, pull * np.sin(phi), -pull * np.cos(phi)]

    return rhs


@pytest.mark.parametrize(
    ("free_length", "radius", "speed"),
    [
        pytest.param(2.0, 0.5, 1.0, id="l4R"),
        pytest.param(1.0, 1.0, 3.0, id="lR"),
        pytest.param(5.0, 0.1, 2.0, id="many-turns"),
    ],
)
def test_winding_against_dop853(free_length, radius, speed):
    total = W.wind_up_time(free_length, radius, speed)
    # Up to 90% of the wind-up time (L -> 0 at T makes the ODE singular there).
    times = np.linspace(0.0, 0.9 * total, 40)
    solution = solve_ivp(
        _string_ode(radius),
        (0.0, times[-1]),
        [radius, free_length, -speed, 0.0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        t_eval=times,
    )
    assert solution.success
    state = W.winding_motion(times, free_length, radius, speed, mass=1.0)
    # The ODE's error grows like 1/L near the end; 1e-9 covers it at L = 0.32 l.
    assert_allclose(state.x, solution.y[0], rtol=0, atol=1e-9 * free_length)
    assert_allclose(state.y, solution.y[1], rtol=0, atol=1e-9 * free_length)
    assert_allclose(state.vx, solution.y[2], rtol=0, atol=1e-9 * speed)
    assert_allclose(state.vy, solution.y[3], rtol=0, atol=1e-9 * speed)
    # The ODE's speed stays v0: the string does no work.
    assert_allclose(np.hypot(solution.y[2], solution.y[3]), speed, rtol=1e-10, atol=0)


def test_closed_forms_of_physics_md():
    l, radius, speed, mass = 2.0, 0.5, 1.5, 0.3
    total = W.wind_up_time(l, radius, speed)
    assert_allclose(total, l**2 / (2 * radius * speed), rtol=1e-15, atol=0)
    times = np.linspace(0.0, total, 11)
    state = W.winding_motion(times, l, radius, speed, mass=mass)
    # Rφ = l − √(l² − 2Rv0t), the textbook form (cancels at small t, fine at these t).
    assert_allclose(
        radius * state.angle, l - np.sqrt(l**2 - 2 * radius * speed * times), rtol=1e-13, atol=1e-15
    )
    assert_allclose(state.free_length, l - radius * state.angle, rtol=1e-13, atol=1e-15)
    assert_allclose(
        state.tension[:-1], mass * speed**2 / state.free_length[:-1], rtol=1e-15, atol=0
    )
    # Fully wound at T: L = 0, φ = l/R, tension infinite.
    assert state.free_length[-1] == 0.0 and state.tension[-1] == np.inf
    assert_allclose(state.angle[-1], l / radius, rtol=1e-15, atol=0)
    # Starts at (R, l) moving in −x.
    assert_allclose(
        (state.x[0], state.y[0], state.vx[0], state.vy[0]), (radius, l, -speed, 0.0), rtol=0, atol=0
    )


def test_small_time_angle_keeps_its_digits():
    # At t = 1e-12 T the textbook l − √(l² − 2Rv0t) keeps ~4 digits; 2v0t/(l + L) keeps all.
    l, radius, speed = 2.0, 0.5, 1.0
    t = 1e-12 * W.wind_up_time(l, radius, speed)
    angle = W.winding_motion(t, l, radius, speed, mass=1.0).angle
    # Series: φ = v0 t/l · (1 + Rv0t/(2l²) + ...); the correction is 1e-13 relative here.
    assert_allclose(
        angle, speed * t / l * (1 + radius * speed * t / (2 * l**2)), rtol=1e-15, atol=0
    )


@settings(max_examples=40, deadline=None)
@given(
    l=st.floats(0.1, 10.0),
    radius=st.floats(0.05, 5.0),
    speed=st.floats(0.1, 10.0),
    fraction=st.floats(0.0, 0.99),
)
def test_speed_is_conserved_and_velocity_is_the_path_derivative(l, radius, speed, fraction):
    total = W.wind_up_time(l, radius, speed)
    t = fraction * total
    state = W.winding_motion(t, l, radius, speed, mass=1.0)
    assert_allclose(np.hypot(state.vx, state.vy), speed, rtol=1e-15, atol=0)
    # Velocity is perpendicular to the string (tangent point to particle): no work done.
    string = np.array(
        [state.x - radius * np.cos(state.angle), state.y - radius * np.sin(state.angle)]
    )
    assert_allclose(string @ [state.vx, state.vy], 0.0, rtol=0, atol=1e-13 * (l + radius) * speed)
    # Central difference of the involute position reproduces the velocity.
    h = 1e-6 * total
    lo, hi = max(t - h, 0.0), min(t + h, total)
    a = W.winding_motion(lo, l, radius, speed, mass=1.0)
    b = W.winding_motion(hi, l, radius, speed, mass=1.0)
    rate = np.array([b.x - a.x, b.y - a.y]) / (hi - lo)
    # Truncation ~ h v0 |φ̇| ~ 1e-6 · v0 · T v0/L, bounded at fraction <= 0.99 by 1e-4 v0.
    assert_allclose(rate, [state.vx, state.vy], rtol=0, atol=2e-4 * speed)


BAD_INPUTS = [
    pytest.param(lambda: W.wind_up_time(0.0, 1.0, 1.0), "free_length", id="length"),
    pytest.param(lambda: W.wind_up_time(1.0, -1.0, 1.0), "radius", id="radius"),
    pytest.param(lambda: W.wind_up_time(1.0, 1.0, np.nan), "speed", id="speed"),
    pytest.param(lambda: W.winding_motion(-0.1, 1.0, 1.0, 1.0, mass=1.0), "t", id="t-neg"),
    pytest.param(lambda: W.winding_motion(0.6, 1.0, 1.0, 1.0, mass=1.0), "t", id="t-past-T"),
    pytest.param(lambda: W.winding_motion(0.1, 1.0, 1.0, 1.0, mass=0.0), "mass", id="mass"),
]


@pytest.mark.parametrize(("call", "name"), BAD_INPUTS)
def test_bad_inputs(call, name):
    with pytest.raises(ValueError, match=name):
        call()
