"""What a report reads from the results store: one sweep's runs, fits and trajectories.

Every number a report prints or plots comes through :class:`ReportData`, which
is built from :class:`~mechval.store.ResultsStore` alone; the suite only says
which stored run belongs to which table or figure.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from datetime import UTC, datetime

from mechval.engines import ENGINES
from mechval.report.suite import Case, OptionSet, Suite
from mechval.scenarios import Trajectory
from mechval.store import ConvergenceFit, ResultsStore, StoredRun

STAMP_FORMAT = "%Y%m%dT%H%M%SZ"
"""UTC timestamp at the end of a report's sweep name, e.g. ``20250101T120000Z``."""


def sweep_name(name: str, when: datetime) -> str:
    """The sweep name of report ``name`` started at ``when``: ``report-<name>-<UTC stamp>``."""
    return f"report-{name}-{when.astimezone(UTC).strftime(STAMP_FORMAT)}"


def sweep_time(sweep: str) -> datetime | None:
    """When a report's sweep started, from the stamp at the end of its name."""
    match = re.search(r"(\d{8}T\d{6}Z)$", sweep)
    if match is None:
        return None
    return datetime.strptime(match.group(1), STAMP_FORMAT).replace(tzinfo=UTC)


@dataclass(frozen=True)
class ReportData:
    """One sweep as stored, with lookups by option set, case and time step."""

    sweep: str
    """Name of the sweep in the store."""
    suite: Suite
    """The plan the sweep ran (which runs feed which table or figure)."""
    runs: tuple[StoredRun, ...]
    """Every stored run of the sweep, in the order stored."""
    fits: tuple[ConvergenceFit, ...]
    """The stored order fits of the sweep."""
    trajectories: Mapping[int, Trajectory]
    """Stored trajectories by run id (only the runs that kept one)."""
    wall_time: float | None = None
    """Wall-clock seconds of the whole sweep as measured by its caller; None if unknown."""
    jobs: int | None = None
    """Worker processes the sweep used; None if unknown."""

    @classmethod
    def load(
        cls,
        store: ResultsStore,
        sweep: str,
        suite: Suite,
        *,
        wall_time: float | None = None,
        jobs: int | None = None,
    ) -> ReportData:
        """Read sweep ``sweep`` back from ``store``."""
        runs = tuple(store.runs(sweep=sweep))
        trajectories = {}
        for run in runs:
            trajectory = store.trajectory(run.id)
            if trajectory is not None:
                trajectories[run.id] = trajectory
        return cls(
            sweep=sweep,
            suite=suite,
            runs=runs,
            fits=tuple(store.convergence(sweep=sweep)),
            trajectories=trajectories,
            wall_time=wall_time,
            jobs=jobs,
        )

    @property
    def started(self) -> datetime | None:
        """When the sweep started (UTC), from its name."""
        return sweep_time(self.sweep)

    def option_sets(self) -> list[OptionSet]:
        """The suite's option sets that have at least one stored run."""
        present = {_key(run) for run in self.runs}
        return [s for s in self.suite.option_sets if s.key in present]

    def runs_of(self, option_set: OptionSet) -> list[StoredRun]:
        """Every stored run of ``option_set``."""
        return [run for run in self.runs if _key(run) == option_set.key]

    def run(self, option_set: OptionSet, case: Case, dt: float) -> StoredRun | None:
        """The stored run of ``option_set`` on ``case`` at ``dt``, or None."""
        for run in self.runs:
            spec = run.record.spec
            if _key(run) == option_set.key and spec.dt == dt and case.matches(spec.params):
                return run
        return None

    def fit(self, option_set: OptionSet, case: Case, observable: str) -> ConvergenceFit | None:
        """The stored order fit of ``observable`` for ``option_set`` on ``case``, or None."""
        for fit in self.fits:
            if (
                fit.engine == option_set.engine
                and fit.options == dict(option_set.options)
                and fit.observable == observable
                and case.matches(fit.params)
            ):
                return fit
        return None

    def versions(self) -> dict[str, str]:
        """Engine name → version, as stored with the runs, in registry order."""
        stored = {run.record.spec.engine: run.record.engine_version for run in self.runs}
        return {name: stored[name] for name in ENGINES if name in stored}

    def versions_text(self) -> str:
        """The engine versions in one line, for figure titles and captions."""
        return ", ".join(f"{name} {version}" for name, version in self.versions().items())

    def status_counts(self) -> Counter:
        """Number of runs per status."""
        return Counter(run.record.status for run in self.runs)


def _key(run: StoredRun) -> str:
    return OptionSet(run.record.spec.engine, run.record.spec.options).key
