"""The damped driven oscillator: observables exact on exact samples, each engine's numbers
against the prediction of its own one-step map (a linear engine is a linear map: its
eigenvalues give its frequency and decay, its response to the held drive its steady
amplitude and lag), the controlled rollout bit-identical to the loop, bad params refused."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from mechval.runner import OK, execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.base import Trajectory
from mechval.scenarios.oscillator import (
    RESONANT,
    STEADY_RESOLUTION,
    UNDERDAMPED,
    ExactOscillator,
)

OSCILLATOR = SCENARIOS["oscillator"]
DT = OSCILLATOR.report_plan().dt  # 2 ms: the report's step
DURATION = 12.0  # the report's runs: the transient below 1e-4 B by ~9.5 s


def exact_trajectory(params, dt: float = DT, duration: float = DURATION) -> Trajectory:
    """The exact motion sampled every dt like an engine run."""
    times = dt * np.arange(round(duration / dt) + 1)
    motion = ExactOscillator(params).motion(times)
    return Trajectory(times, np.column_stack([motion.x, motion.v]), OSCILLATOR.channel_names)


@pytest.mark.parametrize("dt", [DT, 4e-3])
def test_free_observables_of_exact_samples_are_exact(dt):
    params = OSCILLATOR.make_params(UNDERDAMPED.params)
    observables = OSCILLATOR.compare(params, exact_trajectory(params, dt))
    # Hermite crossings: O(dt⁴) per crossing, 2e-13 relative at 2 ms; parabolic extrema:
    # 2e-9 at 2 ms, 2.5e-8 at 4 ms (their vertices' O(dt³) error, the same at every
    # extremum in shape but not in sample phase).
    assert observables["frequency"].rel_error < 1e-10
    assert observables["decay_rate"].rel_error < 5e-8
    for name in ("amplitude", "phase_lag", "energy_balance"):
        assert observables[name].measured is None and "no drive" in observables[name].note


def test_steady_observables_of_exact_samples_are_exact_without_a_transient():
    # Started on the particular solution there is no transient: the fit is exact.
    driven = OSCILLATOR.make_params(RESONANT.params)
    start = ExactOscillator(driven).motion(0.0)
    params = OSCILLATOR.make_params(
        {**RESONANT.params, "x0": float(start.x_particular), "v0": float(start.v_particular)}
    )
    observables = OSCILLATOR.compare(params, exact_trajectory(params))
    assert observables["amplitude"].rel_error < 1e-13
    assert observables["phase_lag"].abs_error < 1e-13
    # Simpson's rule on 12 s at 2 ms: O(dt⁴) of works of ~300 J.
    assert observables["energy_balance"].measured < 1e-9
    for name in ("frequency", "decay_rate"):
        assert "driven" in observables[name].note


def test_steady_fit_from_rest_is_within_its_stated_resolution():
    params = OSCILLATOR.make_params(RESONANT.params)
    observables = OSCILLATOR.compare(params, exact_trajectory(params))
    # The window starts where the exact transient is below 1e-4 B: the fit is that good.
    assert observables["amplitude"].rel_error < STEADY_RESOLUTION
    assert observables["phase_lag"].abs_error < STEADY_RESOLUTION
    assert "upper bound" in observables["amplitude"].note


@pytest.mark.parametrize(("damping", "why"), [(20.0, "critically damped"), (50.0, "overdamped")])
def test_free_observables_say_why_outside_the_underdamped_regime(damping, why):
    params = OSCILLATOR.make_params({**UNDERDAMPED.params, "damping": damping})
    observables = OSCILLATOR.compare(params, exact_trajectory(params))
    for name in ("frequency", "decay_rate"):
        assert observables[name].measured is None and why in observables[name].note


# --- each engine is a linear map: its numbers are that map's --------------------------


def _map(engine: str, h: float, omega: float, beta: float, mass: float):
    """One step (x, v) → T (x, v) + g F of each engine's integrator with the drive F held
    over the step, as written out from its documented update."""
    # Semi-implicit Euler, the damper explicit; the textbook's one step evaluates the drive
    # at t_k, held as the engines hold it.
    if engine in ("bullet", "textbook"):
        transition = np.array(
            [[1 - h * h * omega**2, h * (1 - 2 * beta * h)], [-h * omega**2, 1 - 2 * beta * h]]
        )
        return transition, np.array([h * h, h]) / mass
    if engine == "mujoco":  # semi-implicit Euler, the joint damping implicit (eulerdamp)
        d = 1 / (1 + 2 * beta * h)
        transition = np.array([[1 - h * h * omega**2 * d, h * d], [-h * omega**2 * d, d]])
        return transition, np.array([h * h * d, h * d]) / mass
    if engine == "mujoco RK4":  # classical RK4 of the affine ODE, F constant on the step
        a = np.array([[0.0, 1.0], [-(omega**2), -2 * beta]])
        ha, eye = h * a, np.eye(2)
        transition = eye + ha + ha @ ha / 2 + ha @ ha @ ha / 6 + ha @ ha @ ha @ ha / 24
        kick = h * (eye + ha / 2 + ha @ ha / 6 + ha @ ha @ ha / 24)
        return transition, kick @ np.array([0.0, 1.0 / mass])
    # pymunk: Chipmunk moves the body first, then kicks it with the drive and the spring at
    # the new position, and decays the velocity along the spring by e^{−(c/m) h} exactly.
    e = math.exp(-2 * beta * h)
    transition = np.array([[1.0, h], [-h * omega**2 * e, e * (1 - h * h * omega**2)]])
    return transition, np.array([0.0, e * h]) / mass


ENGINES = [
    ("mujoco", {}),
    ("mujoco RK4", {"integrator": "RK4"}),
    ("bullet", {}),
    ("pymunk", {}),
    ("textbook", {}),
]
"""The default profiles and MuJoCo's RK4, named as _map knows them."""


