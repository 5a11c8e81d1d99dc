"""cycloid: observables on exact samples, physics per engine with written bands, params."""

import math

import numpy as np
import pytest

from mechval.analytic import curves
from mechval.runner import execute, make_spec
from mechval.scenarios import SCENARIOS, measure, tracks
from mechval.scenarios.base import Trajectory

SCENARIO = SCENARIOS["cycloid"]
PLAN = SCENARIO.report_plan()
MAIN = PLAN.cases[0].params  # ψ0 = 1.5 rad, 101 pieces, R = 0.25 m


def test_period_check_value():
    # PHYSICS.md §5's check value: R = 1, g = 9.81 → 4π√(1/9.81), matched there by DOP853.
    params = SCENARIO.make_params({"radius": 1.0})
    assert SCENARIO.smooth_period(params) == pytest.approx(4.012133361421295, rel=1e-15)


@pytest.mark.parametrize("psi0", [0.3, 1.5, 3.0])
def test_observables_of_exact_samples_are_exact(psi0):
    """The smooth cycloid's exact motion (analytic.curves.cycloid_motion), sampled as an
    engine run is: the period is 4π√(R/g) to the crossings' extraction and no energy is
    lost."""
    params = SCENARIO.make_params(MAIN | {"psi0": psi0})
    times = PLAN.dt * np.arange(round(PLAN.duration / PLAN.dt) + 1)
    state = curves.cycloid_motion(params.radius, psi0, times, g=params.g)
    half = state.psi / 2
    values = np.column_stack(
        [state.x, state.z, state.s_dot * np.cos(half), state.s_dot * np.sin(half)]
        + [np.full_like(times, np.nan)]
    )
    trajectory = Trajectory(times, values, SCENARIO.channel_names, {"pieces": 0.0})
    result = SCENARIO.compare(params, trajectory)
    assert result["period"].rel_error < 1e-11
    assert abs(result["energy_loss"].measured) < 1e-13


def test_faceting_error_grows_as_the_amplitude_shrinks():
    """The rigid faceted track's own period (the reference's exact solution): a small
    swing crosses few of the 101 pieces."""
    errors = {}
    for psi0 in (0.3, 1.5):
        params = SCENARIO.make_params(MAIN | {"psi0": psi0})
        faceted = SCENARIO.reference(params, {"pieces": 101.0}).faceted
        period = measure.mean_period(np.asarray(faceted.crossings[:3]))
        errors[psi0] = abs(period / SCENARIO.smooth_period(params) - 1)
    assert errors[0.3] > 10 * errors[1.5]
    assert 1e-3 < errors[0.3] < 1e-2  # within a percent at 101 pieces even there


# (options, period band, band of the energy loss over the rigid faceted track's, signed:
# measured / reference), at the plan's main case and dt = 1 ms. Measured values beside
# each. Every engine loses at least the rigid loss (measured: every ratio above 1), so
# the bands start at 1: an engine that gained energy, or lost less, would fail.
BANDS = [
    # Soft contact (timeconst 0.02 s sinks the resting ball 0.37 mm and rounds each
    # corner): the period is close (8e-5), but it loses 4.34x the rigid track's energy per
    # period (rel_error 3.34). Band (3, 6): the soft contact's excess, within ~1.4x.
    pytest.param("mujoco", {}, 1e-3, (3.0, 6.0), id="mujoco-default"),
    # Stiff contact (timeconst 2 dt): the rigid model to 2% (ratio 1.019), period 1.6e-4.
    pytest.param("mujoco", {"contact_timeconst": 0.002}, 1e-3, (1.0, 1.05), id="mujoco-stiff"),
    # Bullet's default processing threshold takes in the next piece's contact early:
    # 31% more loss (ratio 1.31), period 4.5e-4.
    pytest.param("bullet", {}, 2e-3, (1.15, 1.6), id="bullet-default"),
    # Only touching contacts: 5% (ratio 1.054) above the rigid loss, period 1.5e-4.
    pytest.param(
        "bullet", {"contact_processing_threshold": 0.0}, 1e-3, (1.0, 1.1), id="bullet-cpt0"
    ),
    # Collision slop 0.1 m (5 ball radii) lets the ball sink: ratio 1.16, period 5.4e-4.
    pytest.param("pymunk", {}, 2e-3, (1.05, 1.3), id="pymunk-default"),
    # Exact contact geometry: ratio 1.065, period 1.3e-4.
    pytest.param("pymunk", {"collision_slop": 0.0}, 1e-3, (1.0, 1.12), id="pymunk-slop0"),
]


@pytest.mark.parametrize(("engine", "options", "period_band", "loss_band"), BANDS)
def test_engines_on_the_pieces(engine, options, period_band, loss_band):
    spec = make_spec(
        "cycloid", engine, dt=PLAN.dt, duration=PLAN.duration, params=MAIN, options=options
    )
    record = execute(spec)
    assert record.status == "ok", record.message
    period, loss = record.observables["period"], record.observables["energy_loss"]
    assert period.rel_error < period_band
    assert loss_band[0] <= loss.measured / loss.reference <= loss_band[1], loss
    assert "rigid faceted track" in period.note and "rigid faceted track" in loss.note


def test_textbook_integrates_the_smooth_cycloid():
    # Symplectic Euler at ω dt = 3.1e-3: period error (ω dt)²/24 = 4e-7 (measured 4.09e-7);
    # it has no junctions, so its energy loss is its own bounded energy error.
    record = execute(make_spec("cycloid", "textbook", dt=PLAN.dt, duration=PLAN.duration))
    assert record.observables["period"].rel_error == pytest.approx(4.09e-7, rel=0.01)
    assert abs(record.observables["energy_loss"].measured) < 1e-5
    assert record.observables["energy_loss"].rel_error is None  # the exact loss is 0


def test_mujoco_rollout_is_bit_identical_to_the_step_loop():
    records = [
        execute(
            make_spec(
                "cycloid",
                "mujoco",
                dt=PLAN.dt,
                duration=1.0,
                params=MAIN,
                options={"stepping": stepping},
            ),
            keep_trajectory=True,
        )
        for stepping in ("mj_step", "rollout")
    ]
    loop, rollout = (r.trajectory.values for r in records)
    assert np.array_equal(loop, rollout, equal_nan=True)
    assert np.nanmax(loop[:, tracks.CONTACT_FORCE]) > 0  # the touch sensor sees the track


@pytest.mark.parametrize(
    ("values", "field"),
    [
        ({"psi0": 0.0}, "psi0"),
        ({"psi0": math.pi}, "psi0"),
        ({"psi0": -4.0}, "psi0"),
        ({"pieces": 2}, "pieces"),
        ({"pieces": 3.5}, "pieces"),
        ({"radius": -1.0}, "radius"),
        ({"ball_radius": 0.0}, "ball_radius"),
        ({"g": 0.0}, "g"),
    ],
    ids=[
        "psi0-zero",
        "psi0-cusp",
        "psi0-beyond",
        "pieces-2",
        "pieces-fraction",
        "radius",
        "ball",
        "g",
    ],
)
def test_bad_params_name_the_field(values, field):
    with pytest.raises(ValueError, match=field):
        SCENARIO.make_params(values)
