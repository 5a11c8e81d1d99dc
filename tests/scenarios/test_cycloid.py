"""cycloid: observables on exact samples, each option set against the scenario's bands, params."""

import math

import numpy as np
import pytest

from mechval.analytic import curves
from mechval.runner import execute, make_spec
from mechval.scenarios import SCENARIOS, measure, tracks
from mechval.scenarios.base import Trajectory
from mechval.verdicts import KNOWN_LIMIT, NO_BAND, PASS, verdict

SCENARIO = SCENARIOS["cycloid"]
PLAN = SCENARIO.report_plan()
MAIN = PLAN.cases[0].params  # ψ0 = 1.5 rad, 101 pieces, R = 0.25 m


def test_period_check_value():
    # docs/physics.md §5's check value: R = 1, g = 9.81 → 4π√(1/9.81), matched there by DOP853.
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
        + [np.full_like(times, np.nan)] * 2  # no contact force, no contacts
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


@pytest.mark.parametrize(("engine", "options"), PLAN.option_sets, ids=str)
def test_each_option_set_meets_the_scenarios_bands(engine, options):
    """The plan's main case in every option set of the report, judged by the scenario's own
    band table (the bands are predictions: within 3 times, and not 100 times below)."""
    spec = make_spec(
        "cycloid", engine, dt=PLAN.dt, duration=PLAN.duration, params=MAIN, options=options
    )
    record = execute(spec)
    assert record.status == "ok", record.message
    for observable in ("period", "energy_loss"):
        judged = verdict(record, observable)
        assert judged.verdict in (PASS, KNOWN_LIMIT, NO_BAND), (observable, judged)
    if engine != "textbook":
        assert "rigid faceted track" in record.observables["period"].note
        assert "rigid faceted track" in record.observables["energy_loss"].note


def test_textbook_period_is_symplectic_eulers_exact_discrete_period():
    """On the smooth cycloid s̈ = −ω² s is linear: symplectic Euler's samples are exactly a
    sinusoid of frequency Ω, 2 sin(Ω h / 2) = ω h, so its period is off by
    ω h / (2 asin(ω h / 2)) − 1 (−(ω h)²/24 to leading order), to the crossings' extraction
    (Hermite on samples whose velocity is half a step out of phase with their position:
    measured 7e-11 of T here, against 4e-7 of the error itself)."""
    params = SCENARIO.make_params(MAIN)
    omega = math.sqrt(params.g / (4 * params.radius))
    exact = omega * PLAN.dt / (2 * math.asin(omega * PLAN.dt / 2)) - 1
    record = execute(make_spec("cycloid", "textbook", dt=PLAN.dt, duration=PLAN.duration))
    period = record.observables["period"]
    assert period.measured / period.reference - 1 == pytest.approx(exact, rel=0, abs=1e-9)
    # It has no junctions, so its energy loss is its own bounded energy error.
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
    assert np.nanmax(loop[:, tracks.CONTACTS]) >= 2  # the double contact near a junction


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
        ({"piece_thickness": 0.0}, "piece_thickness"),
        ({"piece_overlap": -0.01}, "piece_overlap"),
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
        "thickness",
        "overlap",
    ],
)
def test_bad_params_name_the_field(values, field):
    with pytest.raises(ValueError, match=field):
        SCENARIO.make_params(values)
