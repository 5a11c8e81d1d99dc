"""The rolling body: measurement on exact samples, then each engine against the exact
motion at the report's cases (1.2 s at dt = 1 ms, the issue's α = 0.3, μ = 0.6, κ = 0.4),
judged by the scenario's bands where it has one and by the physics asserted here.
"""

import math

import numpy as np
import pytest

from mechval.runner import OK, execute, make_spec
from mechval.scenarios import SCENARIOS, rolling
from mechval.scenarios.base import Trajectory
from mechval.verdicts import verdict

ROLLING = SCENARIOS["rolling"]
DT, DURATION = 1e-3, rolling.DURATION
CASES = {
    "rolls": dict(rolling.ROLLING.params),
    "level-slide": dict(rolling.LEVEL_SLIDE.params),
    "backspin": dict(rolling.BACKSPIN.params),
    "slips": dict(rolling.SLIPS.params),
    "incline-slide": dict(rolling.INCLINE_SLIDE.params),
}


def _record(engine, params, options=None, dt=DT):
    spec = make_spec("rolling", engine, dt=dt, duration=DURATION, params=params, options=options)
    record = execute(spec, keep_trajectory=True)
    assert record.status == OK, record.message
    return record


def _exact_trajectory(params_values, dt=DT) -> Trajectory:
    params = ROLLING.make_params(params_values)
    times = dt * np.arange(round(DURATION / dt) + 1)
    motion = rolling.motion(params, times)
    values = np.column_stack([motion.x, motion.v, motion.omega, np.zeros_like(times)])
    return Trajectory(times, values, ROLLING.channel_names)


# --- (1) the observables of exact samples are exact -----------------------------------


@pytest.mark.parametrize(
    ("case", "unavailable"),
    [
        ("rolls", {"roll_time", "roll_speed"}),  # it never slips
        ("level-slide", {"acceleration"}),  # rolls on the level: a = 0
        ("backspin", {"acceleration"}),
        ("slips", {"slip_speed", "roll_time", "roll_speed"}),  # never rolls
        ("incline-slide", set()),
    ],
)
def test_exact_samples_give_exact_observables(case, unavailable):
    params = CASES[case]
    compared = ROLLING.compare(ROLLING.make_params(params), _exact_trajectory(params))
    assert {name for name, c in compared.items() if c.measured is None} == unavailable
    for name, comparison in compared.items():
        if comparison.measured is None:
            continue
        error = comparison.rel_error if comparison.rel_error is not None else comparison.abs_error
        assert error < 1e-12, (name, comparison)


def test_exact_rolling_reference_values():
    """The report's cases at the closed form's numbers (docs/physics.md §11)."""
    level = rolling.motion(ROLLING.make_params(CASES["level-slide"]), DURATION)
    assert level.roll_time == pytest.approx(2.0 / (3.5 * 0.3 * 9.81), rel=1e-14)
    assert level.roll_speed == pytest.approx(2.0 / 1.4, rel=1e-14)
    rolls = rolling.motion(ROLLING.make_params({}), DURATION)
    assert rolls.second.acceleration == pytest.approx(9.81 * math.sin(0.3) / 1.4, rel=1e-15)


# --- (2) each engine, judged ----------------------------------------------------------


@pytest.mark.parametrize("engine", ["mujoco", "bullet", "pymunk", "textbook"])
@pytest.mark.parametrize("case", list(CASES))
def test_every_band_passes_and_every_flag_matches(engine, case):
    record = _record(engine, CASES[case])
    assert record.observables["rolls"].abs_error == 0.0
    for name in ROLLING.observable_names:
        judged = verdict(record, name)
        assert judged.verdict in ("pass", "no band", "unavailable"), (name, judged)


@pytest.mark.parametrize("engine", ["bullet", "pymunk"])
def test_hard_contacts_roll_and_slip_exactly(engine):
    rolls = _record(engine, CASES["rolls"]).observables
    assert rolls["acceleration"].rel_error < 1e-12
    assert rolls["slip_speed"].abs_error < 1e-12
    slide = _record(engine, CASES["level-slide"]).observables
    assert slide["roll_time"].rel_error < 1e-12
    assert slide["roll_speed"].rel_error < 1e-12


def test_mujoco_rolls_short_by_its_depth():
    """MuJoCo's acceleration error, at the issue's case, is the depth model's to 5 %, and
    it rolls (slip under 1 % of ROLL_SLIP)."""
    record = _record("mujoco", CASES["rolls"])
    params = ROLLING.make_params(CASES["rolls"])
    late = record.trajectory.times >= 0.5 * DURATION
    depth = -float(np.mean(record.trajectory["lift"][late]))
    acceleration = record.observables["acceleration"]
    signed = (acceleration.measured - acceleration.reference) / acceleration.reference
    assert signed == pytest.approx(rolling.depth_error(params, depth), rel=0.05)
    assert 1e-5 < record.observables["slip_speed"].abs_error < 0.01 * rolling.ROLL_SLIP


def test_textbook_chatter_is_the_predicted_step():
    """The symplectic Euler's slip speed once rolling is within [1/2, 1] of the band's
    chatter model (μ g cos α (1 + 1/κ) + g sin α) dt."""
    record = _record("textbook", CASES["rolls"])
    predicted = rolling.chatter(
        type("Run", (), {"p": ROLLING.make_params(CASES["rolls"]), "dt": DT})
    )
    assert 0.5 * predicted <= record.observables["slip_speed"].abs_error <= predicted


def test_conditions_are_checked():
    with pytest.raises(ValueError, match="kappa"):
        ROLLING.make_params({"kappa": 1.5})
    with pytest.raises(ValueError, match="condim"):
        ROLLING.make_params({"condim": 4})
    with pytest.raises(ValueError, match="angle"):
        ROLLING.make_params({"angle": math.pi / 2})