def _run(engine: str, options, case):
    spec = make_spec(
        "oscillator",
        engine.split()[0],
        dt=DT,
        duration=DURATION,
        params=case.params,
        options=options,
    )
    record = execute(spec)
    assert record.status == OK, record.message
    return record.observables


@pytest.mark.parametrize(("engine", "options"), ENGINES, ids=[e for e, _ in ENGINES])
def test_free_frequency_and_decay_are_those_of_the_engine_map(engine, options):
    params = OSCILLATOR.make_params(UNDERDAMPED.params)
    transition, _ = _map(engine, DT, params.omega, params.beta, params.mass)
    eigenvalue = np.linalg.eigvals(transition)[0]
    predicted_frequency = abs(np.angle(eigenvalue)) / DT
    predicted_decay = -math.log(abs(eigenvalue)) / DT
    observables = _run(engine, options, UNDERDAMPED)
    # The map's own numbers to 2e-7 relative: left is the crossing and extremum extraction
    # on samples of a discrete motion (its velocity staggered by up to half a step).
    assert observables["frequency"].measured == pytest.approx(predicted_frequency, rel=2e-7)
    assert observables["decay_rate"].measured == pytest.approx(predicted_decay, rel=2e-7)
    if engine in ("bullet", "textbook", "mujoco"):
        # First order: the effective β is β(1 ± βh), 2e-3 off, and reported as such.
        assert observables["decay_rate"].rel_error == pytest.approx(2e-3, rel=0.01)
        # The frequency's signed error is the map's: +1.009e-3 (Bullet, textbook), −0.971e-3
        # (MuJoCo), to 1% of itself (the error, not the frequency).
        frequency = observables["frequency"]
        signed = (frequency.measured - frequency.reference) / frequency.reference
        expected = {"bullet": 1.009e-3, "textbook": 1.009e-3, "mujoco": -0.971e-3}[engine]
        assert signed == pytest.approx(expected, rel=0.01)
        assert signed == pytest.approx(
            (predicted_frequency - frequency.reference) / frequency.reference, rel=0.01
        )


