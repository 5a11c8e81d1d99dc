"""analytic/friction.py against mpmath, DOP853 and its own identities (docs/physics.md §2)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from mechval.analytic import friction as F

G = 9.81


def _ode(rhs, t_end, y0, *, events=None, t_eval=None, dense_output=False, max_step=np.inf):
    solution = solve_ivp(
        rhs,
        (0.0, t_end),
        y0,
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        events=events,
        t_eval=t_eval,
        dense_output=dense_output,
        max_step=max_step,
    )
    assert solution.success
    return solution


# ---------------------------------------------------------------------------------------
# Incline


@pytest.mark.parametrize(
    ("angle", "static_friction", "expected"),
    [
        pytest.param(0.3, 0.4, True, id="shallow"),
        pytest.param(np.arctan(0.4), 0.4, True, id="at-breakaway"),
        pytest.param(np.arctan(0.4) + 1e-12, 0.4, False, id="just-past"),
        pytest.param(0.0, 0.0, True, id="level-frictionless"),
    ],
)
def test_sticks_on_incline(angle, static_friction, expected):
    assert F.sticks_on_incline(angle, static_friction) is expected


def test_breakaway_angle_and_vectorisation():
    assert_allclose(F.breakaway_angle(1.0), np.pi / 4, rtol=1e-15, atol=0)
    angles = np.array([0.1, 0.4, 1.0])  # tan: 0.10, 0.42, 1.56
    assert F.sticks_on_incline(angles, 0.5).tolist() == [True, True, False]
    down = F.incline_acceleration(angles, 0.2, g=G)
    up = F.incline_acceleration(angles, 0.2, sliding_up=True, g=G)
    assert_allclose(down, G * (np.sin(angles) - 0.2 * np.cos(angles)), rtol=1e-15, atol=0)
    # Sliding up, gravity and friction both act down the slope.
    assert_allclose(up - down, 2 * 0.2 * G * np.cos(angles), rtol=1e-14, atol=0)


def _incline_reference(angle, v0, f_s, f_d, times):
    """DOP853 phase by phase: slide until v = 0, then stick or slide down again."""
    # Friction opposes the initial direction until the stop (a sign(v) right-hand side
    # would chatter at v = 0 instead of letting the event end the phase).
    direction = np.sign(v0)

    def slide(t, y):
        return [y[1], G * (np.sin(angle) - direction * f_d * np.cos(angle))]

    def stops(t, y):
        return y[1]

    stops.terminal = True
    s, v = np.zeros_like(times), np.zeros_like(times)
    first = _ode(slide, times[-1], [0.0, v0], events=stops, dense_output=True)
    t_stop = first.t[-1]
    before = times <= t_stop
    s[before], v[before] = first.sol(times[before])
    s_stop = first.y[0, -1]
    if before.all():
        pass
    elif np.tan(angle) <= f_s:
        s[~before], v[~before] = s_stop, 0.0
    else:
        second = _ode(
            lambda t, y: [y[1], G * (np.sin(angle) - f_d * np.cos(angle))],
            times[-1] - t_stop,
            [s_stop, 0.0],
            dense_output=True,
        )
        s[~before], v[~before] = second.sol(times[~before] - t_stop)
    return s, v, t_stop


INCLINE_CASES = [
    pytest.param(0.5, 2.0, 0.3, 0.2, False, id="accelerates-down"),
    pytest.param(0.2, 2.0, 0.4, 0.3, True, id="brakes-to-stop-down"),
    pytest.param(0.2, -2.0, 0.4, 0.3, True, id="up-then-sticks"),
    pytest.param(0.6, -2.0, 0.3, 0.2, False, id="up-then-slides-back"),
    pytest.param(0.0, -1.5, 0.3, 0.2, True, id="level"),
]


@pytest.mark.parametrize(("angle", "v0", "f_s", "f_d", "sticks"), INCLINE_CASES)
def test_incline_against_dop853(angle, v0, f_s, f_d, sticks):
    times = np.linspace(0.0, 3.0, 61)
    motion = F.incline_motion(times, angle, v0, static_friction=f_s, dynamic_friction=f_d, g=G)
    s_ref, v_ref, t_stop = _incline_reference(angle, v0, f_s, f_d, times)
    assert motion.sticks is sticks
    if np.isfinite(motion.stop_time):
        # DOP853 locates the v = 0 event to ~1e-13.
        assert_allclose(motion.stop_time, t_stop, rtol=1e-11, atol=1e-12)
    assert_allclose(motion.s, s_ref, rtol=0, atol=1e-10)
    assert_allclose(motion.v, v_ref, rtol=0, atol=1e-10)


def test_incline_at_rest():
    sticking = F.incline_motion([0.0, 5.0], 0.3, 0.0, static_friction=0.4, dynamic_friction=0.3)
    assert sticking.sticks and sticking.stop_time == 0.0
    assert_allclose(sticking.s, 0.0, rtol=0, atol=0)
    slipping = F.incline_motion(2.0, 0.6, 0.0, static_friction=0.3, dynamic_friction=0.2, g=G)
    a = G * (np.sin(0.6) - 0.2 * np.cos(0.6))
    assert not slipping.sticks
    assert_allclose((slipping.s, slipping.v), (0.5 * a * 4.0, 2 * a), rtol=1e-15, atol=0)


@settings(max_examples=40, deadline=None)
@given(
    angle=st.floats(0.0, 1.4),
    v0=st.floats(-5.0, 5.0),
    f_d=st.floats(0.0, 1.0),
    extra=st.floats(0.0, 0.5),
)
def test_incline_work_energy(angle, v0, f_d, extra):
    # ½v² − ½v0² = g sin α · s − f_d g cos α · (distance slid), the distance slid being
    # |s| for a single phase, and |s_stop| + (s − s_stop) after a slide back down.
    f_s = f_d + extra
    times = np.linspace(0.0, 4.0, 41)
    motion = F.incline_motion(times, angle, v0, static_friction=f_s, dynamic_friction=f_d, g=G)
    if np.isfinite(motion.stop_time) and not motion.sticks:
        s_stop = F.incline_motion(
            motion.stop_time, angle, v0, static_friction=f_s, dynamic_friction=f_d, g=G
        ).s
        path = np.where(
            times <= motion.stop_time, np.abs(motion.s), abs(s_stop) + np.abs(motion.s - s_stop)
        )
    else:
        path = np.abs(motion.s)
    kinetic_change = 0.5 * (motion.v**2 - v0**2)
    work = G * np.sin(angle) * motion.s - f_d * G * np.cos(angle) * path
    assert_allclose(kinetic_change, work, rtol=1e-11, atol=1e-11 * (1 + v0**2 + G * 16))


# ---------------------------------------------------------------------------------------
# Sliding to a stop on a level plane


def test_slide_to_stop_against_dop853():
    v0, f_d = np.array([3.0, -4.0]), 0.25
    t_stop = 5.0 / (f_d * G)
    times = np.linspace(0.0, 0.999 * t_stop, 50)

    # The ODE v̇ = −f_d g v/|v| is singular at the stop: integrate up to 0.999 t_stop.
    def rhs(t, y):
        v = y[2:]
        return [*v, *(-f_d * G * v / np.linalg.norm(v))]

    reference = _ode(rhs, times[-1], [0.0, 0.0, *v0], t_eval=times)
    slide = F.slide_to_stop(times, v0, dynamic_friction=f_d, g=G)
    assert_allclose(slide.position, reference.y[:2].T, rtol=0, atol=1e-10)
    assert_allclose(slide.velocity, reference.y[2:].T, rtol=0, atol=1e-10)
    assert_allclose(slide.stop_time, t_stop, rtol=1e-15, atol=0)
    assert_allclose(slide.stop_distance, 25.0 / (2 * f_d * G), rtol=1e-15, atol=0)
    assert_allclose(
        (F.stopping_time(5.0, f_d, g=G), F.stopping_distance(5.0, f_d, g=G)),
        (slide.stop_time, slide.stop_distance),
        rtol=1e-15,
        atol=0,
    )


@settings(max_examples=50, deadline=None)
@given(
    direction=st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=3).filter(
        lambda d: np.linalg.norm(d) > 1e-3
    ),
    speed=st.floats(0.01, 20.0),
    f_d=st.floats(0.05, 1.5),
)
def test_slide_path_is_straight_whatever_the_direction(direction, speed, f_d):
    unit = np.asarray(direction) / np.linalg.norm(direction)
    if unit.size == 3:
        unit[2] = 0.0  # the plane's normal is z in 3-D
        if np.linalg.norm(unit) < 1e-3:
            return
        unit /= np.linalg.norm(unit)
    x0 = np.arange(unit.size, dtype=float)
    slide = F.slide_to_stop(
        np.linspace(0.0, 2.0, 41) * speed / (f_d * G),
        speed * unit,
        dynamic_friction=f_d,
        g=G,
        x0=x0,
    )
    displacement = slide.position - x0
    # Straight: every displacement is a non-negative multiple of v̂0 (no transverse part).
    along = displacement @ unit
    transverse = displacement - along[:, None] * unit
    # Rounding: subtracting x0 (|x0| <= 2) leaves ~1e-15 on each component.
    assert_allclose(transverse, 0.0, rtol=0, atol=1e-14 * (1 + slide.stop_distance))
    assert np.all(np.diff(along) >= -1e-15 * slide.stop_distance)
    # Isotropy: the stop distance does not depend on the direction; clamped after the stop.
    assert_allclose(along[-20:], speed**2 / (2 * f_d * G), rtol=1e-13, atol=1e-14)
    assert_allclose(slide.velocity[-20:], 0.0, rtol=0, atol=0)


def test_slide_from_rest():
    slide = F.slide_to_stop([0.0, 1.0], [0.0, 0.0, 0.0], dynamic_friction=0.3)
    assert slide.stop_time == 0.0
    assert_allclose(slide.position, 0.0, rtol=0, atol=0)


# ---------------------------------------------------------------------------------------
# Inside a vertical circle


def _circle_rhs(radius, friction):
    # θ̇ = v/R, m v̇ = −m g sin θ − f N with N = m(v²/R + g cos θ) > 0 (moving forward).
    def rhs(t, y):
        theta, v = y
        return [v / radius, -G * np.sin(theta) - friction * (v * v / radius + G * np.cos(theta))]

    return rhs


def _circle_events(radius):
    def stops(t, y):
        return y[1]

    def leaves(t, y):
        return y[1] ** 2 / radius + G * np.cos(y[0])

    stops.terminal = leaves.terminal = True
    return [stops, leaves]


# Frozen with mpmath at mp.dps = 40: theta = findroot(fn, guess) with
#   fn = u(th) = C exp(-2 f th) + a sin(th) + b cos(th) for a stop, fn = u(th) + g R cos(th)
#   for leaving, a, b, C as in docs/physics.md §2 from mpf(v0), mpf(R), mpf(f), mpf(9.81)
#   of the doubles;
#   t = quad(2 s R/sqrt(u(theta - s^2)), [0, sqrt(theta)]) for a stop, else
#   quad(R/sqrt(u), linspace(0, theta, 200)).
CIRCLE_CASES = [
    # docs/physics.md's check case: stops below the equator.
    pytest.param(
        5.0,
        1.0,
        0.2,
        "stops",
        1.299793318498929788868895637515019,
        0.0,
        0.5053441771827249839359634670864663,
        id="check-case-stops",
    ),
    # Faster: passes the equator and leaves the track.
    pytest.param(
        8.0,
        1.0,
        0.2,
        "leaves",
        2.074210867655029638418343067316498,
        4.732533131573549761469153130884288,
        0.4323041420367961511646313863602561,
        id="leaves",
    ),
    # Small friction, 27 full loops before leaving: the turn is found by bisection.
    pytest.param(
        30.0,
        1.0,
        0.01,
        "leaves",
        172.4524707688533404443619525348102,
        9.264261335737730463481120059210675,
        15.92048370467697765227852815079327,
        id="27-loops-then-leaves",
    ),
]


@pytest.mark.parametrize(
    ("v0", "radius", "friction", "end", "theta", "u_end", "t_end"), CIRCLE_CASES
)
def test_circle_against_mpmath(v0, radius, friction, end, theta, u_end, t_end):
    result = F.circle_slide_end(v0, radius, friction, g=G)
    assert result.end == end
    # brentq to 4 ulp; a large θ carries its own ulp (3e-14 at θ = 172).
    assert_allclose(result.theta, theta, rtol=1e-15, atol=1e-15)
    assert_allclose(result.speed_squared, u_end, rtol=1e-12, atol=1e-13)
    time = F.circle_slide_time(result.theta, v0, radius, friction, g=G)
    assert_allclose(time, t_end, rtol=1e-12, atol=0)


@pytest.mark.parametrize(
    ("v0", "radius", "friction"),
    [
        pytest.param(5.0, 1.0, 0.2, id="check-case"),
        pytest.param(8.0, 1.0, 0.2, id="leaves"),
        pytest.param(3.0, 2.0, 0.5, id="high-friction"),
        pytest.param(9.0, 1.0, 0.05, id="one-loop"),
    ],
)
def test_circle_against_dop853(v0, radius, friction):
    result = F.circle_slide_end(v0, radius, friction, g=G)
    solution = _ode(
        _circle_rhs(radius, friction),
        100.0,
        [0.0, v0],
        events=_circle_events(radius),
        dense_output=True,
    )
    which = 0 if result.end == "stops" else 1
    theta_event, _ = solution.y_events[which][0]
    t_event = solution.t_events[which][0]
    # docs/physics.md: agreement to 1e-11 (DOP853 event location at rtol 1e-12).
    assert_allclose(result.theta, theta_event, rtol=0, atol=1e-11)
    assert_allclose(
        F.circle_slide_time(result.theta, v0, radius, friction, g=G), t_event, rtol=0, atol=1e-11
    )
    # u(θ) along the way, and θ(t) by inverting the quadrature.
    times = np.linspace(0.0, t_event, 12)[:-1]
    theta_ode, v_ode = solution.sol(times)
    u = F.circle_speed_squared(theta_ode, v0, radius, friction, g=G)
    # DOP853's own error in v² reaches 3e-11 near the end of the slide.
    assert_allclose(u, v_ode**2, rtol=1e-11, atol=5e-11)
    theta = F.circle_slide_angle(times, v0, radius, friction, g=G)
    assert_allclose(theta, theta_ode, rtol=0, atol=1e-11)


def test_circle_u_against_theta_ode():
    # The θ-domain ODE du/dθ = −2fu − 2gR(sin θ + f cos θ) of docs/physics.md §2, u(0) = v0².
    v0, radius, friction = 5.0, 1.0, 0.2
    thetas = np.linspace(0.0, 1.29, 30)
    solution = _ode(
        lambda th, u: -2 * friction * u - 2 * G * radius * (np.sin(th) + friction * np.cos(th)),
        thetas[-1],
        [v0**2],
        t_eval=thetas,
        # This smooth problem lets DOP853 take steps of 0.15 rad, between which its
        # 7th-order dense output is off by 4e-9; capping the step makes the route sharp.
        max_step=0.05,
    )
    u = F.circle_speed_squared(thetas, v0, radius, friction, g=G)
    assert_allclose(u, solution.y[0], rtol=0, atol=1e-11)
    normal = F.circle_normal_force(thetas, v0, radius, friction, mass=2.0, g=G)
    assert_allclose(normal, 2.0 * (u / radius + G * np.cos(thetas)), rtol=1e-15, atol=1e-13)


def test_frictionless_loop_and_leave():
    # f = 0: loops iff v0² >= 5gR (normal force >= 0 at the top).
    assert F.circle_slide_end(np.sqrt(5 * G) * 1.001, 1.0, 0.0, g=G).end == "loops"
    leaves = F.circle_slide_end(np.sqrt(5 * G) * 0.999, 1.0, 0.0, g=G)
    assert leaves.end == "leaves" and np.pi / 2 < leaves.theta < np.pi
    # Energy conservation then fixes u at the leaving point: v0² − 2gR(1 − cos θ) = −gR cos θ.
    v0 = np.sqrt(5 * G) * 0.999
    assert_allclose(np.cos(leaves.theta), (2 * G - v0**2) / (3 * G), rtol=1e-13, atol=0)
    # A frictionless loop is periodic in time.
    v0 = 9.0
    period = F.circle_slide_time(2 * np.pi, v0, 1.0, 0.0, g=G)
    theta = F.circle_slide_angle([0.3, 0.3 + 2 * period], v0, 1.0, 0.0, g=G)
    assert_allclose(theta[1] - theta[0], 4 * np.pi, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------------
# Input checks

BAD_INPUTS = [
    pytest.param(lambda: F.sticks_on_incline(np.pi / 2, 0.3), "angle", id="angle-vertical"),
    pytest.param(lambda: F.sticks_on_incline(-0.1, 0.3), "angle", id="angle-negative"),
    pytest.param(lambda: F.sticks_on_incline(0.1, -0.3), "static_friction", id="fs-negative"),
    pytest.param(lambda: F.breakaway_angle(np.nan), "static_friction", id="fs-nan"),
    pytest.param(lambda: F.incline_acceleration(0.1, -1.0), "dynamic_friction", id="fd-neg"),
    pytest.param(lambda: F.incline_acceleration(0.1, 0.1, g=0.0), "g", id="g-zero"),
    pytest.param(
        lambda: F.incline_motion(1.0, 0.1, 1.0, static_friction=0.2, dynamic_friction=0.3),
        "dynamic_friction",
        id="fd-above-fs",
    ),
    pytest.param(
        lambda: F.incline_motion(-1.0, 0.1, 1.0, static_friction=0.3, dynamic_friction=0.2),
        "t",
        id="t-negative",
    ),
    pytest.param(
        lambda: F.incline_motion(1.0, 0.1, np.nan, static_friction=0.3, dynamic_friction=0.2),
        "v0",
        id="v0-nan",
    ),
    pytest.param(
        lambda: F.slide_to_stop(1.0, [1.0, 2.0, 3.0, 4.0], dynamic_friction=0.2), "v0", id="v0-4d"
    ),
    pytest.param(
        lambda: F.slide_to_stop(1.0, [1.0, 2.0], dynamic_friction=0.2, x0=[0.0, 0.0, 0.0]),
        "x0",
        id="x0-shape",
    ),
    pytest.param(
        lambda: F.slide_to_stop(1.0, [1.0, 2.0], dynamic_friction=0.0),
        "dynamic_friction",
        id="fd-zero-level",
    ),
    pytest.param(lambda: F.stopping_time(-1.0, 0.2), "speed", id="speed-negative"),
    pytest.param(lambda: F.stopping_distance(1.0, 0.0), "dynamic_friction", id="distance-fd"),
    pytest.param(lambda: F.circle_slide_end(0.0, 1.0, 0.2), "v0", id="circle-v0"),
    pytest.param(lambda: F.circle_slide_end(5.0, -1.0, 0.2), "radius", id="circle-radius"),
    pytest.param(lambda: F.circle_slide_end(5.0, 1.0, -0.2), "friction", id="circle-friction"),
    pytest.param(lambda: F.circle_speed_squared(-0.1, 5.0, 1.0, 0.2), "theta", id="u-theta"),
    pytest.param(
        lambda: F.circle_normal_force(0.1, 5.0, 1.0, 0.2, mass=0.0), "mass", id="normal-mass"
    ),
    pytest.param(lambda: F.circle_slide_time(1.5, 5.0, 1.0, 0.2), "theta", id="time-past-end"),
    pytest.param(lambda: F.circle_slide_angle(0.6, 5.0, 1.0, 0.2), "t", id="angle-past-end"),
]


@pytest.mark.parametrize(("call", "name"), BAD_INPUTS)
def test_bad_inputs(call, name):
    with pytest.raises(ValueError, match=name):
        call()
