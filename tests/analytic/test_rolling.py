"""analytic/rolling.py against mpmath and DOP853 on the piecewise ODE (docs/physics.md §11).

Check values: mpmath at 30 digits from the closed forms written out here; the second,
independent computation integrates ẏ = (v, v̇, ω̇) with scipy's DOP853 at rtol 1e-12, phase
by phase, stopping at the slip's zero with an event (the right-hand side jumps there).
"""

import math

import mpmath as mp
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from mechval.analytic import rolling as R

G = 9.81
mp.mp.dps = 30


def _mp_level_transition(v0, omega0_r, friction, kappa):
    """t*, v* on the level in mpmath: ṡ = −μ g (1 + 1/κ) from s0 = v0 − ω0 r > 0."""
    v0, w, mu, k, g = (mp.mpf(str(x)) for x in (v0, omega0_r, friction, kappa, G))
    t_star = (v0 - w) / (mu * g * (1 + 1 / k))
    return t_star, v0 - mu * g * t_star


@pytest.mark.parametrize(
    ("v0", "omega0_r", "friction", "kappa"),
    [
        pytest.param(2.0, 0.0, 0.3, 0.4, id="sphere-no-spin"),
        pytest.param(2.0, -1.0, 0.3, 1.0, id="hoop-backspin"),
        pytest.param(1.5, 0.5, 0.8, 2 / 3, id="shell-topspin"),
    ],
)
def test_level_transition_against_mpmath(v0, omega0_r, friction, kappa):
    t_star, v_star = _mp_level_transition(v0, omega0_r, friction, kappa)
    motion = R.rolling_motion(0.0, 0.0, friction, kappa, 0.1, v0, omega0_r / 0.1)
    assert motion.roll_time == pytest.approx(float(t_star), rel=1e-14)
    assert motion.roll_speed == pytest.approx(float(v_star), rel=1e-14)
    # v* = (v0 + κ ω0 r)/(1 + κ): the angular momentum about the contact line is kept.
    assert motion.roll_speed == pytest.approx((v0 + kappa * omega0_r) / (1 + kappa), rel=1e-14)


def test_check_values_of_the_physics_page():
    """docs/physics.md §11's numbers."""
    assert R.rolling_acceleration(0.3, 0.4, g=G) == pytest.approx(
        float(G * mp.sin(mp.mpf("0.3")) / mp.mpf("1.4")), rel=1e-15
    )
    assert R.rolling_acceleration(0.3, 0.4, g=G) == pytest.approx(2.070752305248387, rel=1e-15)
    assert R.rolling_threshold(0.3, 0.4) == pytest.approx(0.0883817856027495, rel=1e-14)
    level = R.rolling_motion(0.0, 0.0, 0.3, 0.4, 0.1, 2.0)
    assert level.roll_time == pytest.approx(0.1941653317800107, rel=1e-14)
    assert level.roll_speed == pytest.approx(10 / 7, rel=1e-14)
    hoop = R.rolling_motion(0.0, 0.0, 0.3, 1.0, 0.1, 2.0, -10.0)
    assert hoop.roll_time == pytest.approx(0.5096839959225280, rel=1e-14)
    assert hoop.roll_speed == pytest.approx(0.5, rel=1e-14)


@pytest.mark.parametrize(
    ("angle", "friction", "kappa", "expected"),
    [
        pytest.param(0.3, 0.6, 0.4, True, id="issue-case"),
        pytest.param(1.2, 0.1, 0.4, False, id="steep"),
        pytest.param(0.3, 0.0883817856027495 * (1 + 1e-12), 0.4, True, id="just-above"),
        pytest.param(0.3, 0.0883817856027495 * (1 - 1e-12), 0.4, False, id="just-below"),
        pytest.param(0.0, 0.0, 1.0, True, id="level-frictionless"),
    ],
)
def test_rolls_iff_friction_reaches_the_threshold(angle, friction, kappa, expected):
    assert R.rolls(angle, friction, kappa) is expected