@pytest.mark.parametrize(("engine", "options"), ENGINES, ids=[e for e, _ in ENGINES])
def test_steady_amplitude_and_lag_are_those_of_the_engine_map(engine, options):
    params = OSCILLATOR.make_params(RESONANT.params)
    transition, kick = _map(engine, DT, params.omega, params.beta, params.mass)
    # Steady response of s_{k+1} = T s_k + g F0 cos(Ω t_k): s_k = Re(S e^{iΩ t_k}).
    rotation = np.exp(1j * params.drive * DT)
    response = np.linalg.solve(rotation * np.eye(2) - transition, kick * params.force)[0]
    observables = _run(engine, options, RESONANT)
    # To the fit's resolution: the transient left in the window is below 1e-4 B.
    assert observables["amplitude"].measured == pytest.approx(
        abs(response), rel=2 * STEADY_RESOLUTION
    )
    assert observables["phase_lag"].measured == pytest.approx(
        -np.angle(response), abs=2 * STEADY_RESOLUTION
    )
    # The signed lag error (measured − exact) is the map's, in multiples of Ω h: the held
    # drive +1/2 (MuJoCo RK4 exactly; MuJoCo Euler's implicit damper moves it to 0.487);
    # the symplectic-Euler position update after the kick −1 more (Bullet, textbook);
    # Chipmunk's move-first step +1 more (pymunk, +3/2). Measured at 2 ms: +0.00966,
    # +0.00991, −0.00994, +0.0297, −0.00994. The map's signed prediction to the fit's
    # resolution; the multiple to 5% (MuJoCo Euler's 0.487 is 2.6% off 1/2).
    lag = observables["phase_lag"]
    predicted = -np.angle(response) - lag.reference
    assert lag.measured - lag.reference == pytest.approx(predicted, abs=2 * STEADY_RESOLUTION)
    multiple = {"mujoco": 0.5, "mujoco RK4": 0.5, "bullet": -0.5, "textbook": -0.5, "pymunk": 1.5}
    assert lag.measured - lag.reference == pytest.approx(
        multiple[engine] * params.drive * DT, rel=0.05
    )


def test_textbook_rk4_is_fourth_order_through_the_drive():
    # Time as a coordinate: RK4's stages see the drive at their own times, so the energy
    # balance closes to the extraction's Simpson error (~1e-10), unlike the held drives.
    observables = _run("textbook", {"method": "rk4"}, RESONANT)
    assert observables["energy_balance"].measured < 1e-8
    held = _run("mujoco RK4", {"integrator": "RK4"}, RESONANT)
    assert held["energy_balance"].measured > 1e-4  # the zero-order hold's work is off


def test_mujoco_integrators_integrate_the_damper_alike_except_rk4():
    # Euler (eulerdamp), implicit and implicitfast all take joint damping implicitly and
    # the spring explicitly: the same map, the same numbers.
    runs = [
        _run("mujoco", {"integrator": name}, UNDERDAMPED)["decay_rate"].measured
        for name in ("Euler", "implicit", "implicitfast")
    ]
    assert runs[0] == pytest.approx(runs[1], rel=1e-12) and runs[0] == runs[2]


@pytest.mark.parametrize("integrator", ["Euler", "RK4"])
def test_mujoco_controlled_rollout_is_bit_identical_to_the_step_loop(integrator):
    # 5000 steps: the controls cross a block boundary (4096) of the precomputed drive.
    records = [
        execute(
            make_spec(
                "oscillator",
                "mujoco",
                dt=2e-3,
                duration=10.0,
                params=RESONANT.params,
                options={"integrator": integrator, "stepping": stepping},
            ),
            keep_trajectory=True,
        )
        for stepping in ("mj_step", "rollout")
    ]
    loop, rollout = (r.trajectory.values for r in records)
    assert np.array_equal(loop, rollout)
    assert records[0].observables == records[1].observables
    assert np.max(np.abs(loop[:, 0])) > 0.4  # the drive acted (B_max ≈ 0.503 m)


def test_exact_reference_matches_physics_md():
    # PHYSICS.md §7's check: m = 1, ω = 2, β = 0.3, F0 = 1 → Ω_R = 1.9544820285692064,
    # B_max = 0.8428695623736226 (checked there against DOP853 at rtol 1e-12).
    params = OSCILLATOR.make_params({"stiffness": 4.0, "damping": 0.6, "force": 1.0})
    resonance = ExactOscillator(params).resonance()
    assert resonance.frequency == pytest.approx(1.9544820285692064, rel=1e-15)
    assert resonance.peak_amplitude == pytest.approx(0.8428695623736226, rel=1e-15)
    # And the motion of the model is the matrix exponential's (an independent solution).
    free = OSCILLATOR.make_params(UNDERDAMPED.params)
    a = np.array([[0.0, 1.0], [-(free.omega**2), -2 * free.beta]])
    state = expm(a * 1.3) @ np.array([free.x0, free.v0])
    assert float(ExactOscillator(free).motion(1.3).x) == pytest.approx(state[0], rel=1e-12)


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("mass", 0.0),
        ("stiffness", -1.0),
        ("damping", -0.1),
        ("force", -1.0),
        ("drive", -2.0),
    ],
)
def test_bad_params_are_refused_naming_the_field(name, value):
    with pytest.raises(ValueError, match=name):
        OSCILLATOR.make_params({name: value})
