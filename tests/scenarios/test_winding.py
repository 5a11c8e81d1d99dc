"""The winding string: observables exact on exact samples, MuJoCo's tendon and the textbook
methods measured with their bands, the wrap's flip located, bad params refused."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mechval.analytic import winding as exact
from mechval.runner import OK, UNSUPPORTED, execute, make_spec
from mechval.scenarios import SCENARIOS, measure
from mechval.scenarios.base import Trajectory
from mechval.scenarios.winding import DURATION, LIMIT_TIMECONST, flip_angle, flip_time

WINDING = SCENARIOS["winding"]
DT = 1e-3  # the report's step


def exact_trajectory(params, dt=DT, duration=DURATION) -> Trajectory:
    """analytic/winding.py's closed form sampled every dt like an engine run."""
    times = dt * np.arange(int(round(duration / dt)) + 1)
    state = exact.winding_motion(
        times, params.free_length, params.radius, params.speed, mass=params.mass
    )
    columns = {
        "x": state.x,
        "y": state.y,
        "vx": state.vx,
        "vy": state.vy,
        "tension": state.tension,
        "string_length": np.full_like(times, params.free_length),
    }
    values = np.column_stack([columns[name] for name in WINDING.channel_names])
    return Trajectory(times, values, WINDING.channel_names)


@pytest.mark.parametrize(
    "params", [{}, {"free_length": 2.0, "speed": 2.0}, {"radius": 0.3}], ids=["slow", "fast", "R"]
)
def test_observables_of_exact_samples_are_exact(params):
    chosen = WINDING.make_params(params)
    duration = min(
        DURATION, 0.9 * exact.wind_up_time(chosen.free_length, chosen.radius, chosen.speed)
    )
    observables = WINDING.compare(chosen, exact_trajectory(chosen, duration=duration))
    # The tangent from the involute's points gives L back to rounding (1e-15 m).
    assert observables["free_length"].measured < 1e-13
    assert observables["tension"].measured < 1e-13
    assert observables["speed_drift"].measured < 1e-14
    assert observables["stretch"].measured == 0.0


def _run(engine, options=None, duration=DURATION, dt=DT, **params):
    record = execute(
        make_spec(
            "winding", engine, dt=dt, duration=duration, params=params, options=options or {}
        ),
        keep_trajectory=True,
    )
    assert record.status == OK, record.message
    return record


def test_mujoco_string_within_its_measured_band():
    # Measured at the defaults, dt = 1 ms, 2.5 s: the soft length limit (solreflimit 0.02 s)
    # stretches the string by 0.56 mm and its damping costs 5.9e-4 of the speed, so the free
    # length is off by 0.92 mm at the end. Its force starts at 0 (no violation at t = 0),
    # reaches the tension at 0.02 s, overshoots by 13% at 0.05 s and settles by 0.15 s: the
    # tension error is the whole initial tension at t = 0, so the observable compares from
    # 10 limit time constants on (10 × 0.02 s = 0.2 s, past the settling), where it is at
    # most 3.5e-3 m v0²/l (at the end, as the tension grows). Bands: a factor 2 either way.
    record = _run("mujoco")
    observables = record.observables
    assert 4.5e-4 < observables["free_length"].measured < 2e-3
    assert 2.5e-4 < observables["stretch"].measured < 1.2e-3
    assert 2.5e-4 < observables["speed_drift"].measured < 1.2e-3
    assert 1.7e-3 < observables["tension"].measured < 7e-3
    assert "compared from t = 0.2 s" in observables["tension"].note
    times, tension = record.trajectory.times, record.trajectory["tension"]
    expected = exact.winding_motion(times, 1.0, 0.1, 1.0, mass=1.0).tension
    settled = times >= 10 * LIMIT_TIMECONST  # 0.2 s: the observable's settling time
    assert observables["tension"].measured == np.max(np.abs(tension - expected)[settled])
    # Before it the start's artefact: the limit force is 0 at t = 0, the whole tension.
    assert np.abs(tension - expected)[0] == pytest.approx(1.0, abs=1e-6)


