"""The accuracy report: run every scenario's report plan, store it, write HTML and Markdown.

:func:`build_report` is what ``mechval report`` calls: one sweep over every
selected scenario's plan (:mod:`mechval.report.suite`), stored in the results
store, then :func:`render_sweep` writes one page per scenario, assembled from
sections (:mod:`mechval.report.sections`) built from the runs read back from the
store (:class:`mechval.report.data.ReportData`), and an index page over them
(:mod:`mechval.report.index`), rendered by :mod:`mechval.report.render`.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

from mechval.claims import ClaimPlan, claims_of, plan_claims
from mechval.report.data import ReportData, claims_sweep, sweep_name, sweep_runs
from mechval.report.index import index_sections
from mechval.report.render import (
    Figure,
    Link,
    Section,
    Table,
    check_report_dir,
    check_report_name,
    write_report,
)
from mechval.report.sections import Companions, build_sections
from mechval.report.suite import (
    OptionSet,
    Suite,
    Unplanned,
    all_specs,
    plan_suites,
    trajectory_keeper,
)
from mechval.runner import RunRecord, RunSpec
from mechval.scenarios import SCENARIOS
from mechval.store import LOCK_TIMEOUT, ResultsStore
from mechval.sweep import fit_orders, run_sweep

if TYPE_CHECKING:
    from mechval.cluster import DaskExecutor


def build_report(
    scenarios: Sequence[str] | None = None,
    *,
    name: str = "all",
    db: str | Path = "mechval-results.sqlite",
    out_dir: str | Path = "reports",
    jobs: int = 2,
    quick: bool = False,
    progress: Callable[[int, int, RunRecord], None] | None = None,
    force: bool = False,
    lock_timeout: float = LOCK_TIMEOUT,
    engines: Sequence[str] | None = None,
    executor: DaskExecutor | None = None,
) -> Path:
    """Run the report plans of ``scenarios`` (every registered scenario if None) as one
    sweep named f"report-{name}-<UTC timestamp>", store it, fit orders (store them), and
    write out_dir/<scenario>/ per scenario and the index out_dir/index.html and
    out_dir/README.md; return ``out_dir``.

    Args:
        scenarios: scenario names; a scenario without a usable plan is listed on the index
            page with the reason.
        name: the sweep's name part.
        db: the results database; the sweep is added to whatever it holds.
        out_dir: parent folder of the pages (created if missing).
        jobs: worker processes for the whole sweep; 1 runs in this process.
        quick: the plans' small versions with short runs (for tests).
        progress: called as progress(done, planned, record) after each run.
        force: write into ``out_dir`` and its scenario folders even if they exist and were
            not written by mechval (see :func:`~mechval.report.render.check_report_dir`).
        lock_timeout: seconds to wait for another process's lock on ``db``.
        engines: run only the plans' runs of these engines (every engine if None): one
            engine's part of the suite, for ``mechval compare`` across its versions.
        executor: a Dask cluster to run the sweep on instead of ``jobs`` local processes
            (which still draw the pages).

    Raises:
        ValueError: a bad name, a folder mechval may not write into, or a results file it
            cannot use (:class:`~mechval.store.StoreError`): before any run.
        mechval.sweep.SweepInterrupted: Ctrl-C; the runs kept are stored, no page written.
    """
    check_report_name(name)
    planned = plan_report(scenarios, quick=quick, engines=engines)
    report_folders(out_dir, planned.suites, force=force)  # every folder checked before any run
    with ResultsStore(db, lock_timeout=lock_timeout) as store:
        sweep = sweep_name(name, datetime.now(UTC))
        while store.has_sweep(sweep):  # two reports started in the same microsecond
            sweep = sweep_name(name, datetime.now(UTC))
        run_report(store, sweep, planned, jobs=jobs, progress=progress, executor=executor)
        try:
            return render_sweep(
                store,
                sweep,
                planned.suites,
                out_dir,
                unplanned=planned.unplanned,
                jobs=jobs,
                force=force,
            )
        except OSError as failure:  # the runs are stored: say which sweep to render
            raise RenderFailed(sweep) from failure


@dataclass(frozen=True)
class ReportRuns:
    """What one report runs (:func:`plan_report`): the plans' runs and, in a sweep of their
    own, the claims' runs."""

    suites: list[Suite]
    """The selected scenarios' plans."""
    unplanned: list[Unplanned]
    """The selected scenarios without a usable plan, with the reason."""
    specs: list[RunSpec]
    """The plans' runs (of the selected engines), each once."""
    claims: ClaimPlan
    """The claims' runs (those whose every setup is of a selected engine)."""

    @property
    def planned(self) -> int:
        """How many runs the report makes, its claims' included."""
        return len(self.specs) + len(self.claims.specs)


