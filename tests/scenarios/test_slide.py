"""The level slide: measurement on exact samples, then each engine's stop and isotropy.

Runs are 1 s at dt = 1 ms (the report's), v0 = 2 m/s, μ = 0.5. Bands are written beside
each test with their reason; anisotropic friction is asserted to be measured, not hidden.
"""

import math
import re

import numpy as np
import pytest

from mechval.analytic import friction as exact
from mechval.runner import OK, UNSUPPORTED, execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.bands import BandRun
from mechval.scenarios.base import Trajectory
from mechval.scenarios.slide import (
    anisotropic_slide,
    mujoco_tail_time_of,
    semi_implicit_distance,
    textbook_stop_distance,
)

SLIDE = SCENARIOS["slide"]
DT, DURATION = 1e-3, 1.0
ALONG_X = {"speed": 2.0, "direction": 0.0, "friction": 0.5}
DIAGONAL = {"speed": 2.0, "direction": math.pi / 4, "friction": 0.5}

# v0/(μ g) and v0²/(2 μ g) for v0 = 3 m/s, μ = 0.5, g = 9.81: mpmath at 30 digits. Not the
# report's v0 = 2, where the two are equal in value (v0/(μ g) = v0²/(2 μ g) only at v0 = 2
# m/s), so swapping the formulas would pass there; at 3 m/s time and distance differ.
REFERENCE_CASE = {**ALONG_X, "speed": 3.0}
STOP_TIME = 0.61162079510703363914373088685
STOP_DISTANCE = 0.917431192660550458715596330275


def _run(engine, params, options=None, dt=DT):
    record = execute(
        make_spec("slide", engine, dt=dt, duration=DURATION, params=params, options=options)
    )
    assert record.status == OK, record.message
    return record.observables


def _exact_trajectory(params_values) -> Trajectory:
    params = SLIDE.make_params(params_values)
    times = DT * np.arange(round(DURATION / DT) + 1)
    slide = exact.slide_to_stop(times, np.array(params.velocity), dynamic_friction=params.friction)
    rest = np.zeros_like(times)  # a rigid block neither sinks nor lifts
    values = np.column_stack([slide.position, slide.velocity, rest, rest])
    return Trajectory(times, values, SLIDE.channel_names)


# --- (1) exact samples, reference values --------------------------------------------------


@pytest.mark.parametrize("direction", [0.0, math.pi / 4, 2.0, math.pi])
def test_exact_samples_give_exact_observables(direction):
    params = {**ALONG_X, "direction": direction}
    compared = SLIDE.compare(SLIDE.make_params(params), _exact_trajectory(params))
    # The fitted line's root and the sampled closed form: rounding.
    assert compared["stop_time"].rel_error < 1e-12
    assert compared["stop_distance"].rel_error < 1e-14
    assert compared["path_deviation"].measured < 1e-15
    assert compared["lift"].measured == 0.0
    # A dead stop, wherever it falls between samples: no tail, to rounding.
    assert abs(compared["tail_time"].measured) < 1e-14


def test_reference_values():
    reference = SLIDE.reference(SLIDE.make_params(REFERENCE_CASE), {})
    assert reference.stop_time == pytest.approx(STOP_TIME, rel=1e-15)
    assert reference.stop_distance == pytest.approx(STOP_DISTANCE, rel=1e-15)


def test_stop_distance_is_unavailable_while_the_block_still_slides():
    # v0 = 5 m/s stops after 5/(0.5 · 9.81) = 1.019 s, after the 1 s run: the exact distance
    # at the end (2.5475 m) is not the stop distance (2.5484 m), so nothing is compared.
    params = {**ALONG_X, "speed": 5.0}
    compared = SLIDE.compare(SLIDE.make_params(params), _exact_trajectory(params))
    stop_distance = compared["stop_distance"]
    assert stop_distance.measured is None and stop_distance.rel_error is None
    assert "after the run's end" in stop_distance.note
    # The speed halves within the run, so the decelerating line still gives the stop.
    assert compared["stop_time"].rel_error < 1e-12


