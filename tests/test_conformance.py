"""Conformance over every (scenario, engine) pair: it builds, its channels are finite, two
runs are bit-identical, row 0 is the initial state, and every observable is formed as its
kind says. New scenarios and engines are picked up from the registries; what to check is
read from each scenario (its channels, its initial state, its observables' declarations),
so no scenario is named here."""

import dataclasses
import itertools

import numpy as np
import pytest

from mechval.engines import ENGINES
from mechval.runner import OK, UNSUPPORTED, execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.base import Kind
from tests.conftest import PAIRS, require_pair

# Short runs: enough steps for the constraint solvers to settle and for drift to begin, at
# the time step the scenario's own report uses (stiff contact needs its small dt).
DURATION = 1.0


def _dt(scenario: str) -> float:
    return SCENARIOS[scenario].report_plan(quick=True).dt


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
    spec = make_spec(scenario, engine, dt=_dt(scenario), duration=DURATION, options=options)
    first = execute(spec, keep_trajectory=True)
    second = execute(spec, keep_trajectory=True)
    if first.status == UNSUPPORTED:
        pytest.skip(f"{scenario} with {engine} {options}: {first.message}")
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


def _row_zero_mismatches(scenario: str, engine: str) -> tuple[list[str], int]:
    """Channels whose row 0 is not the scenario's initial state (run from its conformance
    state), and how many were checked."""
    chosen = SCENARIOS[scenario]
    dt = _dt(scenario)
    spec = make_spec(scenario, engine, params=chosen.conformance_params, dt=dt, duration=10 * dt)
    record = execute(spec, keep_trajectory=True)
    assert record.status == OK, record.message
    expected = chosen.initial_channels(chosen.make_params(chosen.conformance_params))
    assert expected, "a scenario states its initial state"
    mismatched, checked = [], 0
    for name, value in expected.items():
        if record.trajectory.has(name):
            # Engines store positions in float32 here and there (pymunk's Vec2d is double;
            # Bullet's API returns doubles of its btScalar): 1e-9 of the value's scale.
            if record.trajectory[name][0] != pytest.approx(value, rel=1e-9, abs=1e-9):
                mismatched.append(f"{name}: {record.trajectory[name][0]!r} != {value!r}")
            checked += 1
    return mismatched, checked


@pytest.mark.parametrize(("scenario", "engine"), PAIRS)
def test_initial_row_is_the_initial_condition(scenario, engine):
    """Row 0 is sampled before the first step, so it holds the scenario's initial state."""
    require_pair(scenario, engine)
    mismatched, checked = _row_zero_mismatches(scenario, engine)
    assert not mismatched
    assert checked, f"{engine} measures none of the initial channels"


def test_a_reader_that_swaps_two_channels_fails_the_row_zero_check(monkeypatch):
    # The check exists to catch this: the bounce's MuJoCo reader writing vx into vz.
    bounce = SCENARIOS["bounce"]
    vx, vz = bounce.channel_names.index("vx"), bounce.channel_names.index("vz")
    original = bounce.builders["mujoco"]

    def swapped_build(params, options):
        model = original(params, options)

        def read(mj_model, states, sensordata, values):
            model.read_rollout(mj_model, states, sensordata, values)
            values[:, [vx, vz]] = values[:, [vz, vx]]

        return dataclasses.replace(model, read_rollout=read)

    variant = type("SwappedBounce", (type(bounce),), {})()
    variant.builders = {**bounce.builders, "mujoco": swapped_build}
    monkeypatch.setitem(SCENARIOS, "bounce", variant)
    mismatched, _ = _row_zero_mismatches("bounce", "mujoco")
    assert {line.split(":")[0] for line in mismatched} == {"vx", "vz"}


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_the_conformance_state_tells_every_channel_apart(scenario):
    """Row 0 is checked channel by channel: two channels swapped in a reader go unseen
    where their initial values are equal, so the conformance state gives each its own."""
    chosen = SCENARIOS[scenario]
    initial = chosen.initial_channels(chosen.make_params(chosen.conformance_params))
    allowed = {frozenset(pair) for pair in chosen.equal_at_start}
    clashes = [
        (a, b)
        for a, b in itertools.combinations(initial, 2)
        if initial[a] == initial[b] != 0 and frozenset((a, b)) not in allowed
    ]
    assert not clashes, f"equal initial values {clashes}: set conformance_params"


@pytest.mark.parametrize(("scenario", "engine"), PAIRS)
def test_observables_are_formed_as_their_kind_says(scenario, engine):
    require_pair(scenario, engine)
    dt = _dt(scenario)
    record = execute(make_spec(scenario, engine, dt=dt, duration=DURATION))
    assert record.status == OK, record.message
    for spec in SCENARIOS[scenario].observables:
        comparison = record.observables[spec.name]
        if comparison.measured is None:
            assert comparison.note, f"{spec.name} is unavailable without saying why"
            continue
        assert comparison.abs_error is not None and comparison.abs_error >= 0, spec.name
        if spec.kind is Kind.DEVIATION:
            assert comparison.reference == 0.0 and comparison.rel_error is None, spec.name
        elif spec.kind is Kind.ANGLE:
            assert comparison.abs_error <= np.pi and comparison.rel_error is None, spec.name
        elif spec.kind is Kind.FLAG:
            assert comparison.abs_error in (0.0, 1.0), spec.name
        elif comparison.reference != 0:
            assert comparison.rel_error == pytest.approx(
                comparison.abs_error / abs(comparison.reference), rel=1e-12
            ), spec.name


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_scenario_declares_what_the_harness_needs(scenario):
    chosen = SCENARIOS[scenario]
    params = chosen.make_params()
    assert chosen.summary and chosen.version
    for spec in chosen.observables:
        for channel in spec.requires:
            assert channel in chosen.channel_names, f"{spec.name} requires unknown {channel}"
    for described in params.describe():
        assert described["unit"] and described["doc"], f"parameter {described['name']}"
    plan = chosen.report_plan(quick=True)
    full = chosen.report_plan()
    for option_engine, options in (*plan.option_sets, *full.option_sets):
        ENGINES[option_engine].check_options(options)  # every planned option set is valid
    assert full.cases, "the report has at least one table case"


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
