"""Conformance over every (scenario, engine) pair: it builds, its channels are finite, and
two runs are bit-identical. New scenarios and engines are picked up from the registries."""

import numpy as np
import pytest

from mechval.engines import ENGINES
from mechval.runner import OK, execute, make_spec
from mechval.scenarios import SCENARIOS
from tests.conftest import PAIRS, require_pair

# Short runs: enough steps for the constraint solvers to settle and for drift to begin.
DT, DURATION = 0.005, 1.0


def _variants(engine: str):
    """Each string option value of the engine is one variant (Bullet's coordinates, say)."""
    yield {}
    for option in ENGINES[engine].options:
        for choice in option.choices or ():
            if choice != option.default:
                yield {option.name: choice}


CASES = [
    pytest.param(s, e, v, id=f"{s}-{e}-" + ("-".join(map(str, v.values())) or "default"))
    for s, e in PAIRS
    for v in _variants(e)
]


@pytest.mark.parametrize(("scenario", "engine", "options"), CASES)
def test_builds_runs_and_is_deterministic(scenario, engine, options):
    require_pair(scenario, engine)
    spec = make_spec(scenario, engine, dt=DT, duration=DURATION, options=options)
    first = execute(spec, keep_trajectory=True)
    second = execute(spec, keep_trajectory=True)
    assert first.status == OK, first.message
    channels = SCENARIOS[scenario].channel_names
    assert first.trajectory.channels == channels
    assert first.trajectory.values.shape == (spec.n_steps + 1, len(channels))
    measured = [c for c in channels if first.trajectory.has(c)]
    assert measured, "an engine must measure at least one channel"
    for name in measured:
        assert np.all(np.isfinite(first.trajectory[name])), f"{name} has non-finite samples"
    # Bit-identical: rebuilt from nothing, the same inputs give the same bits.
    assert np.array_equal(first.trajectory.values, second.trajectory.values, equal_nan=True)
    assert first.observables == second.observables
    assert set(first.observables) == set(SCENARIOS[scenario].observable_names)


@pytest.mark.parametrize(("scenario", "engine"), PAIRS)
def test_initial_row_is_the_initial_condition(scenario, engine):
    """Row 0 is sampled before the first step, so it holds the scenario's initial state."""
    require_pair(scenario, engine)
    spec = make_spec(scenario, engine, dt=DT, duration=10 * DT, params={"theta0": 0.7})
    record = execute(spec, keep_trajectory=True)
    assert record.trajectory["theta"][0] == pytest.approx(0.7, abs=1e-12)
    assert record.trajectory["theta_dot"][0] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("engine", list(ENGINES))
def test_engine_reports_name_version_and_default_profile(engine):
    adapter = ENGINES[engine]
    assert adapter.name == engine
    assert adapter.version() and adapter.version() != "not installed"
    assert adapter.profile_doc
    defaults = adapter.check_options({})
    assert defaults == {o.name: o.default for o in adapter.options}


@pytest.mark.parametrize("integrator", ["Euler", "RK4", "implicitfast"])
def test_mujoco_rollout_is_bit_identical_to_the_step_loop(integrator):
    """The fast path (one C rollout, no Python per step) against the loop it replaces."""
    require_pair("pendulum", "mujoco")
    records = [
        execute(
            make_spec(
                "pendulum",
                "mujoco",
                dt=1e-3,
                duration=5,
                params={"theta0": 2.5},
                options={"integrator": integrator, "stepping": stepping},
            ),
            keep_trajectory=True,
        )
        for stepping in ("mj_step", "rollout")
    ]
    loop, rollout = (r.trajectory.values for r in records)
    assert np.array_equal(loop, rollout, equal_nan=True)
    assert records[0].observables == records[1].observables


def test_mujoco_rollout_divergence_is_caught_by_the_energy_check():
    # ω dt = 9.4: semi-implicit Euler is unstable; inside a rollout MuJoCo's own warning
    # is not seen, so the harness's energy check must catch it.
    record = execute(
        make_spec("pendulum", "mujoco", dt=3.0, duration=3000, options={"stepping": "rollout"})
    )
    assert record.status == "diverged"
    assert "energy scale" in record.message
