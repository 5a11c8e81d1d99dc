"""Running the scenarios' claims: each explanation of the report checked by the runs it names.

A claim (:mod:`mechval.scenarios.claims`) names a base run, one thing varied and what it
expects of an observable; here its runs are made (in worker processes, every distinct
run once), the quantity read from each record and the expectation judged. The result
carries the numbers: the report prints them beside the claim, ``mechval claims`` lists
them, and the tests fail on a refuted one.
"""

from __future__ import annotations

import json
import math
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from mechval.runner import OK, RunRecord, RunSpec, make_spec
from mechval.scenarios import get_scenario
from mechval.scenarios.base import Scenario
from mechval.scenarios.claims import CONFIRMED, FINDING, REFUTED, Claim, Setup
from mechval.sweep import run_sweep
from mechval.verdicts import error_of

ERROR = "error"
"""A claim whose runs could not be made or read (a bad setup, a run that did not end ok):
it is not confirmed, and the tests fail on it as on a refuted one."""

STATUSES = (REFUTED, ERROR, FINDING, CONFIRMED)
"""Every status, worst first."""


@dataclass(frozen=True)
class ClaimResult:
    """One claim, checked."""

    scenario: str
    """Scenario name."""
    name: str
    """The claim's key within its scenario."""
    claim: str
    """The sentence it checks."""
    check: str
    """What was run and expected, in words."""
    status: str
    """One of :data:`STATUSES`."""
    evidence: str
    """The numbers it was judged on, in words."""
    values: list[dict[str, Any]] = field(default_factory=list)
    """Per run: the varied value and the quantity read (``x``, ``y``)."""

    def to_json(self) -> dict[str, Any]:
        """As plain JSON types."""
        return {
            "scenario": self.scenario,
            "name": self.name,
            "claim": self.claim,
            "check": self.check,
            "status": self.status,
            "evidence": self.evidence,
            "values": self.values,
        }


def claims_of(scenario: Scenario) -> tuple[Claim, ...]:
    """A scenario's claims: declared, then generated for its nuisances."""
    return scenario.all_claims()


def _spec(scenario: Scenario, setup: Setup) -> RunSpec:
    return make_spec(
        scenario.name,
        setup.engine,
        dt=setup.dt,
        duration=setup.duration,
        params=setup.params,
        options=setup.options,
    )


def run_key(spec: RunSpec) -> str:
    """A run's identity among a claim plan's runs."""
    return json.dumps(
        [spec.scenario, spec.engine, spec.params_key(), spec.dt, spec.duration, spec.options_key()]
    )


def quantity_of(scenario: Scenario, record: RunRecord, observable: str, quantity: str) -> float:
    """What a claim reads of ``observable`` in ``record``: the kind's error, the signed
    error or the measured value; NaN where the run has none."""
    comparison = record.observables.get(observable)
    if record.status != OK or comparison is None or comparison.measured is None:
        return math.nan
    if quantity == "measured":
        return float(comparison.measured)
    if quantity == "signed":
        return float(comparison.measured - comparison.reference)
    error = error_of(scenario.observable(observable), comparison)
    return math.nan if error is None else float(error)


def judge(scenario: Scenario, claim: Claim, records: Sequence[RunRecord]) -> ClaimResult:
    """``claim`` judged on the records of its setups (in :meth:`Claim.setups` order)."""

    def result(status: str, evidence: str, values=()) -> ClaimResult:
        if status in (CONFIRMED, REFUTED) and claim.finding:
            status = FINDING
        return ClaimResult(
            scenario.name, claim.name, claim.text, claim.check, status, evidence, list(values)
        )

    broken = [record for record in records if record.status != OK]
    if broken:
        first = broken[0]
        return result(ERROR, f"a run ended {first.status}: {first.message}")
    try:
        if claim.judge is not None:
            holds, evidence = claim.judge(list(records))
            return result(CONFIRMED if holds else REFUTED, evidence)
        xs = list(claim.vary.values) if claim.vary is not None else [None]
        ys = [quantity_of(scenario, r, claim.observable, claim.quantity) for r in records]
        values = [{"x": x, "y": y} for x, y in zip(xs, ys, strict=True)]
        if not all(math.isfinite(y) for y in ys):
            return result(ERROR, f"{claim.observable} is unavailable in a run: {ys}", values)
        holds, evidence = claim.expect.judge(xs, ys)
        return result(CONFIRMED if holds else REFUTED, evidence, values)
    except Exception as error:  # a claim's own judge failed: say so, keep the others
        detail = traceback.format_exception_only(error)[-1].strip()
        return result(ERROR, f"the check raised {detail}")


