"""The bouncing ball: observables exact on exact samples, each engine's bounce measured
against the rigid reference with its tolerance band, bad parameters refused."""

import math

import numpy as np
import pytest

from mechval.analytic import contact as exact
from mechval.engines.contact import DEFAULT_SOLIMP, mujoco_contact, mujoco_restitution_solref
from mechval.runner import OK, execute, make_spec
from mechval.scenarios import SCENARIOS, bounce
from mechval.scenarios.base import Measurement, Trajectory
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


# --- MuJoCo: a soft contact, e through solref ---------------------------------------------


@pytest.mark.parametrize(
    "options", [{}, {"contact_stiffness": 1e5}], ids=["default-stiffness", "stiff"]
)
@pytest.mark.parametrize("restitution", [0.8, 0.5])
def test_mujoco_restitution_no_longer_has_the_clipping_bias(options, restitution):
    # §3's unclipped ζ(e) made MuJoCo's contact, whose force cannot pull, rebound high by
    # the clipped law's e_c(ζ(e))/e − 1: +1.0 % at e = 0.8 and +10 % at e = 0.5 (measured
    # with scenario version 1's mapping at this dt: +1.10e-2, +8.27e-2 at the default
    # profile; +7.36e-3, +8.18e-2 at k = 1e5). With ζ from the clipped law the error left
    # is gravity's share during the contact: below e, and smaller than that bias (measured
    # −7.6e-3, −4.5e-2 at the default stiffness, the latter an upper bound only: its one
    # rebound is below the counting floor; −1.8e-3, −2.1e-2 at k = 1e5).
    old_bias = exact.clipped_restitution(exact.damping_ratio_from_restitution(restitution))
    old_bias = old_bias / restitution - 1
    observables = run("mujoco", restitution, options)
    signed = observables["restitution"].measured / restitution - 1
    assert -old_bias < signed < 0
    assert observables["tangential_speed"].measured == 0.0  # slide joints, condim 1


def test_mujoco_restitution_is_the_replayed_contact_law():
    # The bands' model replays each counted bounce with engines/contact.py mujoco_contact
    # (clipped force, gravity's share, solimp's ramp). At a step ten times finer than the
    # report's the step's own share, (b + d0 g/v) dt/√12 ≈ 3e-4 a bounce, is small, and the
    # measured restitution is the mean of the replayed ratios to that (2e-3: a few of it).
    dt = 2.5e-5
    options = {"contact_stiffness": 1e5, "stepping": "rollout"}
    spec = make_spec(
        "bounce", "mujoco", dt=dt, duration=DURATION, params={"restitution": 0.8}, options=options
    )
    record = execute(spec, keep_trajectory=True)
    params = BOUNCE.make_params(spec.params)
    measurement = Measurement(params, record.trajectory, BOUNCE.reference(params, {}), BOUNCE)
    counted = len(bounce.bounces(measurement).apexes)
    impact = bounce._mujoco_impact(params, dt, spec.options)
    ratios, speed = [], math.sqrt(2 * params.g * params.height)
    for _ in range(counted):
        ratios.append(impact(speed).ratio)
        speed *= ratios[-1]
    assert counted >= 4
    assert record.observables["restitution"].measured == pytest.approx(np.mean(ratios), abs=2e-3)


@pytest.mark.parametrize(
    ("options", "stiffness"),
    [({}, 1 / 0.02**2), ({"contact_stiffness": 1e5}, 1e5)],
    ids=["positive-form-as-negative", "negative-form"],
)
def test_mujoco_elastic_contact_is_undamped(options, stiffness):
    # e = 1 is solref (−k, 0): no damping, so e = 1 but for the step (at most d0 g dt/v =
    # 5e-4: the force's jump by d0 g at entry; the claim mujoco-elastic-step-error). The
    # default stiffness 1/0.02² (the same as at e < 1): the penetration is v1/ω =
    # √(2gh) · 0.02 = 8.9 cm, that undamped spring's, to 2% (gravity's share and the
    # impedance ramp).
    observables = run("mujoco", 1.0, options)
    impact_speed = math.sqrt(2 * 9.81 * 1.0)
    step_bound = DEFAULT_SOLIMP[0] * 9.81 * DT / impact_speed
    assert observables["restitution"].measured == pytest.approx(1.0, abs=step_bound)
    assert observables["penetration"].measured == pytest.approx(
        impact_speed / math.sqrt(stiffness), rel=0.02
    )


