"""What a report reads from the results store: one sweep's runs, fits and trajectories.

Every number a report prints or plots comes through :class:`ReportData`, which
is built from :class:`~mechval.store.ResultsStore` alone; the suite only says
which stored run belongs to which table or figure. One :class:`ReportData` holds
one scenario's part of the sweep.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

from mechval.claims import ClaimResult, claims_of, judge_plan, plan_claims, run_key
from mechval.engines import ENGINES
from mechval.records import error_name as error_name  # its home is mechval.records
from mechval.records import sweep_runs as sweep_runs  # its home is mechval.records
from mechval.report.suite import OptionSet, Suite
from mechval.report.verdict_table import VerdictTable
from mechval.scenarios import Trajectory
from mechval.store import ConvergenceFit, ResultsStore, StoredRun, SweepTiming
from mechval.verdicts import error_of as error_of  # its home is mechval.verdicts

STAMP_FORMAT = "%Y%m%dT%H%M%S.%fZ"
"""UTC timestamp at the end of a report's sweep name, e.g. ``20250101T120000.123456Z``: to
the microsecond, so that two reports started in the same second get different sweeps."""


def sweep_name(name: str, when: datetime) -> str:
    """The sweep name of report ``name`` started at ``when``: ``report-<name>-<UTC stamp>``."""
    return f"report-{name}-{when.astimezone(UTC).strftime(STAMP_FORMAT)}"


def sweep_time(sweep: str) -> datetime | None:
    """When a report's sweep started, from the stamp at the end of its name."""
    match = re.search(r"(\d{8}T\d{6})(\.\d{6})?Z$", sweep)  # older names: to the second
    if match is None:
        return None
    stamp = match.group(1) + (match.group(2) or ".000000") + "Z"
    return datetime.strptime(stamp, STAMP_FORMAT).replace(tzinfo=UTC)


def sweep_wall_time(sweep: str, timing: SweepTiming | None) -> float | None:
    """Seconds from the start of report sweep ``sweep`` (the stamp of its name) to its last
    stored run (``timing``, its claims' runs included), to the second: read from the store
    alone, so a page rendered again later says the same. Without a stamp in the name, from
    the first stored run (which misses that run's own time); None without runs."""
    if timing is None:
        return None
    start = sweep_time(sweep) or timing.first_stored
    # stored_at is to the second: so is the span (a page printing tenths shows .0)
    return float(max(round((timing.last_stored - start).total_seconds()), 0))


def claims_sweep(sweep: str) -> str:
    """The name of the sweep that holds the claims' runs of report sweep ``sweep``."""
    return f"{sweep}-claims"


def load_claims(store: ResultsStore, sweep: str, scenario) -> tuple[ClaimResult, ...] | None:
    """The scenario's claims judged on the runs stored for report sweep ``sweep``; None if
    the store holds no claims sweep for it (a sweep stored before claims were run)."""
    if not store.has_sweep(claims_sweep(sweep)):
        return None
    plan = plan_claims((scenario, claim) for claim in claims_of(scenario))
    records = {}
    for run in store.runs(sweep=claims_sweep(sweep), scenario=scenario.name):
        key = run_key(run.record.spec)
        if key in plan.keep:
            run.record.trajectory = store.trajectory(run.id)
        records[key] = run.record
    return tuple(judge_plan(plan, records))