def _dop853(angle, friction, kappa, radius, v0, omega0, t_end):
    """The piecewise ODE integrated phase by phase: in a slip until s = 0 (an event), then
    from s = 0 under the rolling rule; returns a function of t giving (x, v, ω), and t*."""
    rhs = R.rolling_ode(angle, friction, kappa, radius, g=G)

    def slip(t, y, sign):
        return y[1] - y[2] * radius

    slip.terminal = True
    y0, sign0 = [0.0, v0, omega0], np.sign(v0 - omega0 * radius)
    pieces, t0, t_star = [], 0.0, math.inf
    if sign0 != 0:
        first = solve_ivp(
            rhs, (0.0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-12,
            args=(sign0,), events=slip, dense_output=True,
        )  # fmt: skip
        pieces.append((0.0, first.sol))
        if first.t_events[0].size:
            t_star = float(first.t_events[0][0])
            t0, y0 = t_star, first.y_events[0][0]
    if sign0 == 0 or math.isfinite(t_star):
        second = solve_ivp(
            rhs, (t0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-12, args=(0.0,),
            dense_output=True,
        )  # fmt: skip
        pieces.append((t0, second.sol))

    def at(t):
        start, sol = next((s, f) for s, f in reversed(pieces) if t >= s)
        return sol(t)

    return at, t_star


CASES = [
    pytest.param(0.3, 0.6, 0.4, 0.0, 0.0, id="rolls-from-rest"),
    pytest.param(0.3, 0.6, 0.4, 2.0, 0.0, id="thrown-down-slides-then-rolls"),
    pytest.param(1.2, 0.1, 0.4, 0.0, 0.0, id="slips-from-rest"),
    pytest.param(0.0, 0.3, 1.0, 2.0, -10.0, id="hoop-backspin-level"),
    pytest.param(0.5, 0.05, 0.5, 0.5, 30.0, id="topspin-then-slips-forward"),
]


@pytest.mark.parametrize(("angle", "friction", "kappa", "v0", "omega0"), CASES)
def test_closed_form_against_dop853(angle, friction, kappa, v0, omega0):
    radius, t_end = 0.1, 1.5
    numeric, t_star = _dop853(angle, friction, kappa, radius, v0, omega0, t_end)
    times = np.linspace(0.0, t_end, 31)
    motion = R.rolling_motion(times, angle, friction, kappa, radius, v0, omega0, g=G)
    got = np.array([numeric(t) for t in times]).T
    assert_allclose(motion.x, got[0], rtol=1e-10, atol=1e-11)
    assert_allclose(motion.v, got[1], rtol=1e-10, atol=1e-11)
    assert_allclose(motion.omega, got[2], rtol=1e-10, atol=1e-10)
    if v0 != omega0 * radius:
        assert motion.roll_time == pytest.approx(t_star, rel=1e-10)


@pytest.mark.parametrize(("angle", "friction", "kappa", "v0", "omega0"), CASES)
def test_energy_falls_by_the_heat(angle, friction, kappa, v0, omega0):
    """E(t) + Q(t) is E0 at every time, and Q grows only while the body slips."""
    radius, mass = 0.1, 2.0
    times = np.linspace(0.0, 1.5, 301)
    m = R.rolling_motion(times, angle, friction, kappa, radius, v0, omega0, mass=mass, g=G)
    energy = mass * (
        0.5 * m.v**2 + 0.5 * kappa * (radius * m.omega) ** 2 - G * math.sin(angle) * m.x
    )
    assert_allclose(energy + m.dissipated, energy[0], atol=1e-11 * max(1.0, abs(energy).max()))
    rolling = np.abs(m.v - m.omega * radius) < 1e-12
    assert np.all(np.diff(m.dissipated)[rolling[1:] & rolling[:-1]] < 1e-12)


def test_a_body_that_cannot_roll_never_does():
    motion = R.rolling_motion(1.0, 1.2, 0.1, 0.4, 0.1, 1.0, 0.0)
    assert math.isinf(motion.roll_time) and math.isnan(motion.roll_speed)
    assert motion.v == pytest.approx(1.0 + R.slipping_acceleration(1.2, 0.1))


@pytest.mark.parametrize(
    ("name", "kwargs"),
    [
        ("angle", {"angle": math.pi / 2}),
        ("friction", {"friction": -0.1}),
        ("kappa", {"kappa": 0.0}),
        ("kappa", {"kappa": 1.5}),
        ("radius", {"radius": 0.0}),
    ],
)
def test_bad_inputs_name_the_argument(name, kwargs):
    args = {"angle": 0.3, "friction": 0.5, "kappa": 0.4, "radius": 0.1, **kwargs}
    with pytest.raises(ValueError, match=name):
        R.rolling_motion(0.0, **args)