# --- (2) physics per engine ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("engine", "options", "band", "time_band"),
    [
        # Bullet moves a body with the velocity at the step's end (semi-implicit Euler):
        # it stops ½ v0 dt = 1e-3 m short (measured 9.9e-4 m, 2.4e-3), on time to 1e-14
        # (1e-5 for the free box, which turns a little).
        ("bullet", {}, 5e-3, 1e-12),
        ("bullet", {"coordinates": "maximal"}, 5e-3, 1e-4),
        # MuJoCo's friction is μ N at every step while it slides: net of its hop the stop
        # time is exact to rounding. Its Euler stops it ½ v0 dt short, and its regularised
        # friction's tail (tail_time) gives some back: 1.9e-3 short (measured).
        ("mujoco", {}, 5e-3, 1e-12),
        ("mujoco", {"cone": "elliptic"}, 5e-3, 1e-12),
        # pymunk moves with the velocity before the friction impulse: ½ v0 dt too far
        # (measured +1.0e-3 m, 2.5e-3), on time to rounding.
        ("pymunk", {}, 5e-3, 1e-12),
        # Symplectic Euler, with the chatter about v = 0 after the stop: measured 6.9e-4.
        ("textbook", {}, 2e-3, 1e-12),
    ],
)
def test_stop_along_x(engine, options, band, time_band):
    observables = _run(engine, ALONG_X, options)
    assert observables["stop_distance"].rel_error < band
    assert observables["stop_time"].rel_error < time_band


@pytest.mark.parametrize("options", [{}, {"cone": "elliptic"}, {"contact_timeconst": 0.04}])
def test_mujoco_tail_is_its_friction_damping(options):
    # Below the speed a τ_c MuJoCo's friction is the damping d0 b m v of its solref: the
    # speed lags the decelerating line by τ_d ln(a τ_c/level) − τ_c + level/a (measured
    # 20 ms at the default time constant, 0.8 to 1.0 of the model).
    record = execute(
        make_spec("slide", "mujoco", dt=DT, duration=DURATION, params=ALONG_X, options=options)
    )
    model = mujoco_tail_time_of(
        BandRun(SLIDE.make_params(ALONG_X), DT, DURATION, record.spec.options, {}), "isotropic"
    )
    assert 0.6 < record.observables["tail_time"].measured / model < 1.5


@pytest.mark.parametrize(("engine", "options"), [("bullet", {}), ("textbook", {"method": "rk4"})])
def test_a_dead_stop_has_no_tail(engine, options):
    # Bullet's block on joints stops within the step that would reverse it (measured 2e-15 s);
    # RK4 creeps at 4e-4 m/s after its stop, below the tail's level 2 mm/s, after a
    # last step that leaves its line by 5e-5 s.
    band = 1e-12 if engine == "bullet" else 1e-4
    assert abs(_run(engine, ALONG_X, options)["tail_time"].measured) < band


@pytest.mark.parametrize("method", ["symplectic_euler", "explicit_euler", "velocity_verlet"])
def test_textbook_chatter_has_no_rest_to_time(method):
    # These chatter or creep about ẋ = 0 at up to μ g dt (3.7 mm/s measured) to the end:
    # above the tail's level 1e-3 v0, so the tail is unavailable, with the reason.
    tail = _run("textbook", ALONG_X, {"method": method})["tail_time"]
    assert tail.measured is None and "chatters or creeps" in tail.note


def test_the_error_models_are_the_engines_own_discrete_answers():
    # Semi-implicit Euler's sum against a direct loop, and the textbook's exact discrete
    # stop against the textbook engine itself (to rounding: the same update, in 1-D).
    v0, a, dt = 2.0, 4.905, 1e-3
    v, distance = v0, 0.0
    while v - a * dt > 0:
        v -= a * dt
        distance += v * dt
    assert semi_implicit_distance(v0, a, dt) == pytest.approx(distance, rel=1e-12)
    for method in ("explicit_euler", "symplectic_euler", "velocity_verlet", "rk4"):
        options = {"method": method}
        record = execute(
            make_spec(
                "slide", "textbook", dt=dt, duration=DURATION, params=ALONG_X, options=options
            )
        )
        run = BandRun(SLIDE.make_params(ALONG_X), dt, DURATION, record.spec.options, {})
        assert record.observables["stop_distance"].rel_error == pytest.approx(
            textbook_stop_distance(run), rel=1e-9
        )


def test_anisotropic_laws_on_the_diagonal():
    # On the diagonal the pyramid's law brakes each component at μ g/2 (√2 less along v),
    # the two directions' at μ g each (√2 more): the stop time scales by √2 and 1/√2.
    params = SLIDE.make_params(DIAGONAL)
    stop = params.speed / (params.friction * params.g)
    for law, factor in (("linf", math.sqrt(2)), ("axes", 1 / math.sqrt(2))):
        times, v, x = anisotropic_slide(params, law, DT, DURATION)
        speed = np.hypot(v[:, 0], v[:, 1])
        assert np.all(np.abs(v[:, 0] - v[:, 1]) < 1e-12)  # it stays on the diagonal
        moving = times[speed > 0]
        assert moving[-1] <= factor * stop < moving[-1] + DT