def evaluate(
    scenarios: Iterable[str] | None = None,
    *,
    jobs: int = 1,
    names: Iterable[str] | None = None,
    progress: Callable[[int, int, RunRecord], None] | None = None,
) -> list[ClaimResult]:
    """Run and judge the claims of ``scenarios`` (all if None), every distinct run once.

    Args:
        scenarios: scenario names.
        jobs: worker processes for the runs.
        names: only the claims of these names (all if None).
        progress: called after each run as progress(done, planned, record).
    """
    from mechval.scenarios import SCENARIOS

    chosen = [get_scenario(name) for name in (scenarios or SCENARIOS)]
    wanted = set(names) if names is not None else None
    items = [
        (scenario, claim)
        for scenario in chosen
        for claim in claims_of(scenario)
        if wanted is None or claim.name in wanted
    ]
    return check_claims(items, jobs=jobs, progress=progress)


@dataclass(frozen=True)
class ClaimPlan:
    """The runs that check a set of claims: every distinct run once."""

    items: tuple[tuple[Scenario, Claim, tuple[str, ...] | str], ...]
    """(scenario, claim, the keys of its runs in setup order, or why it cannot be run)."""
    specs: dict[str, RunSpec]
    """Every distinct run, by key."""
    keep: frozenset[str]
    """Keys of the runs whose trajectories a claim's judge reads."""

    def keeps(self, spec: RunSpec) -> bool:
        """Whether ``spec``'s run keeps its trajectory."""
        return run_key(spec) in self.keep


def plan_claims(items: Iterable[tuple[Scenario, Claim]]) -> ClaimPlan:
    """The runs of each (scenario, claim); a claim whose setups are refused is planned as
    an error with the reason (the others still run)."""
    planned = []
    specs: dict[str, RunSpec] = {}
    keep: set[str] = set()
    for scenario, claim in items:
        try:
            claim_specs = [_spec(scenario, setup) for setup in claim.setups()]
        except ValueError as error:
            planned.append((scenario, claim, f"a run of the claim is refused: {error}"))
            continue
        keys = tuple(run_key(spec) for spec in claim_specs)
        for key, spec in zip(keys, claim_specs, strict=True):
            specs.setdefault(key, spec)
            if claim.keep_trajectory:
                keep.add(key)
        planned.append((scenario, claim, keys))
    return ClaimPlan(tuple(planned), specs, frozenset(keep))


def judge_plan(plan: ClaimPlan, records: Mapping[str, RunRecord]) -> list[ClaimResult]:
    """Every claim of ``plan`` judged on ``records`` (by run key); a claim one of whose
    runs is missing is an error saying so."""
    results = []
    for scenario, claim, keys in plan.items:
        if isinstance(keys, str):
            why = keys
        elif any(key not in records for key in keys):
            why = "its runs are not in this sweep (it was stored before the claim was written)"
        else:
            results.append(judge(scenario, claim, [records[key] for key in keys]))
            continue
        results.append(ClaimResult(scenario.name, claim.name, claim.text, claim.check, ERROR, why))
    return results


def check_claims(
    items: Sequence[tuple[Scenario, Claim]],
    *,
    jobs: int = 1,
    progress: Callable[[int, int, RunRecord], None] | None = None,
) -> list[ClaimResult]:
    """Run and judge each (scenario, claim) of ``items``, every distinct run once."""
    plan = plan_claims(items)
    ordered = list(plan.specs)
    records = run_sweep(
        [plan.specs[key] for key in ordered],
        jobs=jobs,
        keep_trajectory=plan.keeps,
        progress=progress,
    )
    return judge_plan(plan, dict(zip(ordered, records, strict=True)))
