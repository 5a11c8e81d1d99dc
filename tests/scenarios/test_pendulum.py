"""The pendulum scenario's own machinery: observables extracted from exact samples, notes."""

import math

import numpy as np
import pytest

from mechval.analytic import pendulum as exact
from mechval.runner import execute, make_spec
from mechval.scenarios import SCENARIOS, Trajectory
from mechval.scenarios.pendulum import measured_period

PENDULUM = SCENARIOS["pendulum"]


def exact_trajectory(params, dt, duration, inertia_ratio=0.0):
    """The exact solution sampled like an engine run, tension from the exact motion."""
    motion = PENDULUM.motion(params, inertia_ratio)
    times = dt * np.arange(round(duration / dt) + 1)
    theta, theta_dot = motion.theta(times), motion.theta_dot(times)
    tension = params.mass * params.g * motion.tension_over_weight(times)
    rod = np.full_like(times, params.length)
    energy = np.full_like(times, np.nan)  # a reduced-coordinate model: E from θ and θ̇
    values = np.column_stack([theta, theta_dot, tension, rod, energy])
    return Trajectory(times, values, PENDULUM.channel_names, {"inertia_ratio": inertia_ratio})


@pytest.mark.parametrize(
    ("theta0", "omega0"),
    [
        pytest.param(0.1, 0.0, id="small"),
        pytest.param(2.0, 0.0, id="large"),
        pytest.param(3.1, 0.0, id="near-top"),
        pytest.param(0.0, 10.0, id="rotation"),
        pytest.param(0.0, -10.0, id="rotation-backwards"),
        pytest.param(8.0, 1.0, id="oscillation-about-2pi"),
    ],
)
def test_observables_of_the_exact_samples_are_exact(theta0, omega0):
    # Sampled at the coarsest dt of the suite: the crossings' cubic Hermite interpolation
    # has error O(dt⁴); it must sit far below every method's error (RK4 at 1 ms: 1e-12).
    params = PENDULUM.make_params({"theta0": theta0, "omega0": omega0})
    results = PENDULUM.compare(params, exact_trajectory(params, dt=1e-3, duration=20))
    assert results["period"].rel_error < 2e-13
    assert results["phase"].abs_error < 1e-12
    assert results["energy_drift"].measured < 1e-12
    assert results["tension"].measured < 1e-12
    assert results["tension_residual"].measured < 1e-12
    assert results["constraint_violation"].measured == 0.0


def test_period_extraction_converges_fast_with_dt():
    # At dt = 0.02 (crossings from 50 samples per swing) the Hermite error is still ~1e-9.
    params = PENDULUM.make_params({"theta0": 2.0})
    results = PENDULUM.compare(params, exact_trajectory(params, dt=0.02, duration=20))
    assert results["period"].rel_error < 1e-8


def test_fewer_than_two_crossings_is_unavailable_not_zero():
    params = PENDULUM.make_params({"theta0": 1.0})
    short = exact_trajectory(params, dt=1e-3, duration=1.5)  # T = 2.14 s
    assert PENDULUM.compare(params, short)["period"].measured is None
    times = short.times
    assert (
        measured_period(
            times, short["theta"], short["theta_dot"], exact.PendulumRegime.OSCILLATION, 0.0
        )
        is None
    )


def test_oscillation_that_goes_over_the_top_is_measured_as_the_rotation_it_became():
    # Explicit Euler gains ~0.07 m g l in 20 s; at 3.1 rad from rest 0.00087 is enough.
    spec = make_spec(
        "pendulum",
        "textbook",
        dt=1e-3,
        duration=20,
        params={"theta0": 3.1},
        options={"method": "explicit_euler"},
    )
    record = execute(spec)
    period = record.observables["period"]
    assert period.measured is not None
    assert period.rel_error > 0.1  # a rotation's turn is nothing like the exact swing
    assert "go over the top" in period.note


def test_note_when_bob_inertia_changes_the_regime():
    # On the point mass's separatrix, Bullet's maximal-coordinate bob (ρ = 1e-3) has
    # e = 1 + 2e-3: its exact motion is a rotation, and the record says so beside the
    # period. MuJoCo's ρ = 2e-15 stays within the rounding of the separatrix.
    separatrix = {"theta0": 0.0, "omega0": 2 * math.sqrt(9.81)}
    maximal = execute(
        make_spec(
            "pendulum",
            "bullet",
            dt=1e-3,
            duration=20,
            params=separatrix,
            options={"coordinates": "maximal"},
        )
    )
    assert "its exact motion is a rotation" in maximal.observables["period"].note
    mujoco = execute(make_spec("pendulum", "mujoco", dt=1e-3, duration=2, params=separatrix))
    assert mujoco.observables["period"].measured is None
    assert "undefined on the separatrix" in mujoco.observables["period"].note
    textbook = execute(make_spec("pendulum", "textbook", dt=1e-3, duration=2, params=separatrix))
    assert "no constraint force" in textbook.observables["tension"].note


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"length": 0.0}, "parameter length must be > 0"),
        ({"g": -1.0}, "parameter g must be > 0"),
        ({"theta0": -math.pi}, "upright equilibrium"),
        ({"theta0": "nan"}, "parameter theta0 must be finite"),
        ({"omega0": "fast"}, "parameter omega0 must be a number"),
    ],
)
def test_params_name_the_bad_field(values, message):
    with pytest.raises(ValueError, match=message):
        PENDULUM.make_params(values)
