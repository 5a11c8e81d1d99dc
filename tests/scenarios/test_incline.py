"""The incline: measurement on exact samples, then each engine against the exact phases.

Runs are 2 s at dt = 1 ms (the report's), μ = 0.5. Bands are written beside each test with
their reason; where an engine is inaccurate the test asserts that the inaccuracy is
measured and reported, not hidden.
"""

import math
import re

import numpy as np
import pytest

from mechval.runner import OK, execute, make_spec
from mechval.scenarios import SCENARIOS, measure
from mechval.scenarios.bands import BandRun
from mechval.scenarios.base import Trajectory
from mechval.scenarios.block import hop_free_speed
from mechval.scenarios.incline import (
    FRICTION_ANGLE,
    STICK_SPEED,
    THROWN_UP_RETURNS,
    incline_motion,
    model_creep,
    model_displacement,
)

INCLINE = SCENARIOS["incline"]
DT, DURATION = 1e-3, 2.0
DEGREE = math.pi / 180
# Must stick: tan α/μ = 0.9567, 4.3 % of the friction limit to spare.
BELOW = {"angle": FRICTION_ANGLE - DEGREE, "friction": 0.5}
STEEP = {"angle": 0.8, "friction": 0.5}
THROWN_DOWN = {"angle": 0.3, "friction": 0.5, "speed": 1.0}  # stops after 0.56 s

# g(sin 0.8 − 0.5 cos 0.8) at g = 9.81, and the displacement after 2 s of the block thrown
# up at 2 m/s on α = 0.8 (stops at 0.1913 s, then slides back): mpmath at 30 digits,
# phases written out by hand (up at g(sin α + μ cos α), down at g(sin α − μ cos α)).
# The thrown-up case crosses every phase the exact solution has but sticking.
STEEP_ACCELERATION = 3.61991684237647190194630426985
RETURNS_DISPLACEMENT = 5.72976623091310960315627102869


def _run(engine, params, options=None, dt=DT, duration=DURATION):
    record = execute(
        make_spec("incline", engine, dt=dt, duration=duration, params=params, options=options)
    )
    assert record.status == OK, record.message
    return record.observables


def _exact_trajectory(params_values, dt=DT, duration=DURATION) -> Trajectory:
    """The exact motion sampled as an engine run is, with the exact lift and normal force."""
    params = INCLINE.make_params(params_values)
    times = dt * np.arange(round(duration / dt) + 1)
    motion = incline_motion(params, times)
    weight = params.mass * params.g * math.cos(params.angle)
    rest = np.zeros_like(times)  # a rigid block neither sinks nor lifts
    values = np.column_stack([motion.s, motion.v, rest, np.full_like(times, weight), rest])
    return Trajectory(times, values, INCLINE.channel_names)


# --- (1) the observables of exact samples are exact -----------------------------------


@pytest.mark.parametrize(
    ("params", "unavailable"),
    [
        # At rest over the second half: no acceleration to fit.
        (BELOW, {"acceleration"}),
        # Sliding down over the second half: no creep to measure.
        (STEEP, {"creep_speed"}),
        (THROWN_DOWN, {"acceleration"}),
        (dict(THROWN_UP_RETURNS.params), {"creep_speed"}),
    ],
    ids=["sticks", "slides", "slows-and-sticks", "up-and-back"],
)
def test_exact_samples_give_exact_observables(params, unavailable):
    compared = INCLINE.compare(INCLINE.make_params(params), _exact_trajectory(params))
    # Every case has a defined phase over the second half: the flag is always compared.
    assert compared["sticks"].abs_error == 0.0
    assert {name for name, c in compared.items() if c.measured is None} == unavailable
    for name in ("creep_speed", "acceleration", "displacement", "lift", "normal_force"):
        comparison = compared[name]
        if name in unavailable:
            assert comparison.note, name
            continue
        # Rounding of the sampled closed form; the line fit to exact v is exact.
        assert comparison.abs_error <= 1e-12 * max(1.0, abs(comparison.reference)), name


def test_reference_values_match_independent_closed_forms():
    steep = INCLINE.compare(INCLINE.make_params(STEEP), _exact_trajectory(STEEP))
    assert steep["acceleration"].reference == pytest.approx(STEEP_ACCELERATION, rel=1e-15)
    returns = incline_motion(INCLINE.make_params(THROWN_UP_RETURNS.params), DURATION)
    assert returns.s == pytest.approx(RETURNS_DISPLACEMENT, rel=1e-14)


