"""The runner's outcomes: diverged, error, unsupported; a sweep goes on past each."""

import math

import numpy as np
import pytest

from mechval.engines import ENGINES, EngineNotInstalled
from mechval.engines.mujoco_engine import MujocoEngine
from mechval.runner import DIVERGED, ERROR, OK, UNSUPPORTED, execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.pendulum import Pendulum
from mechval.sweep import run_sweep


def test_explicit_euler_blow_up_is_recorded_as_diverged():
    # ω dt = 3.1: each explicit Euler step kicks θ̇ by up to g dt in a near-random
    # direction, so E/(m g l) random-walks upwards by ~(g dt)²/(2 g l) ≈ 5 per step and
    # passes the blow-up threshold of 1000 within a few hundred steps.
    spec = make_spec(
        "pendulum", "textbook", dt=1.0, duration=2000, options={"method": "explicit_euler"}
    )
    record = execute(spec, keep_trajectory=True)
    assert record.status == DIVERGED
    assert 0 < record.diverged_at < 2000
    assert "energy scale" in record.message
    assert all(c.measured is None for c in record.observables.values())
    # What was computed before the blow-up is kept.
    assert record.trajectory.times[-1] < record.diverged_at
    assert np.all(np.isfinite(record.trajectory["theta"]))


def test_mujoco_instability_is_diverged_not_silently_reset():
    # Semi-implicit Euler is unstable for ω dt > 2: here ω dt = 9.4.
    record = execute(make_spec("pendulum", "mujoco", dt=3.0, duration=3000))
    assert record.status == DIVERGED
    assert record.diverged_at is not None


class _BrokenMujoco(Pendulum):
    name = "broken_pendulum"

    builders = {**Pendulum.builders, "mujoco": lambda params, options: 1 / 0}
    unsupported = {"pymunk": "needs three dimensions, pymunk is 2-D"}


@pytest.fixture
def broken(monkeypatch):
    monkeypatch.setitem(SCENARIOS, "broken_pendulum", _BrokenMujoco())
    return "broken_pendulum"


def test_sweep_goes_on_past_error_and_unsupported(broken):
    specs = [
        make_spec(broken, engine, dt=0.01, duration=1)
        for engine in ("mujoco", "pymunk", "textbook")
    ]
    records = run_sweep(specs)
    assert [r.status for r in records] == [ERROR, UNSUPPORTED, OK]
    assert "ZeroDivisionError" in records[0].message
    assert records[1].message == "needs three dimensions, pymunk is 2-D"


class _Missing(MujocoEngine):
    name = "missing"
    module = "mechval_no_such_engine_module"
    distribution = "no-such-engine"


def test_missing_engine_says_how_to_install(monkeypatch):
    monkeypatch.setitem(ENGINES, "missing", _Missing())
    engine = ENGINES["missing"]
    assert not engine.available()
    assert engine.version() == "not installed"
    with pytest.raises(EngineNotInstalled, match="pip install no-such-engine"):
        engine.require()
    record = execute(make_spec("pendulum", "missing", dt=0.01, duration=1))
    assert record.status == ERROR
    assert "pip install no-such-engine" in record.message


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dt": math.nan}, "dt must be a finite number"),
        ({"dt": 0.1, "duration": 0.05}, "larger than the duration"),
        ({"dt": 0.01, "params": {"g": -9.81}}, "parameter g must be > 0"),
        ({"dt": 0.01, "options": {"method": "leapfrog"}}, "option textbook.method"),
    ],
)
def test_make_spec_rejects_bad_input(kwargs, message):
    with pytest.raises(ValueError, match=message):
        make_spec("pendulum", "textbook", **kwargs)


def test_separatrix_has_no_period_but_the_rest_is_measured():
    spec = make_spec(
        "pendulum",
        "textbook",
        dt=1e-3,
        duration=2,
        params={"theta0": 0.0, "omega0": 2 * math.sqrt(9.81)},
        options={"method": "rk4"},
    )
    record = execute(spec)
    assert record.observables["period"].measured is None
    assert record.observables["phase"].abs_error < 1e-6