def plan_report(
    scenarios: Sequence[str] | None = None,
    *,
    quick: bool = False,
    engines: Sequence[str] | None = None,
) -> ReportRuns:
    """The runs of :func:`build_report` (same arguments), planned: nothing is run."""
    suites, unplanned = plan_suites(scenarios, quick=quick)
    specs = [s for s in all_specs(suites) if engines is None or s.engine in engines]
    # The claims' runs go in a sweep of their own: the tables and figures read the
    # report's sweep alone, the claims section judges these as the page is drawn.
    claims = plan_claims(
        (suite.scenario, claim)
        for suite in suites
        for claim in claims_of(suite.scenario)
        if engines is None or all(setup.engine in engines for setup in claim.setups())
    )
    return ReportRuns(suites, unplanned, specs, claims)


def run_report(
    store: ResultsStore,
    sweep: str,
    planned: ReportRuns,
    *,
    jobs: int = 2,
    progress: Callable[[int, int, RunRecord], None] | None = None,
    executor: DaskExecutor | None = None,
) -> None:
    """Run and store ``planned`` as sweep ``sweep`` and its claims' sweep, then fit and
    store the orders of convergence (see :func:`build_report` for the arguments)."""
    total = planned.planned

    def counted(offset: int) -> Callable[[int, int, RunRecord], None] | None:
        # One count over both sweeps, as the user sees one report being made.
        if progress is None:
            return None
        return lambda done, _, record: progress(offset + done, total, record)

    run_sweep(
        planned.specs,
        store=store,
        sweep=sweep,
        jobs=jobs,
        keep_trajectory=trajectory_keeper(planned.suites),
        progress=counted(0),
        executor=executor,
    )
    run_sweep(
        list(planned.claims.specs.values()),
        store=store,
        sweep=claims_sweep(sweep),
        jobs=jobs,
        keep_trajectory=planned.claims.keeps,
        progress=counted(len(planned.specs)),
        executor=executor,
    )
    stored = [run.record for run in store.runs(sweep=sweep)]
    store.add_convergence(fit_orders(stored), sweep)


class RenderFailed(RuntimeError):
    """A report's runs are stored but its pages could not be written (the cause is chained):
    ``mechval report --sweep`` renders them later."""

    def __init__(self, sweep: str):
        super().__init__(f"the pages of sweep {sweep} were not written")
        self.sweep = sweep


def stored_suites(
    store: ResultsStore, sweep: str, scenarios: Sequence[str] | None = None, *, quick: bool = False
) -> tuple[list[Suite], list[Unplanned]]:
    """The suites to draw stored sweep ``sweep`` with: of ``scenarios``, or of every
    scenario the sweep holds. Each scenario gets the plan, full or quick, that accounts for
    more of its stored runs (``quick`` decides a tie), so a quick report renders as one.

    Raises:
        ValueError: the store has no sweep ``sweep`` (the message lists those it has), or
            a selected scenario has no run in it (the message lists those it has).
    """
    runs = sweep_runs(store, sweep)
    held_scenarios = list(dict.fromkeys(run.record.spec.scenario for run in runs))
    for name in scenarios or ():
        if name not in held_scenarios:
            raise ValueError(
                f"sweep {sweep!r} has no run of scenario {name!r}; it has runs of "
                + ", ".join(held_scenarios)
            )
    names = list(scenarios or [name for name in SCENARIOS if name in held_scenarios])
    unknown = [name for name in held_scenarios if name not in SCENARIOS and not scenarios]
    stored_keys = {_run_key(run.record.spec) for run in runs}

    def covered(suite: Suite) -> int:
        return len(stored_keys & {_run_key(spec) for spec in suite.specs()})

    suites, unplanned = [], []
    for name in names:
        planned, failed = plan_suites([name], quick=quick)
        other, _ = plan_suites([name], quick=not quick)
        if not planned + other:
            unplanned += failed
            continue
        # max keeps the first of a tie: the plan ``quick`` names
        suites.append(max(planned + other, key=covered))
    unplanned += [Unplanned(name, "not a scenario of this mechval") for name in unknown]
    return suites, unplanned