def test_which_observables_apply_in_which_phase():
    # The textbook ODE is in s alone: no lift and no normal force, whatever the phase.
    no_contact = {"lift", "normal_force"}
    sticking = _run("textbook", BELOW)
    unavailable = {name for name, c in sticking.items() if c.measured is None}
    assert unavailable == {"acceleration"} | no_contact
    assert sticking["acceleration"].measured is None and "does not slide" in (
        sticking["acceleration"].note
    )
    sliding = _run("textbook", STEEP)
    unavailable = {name for name, c in sliding.items() if c.measured is None}
    assert unavailable == {"creep_speed"} | no_contact
    assert sliding["creep_speed"].measured is None and "not at rest" in sliding["creep_speed"].note
    assert sliding["normal_force"].measured is None and "textbook" in sliding["normal_force"].note


# --- (2) physics per engine -------------------------------------------------------------


@pytest.mark.parametrize(
    ("engine", "options"),
    [
        ("mujoco", {}),
        ("mujoco", {"cone": "elliptic"}),
        ("bullet", {}),
        ("bullet", {"coordinates": "maximal"}),
        ("pymunk", {}),
        ("textbook", {"method": "rk4"}),
    ],
)
def test_every_model_sticks_below_and_slides_above_the_friction_angle(engine, options):
    assert _run(engine, BELOW, options)["sticks"].abs_error == 0.0
    above = _run(engine, {"angle": FRICTION_ANGLE + DEGREE, "friction": 0.5}, options)
    assert above["sticks"].abs_error == 0.0
    # 1° above the friction angle a = 0.19 m/s²: every model within 0.5 % (measured: Bullet's
    # free box 5e-4; the rest, MuJoCo's net of its hop included, to rounding).
    assert above["acceleration"].rel_error < 5e-3


def test_mujoco_default_creeps_and_the_report_says_how_fast():
    # MuJoCo's soft contact lets a held block slip under a tangential load: the default
    # pyramid creeps at a few mm/s 1° below the friction angle (measured 4.0e-3 m/s), well
    # below the sticking threshold, so the block counts as stuck and the creep is measured.
    default = _run("mujoco", BELOW)
    assert 1e-3 < default["creep_speed"].measured < STICK_SPEED
    # The elliptic cone creeps less (1.3e-3), impratio 10 ten times less again, and the
    # no-slip post-solver on the elliptic cone all but removes it (1.4e-6).
    elliptic = _run("mujoco", BELOW, {"cone": "elliptic"})["creep_speed"].measured
    impratio = _run("mujoco", BELOW, {"cone": "elliptic", "impratio": 10})["creep_speed"].measured
    noslip = _run("mujoco", BELOW, {"cone": "elliptic", "noslip_iterations": 10})
    assert impratio < 0.2 * elliptic < 0.2 * default["creep_speed"].measured
    assert noslip["creep_speed"].measured < 1e-5


def test_mujoco_noslip_does_not_help_the_pyramid():
    # Measured: noslip_iterations = 10 leaves the pyramidal cone's creep unchanged (to 1e-12
    # m/s) on this free box, while it removes the elliptic cone's: a result to show.
    plain = _run("mujoco", BELOW)["creep_speed"].measured
    noslip = _run("mujoco", BELOW, {"noslip_iterations": 10})["creep_speed"].measured
    assert noslip == pytest.approx(plain, rel=1e-6)


@pytest.mark.parametrize(
    ("engine", "options", "creep_band"),
    [
        # Bullet's prismatic block (one contact point) holds: 0 m/s measured.
        ("bullet", {}, 1e-12),
        # A free Bullet box rests on three contact points (its manifold, counted) and
        # creeps: 2e-5 m/s measured.
        ("bullet", {"coordinates": "floating_base"}, 1e-4),
        # pymunk's contact holds: 0 m/s measured.
        ("pymunk", {}, 1e-9),
        # From rest the textbook stick rule holds exactly: ṡ = 0 is never left.
        ("textbook", {}, 0.0),
    ],
)
def test_hard_contacts_hold_a_block_at_rest(engine, options, creep_band):
    assert _run(engine, BELOW, options)["creep_speed"].measured <= creep_band