def test_mujoco_pyramid_is_anisotropic_and_the_elliptic_cone_is_not():
    # The default pyramid's edges lie along x and y: on the diagonal each edge carries
    # μN/√2 of the friction, so the block slides √2 times as far (measured 0.5759 m against
    # 0.4077, ratio 1.412). The elliptic cone stops within 0.2 % at every heading.
    pyramid = _run("mujoco", DIAGONAL)["stop_distance"]
    assert pyramid.measured / pyramid.reference == pytest.approx(math.sqrt(2), rel=0.01)
    assert _run("mujoco", DIAGONAL, {"cone": "elliptic"})["stop_distance"].rel_error < 5e-3


def test_bullet_two_direction_friction_is_anisotropic():
    # With cone_friction off Bullet applies μN along each of two directions: on the
    # diagonal the friction is √2 μN and the block stops at 1/√2 of the distance (measured
    # 0.2873 m, ratio 0.705). The default implicit cone stops within 0.3 %.
    pyramid = _run("bullet", DIAGONAL, {"cone_friction": "off"})["stop_distance"]
    assert pyramid.measured / pyramid.reference == pytest.approx(1 / math.sqrt(2), rel=0.01)
    assert _run("bullet", DIAGONAL)["stop_distance"].rel_error < 5e-3


@pytest.mark.parametrize(
    ("engine", "options", "band"),
    [
        # A block on joints or a point ODE cannot leave the line but by rounding.
        ("bullet", {}, 1e-12),
        ("textbook", {}, 1e-12),
        # MuJoCo's free box, even on the pyramid's diagonal: symmetric, so straight.
        ("mujoco", {}, 1e-12),
        # Bullet's free box (three contact points, counted) turns a little: 6e-5 m off the line
        # along x (measured); on the diagonal, 7e-15.
        ("bullet", {"coordinates": "floating_base"}, 1e-4),
    ],
)
def test_path_stays_straight(engine, options, band):
    assert _run(engine, ALONG_X, options)["path_deviation"].measured < band
    assert _run(engine, DIAGONAL, options)["path_deviation"].measured < band


def test_pymunk_slides_along_its_axis_only():
    record = execute(make_spec("slide", "pymunk", dt=DT, duration=DURATION, params=DIAGONAL))
    assert record.status == UNSUPPORTED and "one horizontal axis" in record.message
    backwards = _run("pymunk", {**ALONG_X, "direction": math.pi})
    assert backwards["stop_distance"].rel_error < 5e-3
    assert "2-D" in backwards["path_deviation"].note


@pytest.mark.parametrize("method", ["explicit_euler", "velocity_verlet"])
def test_textbook_methods_that_stop_late_converge_to_first_order(method):
    # Explicit Euler moves with the velocity before each kick, Verlet's predicted velocity
    # overshoots the stop: both slide O(dt) too far, and halving dt halves it (measured
    # ratios 2.4 and 2.3).
    coarse = _run("textbook", ALONG_X, {"method": method}, dt=2e-3)["stop_distance"].abs_error
    fine = _run("textbook", ALONG_X, {"method": method})["stop_distance"].abs_error
    assert 1.8 < coarse / fine < 2.6


@pytest.mark.parametrize("method", ["symplectic_euler", "rk4"])
def test_textbook_stop_error_is_within_a_step_of_travel(method):
    # Where the stop falls inside the step decides the error of these two (measured at
    # dt = 2 and 1 ms: symplectic Euler 1.7e-4 and 2.8e-4, RK4 2.3e-4 and 2.5e-4 m): it
    # does not shrink monotonically with dt, but stays below a step's travel v0 dt.
    for dt in (2e-3, 1e-3):
        error = _run("textbook", ALONG_X, {"method": method}, dt=dt)["stop_distance"].abs_error
        assert error < ALONG_X["speed"] * dt


# --- (3) bad parameters ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "value"), [("speed", 0.0), ("friction", 0.0), ("mass", -1.0), ("g", 0.0)]
)
def test_bad_params_name_the_field(name, value):
    with pytest.raises(ValueError, match=rf"parameter {name} .*{re.escape(repr(value))}"):
        SLIDE.make_params({name: value})


# --- MuJoCo's rollout path -------------------------------------------------------------


def test_mujoco_rollout_is_bit_identical_to_the_step_loop():
    records = [
        execute(
            make_spec(
                "slide",
                "mujoco",
                dt=DT,
                duration=0.5,
                params=DIAGONAL,
                options={"stepping": stepping},
            ),
            keep_trajectory=True,
        )
        for stepping in ("mj_step", "rollout")
    ]
    loop, rollout = (r.trajectory.values for r in records)
    assert np.array_equal(loop, rollout, equal_nan=True)
    assert records[0].observables == records[1].observables
