"""The damped driven oscillator: observables exact on exact samples, each engine's numbers
against the prediction of its own one-step map (a linear engine is a linear map: its
eigenvalues give its frequency and decay, its response to the held drive its steady
amplitude and lag; analytic.oscillator.step_map, checked here against each engine's update
as written and against its runs), every band's prediction holding both ways, the
controlled rollout bit-identical to the loop, bad params refused."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from mechval.analytic import oscillator as exact
from mechval.runner import OK, execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.base import Trajectory
from mechval.scenarios.oscillator import (
    CLAIMS,
    OPTION_SETS,
    RESOLUTION,
    RESONANT,
    UNDERDAMPED,
    ExactOscillator,
    map_errors,
    step_method,
)
from mechval.verdicts import OFF, PASS, verdict

OSCILLATOR = SCENARIOS["oscillator"]
DT = OSCILLATOR.report_plan().dt  # 2 ms: the report's step
DURATION = 12.0  # the report's runs


def exact_trajectory(params, dt: float = DT, duration: float = DURATION) -> Trajectory:
    """The exact motion sampled every dt like an engine run."""
    times = dt * np.arange(round(duration / dt) + 1)
    motion = ExactOscillator(params).motion(times)
    return Trajectory(times, np.column_stack([motion.x, motion.v]), OSCILLATOR.channel_names)


@pytest.mark.parametrize("dt", [DT, 4e-3])
def test_free_observables_of_exact_samples_are_exact(dt):
    params = OSCILLATOR.make_params(UNDERDAMPED.params)
    observables = OSCILLATOR.compare(params, exact_trajectory(params, dt))
    # The whole-run fit of e^(−βt)(a cos ω_d t + b sin ω_d t): exact for these samples.
    assert observables["frequency"].rel_error < RESOLUTION["frequency"]
    assert observables["decay_rate"].rel_error < RESOLUTION["decay_rate"]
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
    assert observables["amplitude"].rel_error < RESOLUTION["amplitude"]
    assert observables["phase_lag"].abs_error < RESOLUTION["lag"]
    # Simpson's rule on 12 s at 2 ms: O(dt⁴) of works of ~300 J.
    assert observables["energy_balance"].measured < 1e-9
    for name in ("frequency", "decay_rate"):
        assert "driven" in observables[name].note


@pytest.mark.parametrize("duration", [DURATION, 1.0], ids=["12s", "1s"])
def test_steady_fit_from_rest_is_within_its_stated_resolution(duration):
    # The transient (as large as B at first) is fitted with the steady sinusoid: no window,
    # so even a run of 1 s, the transient still e^(−1) of itself, gives B and δ exactly.
    params = OSCILLATOR.make_params(RESONANT.params)
    observables = OSCILLATOR.compare(params, exact_trajectory(params, duration=duration))
    assert observables["amplitude"].rel_error < RESOLUTION["amplitude"]
    assert observables["phase_lag"].abs_error < RESOLUTION["lag"]
    assert "residual" in observables["amplitude"].note


@pytest.mark.parametrize(("damping", "why"), [(20.0, "critically damped"), (50.0, "overdamped")])
def test_free_observables_say_why_outside_the_underdamped_regime(damping, why):
    params = OSCILLATOR.make_params({**UNDERDAMPED.params, "damping": damping})
    observables = OSCILLATOR.compare(params, exact_trajectory(params))
    for name in ("frequency", "decay_rate"):
        assert observables[name].measured is None and why in observables[name].note


# --- each engine is a linear map: its numbers are that map's --------------------------


def _documented_map(engine: str, h: float, omega: float, beta: float, mass: float):
    """One step (x, v) → T (x, v) + g F of each engine's integrator with the drive F held
    over the step, written out here from its documented update (independently of
    analytic.oscillator.step_map, which must agree)."""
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
"""The default profiles and MuJoCo's RK4, named as _documented_map knows them."""


def _method(engine: str, options) -> str:
    name = engine.split()[0]
    return step_method(name, make_spec("oscillator", name, dt=DT, options=options).options)


@pytest.mark.parametrize(("engine", "options"), ENGINES, ids=[e for e, _ in ENGINES])
def test_step_map_is_each_engines_documented_update(engine, options):
    params = OSCILLATOR.make_params(RESONANT.params)
    transition, kick = _documented_map(engine, DT, params.omega, params.beta, params.mass)
    one_step = exact.step_map(
        _method(engine, options), DT, params.omega, params.beta, mass=params.mass
    )
    np.testing.assert_allclose(one_step.transition, transition, rtol=1e-14, atol=1e-17)
    np.testing.assert_allclose(one_step.kick.real, kick, rtol=1e-14, atol=1e-20)
    assert not np.any(one_step.kick.imag)  # a held drive: the kick's phase is t_k's


def _run(engine: str, options, case, dt: float = DT, duration: float = DURATION):
    spec = make_spec(
        "oscillator",
        engine.split()[0],
        dt=dt,
        duration=duration,
        params=case.params,
        options=options,
    )
    record = execute(spec)
    assert record.status == OK, record.message
    return record.observables


