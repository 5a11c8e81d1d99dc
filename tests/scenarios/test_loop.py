"""The loop scenario: its measurements on exact samples, each engine against the scenario's
band table, and its parameter checks.

Engine numbers below were measured at the scenario's defaults (R = 1 m, n = 256 pieces,
dt = 1 ms) with mujoco 4.0.1, pybullet 3.2.7, pymunk 7.4.0. The exact values come from
analytic/friction.py (closed form u(θ), brentq end, quad time) and, for the sampled
trajectories, from an independent DOP853 solve of m R θ̈ = −m g sin θ − μ N at
rtol = atol = 1e-12 with the stop (θ̇ = 0) and the leaving (N = 0) as terminal events.
"""

import math
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mechval.runner import OK, execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios import loop as L
from mechval.scenarios.base import Trajectory
from mechval.verdicts import PASS, verdict

LOOP = SCENARIOS["loop"]
DT = 1e-3
STOPS = {"friction": 0.2, "speed": 4.0}  # stops at θ = 1.009 rad, t = 0.47 s
LEAVES = {"friction": 0.2, "speed": 7.0}  # leaves at θ = 1.822 rad, t = 0.44 s
LOOPS = {"friction": 0.0, "speed": 9.0}  # v0² > 5 g R: loops for ever, 0.818 s a turn


def _exact_samples(values: dict, duration: float = 1.0) -> Trajectory:
    """The exact motion sampled every DT like an engine run: DOP853 on the smooth circle to
    the stop or the leaving, then at rest (stop) or in free flight (leaving)."""
    params = LOOP.make_params(values)
    R, g, mu = params.radius, params.g, params.friction

    def rhs(t, y):
        normal = R * y[1] ** 2 + g * math.cos(y[0])
        return [y[1], (-g * math.sin(y[0]) - mu * normal) / R]

    def stops(t, y):
        return y[1]

    def leaves(t, y):
        return R * y[1] ** 2 + g * math.cos(y[0])

    stops.terminal = leaves.terminal = True
    times = DT * np.arange(round(duration / DT) + 1)
    solution = solve_ivp(
        rhs,
        (0.0, duration),
        [0.0, params.speed / R],
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        events=(stops, leaves),
        dense_output=True,
    )
    t_end = solution.t[-1]
    values_out = np.zeros((len(times), len(LOOP.channels)))
    on = times <= t_end
    theta, theta_dot = solution.sol(times[on])
    values_out[on, L.THETA], values_out[on, L.THETA_DOT] = theta, theta_dot
    values_out[on, L.SPEED_SQUARED] = (R * theta_dot) ** 2
    values_out[on, L.RADIUS] = R
    values_out[on, L.NORMAL_FORCE] = L.MASS * (R * theta_dot**2 + g * np.cos(theta))
    after = times[~on] - t_end
    theta_e, rate_e = solution.y[:, -1]
    if len(solution.t_events[1]):  # left the track: free flight from the leaving state
        x0, z0 = R * math.sin(theta_e), -R * math.cos(theta_e)
        vx, vz = R * rate_e * math.cos(theta_e), R * rate_e * math.sin(theta_e)
        x, z = x0 + vx * after, z0 + vz * after - 0.5 * g * after**2
        wz = vz - g * after
        r2 = x * x + z * z
        values_out[~on, L.THETA] = np.arctan2(x, -z)
        values_out[~on, L.THETA_DOT] = (x * wz - z * vx) / r2
        values_out[~on, L.SPEED_SQUARED] = vx * vx + wz * wz
        values_out[~on, L.RADIUS] = np.sqrt(r2)
    else:  # stopped (held there: these samples are after the end and unused)
        values_out[~on, L.THETA] = theta_e
        values_out[~on, L.RADIUS] = R
    return Trajectory(times, values_out, LOOP.channel_names)