@pytest.mark.parametrize("method", ["explicit_euler", "symplectic_euler", "velocity_verlet", "rk4"])
def test_textbook_methods_chatter_once_they_come_to_rest(method):
    # Thrown down on α = 0.3, the block stops at 0.56 s; no step lands on ṡ = 0, so every
    # method overshoots and the friction flips each step: a mean drift of order the
    # step's speed change, g(sin α + μ cos α) dt = 7.6e-3 m/s (measured 1.2e-3 to 3.8e-3).
    # It still counts as stuck, and the drift is reported as its creep speed.
    observables = _run("textbook", THROWN_DOWN, {"method": method})
    assert observables["sticks"].abs_error == 0.0
    step_change = 9.81 * (math.sin(0.3) + 0.5 * math.cos(0.3)) * DT
    assert 0.05 * step_change < observables["creep_speed"].measured < step_change


def test_textbook_chatter_is_first_order_in_dt():
    # The creep is a step-size artefact: halving dt halves it (measured ratio 2.0).
    coarse = _run("textbook", THROWN_DOWN, dt=2e-3)["creep_speed"].measured
    fine = _run("textbook", THROWN_DOWN, dt=1e-3)["creep_speed"].measured
    assert coarse / fine == pytest.approx(2.0, rel=0.05)


@pytest.mark.parametrize(
    ("engine", "options", "params", "band"),
    [
        # Bullet's and pymunk's velocity-level contacts: net of the box's vertical momentum,
        # the mean normal force is the weight's normal part to rounding, held or sliding.
        ("bullet", {}, BELOW, 1e-13),
        ("bullet", {"coordinates": "maximal"}, STEEP, 1e-13),
        ("pymunk", {}, STEEP, 1e-13),
        # MuJoCo's sensor reports the force of its Newton solve, which stops at its
        # tolerance: held, 8e-11 off (measured); sliding, up to 5e-7.
        ("mujoco", {"cone": "elliptic"}, BELOW, 1e-9),
        ("mujoco", {}, STEEP, 1e-6),
        ("mujoco", {"tolerance": 0.0}, STEEP, 1e-13),
    ],
)
def test_normal_force_is_the_weight_normal_part(engine, options, params, band):
    assert _run(engine, params, options)["normal_force"].rel_error < band


def test_sliding_mujoco_box_hops_and_the_plain_mean_reads_its_momentum():
    # Sliding at up to 7 m/s on α = 0.8, MuJoCo's free box rocks and leaves the plane at
    # times (a rigid box does neither: friction's tipping moment μ N h is far below its
    # weight's m g cos α · half-width): its centre rises by millimetres (measured 6.8 mm with
    # the pyramid, 8.7 mm elliptic). The plain mean of N over the second half is then off by
    # percents (2.3 %, 1.5 %), all of it m Δv_z / T, the box's vertical momentum at the
    # window's ends: net of it the mean is m g cos α to the solver's residual.
    for options in ({}, {"cone": "elliptic"}):
        record = execute(
            make_spec("incline", "mujoco", dt=DT, duration=1.5, params=STEEP, options=options),
            keep_trajectory=True,
        )
        trajectory, weight = record.trajectory, 9.81 * math.cos(0.8)
        assert record.observables["lift"].measured > 5e-3
        window = measure.net_window_force(
            trajectory.times,
            trajectory["normal_force"],
            trajectory["lift_rate"],
            1.0,
            0.75,
        )
        assert abs(window.raw_mean - weight) > 1e-2 * weight
        assert window.raw_mean - window.mean == pytest.approx(window.momentum_term, abs=1e-12)
        assert record.observables["normal_force"].rel_error < 1e-6
    assert _run("bullet", STEEP)["lift"].measured < 2e-5
    assert _run("pymunk", STEEP)["lift"].measured < 2e-5


def test_hop_free_speed_takes_out_the_vertical_momentum_friction_reads():
    # Exact samples of a box that hops while it slides down α = 0.8: friction μ N against
    # the motion with N in kicks (zero in the air), v_z from the normal balance. The slope
    # of v alone reads the kicks at the window's ends; that of v + μ v_z is exact.
    alpha, mu, g = 0.8, 0.5, 9.81
    times = DT * np.arange(1501)
    kicks = np.where(np.arange(1501) % 15 == 0, 15 * g * math.cos(alpha), 0.0)
    dv = DT * (g * math.sin(alpha) - mu * kicks[:-1])
    dvz = DT * (kicks[:-1] - g * math.cos(alpha))
    v = np.concatenate([[0.0], np.cumsum(dv)])
    vz = np.concatenate([[0.0], np.cumsum(dvz)])
    values = np.column_stack([0 * times, v, 0 * times, kicks, vz])
    trajectory = Trajectory(times, values, INCLINE.channel_names)
    exact_a = g * (math.sin(alpha) - mu * math.cos(alpha))
    window = times >= 0.7463
    plain = measure.fit_line(times[window], v[window]).slope
    net = measure.fit_line(times[window], hop_free_speed(trajectory, v, mu)[window]).slope
    assert net == pytest.approx(exact_a, rel=1e-12)
    # The plain slope is off by exactly μ times the slope of v_z over the window: nonzero.
    hop = mu * measure.fit_line(times[window], vz[window]).slope
    assert plain - exact_a == pytest.approx(-hop, rel=1e-6)
    assert abs(hop) > 1e-4 * exact_a


