"""circle_track: observables on exact samples, each option set against the scenario's bands,
params."""

import math

import numpy as np
import pytest

from mechval.analytic import pendulum
from mechval.runner import execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.base import Trajectory
from mechval.verdicts import KNOWN_LIMIT, NO_BAND, PASS, verdict

SCENARIO = SCENARIOS["circle_track"]
PLAN = SCENARIO.report_plan()
MAIN = PLAN.cases[0].params  # θ0 = 0.75 rad, 101 pieces, ρ = 1 m


def test_period_check_value():
    # docs/physics.md §6's check value (mpmath at 40 digits, correctly rounded): l = 1, θ0 = 1.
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
            np.full_like(times, np.nan),  # no contact force
            np.full_like(times, np.nan),  # no contacts
        ]
    )
    trajectory = Trajectory(times, values, SCENARIO.channel_names, {"pieces": 0.0})
    result = SCENARIO.compare(params, trajectory)
    assert result["period"].rel_error < 1e-11
    assert abs(result["energy_loss"].measured) < 1e-13


@pytest.mark.parametrize(("engine", "options"), PLAN.option_sets, ids=str)
def test_each_option_set_meets_the_scenarios_bands(engine, options):
    """The plan's main case in every option set of the report, judged by the scenario's own
    band table (the bands are predictions: within 3 times, and not 100 times below). The
    textbook's smooth circle has no junctions: its energy loss is its own bounded drift."""
    spec = make_spec(
        "circle_track", engine, dt=PLAN.dt, duration=PLAN.duration, params=MAIN, options=options
    )
    record = execute(spec)
    assert record.status == "ok", record.message
    for observable in ("period", "energy_loss"):
        judged = verdict(record, observable)
        assert judged.verdict in (PASS, KNOWN_LIMIT, NO_BAND), (observable, judged)
    assert verdict(record, "period").verdict != NO_BAND  # every option set's period is judged
    if engine == "textbook":
        assert abs(record.observables["energy_loss"].measured) < 1e-5


def test_mujoco_period_shortfall_is_a_known_limit():
    # The 1 % period failure of the first build: now MuJoCo's known limit, predicted by the
    # faceted model with its junction cost (claims mujoco-period-is-the-loss, -junction-cost).
    record = execute(
        make_spec("circle_track", "mujoco", dt=PLAN.dt, duration=PLAN.duration, params=MAIN)
    )
    judged = verdict(record, "period")
    assert judged.verdict == KNOWN_LIMIT, judged
    assert record.observables["period"].measured < record.observables["period"].reference
    assert "junction cost" in record.observables["period"].note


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
        ({"piece_thickness": -0.02}, "piece_thickness"),
        ({"piece_overlap": -1.0}, "piece_overlap"),
    ],
    ids=["zero", "edge-of-track", "beyond", "pieces", "radius", "ball", "g", "thick", "overlap"],
)
def test_bad_params_name_the_field(values, field):
    with pytest.raises(ValueError, match=field):
        SCENARIO.make_params(values)