@dataclass(frozen=True)
class ReportData:
    """One scenario's runs of a sweep as stored, with lookups by option set, params and dt."""

    sweep: str
    """Name of the sweep in the store."""
    suite: Suite
    """The scenario's plan (which runs feed which table or figure)."""
    runs: tuple[StoredRun, ...]
    """Every stored run of the scenario in the sweep, in the order stored."""
    fits: tuple[ConvergenceFit, ...]
    """The stored order fits of the scenario in the sweep."""
    trajectories: Mapping[int, Trajectory]
    """Stored trajectories by run id (only the runs that kept one)."""
    wall_time: float | None = None
    """Wall-clock seconds of the whole sweep (every scenario, its claims' runs included),
    read from the store: from its start (the stamp of its name) to its last stored run, to
    the second (:func:`sweep_wall_time`); None if the store cannot say."""
    jobs: int | None = None
    """Worker processes the sweep used, as the caller that draws the pages says (the store
    does not hold it); None if unknown."""
    timing: SweepTiming | None = None
    """The whole sweep's stored runs (its claims' included): count, summed run times, first
    and last stored."""
    claims: tuple[ClaimResult, ...] | None = None
    """The scenario's claims judged on their stored runs; None: none were run."""
    verdicts: VerdictTable = field(default=None, repr=False, compare=False)
    """Every stored run's observables judged once (:class:`VerdictTable`), which every
    section and the index read; judged from :attr:`runs` when not given."""
    _index: dict[tuple[str, str, float], StoredRun] = field(
        default_factory=dict, repr=False, compare=False
    )

    def __post_init__(self):
        if self.verdicts is None:
            judged = VerdictTable.judge(self.runs, self.scenario.observable_names)
            object.__setattr__(self, "verdicts", judged)  # frozen: set once, here
        for run in self.runs:
            spec = run.record.spec
            self._index.setdefault((OptionSet.of(spec).key, spec.params_key(), spec.dt), run)

    @classmethod
    def load(
        cls,
        store: ResultsStore,
        sweep: str,
        suite: Suite,
        *,
        jobs: int | None = None,
    ) -> ReportData:
        """Read ``suite``'s scenario's part of sweep ``sweep`` back from ``store``, with the
        whole sweep's timing as stored; ``jobs``: the sweep's worker processes, if known."""
        runs = tuple(store.runs(sweep=sweep, scenario=suite.name))
        trajectories = {}
        for run in runs:
            trajectory = store.trajectory(run.id)
            if trajectory is not None:
                trajectories[run.id] = trajectory
        fits = tuple(fit for fit in store.convergence(sweep=sweep) if fit.scenario == suite.name)
        claims = load_claims(store, sweep, suite.scenario)
        timing = store.sweep_timing((sweep, claims_sweep(sweep)))
        return cls(
            sweep,
            suite,
            runs,
            fits,
            trajectories,
            wall_time=sweep_wall_time(sweep, timing),
            jobs=jobs,
            claims=claims,
            timing=timing,
        )

    @property
    def scenario(self):
        """The scenario."""
        return self.suite.scenario

    @property
    def plan(self):
        """The scenario's report plan."""
        return self.suite.plan

    @property
    def started(self) -> datetime | None:
        """When the sweep started (UTC), from its name."""
        return sweep_time(self.sweep)

    def option_sets(self) -> list[OptionSet]:
        """The suite's option sets (sweep-only ones last) that have at least one stored run."""
        present = {key for key, _, _ in self._index}
        return [s for s in self.suite.all_option_sets() if s.key in present]

    def runs_of(self, option_set: OptionSet) -> list[StoredRun]:
        """Every stored run of ``option_set``."""
        return [run for run in self.runs if OptionSet.of(run.record.spec).key == option_set.key]

    def run(
        self, option_set: OptionSet, overrides: Mapping[str, Any], dt: float
    ) -> StoredRun | None:
        """The stored run of ``option_set`` with the params of ``overrides`` at ``dt``."""
        return self._index.get((option_set.key, self.suite.key(overrides), dt))

    def trajectory(self, option_set: OptionSet, overrides: Mapping[str, Any], dt: float):
        """(stored run, trajectory) of that run if it kept a trajectory, else None."""
        run = self.run(option_set, overrides, dt)
        if run is None or run.id not in self.trajectories:
            return None
        return run, self.trajectories[run.id]

    def fit(
        self, option_set: OptionSet, overrides: Mapping[str, Any], observable: str
    ) -> ConvergenceFit | None:
        """The stored order fit of ``observable`` for ``option_set`` on those params."""
        params = self.suite.params(overrides)
        for fit in self.fits:
            if (
                fit.engine == option_set.engine
                and fit.options == dict(option_set.options)
                and fit.observable == observable
                and fit.params == params
            ):
                return fit
        return None

    def versions(self) -> dict[str, str]:
        """Engine name → version, as stored with the runs, in registry order."""
        stored = {run.record.spec.engine: run.record.engine_version for run in self.runs}
        return {name: stored[name] for name in ENGINES if name in stored}

    def versions_text(self) -> str:
        """The engine versions in one line, for figure footers and captions."""
        return ", ".join(f"{name} {version}" for name, version in self.versions().items())

    def status_counts(self, engine: str | None = None) -> Counter:
        """Number of runs per status (of one engine if given)."""
        return Counter(
            run.record.status
            for run in self.runs
            if engine is None or run.record.spec.engine == engine
        )
