"""The bouncing ball: observables exact on exact samples, each engine's bounce measured
against the rigid reference with its tolerance band, bad parameters refused."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mechval.analytic import contact as exact
from mechval.runner import OK, execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.base import Trajectory
from mechval.scenarios.bounce import ELASTIC_BULLET

BOUNCE = SCENARIOS["bounce"]
DT = BOUNCE.report_plan().dt  # 0.25 ms: the report's step
DURATION = 3.0  # five bounces at e = 0.8, ending before its t_inf = 4.06 s


def exact_trajectory(params, dt: float, duration: float) -> Trajectory:
    """The rigid bounce sampled every dt like an engine run (no contact force)."""
    times = dt * np.arange(int(round(duration / dt)) + 1)
    motion = exact.bounce_trajectory(times, params.height, params.restitution, g=params.g)
    columns = {
        "x": params.vx0 * times,
        "height": motion.z,
        "vx": np.full_like(times, params.vx0),
        "vz": motion.v,
        "normal_force": np.full_like(times, np.nan),
    }
    values = np.column_stack([columns[name] for name in BOUNCE.channel_names])
    return Trajectory(times, values, BOUNCE.channel_names)


@pytest.mark.parametrize("restitution", [1.0, 0.8, 0.5, 0.0])
@pytest.mark.parametrize("dt", [1e-3, DT])
def test_observables_of_exact_samples_are_exact(restitution, dt):
    # e = 0.5 runs past its t_inf = 1.35 s: the tail of ever shorter flights is cut by the
    # 20-step flight floor, so only resolved bounces are compared.
    params = BOUNCE.make_params({"restitution": restitution})
    observables = BOUNCE.compare(params, exact_trajectory(params, dt, DURATION))
    if restitution > 0:
        assert observables["restitution"].rel_error < 1e-12
        assert observables["rebound_height"].rel_error < 1e-11
    else:  # no rebound: it never rises again, e ≤ √(0/h) = 0 measured; no apex to compare
        assert observables["restitution"].measured == 0.0
        assert observables["rebound_height"].measured is None
    assert observables["impact_times"].measured < 1e-12
    assert observables["penetration"].measured == 0.0
    assert observables["tangential_speed"].measured == 0.0


def test_a_ball_released_on_the_plane_has_no_bounce_to_compare():
    params = BOUNCE.make_params({"height": 0.0})
    observables = BOUNCE.compare(params, exact_trajectory(params, 1e-3, 0.5))
    for name in ("restitution", "rebound_height", "impact_times"):
        assert observables[name].measured is None and "touching" in observables[name].note


def run(engine, restitution, options=None, dt=DT):
    record = execute(
        make_spec(
            "bounce",
            engine,
            dt=dt,
            duration=DURATION,
            params={"restitution": restitution},
            options=options or {},
        )
    )
    assert record.status == OK, record.message
    return record.observables


def unilateral_restitution(restitution: float) -> float:
    """Restitution of the unit spring-damper x'' = −max(0, x + 2ζx') at ζ(e), whose force
    cannot pull: the contact ends where x + 2ζx' falls to 0, before x does (DOP853, rtol
    1e-12; g neglected, as in §3)."""
    zeta = float(exact.damping_ratio_from_restitution(restitution))

    def rhs(t, y):
        return [y[1], -max(y[0] + 2 * zeta * y[1], 0.0)]

    def released(t, y):
        return y[0] + 2 * zeta * y[1]

    released.terminal, released.direction = True, -1
    solution = solve_ivp(
        rhs, (0, 10), [0.0, 1.0], method="DOP853", rtol=1e-12, atol=1e-14, events=released
    )
    # Released at x > 0 moving out, with no force left: it leaves at that speed.
    return -solution.y_events[0][0][1]


def test_unilateral_spring_damper_rebounds_above_the_nominal_restitution():
    # The value the MuJoCo bands below use: at ζ(0.8) = 0.0709 the clipped damper gives
    # e = 0.8081 (the unclipped one, 0.8 to 1e-12: analytic/contact.py's convention).
    assert unilateral_restitution(0.8) == pytest.approx(0.8081, abs=1e-4)


# --- MuJoCo: a soft contact, e through solref ---------------------------------------------


@pytest.mark.parametrize(
    "options", [{}, {"contact_stiffness": 1e5}], ids=["positive-form", "negative-form"]
)
def test_mujoco_restitution_is_the_unilateral_spring_dampers(options):
    # Both forms put the contact's damping ratio at ζ(e) exactly (engines/contact.py), but
    # MuJoCo's contact force cannot pull, so the contact ends early and loses less than the
    # linear spring-damper of §3: e comes out at the clipped law's 0.808, above 0.8.
    # Band 3e-3: the impedance ramp over the first mm, gravity's share (1 − d) during
    # contact, and a contact of ~17 (timeconst 0.02) to ~40 (k = 1e5) steps.
    observables = run("mujoco", 0.8, options)
    assert observables["restitution"].measured == pytest.approx(
        unilateral_restitution(0.8), abs=3e-3
    )
    assert observables["restitution"].measured > 0.803
    assert observables["tangential_speed"].measured == 0.0  # slide joints, condim 1


@pytest.mark.parametrize(
    ("options", "stiffness"),
    [({}, 1 / 0.02**2), ({"contact_stiffness": 1e5}, 1e5)],
    ids=["positive-form-as-negative", "negative-form"],
)
def test_mujoco_elastic_contact_is_undamped(options, stiffness):
    # e = 1 is solref (−k, 0): no damping, so e = 1 to the integration (5e-4: the
    # contact's ~10-250 steps of semi-implicit Euler). The positive form's timeconst 0.02
    # becomes k = 1/0.02²: the penetration is then v1/ω = √(2gh) · 0.02 = 8.9 cm, that
    # undamped spring's, to 2% (gravity's share and the impedance ramp).
    observables = run("mujoco", 1.0, options)
    assert observables["restitution"].measured == pytest.approx(1.0, abs=5e-4)
    impact_speed = math.sqrt(2 * 9.81 * 1.0)
    assert observables["penetration"].measured == pytest.approx(
        impact_speed / math.sqrt(stiffness), rel=0.02
    )


def test_mujoco_soft_contact_delays_every_landing():
    # Each bounce holds the ball for the contact time π/ω of the undamped spring (ω = √k =
    # 1/0.02 = 50 rad/s: 62.8 ms), which every later landing inherits, on top of the first
    # landing's half step (semi-implicit Euler's free fall): landing n is (n − 1) π/ω + dt/2
    # late. Measured 0.000125, 0.0629, 0.1258 s for the three landings in 3 s; the largest
    # is the third's, 2π/ω + dt/2 = 0.1258 s (measured 1.4e-4 of it off). Band 5 %: gravity's
    # share of the contact and the impedance ramp may move the contact time off π/ω.
    impact_times = run("mujoco", 1.0)["impact_times"]
    assert impact_times.note.startswith("3 landings")
    omega = 1 / 0.02
    assert impact_times.measured == pytest.approx(2 * math.pi / omega + DT / 2, rel=0.05)


@pytest.mark.parametrize("integrator", ["Euler", "implicitfast"])
def test_mujoco_rollout_is_bit_identical_to_the_step_loop(integrator):
    records = [
        execute(
            make_spec(
                "bounce",
                "mujoco",
                dt=1e-3,
                duration=2.0,
                options={"integrator": integrator, "stepping": stepping},
            ),
            keep_trajectory=True,
        )
        for stepping in ("mj_step", "rollout")
    ]
    loop, rollout = (r.trajectory.values for r in records)
    assert np.array_equal(loop, rollout, equal_nan=True)
    assert records[0].observables == records[1].observables
    assert np.max(loop[:, BOUNCE.channel_names.index("normal_force")]) > 0  # it touched


# --- Bullet: rigid contact, restitution by product -----------------------------------------


@pytest.mark.parametrize("coordinates", ["reduced", "maximal"])
@pytest.mark.parametrize("restitution", [1.0, 0.8])
def test_bullet_elastic_options_give_the_restitution(coordinates, restitution):
    # Threshold 0, processing threshold 0, contact ERP 0: the contact is found a step late
    # (the ball one step of travel, v dt = 1.1 mm, into the plane) and reversed there;
    # measured e 1.0006 and 0.8007: band 2e-3, the O(dt) of that late reversal.
    observables = run("bullet", restitution, {**ELASTIC_BULLET, "coordinates": coordinates})
    assert observables["restitution"].measured == pytest.approx(restitution, abs=2e-3)
    assert observables["penetration"].measured < 2 * math.sqrt(2 * 9.81) * DT
    assert observables["tangential_speed"].measured < 1e-12


def test_bullet_defaults_lose_the_bounce():
    # pybullet's defaults (restitution threshold 0.2 m/s, contact processing threshold and
    # contact ERP its own): the speculative contact stops the ball before it touches, and
    # no restitution is applied to it: the ball does not rebound measurably even at e = 1.
    observables = run("bullet", 1.0)
    # No apex clears the counting floor: the ball ends resting 0.66 mm above the plane
    # (Bullet's speculative contact holds it off) and never rises again, so the highest
    # point after the impact bounds e by √(0.66e-3 m / 1 m) ≈ 0.026; 0.05 leaves room for
    # that resting gap to double, far below any rebound.
    assert observables["restitution"].measured < 0.05
    assert "upper bound" in observables["restitution"].note


def test_bullet_contact_erp_adds_energy():
    # Without contactERP 0 Bullet pushes the ball out of its one-step penetration with a
    # velocity of its own: every bounce gains energy, e measured above 1 (1.06).
    options = {"restitution_threshold": 0.0, "contact_processing_threshold": 0.0}
    assert run("bullet", 1.0, options)["restitution"].measured > 1.02


# --- pymunk: rigid contact, elasticity by product ------------------------------------------


@pytest.mark.parametrize("slop", [0.1, 0.0], ids=["default-slop", "no-slop"])
@pytest.mark.parametrize("restitution", [1.0, 0.8])
def test_pymunk_gives_the_restitution(restitution, slop):
    # Rigid impulses at the step after contact: e to 1e-3 (measured 1.0000 and 0.7997; the
    # late reversal's O(dt)). The slop changes little here (e and impact times agree to
    # 1e-5 and 3e-6 s between slop 0.1 and 0): the one-step penetration (at most v dt =
    # 1.1 mm, measured 0.45 and 0.80 mm) lasts a step, as the bounce leaves at once, so
    # whether Chipmunk pushes it out (slop 0) or leaves it (slop 0.1 m, far above it) hardly
    # matters. Impact times: the first landing is dt/2 late (semi-implicit Euler's free
    # fall) and each bounce, reversed at the step after contact, adds up to one step's
    # delay that every later landing inherits: measured 5.3e-4 s over 3 landings at e = 1,
    # 9.6e-4 s over 6 at e = 0.8. Band 2e-3 s: above dt/2 + 5 dt = 1.4e-3 s, six landings
    # with a full step of delay at each bounce.
    observables = run("pymunk", restitution, {"collision_slop": slop})
    assert observables["restitution"].measured == pytest.approx(restitution, abs=1e-3)
    assert observables["impact_times"].measured < 2e-3
    # Chipmunk's frictionless contact leaves ~1e-8 m/s of its solve in vx.
    assert observables["tangential_speed"].measured < 1e-6


# --- parameters ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("height", -0.1),
        ("restitution", 1.5),
        ("restitution", -0.1),
        ("radius", 0.0),
        ("mass", -1.0),
        ("g", 0.0),
    ],
)
def test_bad_params_are_refused_naming_the_field(name, value):
    with pytest.raises(ValueError, match=rf"parameter {name} .*{value!r}"):
        BOUNCE.make_params({name: value})


def test_textbook_is_unsupported_with_a_reason():
    record = execute(make_spec("bounce", "textbook", dt=1e-3, duration=0.1))
    assert record.status == "unsupported" and "impact" in record.message


def test_a_mujoco_contact_the_step_cannot_resolve_is_refused():
    # e = 0.99 in the positive solref form at timeconst 0.02 s: ζ = 0.0032, ω = 1/(tc ζ √d_max)
    # ≈ 1.6e4 rad/s, a half period of 0.78 steps at dt = 0.25 ms (it ran "ok" at e = 4.8).
    with pytest.raises(ValueError, match=r"dt = 0.00025 .* restitution = 0.99 .* 0.78 steps"):
        make_spec("bounce", "mujoco", dt=DT, duration=1.0, params={"restitution": 0.99})
    # e = 0.9: ζ = 0.034, ω ≈ 1.5e3 rad/s, 8.2 steps: accepted (it measures 0.908).
    make_spec("bounce", "mujoco", dt=DT, duration=1.0, params={"restitution": 0.9})
    # The other engines and the stiffness form (ω = √(k/d_max) = 324 rad/s) are not refused.
    make_spec("bounce", "bullet", dt=DT, duration=1.0, params={"restitution": 0.99})
    make_spec(
        "bounce",
        "mujoco",
        dt=DT,
        duration=1.0,
        params={"restitution": 0.99},
        options={"contact_stiffness": 1e5},
    )