def test_errors_at_the_round_off_floor_are_flagged():
    # RK4 at 0.25 ms: the period error (h⁴/120 · T ~ 7e-15 s) is below the 5e-13 s floor
    # of accumulated rounding; Euler's (~5e-7 s) is far above it.
    rk4 = execute(
        make_spec("pendulum", "textbook", dt=2.5e-4, duration=10, options={"method": "rk4"})
    )
    euler = execute(make_spec("pendulum", "textbook", dt=1e-3, duration=20))
    assert "round-off floor" in rk4.observables["period"].note
    assert "round-off floor" not in euler.observables["period"].note


@pytest.mark.parametrize("stiffness", [1e7, 1e8])
def test_mujoco_reset_is_diverged_at_the_step_that_set_its_warning(stiffness):
    # Semi-implicit Euler with ω dt = 3.2 or 10 grows until MuJoCo's bad-acceleration reset,
    # a few steps in, inside the harness's first block: the step is found as a plain
    # mj_step loop finds it, by MuJoCo's warning counter after each step.
    import mujoco

    from mechval.engines import ENGINES

    spec = make_spec("oscillator", "mujoco", dt=1e-3, duration=1.0, params={"stiffness": stiffness})
    record = execute(spec, keep_trajectory=True)
    scenario = SCENARIOS["oscillator"]
    with scenario.open(
        ENGINES["mujoco"], scenario.make_params(spec.params), 1e-3, spec.options
    ) as sim:
        warning = sim.data.warning[mujoco.mjtWarning.mjWARN_BADQACC]
        step = 0
        while not warning.number:
            mujoco.mj_step(sim.model, sim.data)
            step += 1
    assert step > 1  # not the first step: the block's rows before it are kept
    assert record.status == DIVERGED and record.message.startswith("MuJoCo reset the state")
    assert record.diverged_at == spec.dt * (step - 1)
    assert len(record.trajectory.times) == step - 1
    # The block is stepped twice to find the step; its warnings are counted once, as the
    # plain loop counts them up to that step.
    assert record.diagnostics["warnings_badqacc"] == warning.number == 1


# --- diagnostics: what each engine's solver did, and its settings -------------------------


def test_mujoco_iterations_and_warnings_are_those_of_a_plain_step_loop():
    # The incline's box in contact needs 1 to a few Newton iterations a step. Over 2.2 s
    # (2201 rows, two of the harness's blocks) the record's mean and largest iterations
    # per step equal those of a plain mj_step loop reading d.solver_niter after each step,
    # one step per row, and its warning counts equal that loop's d.warning.
    import mujoco

    spec = make_spec("incline", "mujoco", dt=1e-3, duration=2.2, options={"integrator": "RK4"})
    record = execute(spec)
    assert record.status == OK, record.message
    scenario = SCENARIOS["incline"]
    with scenario.open(
        ENGINES["mujoco"], scenario.make_params(spec.params), spec.dt, spec.options
    ) as sim:
        counts = []
        for _ in range(spec.n_steps + 1):
            mujoco.mj_step(sim.model, sim.data)
            counts.append(int(sim.data.solver_niter[0]))
        warnings = {i: sim.data.warning[i].number for i in range(len(sim.data.warning))}
        meaninertia = sim.model.stat.meaninertia
    diagnostics = record.diagnostics
    assert max(counts) > min(counts)  # the counts vary: a mean of a constant would prove less
    assert diagnostics["solver_iterations_mean"] == pytest.approx(np.mean(counts), rel=1e-15)
    assert diagnostics["solver_iterations_max"] == max(counts)
    assert diagnostics["meaninertia"] == meaninertia
    assert diagnostics["solver_tolerance"] == mujoco.MjOption().tolerance
    assert diagnostics["solver_iteration_limit"] == mujoco.MjOption().iterations
    warned = {k: v for k, v in diagnostics.items() if k.startswith("warnings_")}
    assert len(warned) == len(warnings)  # every mjtWarning, zeros included
    index = {
        name.removeprefix("mjWARN_").lower(): int(value)
        for name, value in mujoco.mjtWarning.__members__.items()
        if name.startswith("mjWARN_")
    }
    assert all(warned[f"warnings_{name}"] == warnings[i] for name, i in index.items())


