"""measure.circle_tangent on exact points: the involute of a string wound on a circle."""

import numpy as np
from numpy.testing import assert_allclose

from mechval.scenarios import measure


def test_circle_tangent_of_the_involute_gives_back_free_length_and_wound_angle():
    # The involute x = R cos φ − L sin φ, y = R sin φ + L cos φ (docs/physics.md §10) is, by
    # construction, the point at distance L along the tangent at φ: the function must give
    # back L and φ exactly, past a half turn too (the unwrap).
    radius = 0.1
    phi = np.linspace(0.0, 6.0, 601)
    free = 1.0 - radius * phi
    x = radius * np.cos(phi) - free * np.sin(phi)
    y = radius * np.sin(phi) + free * np.cos(phi)
    tangent = measure.circle_tangent(x, y, radius)
    assert_allclose(tangent.length, free, rtol=0, atol=1e-14)
    assert_allclose(tangent.angle, phi, rtol=0, atol=1e-13)


def test_a_point_on_the_circle_has_no_free_length():
    tangent = measure.circle_tangent([0.1, 0.0], [0.0, 0.1], 0.1)
    assert_allclose(tangent.length, [0.0, 0.0], atol=1e-17)
    assert_allclose(tangent.angle, [0.0, np.pi / 2], atol=1e-15)