@pytest.mark.parametrize(
    ("values", "kind"),
    [(STOPS, L.STOP), (LEAVES, L.LEAVE), (LOOPS, L.LOOPS)],
    ids=["stops", "leaves", "loops"],
)
def test_observables_of_exact_samples_are_exact(values, kind):
    params = LOOP.make_params(values)
    observables = LOOP.compare(params, _exact_samples(values))
    assert observables["end_kind"].measured == kind and observables["end_kind"].abs_error == 0
    if kind == L.LOOPS:
        assert observables["end_angle"].measured is None
        assert "loops for ever" in observables["end_angle"].note
    else:
        # The end is extrapolated from the three samples before it: O(dt³) ≈ 1e-9 rad.
        assert observables["end_angle"].rel_error < 1e-8
    # DOP853's v² against the closed form u(θ) at the same θ: its tolerance, 1e-12.
    assert observables["speed_profile"].measured < 1e-10
    # DOP853's m(Rθ̇² + g cos θ) against the closed form's at the same θ, in m g.
    assert observables["normal_force"].measured < 1e-10


def test_an_end_after_the_run_is_not_counted_as_an_end():
    # 0.3 s of a slide that stops at 0.47 s: the run shows no end, and neither does the
    # exact motion within it; the end angle is not measurable.
    params = LOOP.make_params(STOPS)
    observables = LOOP.compare(params, _exact_samples(STOPS, duration=0.3))
    assert observables["end_kind"].measured == observables["end_kind"].reference == L.LOOPS
    assert "after the run" in observables["end_kind"].note
    assert observables["end_angle"].measured is None


def _run(engine, values, options=None, duration=1.0, **run):
    spec = make_spec("loop", engine, dt=DT, duration=duration, params=values, options=options)
    record = execute(spec, **run)
    assert record.status == OK, record.message
    return record


@pytest.mark.parametrize(
    ("engine", "options"),
    [
        ("bullet", {}),
        ("pymunk", {"collision_slop": 0.0}),
        ("mujoco", {}),
        ("textbook", {}),
        ("textbook", {"method": "explicit_euler"}),
    ],
    ids=["bullet", "pymunk-slop0", "mujoco", "symplectic", "explicit"],
)
@pytest.mark.parametrize("values", [STOPS, LEAVES], ids=["stops", "leaves"])
def test_end_angle_meets_the_scenarios_band(engine, options, values):
    """The end angle judged by the scenario's own band table: each engine's band predicts
    the faceted track's junction loss (§2's slide with the junctions' drag), the textbook's
    its first-order error, both ways within the band's safety (claims faceted-end-angle-*,
    end-angle-first-order-*)."""
    record = _run(engine, values, options)
    end_angle, end_kind = record.observables["end_angle"], record.observables["end_kind"]
    assert end_kind.abs_error == 0, end_kind.note
    assert verdict(record, "end_kind").verdict == PASS
    assert verdict(record, "end_angle").verdict == PASS, verdict(record, "end_angle")
    if engine != "textbook":
        # The junctions only take energy: every engine ends early.
        assert end_angle.measured < end_angle.reference


def test_faceted_slide_is_the_smooth_one_without_junctions():
    """faceted_end_angle with the junctions' drag taken out (n → ∞: ε → 0) is §2's closed
    form's end; with n = 256 it ends earlier by about ε = 2π/n per radian's share."""
    params = LOOP.make_params(STOPS)
    smooth = L.exact.circle_slide_end(params.speed, params.radius, params.friction, g=params.g)
    many = LOOP.make_params(STOPS | {"pieces": 10**6})
    assert L.faceted_end_angle(many) == pytest.approx(smooth.theta, rel=1e-5)
    assert L.faceted_end_angle(params) < smooth.theta
    # ε = −(n/π) ln cos(2π/n) = 2π/n (1 + (2π/n)²/3 + ...).
    assert L.junction_drag(256) == pytest.approx(2 * math.pi / 256, rel=2e-4)


