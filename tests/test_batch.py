"""Batched MuJoCo (:func:`mechval.runner.execute_batch`): runs of one scene that differ in
initial state, controls or size-preserving parameters share one rollout call, and every
run is bit-identical to the same run executed alone."""

import numpy as np
import pytest

from mechval.engines import ENGINES
from mechval.runner import OK, _batch_groups, execute, execute_batch, make_spec

pytestmark = pytest.mark.skipif(not ENGINES["mujoco"].available(), reason="needs mujoco")

DT, DURATION = 1e-3, 4.2  # 4201 rows: more than two of the step loop's blocks (CHECK_EVERY)

# Per scenario, runs that differ in what a batch may vary: initial state, controls (the
# oscillator's drive) and parameters that change no array size (stiffness, friction).
VARIANTS = {
    "pendulum": [{"theta0": 0.3}, {"theta0": 1.0}, {"theta0": 2.5, "omega0": 1.0}],
    "oscillator": [{}, {"force": 2.0, "drive": 9.0}, {"stiffness": 40.0, "damping": 0.5}],
    "bounce": [{"height": 0.5}, {"height": 1.0, "vx0": 0.0}],
    "spherical": [{"theta0": 0.5}, {"theta0": 1.2, "phi_dot0": 1.0}],
    "incline": [{"friction": 0.3}, {"friction": 0.8, "speed": 1.0}],
}


@pytest.mark.parametrize("scenario", list(VARIANTS))
def test_a_batch_is_bit_identical_to_its_runs_one_by_one(scenario):
    specs = [
        make_spec(scenario, "mujoco", dt=DT, duration=DURATION, params=params)
        for params in VARIANTS[scenario]
    ]
    assert _batch_groups(specs) == [list(range(len(specs)))]  # one rollout for all
    batched = execute_batch(specs, keep_trajectory=True, threads=2)
    for spec, record in zip(specs, batched, strict=True):
        alone = execute(spec, keep_trajectory=True)
        assert record.status == alone.status == OK, record.message
        assert record.spec == spec
        assert record.trajectory.channels == alone.trajectory.channels
        for name in alone.trajectory.channels:
            np.testing.assert_array_equal(record.trajectory[name], alone.trajectory[name])
        assert record.observables == alone.observables
        # A rollout reports no solver iterations, and a batch's warning counters are shared
        # by its threads: the batched record keeps the solver's settings only.
        assert record.diagnostics == {k: alone.diagnostics[k] for k in SETTINGS}


SETTINGS = ("solver_tolerance", "solver_iteration_limit", "meaninertia")
"""The diagnostics a batched MuJoCo record has: the solver's settings as applied."""


def test_a_lone_rollout_has_its_warnings_but_no_iterations():
    # Alone, the rollout steps the run's own MjData and clears its warning counters first:
    # the counts after it are the run's. Here MuJoCo's bad-acceleration reset of a spring
    # that semi-implicit Euler cannot hold (ω dt = 3.2), counted once, as the step loop does.
    def run(stepping):
        params = {"stiffness": 1e7}
        options = {"stepping": stepping}
        return execute(
            make_spec("oscillator", "mujoco", dt=1e-3, duration=1.0, params=params, options=options)
        )

    rolled, stepped = run("rollout"), run("mj_step")
    assert "solver_iterations_mean" not in rolled.diagnostics
    assert "solver_iterations_mean" in stepped.diagnostics
    warned = {k: v for k, v in stepped.diagnostics.items() if k.startswith("warnings_")}
    assert warned["warnings_badqacc"] == 1
    assert {k: v for k, v in rolled.diagnostics.items() if k.startswith("warnings_")} == warned


def test_what_cannot_batch_runs_one_by_one_in_spec_order():
    specs = [
        make_spec("pendulum", "mujoco", dt=DT, duration=0.1, params={"theta0": 0.5}),
        make_spec("pendulum", "textbook", dt=DT, duration=0.1),
        make_spec("pendulum", "mujoco", dt=2 * DT, duration=0.1),  # another dt: alone
        make_spec("pendulum", "mujoco", dt=DT, duration=0.1, params={"theta0": 1.5}),
    ]
    assert _batch_groups(specs) == [[0, 3]]
    records = execute_batch(specs)
    assert [r.spec for r in records] == specs
    assert all(r.status == OK and r.trajectory is None for r in records)
    for spec, record in zip(specs, records, strict=True):
        assert record.observables == execute(spec).observables