@pytest.mark.parametrize(("engine", "options"), ENGINES, ids=[e for e, _ in ENGINES])
def test_free_frequency_and_decay_are_those_of_the_engine_map(engine, options):
    params = OSCILLATOR.make_params(UNDERDAMPED.params)
    one_step = exact.step_map(
        _method(engine, options), DT, params.omega, params.beta, mass=params.mass
    )
    truth = exact.discrete_free(one_step)
    observables = _run(engine, options, UNDERDAMPED)
    # The engine's run is its map's motion (to its rounding), and the fit recovers that
    # map's frequency and decay rate to its resolution.
    assert observables["frequency"].measured == pytest.approx(
        truth.frequency, rel=RESOLUTION["frequency"]
    )
    assert observables["decay_rate"].measured == pytest.approx(
        truth.decay_rate, rel=RESOLUTION["decay_rate"]
    )
    signed = observables["decay_rate"].measured / params.beta - 1
    beta_h = params.beta * DT
    # Bands B103-B106's old reasons said ω h/2 and "pymunk implicit": the decay error is
    # +βh (the damper explicit), −βh (implicit), 0 (pymunk's exact e^{−2βh}), fourth order.
    expected = {"bullet": beta_h, "textbook": beta_h, "mujoco": -beta_h, "pymunk": 0.0}
    if engine in expected:
        assert signed == pytest.approx(expected[engine], rel=0.01, abs=1e-13)


@pytest.mark.parametrize(("engine", "options"), ENGINES, ids=[e for e, _ in ENGINES])
def test_steady_amplitude_and_lag_are_those_of_the_engine_map(engine, options):
    params = OSCILLATOR.make_params(RESONANT.params)
    one_step = exact.step_map(
        _method(engine, options),
        DT,
        params.omega,
        params.beta,
        mass=params.mass,
        drive_frequency=params.drive,
    )
    truth = exact.discrete_steady(
        one_step, force_amplitude=params.force, drive_frequency=params.drive
    )
    observables = _run(engine, options, RESONANT)
    # pymunk's DampedSpring of rest length 0 has no direction while the body sits on its
    # anchor: started there, its first two steps get neither spring nor damper, a transient
    # of ~2e-7 m off its map's that the fit does not model (residual ~2e-9): 1e-9 for it.
    amplitude, lag = (
        (1e-9, 1e-9) if engine == "pymunk" else (RESOLUTION["amplitude"], 10 * RESOLUTION["lag"])
    )
    # The textbook's lag: its time coordinate t += h carries ~3e-13 s of rounding at 12 s.
    assert observables["amplitude"].measured == pytest.approx(truth.amplitude, rel=amplitude)
    assert observables["phase_lag"].measured == pytest.approx(truth.phase_lag, abs=lag)


def test_steady_fit_recovers_rk4s_fourth_order_error_which_the_old_window_hid():
    # Version 1 fitted the sinusoid after the exact transient fell below 1e-4 B: its floor
    # read textbook RK4's amplitude error as ~2e-5. The whole-run fit reads RK4's own, the
    # map's 4e-9 at Ω_R and 2 ms, to the fit's resolution.
    observables = _run("textbook", {"method": "rk4"}, RESONANT)
    params = OSCILLATOR.make_params(RESONANT.params)
    own = map_errors("rk4", params, DT, DURATION)["amplitude"]
    assert own < 1e-8
    assert observables["amplitude"].rel_error == pytest.approx(own, rel=1e-3)


# --- bands: each a prediction that holds both ways -------------------------------------


def test_every_band_cites_a_declared_claim_or_none():
    names = {claim.name for claim in OSCILLATOR.all_claims()}
    assert {band.claim for band in OSCILLATOR.bands} - {""} <= names
    assert len(CLAIMS) >= 2


@pytest.mark.parametrize(
    ("engine", "options"), OPTION_SETS, ids=[f"{e}{o}" for e, o in OPTION_SETS]
)
@pytest.mark.parametrize("case", [UNDERDAMPED, RESONANT], ids=["free", "driven"])
def test_every_band_passes_and_its_prediction_is_not_off(engine, options, case):
    # Short runs at a dt the report does not use: the predictions are the maps', at any
    # duration and dt, so every observable with a band passes (not fail, not "prediction off").
    spec = make_spec(
        "oscillator", engine, dt=5e-3, duration=4.0, params=case.params, options=options
    )
    record = execute(spec)
    assert record.status == OK, record.message
    judged = {name: verdict(record, name) for name in record.observables}
    with_band = {
        name: v for name, v in judged.items() if v.band is not None and v.error is not None
    }
    assert with_band  # every option set has its bands
    for name, v in with_band.items():
        assert v.verdict == PASS, (name, v)
        assert v.verdict != OFF
        assert v.predicted / 100 <= v.error <= v.tolerance, (name, v.error, v.predicted)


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
    # docs/physics.md §7's check: m = 1, ω = 2, β = 0.3, F0 = 1 → Ω_R = 1.9544820285692064,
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