@pytest.mark.parametrize(
    ("engine", "options"),
    [("pymunk", {"collision_slop": 0.0}), ("bullet", {})],
)
def test_faceting_error_falls_as_one_over_pieces(engine, options):
    # n = 64 at dt = 4 ms and n = 256 at dt = 1 ms: the same steps per piece. Measured
    # errors 0.0381 → 0.0098 (pymunk), 0.0398 → 0.0117 (Bullet), ratios 3.87 and 3.39: 1/n
    # would give 4, and the band is 4 within 20%.
    errors = []
    for pieces, dt in ((64, 4e-3), (256, 1e-3)):
        values = {**STOPS, "pieces": pieces}
        spec = make_spec("loop", engine, dt=dt, duration=0.6, params=values, options=options)
        errors.append(execute(spec).observables["end_angle"].rel_error)
    assert 3.2 <= errors[0] / errors[1] <= 4.8


def test_mujoco_default_contact_loses_a_loop():
    # Without friction the exact body loops for ever. MuJoCo's default contact (timeconst
    # 0.02 s, critically damped) lets the body sink into the capsules, in two or more
    # contacts near every junction (claim mujoco-double-contact), and each junction costs
    # it more than the rigid faceting's share (the circle and cycloid tracks' claims
    # mujoco-junction-cost): it falls from the top in its second turn, and end_kind says so.
    record = _run("mujoco", LOOPS, duration=2.0)
    end_kind = record.observables["end_kind"]
    assert (end_kind.measured, end_kind.reference, end_kind.abs_error) == (L.LEAVE, L.LOOPS, 1)
    assert record.observables["speed_profile"].measured > 0.4


@pytest.mark.parametrize(
    ("engine", "options"),
    [("bullet", {}), ("pymunk", {"collision_slop": 0.0}), ("mujoco", {})],
)
def test_normal_force_windows_average_the_junction_impulses(engine, options):
    # The single samples are the junction impulses, many m g (the note says how many); per
    # window of 1/32 turn they average to the centripetal force, so the windowed deviation
    # is a small part of the largest single one.
    record = _run(engine, STOPS, options)
    normal_force = record.observables["normal_force"]
    single = float(
        re.search(
            r"largest single sample after the first step ([0-9.e+-]+)", normal_force.note
        ).group(1)
    )
    assert single > 1.0
    assert normal_force.measured < single / 10


def test_mujoco_rollout_is_bit_identical_to_the_step_loop():
    loop, rollout = (
        _run("mujoco", LEAVES, {"stepping": stepping}, keep_trajectory=True)
        for stepping in ("mj_step", "rollout")
    )
    assert np.array_equal(loop.trajectory.values, rollout.trajectory.values, equal_nan=True)
    assert loop.observables == rollout.observables


def test_textbook_has_no_contact_force():
    observables = _run("textbook", STOPS).observables
    assert observables["normal_force"].measured is None
    assert "textbook" in observables["normal_force"].note


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("radius", 0.0),
        ("radius", -1.0),
        ("friction", -0.1),
        ("speed", 0.0),
        ("pieces", 2),
        ("g", 0.0),
        ("body_radius", 0.0),
        ("piece_radius", -0.25),
    ],
)
def test_bad_params_name_the_field(name, value):
    with pytest.raises(ValueError, match=rf"parameter {name} .*{re.escape(repr(value))}"):
        LOOP.make_params({name: value})


def test_pieces_must_be_whole():
    with pytest.raises(ValueError, match="pieces must be a whole number"):
        LOOP.make_params({"pieces": 12.5})


def test_track_lays_the_centre_on_the_polygon_of_apothem_r():
    params = LOOP.make_params({"radius": 0.7, "pieces": 12})
    r, pieces = L.body_radius(params), L.track(params)
    assert len(pieces) == 12 and pieces[0].angle == 0.0
    for piece in pieces:
        # The inner face is the axis moved inward by the capsule's radius: at R + r.
        assert math.hypot(*piece.centre) - piece.radius == pytest.approx(0.7 + r, rel=1e-14)
    # Neighbouring axes meet at their ends.
    first_end = L._axis_ends(pieces[0])[1]
    second_start = L._axis_ends(pieces[1])[0]
    assert first_end == pytest.approx(second_start, abs=1e-14)


def test_every_band_cites_a_claim_of_the_scenario():
    claims = {claim.name for claim in LOOP.all_claims()}
    cited = {band.claim for band in LOOP.bands if band.claim}
    assert cited and cited <= claims, cited - claims