def test_the_solver_options_reach_the_solver():
    # An iteration cap of 2 caps the incline's iterations (it takes up to 4 at the default
    # cap); tolerance 0 makes the solver iterate further than the default's.
    default = execute(make_spec("incline", "mujoco", dt=1e-3, duration=0.5))
    capped = execute(
        make_spec("incline", "mujoco", dt=1e-3, duration=0.5, options={"iterations": 2})
    )
    converged = execute(
        make_spec("incline", "mujoco", dt=1e-3, duration=0.5, options={"tolerance": 0})
    )
    assert default.diagnostics["solver_iterations_max"] > 2
    assert capped.diagnostics["solver_iterations_max"] == 2
    assert capped.diagnostics["solver_iteration_limit"] == 2
    assert (
        converged.diagnostics["solver_iterations_mean"]
        > default.diagnostics["solver_iterations_mean"]
    )


def test_bullet_pymunk_and_textbook_diagnostics():
    bullet = execute(
        make_spec(
            "bounce",
            "bullet",
            dt=1e-3,
            duration=1.0,
            options={"solver_iterations": 17, "erp": 0.3, "contact_erp": 0.1},
        )
    )
    assert bullet.diagnostics == {
        "erp": 0.3,
        "contact_erp": 0.1,
        "solver_iterations": 17.0,  # read back from pybullet
        "sub_steps": 0.0,
        "non_contact_inner_iterations": 1.0,
    }
    pymunk = execute(
        make_spec("bounce", "pymunk", dt=1e-3, duration=1.0, options={"iterations": 7})
    )
    assert pymunk.diagnostics["iterations"] == 7.0
    assert pymunk.diagnostics["damping"] == 1.0  # read back: the scene sets no damping
    assert set(pymunk.diagnostics) == {
        "iterations",
        "collision_slop",
        "collision_bias",
        "collision_persistence",
        "damping",
    }
    assert execute(make_spec("bounce", "textbook", dt=1e-3, duration=1.0)).diagnostics == {}


def test_bullet_solver_analytics_report_without_changing_the_run():
    # Bullet's per-step solver report: the iterations its sequential-impulse solver used,
    # at most the 50 it may; the trajectory is bit-identical to the run without it.
    spec = make_spec("bounce", "bullet", dt=1e-3, duration=1.0)
    plain = execute(spec, keep_trajectory=True)
    reported = execute(
        make_spec("bounce", "bullet", dt=1e-3, duration=1.0, options={"solver_analytics": 1}),
        keep_trajectory=True,
    )
    np.testing.assert_array_equal(plain.trajectory.values, reported.trajectory.values)
    assert "solver_iterations_mean" not in plain.diagnostics
    assert 0 < reported.diagnostics["solver_iterations_mean"]
    assert reported.diagnostics["solver_iterations_max"] <= 50
    assert {"solver_residual_max", "solver_residual_nonfinite_steps"} <= set(reported.diagnostics)


def test_diagnostics_in_json_with_non_finite_values_as_null():
    record = execute(make_spec("pendulum", "mujoco", dt=0.01, duration=1))
    record.diagnostics["not_finite"] = math.nan  # as Bullet's residual can be
    exported = record.to_json()["diagnostics"]
    assert exported["not_finite"] is None
    assert exported["solver_iterations_max"] == 0.0  # a hinge alone: no constraint to solve
    assert set(exported) == set(record.diagnostics)


def test_a_run_that_errors_has_no_diagnostics(broken):
    record = execute(make_spec(broken, "mujoco", dt=0.01, duration=1))
    assert record.status == ERROR and record.diagnostics == {}
