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
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from datetime import UTC, datetime
from pathlib import Path

from mechval.report.data import ReportData, sweep_name
from mechval.report.index import index_sections
from mechval.report.render import Figure, Link, Section, Table, write_report
from mechval.report.sections import Companions, build_sections
from mechval.report.suite import Suite, Unplanned, all_specs, plan_suites, trajectory_keeper
from mechval.runner import RunRecord
from mechval.store import ResultsStore
from mechval.sweep import fit_orders, run_sweep


def build_report(
    scenarios: Sequence[str] | None = None,
    *,
    name: str = "all",
    db: str | Path = "mechval-results.sqlite",
    out_dir: str | Path = "reports",
    jobs: int = 2,
    quick: bool = False,
    progress: Callable[[int, int, RunRecord], None] | None = None,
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
    """
    suites, unplanned = plan_suites(scenarios, quick=quick)
    sweep = sweep_name(name, datetime.now(UTC))
    with ResultsStore(db) as store:
        started = time.perf_counter()
        run_sweep(
            all_specs(suites),
            store=store,
            sweep=sweep,
            jobs=jobs,
            keep_trajectory=trajectory_keeper(suites),
            progress=progress,
        )
        wall_time = time.perf_counter() - started
        stored = [run.record for run in store.runs(sweep=sweep)]
        store.add_convergence(fit_orders(stored), sweep)
        return render_sweep(
            store, sweep, suites, out_dir, unplanned=unplanned, wall_time=wall_time, jobs=jobs
        )


def render_sweep(
    store: ResultsStore,
    sweep: str,
    suites: Sequence[Suite],
    out_dir: str | Path,
    *,
    unplanned: Sequence[Unplanned] = (),
    wall_time: float | None = None,
    jobs: int | None = None,
) -> Path:
    """Write the pages of a stored sweep under ``out_dir`` (no engine is run): one folder
    per suite's scenario and the index; return ``out_dir``.

    ``jobs`` (the sweep's worker processes, printed on the pages) also draws the pages in
    that many forked processes: drawing the figures takes longer than a quick sweep.
    """
    out_dir = Path(out_dir)
    datas = {
        suite.name: ReportData.load(store, sweep, suite, wall_time=wall_time, jobs=jobs)
        for suite in suites
    }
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
    sections = index_sections(
        list(datas.values()), unplanned, sweep=sweep, wall_time=wall_time, jobs=jobs
    )
    write_report(out_dir, "mechval report", sections)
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
    )


__all__ = [
    "Figure",
    "Link",
    "ReportData",
    "Section",
    "Suite",
    "Table",
    "build_report",
    "plan_suites",
    "render_sweep",
]
