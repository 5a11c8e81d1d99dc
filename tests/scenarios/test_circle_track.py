"""circle_track: observables on exact samples, physics per engine with written bands,
params."""

import math

import numpy as np
import pytest

from mechval.analytic import pendulum
from mechval.runner import execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.base import Trajectory

SCENARIO = SCENARIOS["circle_track"]
PLAN = SCENARIO.report_plan()
MAIN = PLAN.cases[0].params  # θ0 = 0.75 rad, 101 pieces, ρ = 1 m


def test_period_check_value():
    # PHYSICS.md §6's check value (mpmath at 40 digits, correctly rounded): l = 1, θ0 = 1.
    params = SCENARIO.make_params({"radius": 1.0, "theta0": 1.0})
    assert SCENARIO.smooth_period(params) == pytest.approx(2.139137600558689, rel=1e-14)


@pytest.mark.parametrize("theta0", [0.3, 0.75, 1.5])
def test_observables_of_exact_samples_are_exact(theta0):
    """The pendulum's exact motion (analytic.pendulum) on the smooth circle, sampled as an
    engine run is: the elliptic period to the crossings' extraction, no energy lost."""
    params = SCENARIO.make_params(MAIN | {"theta0": theta0})
    times = PLAN.dt * np.arange(round(PLAN.duration / PLAN.dt) + 1)
    motion = pendulum.motion(theta0, 0.0, length=params.radius, g=params.g)
    theta, theta_dot = motion.theta(times), motion.theta_dot(times)
    rho = params.radius
    values = np.column_stack(
        [
            rho * np.sin(theta),
            rho * (1 - np.cos(theta)),
            rho * theta_dot * np.cos(theta),
            rho * theta_dot * np.sin(theta),
            np.full_like(times, np.nan),
        ]
    )
    trajectory = Trajectory(times, values, SCENARIO.channel_names, {"pieces": 0.0})
    result = SCENARIO.compare(params, trajectory)
    assert result["period"].rel_error < 1e-11
    assert abs(result["energy_loss"].measured) < 1e-13


# (options, period band, band of the energy loss over the rigid faceted track's, signed:
# measured / reference), at the plan's main case and dt = 1 ms. Every engine loses at
# least the rigid loss (measured: every ratio above 1), so the bands start at 1: an engine
# that gained energy, or lost less, would fail. The rigid faceted track itself is 2.6e-3
# short of the pendulum (its junction losses shrink the swing, and a smaller swing is
# quicker): that is in every engine's period error.
BANDS = [
    # Soft contact (timeconst 0.02 s): 4.18x the rigid loss (rel_error 3.18), so the swing
    # shrinks faster and the period is 1.3e-2 short. Band (3, 6): within ~1.4x.
    pytest.param("mujoco", {}, 2e-2, (3.0, 6.0), id="mujoco-default"),
    # Stiff contact: the rigid loss to 1% (ratio 1.0076), period 2.7e-3.
    pytest.param("mujoco", {"contact_timeconst": 0.002}, 4e-3, (1.0, 1.05), id="mujoco-stiff"),
    # Speculative contacts with the next piece: 27% more loss (ratio 1.27), period 3.7e-3.
    pytest.param("bullet", {}, 5e-3, (1.15, 1.6), id="bullet-default"),
    # Touching contacts only: 5% (ratio 1.053), period 2.9e-3.
    pytest.param(
        "bullet", {"contact_processing_threshold": 0.0}, 4e-3, (1.0, 1.1), id="bullet-cpt0"
    ),
    # Collision slop 0.1 m: 15% more loss (ratio 1.15), period 2.1e-3.
    pytest.param("pymunk", {}, 4e-3, (1.05, 1.3), id="pymunk-default"),
    # Exact contact geometry: 4.6% (ratio 1.046), period 2.8e-3.
    pytest.param("pymunk", {"collision_slop": 0.0}, 4e-3, (1.0, 1.1), id="pymunk-slop0"),
]


@pytest.mark.parametrize(("engine", "options", "period_band", "loss_band"), BANDS)
def test_engines_on_the_pieces(engine, options, period_band, loss_band):
    spec = make_spec(
        "circle_track", engine, dt=PLAN.dt, duration=PLAN.duration, params=MAIN, options=options
    )
    record = execute(spec)
    assert record.status == "ok", record.message
    period, loss = record.observables["period"], record.observables["energy_loss"]
    assert period.rel_error < period_band
    assert loss_band[0] <= loss.measured / loss.reference <= loss_band[1], loss


def test_textbook_integrates_the_smooth_circle():
    # Symplectic Euler at ω dt = 3.1e-3: a regression pin of the measured 2.99e-7, not a
    # derived value. It differs from the linear estimate (ω dt)²/24 = 4.09e-7 (ρ = 1 m,
    # dt = 1 ms) because the swing's amplitude enters the nonlinear pendulum's error.
    record = execute(make_spec("circle_track", "textbook", dt=PLAN.dt, duration=PLAN.duration))
    assert record.observables["period"].rel_error == pytest.approx(2.99e-7, rel=0.01)
    assert abs(record.observables["energy_loss"].measured) < 1e-5


def test_mujoco_rollout_is_bit_identical_to_the_step_loop():
    records = [
        execute(
            make_spec(
                "circle_track",
                "mujoco",
                dt=PLAN.dt,
                duration=1.0,
                params=MAIN,
                options={"stepping": stepping, "integrator": "RK4"},
            ),
            keep_trajectory=True,
        )
        for stepping in ("mj_step", "rollout")
    ]
    loop, rollout = (r.trajectory.values for r in records)
    assert np.array_equal(loop, rollout, equal_nan=True)


@pytest.mark.parametrize(
    ("values", "field"),
    [
        ({"theta0": 0.0}, "theta0"),
        ({"theta0": math.pi / 2}, "theta0"),
        ({"theta0": -2.0}, "theta0"),
        ({"pieces": 1}, "pieces"),
        ({"radius": 0.0}, "radius"),
        ({"ball_radius": -0.01}, "ball_radius"),
        ({"g": -9.81}, "g"),
    ],
    ids=["zero", "edge-of-track", "beyond", "pieces", "radius", "ball", "g"],
)
def test_bad_params_name_the_field(values, field):
    with pytest.raises(ValueError, match=field):
        SCENARIO.make_params(values)
