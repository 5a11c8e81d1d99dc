"""landing_times on exact samples: ballistic flights, late contact detection, soft contact."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mechval.analytic import contact as exact
from mechval.scenarios import measure

G = 9.81


@pytest.mark.parametrize(
    ("restitution", "dt"),
    [(1.0, 1e-3), (0.8, 1e-3), (0.8, 2.5e-4), (0.5, 1e-3)],
    ids=["elastic", "e0.8", "e0.8-fine", "e0.5"],
)
def test_landings_of_the_exact_bounce_are_its_impact_times(restitution, dt):
    # The exact bouncing ball sampled every dt: each flight is a parabola, so its
    # extrapolation to the floor is exact to rounding, whatever the phase of the samples.
    times = dt * np.arange(int(round(3.0 / dt)) + 1)
    motion = exact.bounce_trajectory(times, 1.0, restitution, g=G)
    landings = measure.landing_times(times, motion.z, motion.v, G)
    # The first five at most (three in 3 s at e = 1): the last flights before t_inf are
    # shorter than dt.
    compared = landings[:5]
    assert len(compared) >= 3
    expected = exact.impact_times(1.0, restitution, len(compared), g=G)
    assert_allclose(compared, expected, rtol=0, atol=1e-12)


def test_a_contact_found_a_step_late_lands_where_the_flight_meets_the_floor():
    # Free fall from 1 m sampled every 1 ms into the floor (z < 0 at the first sample past
    # it), then reversed a step later, as a rigid engine does: the landing is the root of
    # the flight's own parabola, sqrt(2/g).
    dt = 1e-3
    t = dt * np.arange(1000)
    z = 1.0 - 0.5 * G * t**2
    v = -G * t
    hit = int(np.argmax(z < 0))
    v[hit + 1 :] = -v[hit]  # the impulse comes in the step after the penetration
    z[hit + 1 :] = z[hit] + v[hit + 1] * (t[hit + 1 :] - t[hit])
    landings = measure.landing_times(t, z, v, G)
    assert landings.shape == (1,)
    assert_allclose(landings[0], np.sqrt(2 / G), rtol=0, atol=1e-12)


def test_a_soft_contact_lands_at_its_start_not_at_its_deepest_point():
    # A ball falling at 1 m/s onto a linear spring (ω = 200 rad/s) from 0.1 m, sampled
    # finely: the landing is the onset of contact, t = 0.1 s (constant speed, g = 0 here
    # so that the flight is a straight line), not the reversal a quarter period later.
    dt = 1e-5
    t = dt * np.arange(int(0.2 / dt))
    omega = 200.0
    onset = 0.1
    z = np.where(t < onset, 0.1 - t, -np.sin(omega * (t - onset)) / omega)
    v = np.where(t < onset, -1.0, -np.cos(omega * (t - onset)))
    landings = measure.landing_times(t, z, v, 0.0)
    assert_allclose(landings[0], onset, rtol=0, atol=1e-12)


def test_a_body_at_rest_never_lands_again():
    t = 1e-3 * np.arange(100)
    assert measure.landing_times(t, np.zeros_like(t), np.zeros_like(t), G).size == 0


@pytest.mark.parametrize("dt", [1e-3, 2.5e-4])
def test_semi_implicit_eulers_free_fall_lands_half_a_step_early(dt):
    # A run of known discrete error: semi-implicit Euler's free fall from rest at h, v_n =
    # −g n dt, z_n = h − g dt² n(n+1)/2 (every engine here steps it so). The estimator
    # extrapolates from the last sample above the floor along z_k + v_k s − ½ g s², so its
    # landing is t_k + (v_k + √(v_k² + 2 g z_k))/g exactly; the samples lie on the parabola
    # h − ½ g (t + dt/2)² + g dt²/8, half a step ahead of the exact one: the landing is
    # √(2h/g) − dt/2 to O(dt²) (the claims first-landing-half-step-* measure it in each
    # engine).
    h = 1.0
    n = np.arange(int(0.6 / dt))
    t, v = n * dt, -G * n * dt
    z = h - G * dt**2 * n * (n + 1) / 2
    k = int(np.flatnonzero(z >= 0)[-1])
    after = k + 1
    v[after:], z[after:] = 0.0, z[after]  # stopped at the first sample inside: a landing
    landings = measure.landing_times(t, z, v, G)
    expected = t[k] + (v[k] + np.sqrt(v[k] ** 2 + 2 * G * z[k])) / G
    assert landings.shape == (1,)
    assert_allclose(landings[0], expected, rtol=0, atol=1e-12)
    assert_allclose(landings[0], np.sqrt(2 * h / G) - dt / 2, rtol=0, atol=dt**2)
