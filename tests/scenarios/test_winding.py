"""The winding string: observables exact on exact samples; every band of the scenario's
table passing both ways on runs it judges; the bands' model of MuJoCo's limit checked
against the engine's own row (impedance, regulariser, refsafe, Jacobian) and the methods'
modified equations against their runs; the wrap's flip located; bad params refused."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mechval.analytic import winding as exact
from mechval.engines.mujoco_soft import impedance as mujoco_impedance
from mechval.runner import OK, UNSUPPORTED, execute, make_spec
from mechval.scenarios import SCENARIOS, measure
from mechval.scenarios.base import Trajectory
from mechval.scenarios.winding import (
    DURATION,
    FAST,
    LIMIT_SOLIMP,
    OPTION_SETS,
    SLOW,
    _string_geometry,
    build_mujoco,
    flip_angle,
    flip_time,
    textbook_model_run,
)
from mechval.verdicts import PASS, verdict

mujoco = pytest.importorskip("mujoco")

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


# --- bands: the scenario's own table, each a prediction that holds both ways ----------


def test_every_band_predicts_and_cites_a_declared_claim_or_none():
    names = {claim.name for claim in WINDING.all_claims()}
    assert all(band.model for band in WINDING.bands)  # each states its error model
    assert {band.claim for band in WINDING.bands} - {""} <= names
    assert len(WINDING.claims) >= 2


JUDGED = [(e, o) for e, o in OPTION_SETS if e in ("mujoco", "textbook")]


@pytest.mark.parametrize(("engine", "options"), JUDGED, ids=[f"{e}{o}" for e, o in JUDGED])
@pytest.mark.parametrize("case", [SLOW, FAST], ids=["slow", "fast"])
def test_every_band_passes_and_its_prediction_is_not_off(engine, options, case):
    # At dt = 4 ms, which the report does not use, over 2 s: the predictions are models of
    # the engine and of each method at any dt and duration, so every observable with a band
    # passes: within the tolerance and not over 100 times below the prediction.
    spec = make_spec("winding", engine, dt=4e-3, duration=2.0, params=case.params, options=options)
    record = execute(spec)
    assert record.status == OK, record.message
    judged = {name: verdict(record, name) for name in record.observables}
    with_band = {
        name: v for name, v in judged.items() if v.band is not None and v.error is not None
    }
    if options.get("method") != "rk4":  # RK4's bands hold at h <= 1 ms only
        assert "free_length" in with_band
    for name, v in with_band.items():
        assert v.verdict == PASS, (name, v)
        assert v.predicted / 100 <= v.error <= v.tolerance, (name, v.error, v.predicted)


# --- the bands' models against the engine ------------------------------------------------


@pytest.mark.parametrize(("dt", "timeconst"), [(1e-3, 0.02), (2e-2, 0.04)])
def test_the_limit_row_is_the_one_the_model_assumes(dt, timeconst):
    # A few steps in, the limit is violated: MuJoCo's own row must have the impedance of
    # the model's d(r), the regulariser (1 − d)/d · 1/m, k = 1/(d_width τ)² and
    # b = 2/(d_width τ) with τ raised to 2 dt (refsafe: at 20 ms, 40 ms), and J = −u.
    params = WINDING.make_params()
    spec = build_mujoco(params, {})
    model = mujoco.MjModel.from_xml_string(spec.xml)
    model.opt.timestep = dt
    data = mujoco.MjData(model)
    spec.initialise(model, data)
    mujoco.mj_forward(model, data)
    assert data.nefc == 0  # not yet violated: the force starts at 0
    for _ in range(3):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    r = data.efc_pos[0]
    assert r < 0
    impedance = mujoco_impedance(r, LIMIT_SOLIMP)
    d_width = LIMIT_SOLIMP[1]
    assert data.efc_KBIP[0, 2] == pytest.approx(impedance, rel=1e-12)
    assert data.efc_R[0] == pytest.approx((1 - impedance) / impedance / params.mass, rel=1e-9)
    assert data.efc_KBIP[0, 0] == pytest.approx(1 / (d_width * timeconst) ** 2)
    assert data.efc_KBIP[0, 1] == pytest.approx(2 / (d_width * timeconst))
    x, y = data.qpos
    psi, (ux, uy), _ = _string_geometry(params, x, y, 0.0)
    assert_allclose(data.efc_J[:2], [-ux, -uy], rtol=0, atol=1e-12)  # one row, nv = 2


def test_textbook_models_give_back_each_methods_free_length_error():
    # The modified equation's free-length error against the method's own run: the
    # first-order methods to 1 % (their next term is O(h²)), Verlet to 5 %.
    params = WINDING.make_params()
    for method, within in (
        ("symplectic_euler", 0.01),
        ("explicit_euler", 0.01),
        ("velocity_verlet", 0.05),
    ):
        measured = _run("textbook", {"method": method}).observables["free_length"].measured
        model = textbook_model_run(params, method, DT, DURATION)["free_length"]
        assert model == pytest.approx(measured, rel=within), method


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
    [
        ("free_length", 0.0),
        ("free_length", -1.0),
        ("radius", 0.0),
        ("speed", -1.0),
        ("mass", 0.0),
        ("anchor_offset", 0.0),
    ],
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