@pytest.mark.parametrize("restitution", [0.5, 0.8, 1.0])
def test_mujoco_penetration_is_the_contact_laws(restitution):
    # The penetration band's model: the deepest point of mujoco_contact at the first impact
    # (dynamic compression about the small static one, less with the damper), to 1 %
    # (the samples miss the true peak by a fraction of a step).
    params = BOUNCE.make_params({"restitution": restitution})
    solref = mujoco_restitution_solref(restitution, timeconst=0.02)
    model = mujoco_contact(math.sqrt(2 * params.g * params.height), solref, g=params.g)
    measured = run("mujoco", restitution)["penetration"].measured
    assert measured == pytest.approx(model.peak_penetration, rel=0.01)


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
    # Threshold 0, processing threshold 0, contact ERP 0: the contact is found at the first
    # step inside the plane (at most v dt = 1.1 mm into it) and the rebound set to e times
    # the velocity after the step's gravity: at e = 1 exactly g dt/v too fast (measured
    # 5.535e-4 against g dt/v = 5.537e-4), at e = 0.8 the depth the ball rises from takes
    # some of it back (the bands' model, bounce._rigid_impact): within 2 g dt/v.
    observables = run("bullet", restitution, {**ELASTIC_BULLET, "coordinates": coordinates})
    excess = observables["restitution"].measured / restitution - 1
    step = 9.81 * DT / math.sqrt(2 * 9.81)
    if restitution == 1.0:
        assert excess == pytest.approx(step, rel=1e-2)
    else:
        assert 0 < excess < 2 * step
    assert observables["penetration"].measured < math.sqrt(2 * 9.81) * DT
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
    # Rigid impulses at the step after contact: e to 1e-3 (measured 1.0000 and 0.7997: the
    # ball reversed below the plane rises from there, (g dt/2v)(1/e² − 1) low a bounce,
    # nothing of it at e = 1). The slop changes little here (e and impact times agree to
    # 1e-5 and 3e-6 s between slop 0.1 and 0): the one-step penetration (at most v dt =
    # 1.1 mm, measured 0.45 and 0.80 mm) lasts a step, as the bounce leaves at once, so
    # whether Chipmunk pushes it out (slop 0) or leaves it (slop 0.1 m, far above it) hardly
    # matters. Impact times: the first landing is dt/2 late (semi-implicit Euler's free
    # fall) and each bounce, reversed at the step after contact, adds up to one step's
    # delay that every later landing inherits: measured 5.3e-4 s over 3 landings at e = 1,
    # 9.6e-4 s over 6 at e = 0.8. 2e-3 s: above dt/2 + 5 dt = 1.4e-3 s, six landings with
    # a full step of delay at each bounce.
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
    # The contact's half period π/√k must span 4 steps, whatever e (one stiffness for all):
    # contact_timeconst 2e-4 s is k = 2.5e7 /s², π/(5000 · 2.5e-4) = 2.5 steps; stiffness
    # 1e8 is 1.3 steps.
    with pytest.raises(ValueError, match=r"dt = 0.00025 .* restitution = 0.8 .* 2.5 steps"):
        make_spec("bounce", "mujoco", dt=DT, duration=1.0, options={"contact_timeconst": 2e-4})
    with pytest.raises(ValueError, match=r"1.3 steps"):
        make_spec("bounce", "mujoco", dt=DT, duration=1.0, options={"contact_stiffness": 1e8})
    # e = 0.99 at the default stiffness: π/50 s, 250 steps: accepted (the positive form's
    # own stiffness, 1/(timeconst ζ)², made it 0.78 steps, and e = 4.8, before).
    make_spec("bounce", "mujoco", dt=DT, duration=1.0, params={"restitution": 0.99})
    # The other engines are not refused.
    make_spec("bounce", "bullet", dt=DT, duration=1.0, options={"erp": 0.2})


# --- the bands' model ---------------------------------------------------------------------


def test_an_exact_impact_law_predicts_no_error_but_the_first_half_step():
    # The replay with the rigid law itself (ratio e, no time below the plane, no depth):
    # restitution and apexes exact, the landings off only by semi-implicit Euler's dt/2.
    params = BOUNCE.make_params({"restitution": 0.8})

    def exact_law(v):
        return bounce.Impact(0.8, 0.0, 0.0, 0.0, 0.0)

    predicted = bounce.predict(params, DT, DURATION, exact_law)
    assert predicted.restitution < 1e-15 and predicted.rebound_height < 1e-14
    assert predicted.impact_times == pytest.approx(DT / 2, rel=1e-9)
    assert predicted.penetration == 0.0


def test_bullet_elastic_prediction_is_g_dt_over_v():
    # At e = 1 the rigid law's ratio is 1 + g dt/v (Bullet applies e to the velocity after
    # the step's gravity): the prediction is that, to the relative (g dt/v) by which each
    # bounce's faster impact lowers the next one's share and the (g dt/v)² added (both
    # ~6e-4 of it).
    params = BOUNCE.make_params({"restitution": 1.0})
    step = params.g * DT / math.sqrt(2 * params.g * params.height)
    predicted = bounce.predict(params, DT, DURATION, bounce._rigid_impact(params, DT, 1.0))
    assert predicted.restitution == pytest.approx(step, rel=2e-3)


def test_every_band_claim_is_a_claim_of_the_scenario():
    names = {claim.name for claim in BOUNCE.all_claims()}
    assert len(names) == len(BOUNCE.all_claims())
    cited = {band.claim for band in BOUNCE.bands if band.claim}
    assert cited <= names, cited - names