def test_mujoco_wrap_flips_where_the_particle_faces_away_from_the_sidesite():
    # Past t = 2.75 s the tendon wraps the other way round: its length drops at once. The
    # wound angle where that happens, measured from the particle's position, is where
    # flip_angle puts it (3.2895 rad at the defaults), to within one step's winding.
    params = WINDING.make_params()
    record = _run("mujoco", duration=3.0)
    trajectory = record.trajectory
    jump = int(np.argmax(np.abs(np.diff(trajectory["string_length"])) > 0.01))
    assert jump > 0
    wound = measure.circle_tangent(trajectory["x"], trajectory["y"], params.radius).angle
    step_winding = DT * params.speed / (params.free_length - params.radius * wound[jump])
    assert abs(wound[jump] - flip_angle(params)) < 2 * step_winding
    assert trajectory.times[jump] == pytest.approx(flip_time(params), abs=0.01)
    assert "wrap flips" in record.observables["free_length"].note
    assert record.observables["free_length"].measured > 0.01  # the failure is reported


# Textbook at dt = 1 ms, measured free-length errors (2 ms: 2.2e-5, 6.3e-5, 1.9e-8, ~1e-15):
# symplectic Euler 1.1e-5 and explicit Euler 3.1e-5 (order 1), velocity Verlet 4.6e-9
# (order 2), RK4 at round-off. Bands: within a factor 2 of the measured value.
@pytest.mark.parametrize(
    ("method", "low", "high"),
    [
        ("symplectic_euler", 5e-6, 2.2e-5),
        ("explicit_euler", 1.5e-5, 6.3e-5),
        ("velocity_verlet", 2e-9, 1e-8),
        ("rk4", 0.0, 1e-13),
    ],
)
def test_textbook_free_length_within_its_order_band(method, low, high):
    observables = _run("textbook", {"method": method}).observables
    assert low <= observables["free_length"].measured < high
    assert observables["tension"].measured is None


def test_mujoco_rollout_is_bit_identical_to_the_step_loop():
    loop, rollout = (
        _run("mujoco", {"stepping": stepping}, duration=1.0) for stepping in ("mj_step", "rollout")
    )
    assert np.array_equal(loop.trajectory.values, rollout.trajectory.values, equal_nan=True)
    assert loop.observables == rollout.observables


@pytest.mark.parametrize("engine", ["bullet", "pymunk"])
def test_bullet_and_pymunk_say_why_they_have_no_model(engine):
    record = execute(make_spec("winding", engine, dt=DT, duration=0.1))
    assert record.status == UNSUPPORTED and "string" in record.message


@pytest.mark.parametrize(
    ("name", "value"),
    [("free_length", 0.0), ("free_length", -1.0), ("radius", 0.0), ("speed", -1.0), ("mass", 0.0)],
)
def test_bad_params_are_refused_naming_the_field(name, value):
    with pytest.raises(ValueError, match=name):
        WINDING.make_params({name: value})


def test_a_run_past_the_wind_up_time_is_compared_up_to_it():
    # l²/(2 R v0) = 5 s at the defaults: there the string is fully wound, the exact tension
    # infinite and φ̈ = R φ̇²/(l − Rφ) singular. RK4 at 1 ms reaches the singularity's
    # neighbourhood and is stopped as diverged (measured: at t = 5.001 s, the step after
    # the singularity). MuJoCo's soft limit has no singularity: the run ends ok, its
    # observables compared up to 5 s, and says it passed the wrap's flip (2.75 s).
    # Both deterministic.
    record = execute(
        make_spec("winding", "textbook", dt=DT, duration=6.0, options={"method": "rk4"})
    )
    assert record.status == "diverged", record.message
    assert 5.0 < record.diverged_at <= 5.0 + 2 * DT, record.message
    mujoco = execute(make_spec("winding", "mujoco", dt=DT, duration=6.0))
    assert mujoco.status == OK, mujoco.message
    note = mujoco.observables["free_length"].note
    assert "wind-up time" in note and "wrap flips" in note


def test_flip_angle_solves_its_condition():
    params = WINDING.make_params()
    phi = flip_angle(params)
    free = params.free_length - params.radius * phi
    assert_allclose(phi + np.arctan2(free, params.radius), 1.5 * np.pi, rtol=0, atol=1e-12)
    # A string shorter than the circle's quarter winds up before the particle turns away.
    assert flip_angle(WINDING.make_params({"free_length": 0.1, "radius": 1.0})) is None
