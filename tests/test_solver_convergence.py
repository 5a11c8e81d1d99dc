"""Converged solvers: a MuJoCo number is the engine's, not an artefact of a solver stopped
early.

MuJoCo's constraint solver stops once an iteration's improvement, divided by
``stat.meaninertia · nv``, is below ``opt.tolerance``: one heavy body in a model (a rotor
of 1e8 kg m² to hold a rate) makes it stop after a fraction of an iteration a step, and
every soft constraint then reads wrong (MuJoCo's solver, not physics). So every
scenario's report plan is run, per MuJoCo option set of the plan, at MuJoCo's default tolerance and
at ``tolerance=0`` (iterate until an iteration improves nothing, or to the cap): no
observable's error may move by more than :data:`MOVE` of itself, unless the move is within
the observable's ``convergence_floor`` (absolute, in its unit) where it has one, or within
its reference's own error bound (``Comparison.reference_bound``): a move that small cannot
be told from the reference's rounding (a straight path's deviation of 1e-18 m, say).

The move is that of the signed error, measured − reference (the reference is the same in
both runs, so it is the measured value's move, wrapped for an angle), on the scale the
observable's kind reads (:func:`mechval.verdicts.error_of`): an error that keeps its size
and changes sign has moved by 200 %.
"""

from __future__ import annotations

import json
import math

import pytest

from mechval.cli import describe_engine
from mechval.engines import ENGINES
from mechval.runner import OK, RunRecord, execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.base import Kind, ObservableSpec
from mechval.verdicts import error_of

pytestmark = pytest.mark.skipif(not ENGINES["mujoco"].available(), reason="needs mujoco")

MOVE = 0.05
"""Largest move of an observable's error between the default tolerance and tolerance 0,
as a share of the error at the default: beyond it the default's error is the solver's."""


def _plans():
    """(scenario, options) of every MuJoCo option set of every scenario's quick plan."""
    found = []
    for name, scenario in SCENARIOS.items():
        try:
            plan = scenario.report_plan(quick=True)
        except NotImplementedError:
            continue
        for engine, options in plan.option_sets:
            if engine == "mujoco":
                found.append((name, dict(options)))
    return found


PLANS = _plans()


def _id(scenario: str, options: dict) -> str:
    return scenario + "-" + ("-".join(f"{k}={v}" for k, v in options.items()) or "default")


def _run(scenario: str, options: dict) -> RunRecord:
    """The plan's first case at the plan's dt and (quick) duration, under ``options``."""
    plan = SCENARIOS[scenario].report_plan(quick=True)
    spec = make_spec(
        scenario,
        "mujoco",
        dt=plan.dt,
        duration=plan.duration,
        params=plan.cases[0].params,
        options=options,
    )
    return execute(spec)


def _signed(spec: ObservableSpec, record: RunRecord) -> float:
    """measured − reference in the observable's unit (wrapped to (−π, π] for an angle)."""
    comparison = record.observables[spec.name]
    difference = comparison.measured - comparison.reference
    if spec.kind is Kind.ANGLE:
        difference = (difference + math.pi) % (2 * math.pi) - math.pi
    return difference


def moves(scenario: str, default: RunRecord, converged: RunRecord) -> list[str]:
    """One line per observable whose error moved beyond :data:`MOVE` (or its floor)
    between ``default`` and ``converged``, with the numbers; empty: none did."""
    found = []
    for spec in SCENARIOS[scenario].observables:
        before = error_of(spec, default.observables[spec.name])
        after = error_of(spec, converged.observables[spec.name])
        if before is None and after is None:
            continue  # unavailable in both (no such channel, no period in the run)
        if before is None or after is None:
            found.append(f"{spec.name}: measured in one run only ({before} -> {after})")
            continue
        reference = default.observables[spec.name].reference
        assert converged.observables[spec.name].reference == reference
        shift = abs(_signed(spec, converged) - _signed(spec, default))  # in the unit
        relative = spec.kind is Kind.RELATIVE and default.observables[spec.name].rel_error
        scaled = shift / abs(reference) if relative else shift  # on error_of's scale
        floors = (spec.convergence_floor, default.observables[spec.name].reference_bound)
        floor = max((f for f in floors if f is not None), default=0.0)
        if scaled <= MOVE * before or shift <= floor:
            continue
        share = scaled / before if before else math.inf
        found.append(
            f"{spec.name}: error {before:.4g} -> {after:.4g} at tolerance 0 (signed move "
            f"{scaled:.3g}, {share:.1%} of the default's; floor {floor:.3g} {spec.unit})"
        )
    return found


def _iterations(record: RunRecord) -> str:
    d = record.diagnostics
    return (
        f"solver iterations per step mean {d['solver_iterations_mean']:.3g}, max "
        f"{d['solver_iterations_max']:.0f} (meaninertia {d['meaninertia']:.3g})"
    )


@pytest.mark.parametrize(("scenario", "options"), PLANS, ids=[_id(*p) for p in PLANS])
def test_errors_survive_a_converged_solver(scenario, options):
    default = _run(scenario, options)
    converged = _run(scenario, {**options, "tolerance": 0.0})
    assert default.status == OK, default.message
    assert converged.status == OK, converged.message
    assert converged.diagnostics["solver_tolerance"] == 0.0
    moved = moves(scenario, default, converged)
    assert not moved, (
        f"{scenario} {options or 'default'}: the default tolerance's errors are the "
        f"solver's ({_iterations(default)}; at tolerance 0 {_iterations(converged)}): "
        + "; ".join(moved)
    )


def test_every_scenario_with_a_plan_is_checked():
    # A scenario whose plan has no MuJoCo option set would go unchecked: none may.
    planned = {name for name, _ in PLANS}
    with_plans = set()
    for name, scenario in SCENARIOS.items():
        try:
            scenario.report_plan(quick=True)
        except NotImplementedError:
            continue
        with_plans.add(name)
    assert planned == with_plans


def test_the_check_fails_on_a_starved_solver():
    # The check itself must be able to fail: an iteration cap of 1 (the solver's first
    # iteration only) on the incline, whose box's contacts and friction take a few a step,
    # moves its errors far beyond 5 % of themselves against the same run at tolerance 0.
    starved = _run("incline", {"iterations": 1})
    converged = _run("incline", {"tolerance": 0.0})
    assert starved.status == converged.status == OK
    assert starved.diagnostics["solver_iterations_max"] == 1
    assert converged.diagnostics["solver_iterations_max"] > 1
    assert moves("incline", starved, converged)


def test_the_solver_options_are_mujocos_defaults_and_listed():
    import mujoco

    defaults = mujoco.MjOption()
    engine = ENGINES["mujoco"]
    profile = engine.default_options()
    assert profile["tolerance"] == defaults.tolerance
    assert profile["iterations"] == defaults.iterations
    listed = {o["name"]: o for o in describe_engine(engine)["options"]}
    assert listed["tolerance"]["default"] == defaults.tolerance
    assert listed["iterations"]["default"] == defaults.iterations
    json.dumps(listed)  # `mechval list --format json` prints it
    # Applied to the model, and read back by the record's diagnostics.
    record = _run("incline", {"tolerance": 1e-5, "iterations": 7})
    assert record.diagnostics["solver_tolerance"] == 1e-5
    assert record.diagnostics["solver_iteration_limit"] == 7
    assert record.diagnostics["solver_iterations_max"] <= 7