def _run_key(spec) -> tuple:
    return (OptionSet.of(spec).key, spec.params_key(), spec.dt, spec.duration)


def report_folders(
    out_dir: str | Path, suites: Sequence[Suite], *, force: bool = False
) -> list[Path]:
    """``out_dir`` and its scenario folders, each checked to be one mechval may write into
    (new, empty or marked as mechval's, unless ``force``).

    Raises:
        ValueError: one of them is a user's folder or not a folder, naming it.
    """
    out_dir = Path(out_dir)
    folders = [out_dir, *(out_dir / suite.name for suite in suites)]
    for folder in folders:
        check_report_dir(folder, force=force)
    return folders


def render_sweep(
    store: ResultsStore,
    sweep: str,
    suites: Sequence[Suite],
    out_dir: str | Path,
    *,
    unplanned: Sequence[Unplanned] = (),
    jobs: int | None = None,
    force: bool = False,
) -> Path:
    """Write the pages of a stored sweep under ``out_dir`` (no engine is run): one folder
    per suite's scenario and the index; return ``out_dir``. Nothing is written unless every
    folder may be (:func:`report_folders`).

    ``jobs`` (the sweep's worker processes, printed on the pages: the store does not hold
    them, so a re-render prints its own) also draws the pages in that many forked processes:
    drawing the figures takes longer than a quick sweep. The sweep's wall time and counts
    are read from the store (:meth:`ReportData.load`), so a page rendered again later prints
    the same.
    """
    out_dir = Path(out_dir)
    report_folders(out_dir, suites, force=force)
    datas = {suite.name: ReportData.load(store, sweep, suite, jobs=jobs) for suite in suites}
    global _PAGES
    _PAGES = (datas, out_dir)
    try:
        if jobs and jobs > 1 and len(datas) > 1 and "fork" in mp.get_all_start_methods():
            # Forked workers inherit the loaded data (nothing is pickled but the names).
            context = mp.get_context("fork")
            with ProcessPoolExecutor(min(jobs, len(datas)), mp_context=context) as pool:
                list(pool.map(_write_page, datas))
        else:
            for scenario in datas:
                _write_page(scenario)
    finally:
        _PAGES = None
    sections = index_sections(list(datas.values()), unplanned, sweep=sweep, jobs=jobs)
    write_report(out_dir, "mechval report", sections, force=True)
    return out_dir


_PAGES: tuple[dict[str, ReportData], Path] | None = None
"""The data of the pages being written, for :func:`_write_page` in forked workers."""


def _write_page(scenario: str) -> None:
    """Write one scenario's page from :data:`_PAGES`."""
    datas, out_dir = _PAGES
    write_report(
        out_dir / scenario,
        f"mechval report: {scenario}",
        build_sections(datas[scenario], Companions(datas)),
        force=True,  # render_sweep checked every folder before anything was written
    )


__all__ = [
    "Figure",
    "Link",
    "RenderFailed",
    "ReportData",
    "ReportRuns",
    "Section",
    "Suite",
    "Table",
    "build_report",
    "plan_report",
    "plan_suites",
    "render_sweep",
    "report_folders",
    "run_report",
    "stored_suites",
]