@pytest.mark.parametrize(
    ("engine", "band"),
    [
        # Symplectic Euler is first order in s, and one step straddles the stop, where
        # friction flips: measured 2.2e-3 (the acceleration fit is exact to rounding).
        ("textbook", 5e-3),
        # Bullet's prismatic block: measured 9e-5.
        ("bullet", 5e-3),
        # pymunk: measured 1.4e-3.
        ("pymunk", 5e-3),
        # MuJoCo's soft friction lags the flip at the stop: 1.0 % short (measured).
        ("mujoco", 2e-2),
    ],
)
def test_displacement_through_every_phase(engine, band):
    observables = _run(engine, dict(THROWN_UP_RETURNS.params))
    assert observables["displacement"].rel_error < band
    assert observables["acceleration"].rel_error < band


# --- (3) bad parameters ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "value"),
    [("angle", -0.1), ("angle", math.pi / 2), ("friction", -0.2), ("mass", 0.0), ("g", -9.81)],
)
def test_bad_params_name_the_field(name, value):
    with pytest.raises(ValueError, match=rf"parameter {name} .*{re.escape(repr(value))}"):
        INCLINE.make_params({name: value})


# --- MuJoCo's rollout path -------------------------------------------------------------


@pytest.mark.parametrize("cone", ["pyramidal", "elliptic"])
def test_mujoco_rollout_is_bit_identical_to_the_step_loop(cone):
    records = [
        execute(
            make_spec(
                "incline",
                "mujoco",
                dt=DT,
                duration=1.0,
                params=dict(THROWN_UP_RETURNS.params),
                options={"cone": cone, "stepping": stepping},
            ),
            keep_trajectory=True,
        )
        for stepping in ("mj_step", "rollout")
    ]
    loop, rollout = (r.trajectory.values for r in records)
    assert np.array_equal(loop, rollout, equal_nan=True)
    assert records[0].observables == records[1].observables


# --- the bands' error models ------------------------------------------------------------


@pytest.mark.parametrize("method", ["explicit_euler", "symplectic_euler", "velocity_verlet", "rk4"])
@pytest.mark.parametrize("params", [THROWN_DOWN, dict(THROWN_UP_RETURNS.params), BELOW])
def test_the_textbook_model_is_the_methods_exact_discrete_answer(method, params):
    # The band's model steps the method's own update in 1-D: the textbook engine's
    # displacement and creep to rounding (a chatter's phase included).
    record = execute(
        make_spec(
            "incline", "textbook", dt=DT, duration=1.5, params=params, options={"method": method}
        )
    )
    run = BandRun(INCLINE.make_params(params), DT, 1.5, record.spec.options, {})
    displacement, creep = record.observables["displacement"], record.observables["creep_speed"]
    model = model_displacement(run)
    measured = (
        displacement.rel_error if displacement.rel_error is not None else displacement.abs_error
    )
    assert measured == pytest.approx(model, rel=1e-6, abs=1e-12)
    if creep.measured is not None:
        assert creep.measured == pytest.approx(model_creep(run), rel=1e-6, abs=1e-15)


@pytest.mark.parametrize(
    "params", [THROWN_DOWN, dict(THROWN_UP_RETURNS.params), BELOW, STEEP], ids=str
)
def test_bullet_steps_the_velocity_level_coulomb_law(params):
    # Bullet's block on joints against the implicit law with its free first step: the
    # displacement's error within 10 % (measured 0.1 % to 9 %), the creep exactly 0.
    observables = _run("bullet", params, duration=1.5)
    run = BandRun(
        INCLINE.make_params(params), DT, 1.5, make_spec("incline", "bullet", dt=DT).options, {}
    )
    displacement = observables["displacement"]
    measured = (
        displacement.rel_error if displacement.rel_error is not None else displacement.abs_error
    )
    assert measured == pytest.approx(model_displacement(run, "implicit"), rel=0.1)
    if observables["creep_speed"].measured is not None:
        assert observables["creep_speed"].measured == 0.0 == model_creep(run, "implicit")
