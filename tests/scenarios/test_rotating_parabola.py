"""The bead on the rotating parabola: observables exact on exact samples; every band of the
scenario's table passing both ways on runs it judges; the bands' models (MuJoCo's soft-
constraint law, the methods' modified equations) checked against the engine's own
impedance, regulariser and refsafe and against the methods' linear maps; the rotor light
enough for the solver to converge; bad params refused."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from mechval.analytic import rotating_curve
from mechval.engines import ENGINES
from mechval.engines.mujoco_soft import impedance as mujoco_impedance
from mechval.runner import OK, UNSUPPORTED, execute, make_spec
from mechval.scenarios import SCENARIOS, rotating_parabola
from mechval.scenarios.base import Trajectory
from mechval.scenarios.rotating_parabola import (
    CHECK,
    EQUALITY_SOLIMP,
    EQUALITY_SOLREF,
    OPTION_SETS,
    STIFF_EQUALITY,
    UNSTABLE,
    build_mujoco,
    soft_equality_run,
    textbook_model_run,
)
from mechval.verdicts import PASS, verdict

mujoco = pytest.importorskip("mujoco")

BEAD = SCENARIOS["rotating_parabola"]
DT = 1e-3  # the report's step
DURATION = 4.5  # two upward crossings of x = 0 at A <= 0.7 (7T/4 = 4.06 s at A = 0.7)

# T at λ = 0.8, ω = 2, A = 0.7, g = 9.81: docs/physics.md §9's check point (checked there
# against DOP853 at rtol 1e-12); here 4 E(−4λ²A²)/√(2λg − ω²) with mpmath.ellipe at 30
# digits gives 2.32101691796732035617953539318, rounded to double.
CHECK_PERIOD = 2.3210169179673204


def exact_trajectory(params, dt=DT, duration=DURATION) -> Trajectory:
    """The ODE in x solved by DOP853 at rtol 1e-13 (no closed form of x(t) exists; its
    error is ~1e-12 of the motion, far below every engine's), sampled every dt."""
    lam2 = 4 * params.lam**2
    stiffness = params.omega**2 - 2 * params.lam * params.g

    def rhs(t, y):
        x, v = y
        return [v, (stiffness * x - lam2 * x * v * v) / (1 + lam2 * x * x)]

    times = dt * np.arange(int(round(duration / dt)) + 1)
    solution = solve_ivp(
        rhs,
        (0, times[-1]),
        [params.amplitude, 0.0],
        method="DOP853",
        rtol=1e-13,
        atol=1e-15,
        t_eval=times,
    )
    x, v = solution.y
    columns = {
        "x": x,
        "z": params.lam * x * x,
        "x_dot": v,
        "z_dot": 2 * params.lam * x * v,
        "off_curve": np.zeros_like(x),
        "rate": np.full_like(x, params.omega),
    }
    values = np.column_stack([columns[name] for name in BEAD.channel_names])
    return Trajectory(times, values, BEAD.channel_names)


def test_the_check_period_is_physics_md_s():
    assert BEAD.reference(BEAD.make_params(), {})["period"] == pytest.approx(
        CHECK_PERIOD, rel=1e-15
    )
    assert_allclose(CHECK_PERIOD, 2.3210169179673, rtol=0, atol=5e-14)


@pytest.mark.parametrize("amplitude", [0.1, 0.7, -0.9], ids=["small", "check", "negative"])
def test_observables_of_exact_samples_are_exact(amplitude):
    params = BEAD.make_params({"amplitude": amplitude})
    observables = BEAD.compare(params, exact_trajectory(params))
    # DOP853 at rtol 1e-13 and the crossings' Hermite interpolation (O(dt⁴) ≈ 1e-12 s).
    assert observables["period"].rel_error < 1e-10
    assert observables["stable"].abs_error == 0.0 and observables["stable"].measured == 1.0
    assert observables["constraint_violation"].measured == 0.0
    assert observables["jacobi_drift"].measured < 1e-11
    assert observables["rate_variation"].measured == 0.0


def test_unstable_exact_samples_run_away_and_have_no_period():
    # ω = 5 > ω_c = 3.96: x grows from 0.1 past 2|A| within the run.
    params = BEAD.make_params({"omega": 5.0, "amplitude": 0.1})
    observables = BEAD.compare(params, exact_trajectory(params))
    assert observables["stable"].measured == 0.0 and observables["stable"].abs_error == 0.0
    assert observables["period"].measured is None
    assert "unstable" in observables["period"].note
    # J's terms grow to ~(x/A)² ≈ 1e3 of its scale m g λ A² as the bead runs away, so the
    # DOP853 solve's rtol 1e-13 shows as 2.6e-10 here.
    assert observables["jacobi_drift"].measured < 1e-9


def test_neutral_rate_released_at_rest_stays_and_counts_as_bounded():
    # At ω² = 2λg every x is an equilibrium: the exact motion (constant speed along the
    # curve, here 0) keeps x = A.
    omega = math.sqrt(2 * 0.8 * 9.81)
    params = BEAD.make_params({"omega": omega})
    times = DT * np.arange(1001)
    motion = rotating_curve.critical_uniform_motion(params.lam, params.amplitude, 0.0, times)
    x = np.asarray(motion.x)
    values = np.column_stack(
        [x, params.lam * x * x, np.zeros_like(x), np.zeros_like(x), np.zeros_like(x), 0 * x + omega]
    )
    observables = BEAD.compare(params, Trajectory(times, values, BEAD.channel_names))
    assert observables["stable"].measured == 1.0 and observables["stable"].abs_error == 0.0
    assert observables["period"].measured is None and "neutral" in observables["period"].note


def _run(engine, options=None, dt=DT, **params):
    record = execute(
        make_spec(
            "rotating_parabola",
            engine,
            dt=dt,
            duration=DURATION,
            params=params,
            options=options or {},
        ),
        keep_trajectory=True,
    )
    assert record.status == OK, record.message
    return record


# --- bands: the scenario's own table, each a prediction that holds both ways ----------


def test_every_band_predicts_and_cites_a_declared_claim_or_none():
    names = {claim.name for claim in BEAD.all_claims()}
    assert all(band.model for band in BEAD.bands)  # each states its error model
    assert {band.claim for band in BEAD.bands} - {""} <= names
    assert len(BEAD.claims) >= 2


JUDGED = [(e, o) for e, o in OPTION_SETS if e in ("mujoco", "textbook")]


@pytest.mark.parametrize(("engine", "options"), JUDGED, ids=[f"{e}{o}" for e, o in JUDGED])
@pytest.mark.parametrize("case", [CHECK, UNSTABLE], ids=["check", "unstable"])
def test_every_band_passes_and_its_prediction_is_not_off(engine, options, case):
    # At dt = 2 ms, which the report's tables do not use (the stiff equality's τ is then
    # raised to 4 ms by MuJoCo), 4.5 s: the predictions are models of the engine and of
    # each method at any dt and duration, so every observable with a band passes: within
    # the tolerance and not over 100 times below the prediction.
    spec = make_spec(
        "rotating_parabola", engine, dt=2e-3, duration=4.5, params=case.params, options=options
    )
    record = execute(spec)
    assert record.status == OK, record.message
    judged = {name: verdict(record, name) for name in record.observables}
    with_band = {
        name: v for name, v in judged.items() if v.band is not None and v.error is not None
    }
    assert "stable" in with_band  # every option set of both engines has its bands
    for name, v in with_band.items():
        assert v.verdict == PASS, (name, v)
        if v.predicted:
            assert v.predicted / 100 <= v.error <= v.tolerance, (name, v.error, v.predicted)


# --- the bands' models against the engine and the methods -------------------------------


@pytest.mark.parametrize("violation", [0.0, 2e-4, 5e-4, 8e-4, 3e-3], ids=str)
def test_mujoco_impedance_and_regulariser_are_the_engines(violation):
    # Put the bead off the curve by r at x = 0.3 and read MuJoCo's own impedance and
    # regulariser of the equality row: the soft law's model must use the same (the
    # impedance's two power-law pieces meet at r = 0.5 mm; it saturates at 1 mm).
    params = BEAD.make_params()
    model = mujoco.MjModel.from_xml_string(build_mujoco(params, {}).xml)
    data = mujoco.MjData(model)
    data.qpos[:] = (0.0, 0.3, params.lam * 0.09 - violation)
    mujoco.mj_forward(model, data)
    impedance = mujoco_impedance(-violation, EQUALITY_SOLIMP)
    assert data.efc_KBIP[0, 2] == pytest.approx(impedance, rel=1e-12)
    # R = (1 − d)/d · Â, Â = 2/m: the two slides' inverse weights at qpos0.
    assert data.efc_R[0] == pytest.approx((1 - impedance) / impedance * 2 / params.mass, rel=1e-9)
    # k = 1/(d_width τ ζ)², b = 2/(d_width τ) with the written solref.
    timeconst, dampratio = EQUALITY_SOLREF
    d_width = EQUALITY_SOLIMP[1]
    assert data.efc_KBIP[0, 0] == pytest.approx(1 / (d_width * timeconst * dampratio) ** 2)
    assert data.efc_KBIP[0, 1] == pytest.approx(2 / (d_width * timeconst))


@pytest.mark.parametrize(("dt", "timeconst"), [(1e-3, 0.002), (4e-3, 0.002), (4e-3, 0.02)])
def test_mujoco_raises_a_time_constant_below_two_steps(dt, timeconst):
    # refsafe: the equality's spring is that of max(τ, 2 dt), as mujoco_model_run assumes.
    params = BEAD.make_params()
    model = mujoco.MjModel.from_xml_string(build_mujoco(params, {}).xml)
    model.opt.timestep = dt
    model.eq_solref[0, 0] = timeconst
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    used = max(timeconst, 2 * dt)
    assert data.efc_KBIP[0, 1] == pytest.approx(2 / (EQUALITY_SOLIMP[1] * used))


def test_textbook_models_give_back_each_methods_period_error():
    # The modified equation's period error against the method's own run at the check
    # point: the first-order methods to 1 % (their next term is O(h²)), Verlet to 30 %.
    params = BEAD.make_params()
    for method, within in (
        ("symplectic_euler", 0.01),
        ("explicit_euler", 0.01),
        ("velocity_verlet", 0.3),
    ):
        run = _run("textbook", {"method": method})
        period = run.observables["period"]
        signed = (period.measured - period.reference) / period.reference
        model = textbook_model_run(params, method, DT, DURATION).period_error
        assert model == pytest.approx(signed, rel=within), method


def test_soft_law_solved_by_lsoda_agrees_with_dop853():
    # SOFT_LAW_RTOL's LSODA against DOP853 at rtol 1e-12 on the stiff option set, whose
    # spring (500 rad/s) makes the law stiff: the period error to 1e-3 of itself.
    params = BEAD.make_params()
    args = (params, 0.002, 1.0, (0.9999, 0.9999, *EQUALITY_SOLIMP[2:]), DT, DURATION, DT)
    lsoda = soft_equality_run(*args)
    with pytest.MonkeyPatch.context() as patch:
        original = rotating_parabola.solve_ivp

        def dop853(*a, **k):
            return original(*a, **{**k, "method": "DOP853", "rtol": 1e-12})

        patch.setattr(rotating_parabola, "solve_ivp", dop853)
        soft_equality_run.cache_clear()
        reference = soft_equality_run(*args)
    soft_equality_run.cache_clear()
    assert lsoda.period_error == pytest.approx(reference.period_error, rel=1e-3)
    assert lsoda.violation == pytest.approx(reference.violation, rel=1e-6)


# --- the rotor ---------------------------------------------------------------------


def test_default_rotor_lets_the_solver_converge():
    # MuJoCo's Newton solver stops when its improvement over meaninertia · nv is below
    # the tolerance: at rotor_inertia 1e6 it makes at least one iteration every step, and
    # the rate varies by m A² / I = 1e-6 of ω ((I + m x²) Ω is conserved).
    record = _run("mujoco")
    assert record.diagnostics["solver_iterations_mean"] >= 1.0
    assert record.observables["rate_variation"].measured == pytest.approx(1e-6, rel=0.01)


@pytest.mark.parametrize("engine", ["mujoco", "textbook"])
@pytest.mark.parametrize(("omega", "stable"), [(3.5, 1.0), (4.5, 0.0)])
def test_every_model_switches_at_the_critical_rate(engine, omega, stable):
    # ω_c = 3.962 rad/s; at 4.5 the exact x grows from 0.1 past 0.2 by t ≈ 0.7 s.
    observables = _run(engine, omega=omega, amplitude=0.1).observables
    assert observables["stable"].measured == stable
    assert observables["stable"].abs_error == 0.0


def test_mujoco_rollout_is_bit_identical_to_the_step_loop():
    loop, rollout = (
        _run("mujoco", {"stepping": stepping}, dt=2e-3) for stepping in ("mj_step", "rollout")
    )
    assert np.array_equal(loop.trajectory.values, rollout.trajectory.values, equal_nan=True)
    assert loop.observables == rollout.observables


def test_stiff_equality_options_are_read_back_from_the_built_model():
    scenario_params = BEAD.make_params()
    options = ENGINES["mujoco"].check_options(STIFF_EQUALITY)
    with BEAD.open(ENGINES["mujoco"], scenario_params, DT, options) as simulation:
        assert simulation.model.eq_solref[0, 0] == 0.002
        assert np.all(simulation.model.eq_solimp[0, :2] == 0.9999)
    defaults = ENGINES["mujoco"].check_options({})
    with BEAD.open(ENGINES["mujoco"], scenario_params, DT, defaults) as simulation:
        # MuJoCo's defaults: solref (0.02, 1), solimp (0.9, 0.95, ...).
        assert_allclose(simulation.model.eq_solref[0], [0.02, 1.0])
        assert_allclose(simulation.model.eq_solimp[0, :2], [0.9, 0.95])


@pytest.mark.parametrize("engine", ["bullet", "pymunk"])
def test_bullet_and_pymunk_say_why_they_have_no_model(engine):
    record = execute(make_spec("rotating_parabola", engine, dt=DT, duration=0.1))
    assert record.status == UNSUPPORTED
    assert ("curve" if engine == "bullet" else "2-D") in record.message


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("lam", 0.0),
        ("lam", -1.0),
        ("omega", -0.1),
        ("amplitude", 0.0),
        ("mass", 0.0),
        ("g", -9.81),
        ("rotor_inertia", 0.0),
    ],
)
def test_bad_params_are_refused_naming_the_field(name, value):
    with pytest.raises(ValueError, match=name):
        BEAD.make_params({name: value})
