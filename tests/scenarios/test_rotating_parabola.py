"""The bead on the rotating parabola: observables exact on exact samples, each model's
period, stability, constraint and Jacobi drift measured with its band, bad params refused."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from mechval.analytic import rotating_curve
from mechval.engines import ENGINES
from mechval.runner import OK, UNSUPPORTED, execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.base import Trajectory
from mechval.scenarios.rotating_parabola import STIFF_EQUALITY

BEAD = SCENARIOS["rotating_parabola"]
DT = 1e-3  # the report's step
DURATION = 4.5  # two upward crossings of x = 0 at A <= 0.7 (7T/4 = 4.06 s at A = 0.7)

# T at λ = 0.8, ω = 2, A = 0.7, g = 9.81: PHYSICS.md §9's check point (checked there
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


# Bands per model at the check point, dt = 1 ms (measured: see the comment of each).
# MuJoCo default (Euler): the soft equality (solref 0.02 s, solimp 0.9 .. 0.95) applies part
# of the constraint force, so the bead lags: period long by 4.3e-3, |z − λx²| up to 4.0e-3
# m, Jacobi integral up 1.7e-2 m g λ A². Stiff equality: 6.4e-5, 1.8e-5 m, 1.3e-3.
# The bands bracket each measured value within a factor 2 either way: the inaccuracy of
# the default is asserted to be there and measured, not hidden.
ENGINE_BANDS = [
    pytest.param("mujoco", {}, (2e-3, 9e-3), (2e-3, 8e-3), (8e-3, 4e-2), id="mujoco-default"),
    pytest.param(
        "mujoco", STIFF_EQUALITY, (3e-5, 1.3e-4), (9e-6, 4e-5), (6e-4, 3e-3), id="mujoco-stiff"
    ),
]


@pytest.mark.parametrize(("engine", "options", "period", "violation", "jacobi"), ENGINE_BANDS)
def test_mujoco_bead_within_its_measured_band(engine, options, period, violation, jacobi):
    observables = _run(engine, options).observables
    assert period[0] < observables["period"].rel_error < period[1]
    assert violation[0] < observables["constraint_violation"].measured < violation[1]
    assert jacobi[0] < observables["jacobi_drift"].measured < jacobi[1]
    # The rotor (1e8 m A²) holds ω to the ratio of the bead's m x² to its inertia: 1e-8.
    assert observables["rate_variation"].measured < 3e-8
    assert observables["stable"].abs_error == 0.0


def test_mujoco_implicitfast_period_error_at_its_measured_band():
    # Default (soft) equality, implicitfast at 1 ms: period error 1.6e-5 (1.595e-5), below
    # the stiff equality's 6.4e-5 under Euler, while the bead still leaves the curve by
    # 3.9 mm. Band: within a factor 2 of the measured value either way, as the others, so
    # that the integrator's share of the soft equality's error stays measured.
    observables = _run("mujoco", {"integrator": "implicitfast"}).observables
    assert 8e-6 < observables["period"].rel_error < 3.2e-5
    assert 2e-3 < observables["constraint_violation"].measured < 8e-3


# Textbook at dt = 1 ms, measured period errors (and at 2 ms, for the order): symplectic
# Euler 1.2e-3 (2.4e-3: order 1, the acceleration depends on ẋ, so the method is not
# symplectic here); explicit Euler 4.3e-3 (8.8e-3); velocity Verlet 1.3e-7 (6.2e-7); RK4
# 6e-13 (9e-12). Bands: within a factor 2 of the measured value, and RK4 at round-off.
TEXTBOOK_BANDS = [
    pytest.param("symplectic_euler", 6e-4, 2.4e-3, id="symplectic_euler"),
    pytest.param("explicit_euler", 2e-3, 9e-3, id="explicit_euler"),
    pytest.param("velocity_verlet", 6e-8, 3e-7, id="velocity_verlet"),
    pytest.param("rk4", 0.0, 1e-11, id="rk4"),
]


@pytest.mark.parametrize(("method", "low", "high"), TEXTBOOK_BANDS)
def test_textbook_period_within_its_order_band(method, low, high):
    observables = _run("textbook", {"method": method}).observables
    assert low <= observables["period"].rel_error < high
    assert observables["constraint_violation"].measured is None  # on the curve by construction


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
    with ENGINES["mujoco"].open(BEAD, scenario_params, DT, options) as simulation:
        assert simulation.model.eq_solref[0, 0] == 0.002
        assert np.all(simulation.model.eq_solimp[0, :2] == 0.9999)
    defaults = ENGINES["mujoco"].check_options({})
    with ENGINES["mujoco"].open(BEAD, scenario_params, DT, defaults) as simulation:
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
    [("lam", 0.0), ("lam", -1.0), ("omega", -0.1), ("amplitude", 0.0), ("mass", 0.0), ("g", -9.81)],
)
def test_bad_params_are_refused_naming_the_field(name, value):
    with pytest.raises(ValueError, match=name):
        BEAD.make_params({name: value})
