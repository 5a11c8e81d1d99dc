"""The sliding block's shared pieces (scenarios/block.py): the textbook update in one
coordinate, which the incline's and the slide's bands take as each method's exact discrete
answer, against the textbook engine's own runs of both scenarios."""

import math

import pytest
from numpy.testing import assert_allclose

from mechval.engines.textbook import METHODS
from mechval.runner import OK, execute, make_spec
from mechval.scenarios import block
from mechval.scenarios.incline import InclineParams, slope_acceleration

DT, DURATION = 1e-3, 1.5
STEPS = round(DURATION / DT)
# A few ulps of positions of a few metres: RK4's stage sums associate differently in the
# engine's vectorised update (the Eulers and velocity Verlet agree bit for bit).
ROUNDING = 1e-14


def _positions(scenario, channel, params, method):
    spec = make_spec(
        scenario, "textbook", dt=DT, duration=DURATION, params=params, options={"method": method}
    )
    record = execute(spec, keep_trajectory=True)
    assert record.status == OK, record.message
    return record.trajectory[channel]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("speed", [1.0, -2.0])
def test_method_positions_are_the_textbook_incline(method, speed):
    # Thrown down at 0.3 rad (stops, then chatters) and up at 0.8 rad (stops, slides back):
    # both cross the jump of the force at ṡ = 0.
    params = {"angle": 0.3 if speed > 0 else 0.8, "friction": 0.5, "speed": speed}
    accel = slope_acceleration(InclineParams(**params))
    expected = block.method_positions(method, accel, DT, STEPS, speed)
    assert_allclose(_positions("incline", "s", params, method), expected, rtol=0, atol=ROUNDING)


@pytest.mark.parametrize("method", METHODS)
def test_method_positions_are_the_textbook_slide_along_x(method):
    deceleration = 0.5 * 9.81

    def accel(v):
        return 0.0 if v == 0.0 else -math.copysign(deceleration, v)

    # It stops at v0/(μ g) = 0.41 s, within the run: the comparison crosses the jump.
    params = {"speed": 2.0, "direction": 0.0, "friction": 0.5}
    expected = block.method_positions(method, accel, DT, STEPS, 2.0)
    assert_allclose(_positions("slide", "x", params, method), expected, rtol=0, atol=ROUNDING)
