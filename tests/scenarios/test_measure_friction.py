"""The friction measurements of scenarios/measure.py on exact samples.

Each expected value is a closed form of the sampled function (no engine): a constant
deceleration to rest, a uniform creep, points on and off a line. The tolerances are the
measurement's own error, which for these polynomial samples is rounding.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mechval.scenarios import measure

DT = 1e-3


def _deceleration_to_rest(v0: float, deceleration: float, duration: float = 1.0):
    times = np.arange(0, duration + DT / 2, DT)
    return times, np.maximum(v0 - deceleration * times, 0.0)


@pytest.mark.parametrize(("v0", "deceleration"), [(2.0, 4.905), (0.7, 9.81), (3.0, 1.3)])
def test_stop_time_of_a_constant_deceleration_is_exact(v0, deceleration):
    # v0/a falls between samples (none of these is a multiple of 1 ms): rest_time alone
    # would be early by threshold/a; the fitted line's root is exact to rounding.
    times, speed = _deceleration_to_rest(v0, deceleration, duration=3.0)
    stopped = measure.stop_time(times, speed, threshold=0.01 * v0)
    assert stopped == pytest.approx(v0 / deceleration, rel=1e-12, abs=0)


def test_stop_time_ignores_chatter_below_the_threshold():
    # A first-order integrator that overshoots v = 0 chatters there below one step's speed
    # change a dt; the samples at rest are left out of the fit, so the stop is still exact.
    v0, a = 2.0, 4.905
    times, speed = _deceleration_to_rest(v0, a)
    resting = times > v0 / a
    speed[resting] = 0.5 * a * DT * (1 + np.cos(1e3 * times[resting])) / 2
    assert measure.stop_time(times, speed, threshold=2 * a * DT) == pytest.approx(
        v0 / a, rel=1e-12, abs=0
    )


def test_stop_time_when_it_never_rests_or_never_moved():
    times = np.arange(0, 1, DT)
    assert measure.stop_time(times, 1.0 + 0 * times, threshold=0.01) is None
    assert measure.stop_time(times, 0 * times, threshold=0.01) == 0.0


def test_mean_rate_of_a_uniform_creep_from_a_time_on():
    times = np.arange(0, 2 + DT / 2, DT)
    position = np.where(times < 1, 0.3 * times**2, 0.3 + 2.5e-3 * (times - 1))
    assert measure.mean_rate(times, position, since=1.0) == pytest.approx(2.5e-3, rel=1e-9)
    with pytest.raises(ValueError, match="two samples"):
        measure.mean_rate(times, position, since=5.0)


def test_line_offsets_along_and_across_a_heading():
    heading = math.pi / 6
    along = np.array([0.0, 0.5, 1.0, 2.0])
    across = np.array([0.0, 0.1, -0.2, 0.3])  # signed offsets to the left of the line
    origin = (0.4, -1.2)
    x = origin[0] + along * math.cos(heading) - across * math.sin(heading)
    y = origin[1] + along * math.sin(heading) + across * math.cos(heading)
    offsets = measure.line_offsets(x, y, origin, heading)
    assert_allclose(offsets.along, along, rtol=0, atol=1e-15)
    assert_allclose(offsets.across, np.abs(across), rtol=0, atol=1e-15)
