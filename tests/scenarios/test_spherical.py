"""The spherical pendulum: observables of exact samples, each engine against §8 with its band,
the rollout against the step loop, bad params."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mechval.analytic import sphere
from mechval.runner import DIVERGED, OK, execute, make_spec
from mechval.scenarios import SCENARIOS, Trajectory
from mechval.scenarios.spherical import conical_rate, initial_state, motion
from mechval.verdicts import COARSE, PASS, UNAVAILABLE, verdict

SPHERICAL = SCENARIOS["spherical"]
CONE = conical_rate(1.0)
GENERAL = {"theta0": 1.0, "theta_dot0": 0.0, "phi_dot0": 2.0}
CONICAL = {"theta0": 1.0, "theta_dot0": 0.0, "phi_dot0": CONE}


def exact_trajectory(params, dt, duration):
    """The exact motion sampled like an engine run: DOP853 on the (θ, φ) ODE at rtol = atol
    = 1e-13 (an integrator independent of the quadrature references), the tension from §8
    with the invariant E0 (not from the sampled state)."""
    g_over_l = params.g / params.length

    def rhs(t, y):
        theta, phi, theta_dot, phi_dot = y
        s, c = math.sin(theta), math.cos(theta)
        return [
            theta_dot,
            phi_dot,
            s * c * phi_dot**2 - g_over_l * s,
            -2 * theta_dot * phi_dot * c / s,
        ]

    times = dt * np.arange(round(duration / dt) + 1)
    theta0, theta_dot0, phi0, phi_dot0 = initial_state(params)
    solution = solve_ivp(
        rhs,
        (0, duration),
        [theta0, phi0, theta_dot0, phi_dot0],
        method="DOP853",
        t_eval=times,
        rtol=1e-13,
        atol=1e-13,
    )
    theta, phi, theta_dot, phi_dot = solution.y
    energy0 = motion(params).energy
    tension = sphere.rod_tension(
        np.pi - theta, energy0, radius=params.length, g=params.g, mass=params.mass
    )
    values = np.column_stack([theta, theta_dot, phi, phi_dot, tension])
    return Trajectory(times, values, SPHERICAL.channel_names, {"inertia_ratio": 0.0})


def run(engine, params=GENERAL, *, dt=2e-3, duration=20.0, keep=False, **options):
    record = execute(
        make_spec("spherical", engine, dt=dt, duration=duration, params=params, options=options),
        keep_trajectory=keep,
    )
    return record


@pytest.mark.parametrize(
    ("values", "turning_tolerance"),
    [
        # Turning angles on the Hermite cubic err by O(dt⁴) times θ's fourth derivative at
        # the turn, which grows as φ̇⁴ = (c/sin²θ)⁴ near the pole: 1e-9 rel where θ turns
        # slowly; 1e-7 for the fast turns (5e-8 and 1.5e-8 measured at 2 ms, falling
        # 16-fold per halving of dt: 3.8e-10 at 1 ms), below the engines' Euler (1e-7).
        pytest.param(GENERAL, 1e-9, id="general"),
        pytest.param({"theta0": -1.0, "theta_dot0": 0.7, "phi_dot0": -3.0}, 1e-9, id="negative"),
        pytest.param({"theta0": 2.5, "theta_dot0": 0.0, "phi_dot0": 8.0}, 1e-7, id="flung-up"),
        pytest.param({"theta0": 1.0, "theta_dot0": 0.0, "phi_dot0": 0.5}, 1e-7, id="near-pole"),
    ],
)
def test_observables_of_the_exact_samples_are_exact(values, turning_tolerance):
    # At dt = 2 ms, the plan's. The Hermite crossings err by O(dt⁴) and must sit below
    # RK4's errors (1e-13 relative, MuJoCo's RK4 at 2 ms, on the period); DOP853's own error
    # is ~1e-12 over 10 s.
    params = SPHERICAL.make_params(values)
    results = SPHERICAL.compare(params, exact_trajectory(params, dt=2e-3, duration=10.0))
    assert results["theta_min"].rel_error < turning_tolerance
    assert results["theta_max"].rel_error < turning_tolerance
    assert results["theta_period"].rel_error < 1e-11
    assert results["apsidal_angle"].rel_error < 1e-11
    assert results["angular_momentum"].measured < 1e-11
    assert results["energy_drift"].measured < 1e-11
    assert results["tension"].measured < 1e-10
    assert (
        results["cone_drift"].measured is None
        and "not a conical case" in results["cone_drift"].note
    )


def test_conical_samples_give_no_drift_and_no_period():
    params = SPHERICAL.make_params(CONICAL)
    results = SPHERICAL.compare(params, exact_trajectory(params, dt=2e-3, duration=5.0))
    assert results["cone_drift"].measured < 1e-12
    assert results["theta_max"].abs_error < 1e-12
    for name in ("theta_period", "apsidal_angle"):
        assert results[name].measured is None and "conical" in results[name].note


def test_conical_rate_and_the_compound_correction():
    # √(9.81/cos 1) with mpmath at 30 digits: 4.26104472992831689...; θ0 = 1 is the plan's.
    assert CONE == pytest.approx(4.261044729928317, rel=1e-15, abs=0)
    # The engines' bob (ρ = 2e-15, MuJoCo's floor) against a point mass: the reference
    # moves by ~ρ, far below every error measured (MuJoCo's RK4: 1e-13).
    params = SPHERICAL.make_params(GENERAL)
    point, compound = motion(params), motion(params, 2e-15)
    assert abs(compound.apsidal_angle - point.apsidal_angle) / point.apsidal_angle < 1e-14
    assert abs(compound.theta_period - point.theta_period) / point.theta_period < 1e-14


PLAN = SPHERICAL.report_plan()
DTS = (PLAN.dt, 2.5 * PLAN.dt)
DURATION = 10.0
"""s: seven θ periods of the general case; every observable is defined."""


def _covers(band, params, dt) -> bool:
    return band.dt_min <= dt <= band.dt_max and all(
        low <= params[name] <= high for name, (low, high) in band.params.items()
    )


CHECKS = [
    pytest.param(
        number,
        case.params,
        dt,
        id=f"B{number}-{band.observable}-{band.engine}"
        f"{''.join('-' + str(v) for v in band.options.values())}-{case.label}-{dt:g}",
    )
    for number, band in enumerate(SPHERICAL.bands)
    for case in PLAN.cases
    for dt in DTS
    if _covers(band, SPHERICAL.make_params(case.params).as_dict(), dt)
]

_RUNS = {}


def _banded_run(band, params, dt):
    key = (band.engine, tuple(sorted(band.options.items())), tuple(sorted(params.items())), dt)
    if key not in _RUNS:
        _RUNS[key] = run(band.engine, params, dt=dt, duration=DURATION, **band.options)
    return _RUNS[key]


@pytest.mark.parametrize(("number", "params", "dt"), CHECKS)
def test_every_band_holds_on_the_report_cases(number, params, dt):
    # Each band's prediction (the engines' splitting's modified Hamiltonian, RK4's local
    # error carried along the motion) against a real run of the report's cases, shorter.
    band = SPHERICAL.bands[number]
    record = _banded_run(band, params, dt)
    assert record.status == OK, record.message
    judged = verdict(record, band.observable)
    assert judged.band is band
    if judged.verdict == UNAVAILABLE:
        assert band.observable in ("theta_period", "apsidal_angle", "cone_drift")
        return
    assert judged.verdict in (PASS, COARSE), (
        f"{judged.why}: error {judged.error:.4g}, predicted {judged.predicted:.4g}"
    )
    if judged.verdict == COARSE:
        # only where the error is below what a reference rounded at 1e-13 can certify
        assert judged.error < 1e-11


def test_every_band_is_checked_somewhere():
    assert {c.values[0] for c in CHECKS} == set(range(len(SPHERICAL.bands)))


def test_implicitfast_and_bullet_repeat_mujoco_euler():
    # The same semi-implicit Euler step on the joint: implicitfast differs from Euler only by
    # damping and actuator derivatives (none here), bit for bit; Bullet's multibody to rounding.
    euler = run("mujoco", duration=5.0, keep=True).trajectory.values
    fast = run("mujoco", duration=5.0, keep=True, integrator="implicitfast").trajectory.values
    bullet = run("bullet", duration=5.0, keep=True).trajectory.values
    assert np.array_equal(euler, fast)
    assert np.max(np.abs(bullet[:, :4] - euler[:, :4])) < 1e-10


def test_textbook_symplectic_euler_blows_up_at_10_ms():
    # Not symplectic in (θ, φ) (claim textbook-euler-drifts): the report's failures show it
    # lost at the coarsest step, and the runner says so rather than keeping its numbers.
    assert run("textbook", dt=0.01).status == DIVERGED


@pytest.mark.parametrize("integrator", ["Euler", "RK4", "implicitfast"])
def test_mujoco_rollout_is_bit_identical_to_the_step_loop(integrator):
    records = [
        run(
            "mujoco",
            {"theta0": -2.0, "theta_dot0": 1.0, "phi_dot0": 3.0},
            dt=1e-3,
            duration=5.0,
            keep=True,
            integrator=integrator,
            stepping=stepping,
        )
        for stepping in ("mj_step", "rollout")
    ]
    loop, rollout = (r.trajectory.values for r in records)
    assert np.array_equal(loop, rollout, equal_nan=True)
    assert records[0].observables == records[1].observables


def test_pymunk_and_bullet_free_bodies_are_unsupported_with_reasons():
    assert "2-D" in run("pymunk", duration=1.0).message
    record = run("bullet", duration=1.0, coordinates="maximal")
    assert record.status == "unsupported" and "JOINT_SPHERICAL" in record.message


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("theta0", math.pi),
        ("theta0", -math.pi),
        ("theta0", 4.0),
        ("theta0", 0.0),
        ("phi_dot0", 0.0),
        ("length", -1.0),
        ("mass", 0.0),
        ("g", 0.0),
    ],
)
def test_bad_params_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        SPHERICAL.make_params({field: value})
