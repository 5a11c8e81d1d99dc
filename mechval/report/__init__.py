"""The accuracy report: run the default suite, store it, write HTML and Markdown.

:func:`build_report` is what ``mechval report`` calls. The report is assembled
from sections (:mod:`mechval.report.sections`), each built from the runs read
back from the results store (:class:`mechval.report.data.ReportData`), and
rendered by :mod:`mechval.report.render`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path

from mechval.report.data import ReportData, sweep_name
from mechval.report.render import Figure, Section, Table, write_report
from mechval.report.sections import build_sections
from mechval.report.suite import Suite, default_suite
from mechval.runner import RunRecord
from mechval.store import ResultsStore
from mechval.sweep import fit_orders, run_sweep


def build_report(
    name: str = "pendulum",
    *,
    db: str | Path = "mechval-results.sqlite",
    out_dir: str | Path = "reports",
    jobs: int = 2,
    quick: bool = False,
    progress: Callable[[int, int, RunRecord], None] | None = None,
) -> Path:
    """Run the default suite, store it under sweep name f"report-{name}-<UTC timestamp>", fit
    orders (store them), write out_dir/name/index.html (self-contained: PNGs embedded as
    base64) and out_dir/name/README.md with the PNGs beside it; return the directory.

    Args:
        name: report name: the sweep's name part and the output folder's name.
        db: the results database; the sweep is added to whatever it holds.
        out_dir: folder under which ``name/`` is written (created if missing).
        jobs: worker processes for the sweep; 1 runs in this process.
        quick: a much smaller suite with short runs (for tests).
        progress: called as progress(done, planned, record) after each run.
    """
    suite = default_suite(quick=quick)
    sweep = sweep_name(name, datetime.now(UTC))
    with ResultsStore(db) as store:
        started = time.perf_counter()
        run_sweep(
            suite.specs(),
            store=store,
            sweep=sweep,
            jobs=jobs,
            keep_trajectory=suite.keeps_trajectory,
            progress=progress,
        )
        wall_time = time.perf_counter() - started
        stored = [run.record for run in store.runs(sweep=sweep)]
        store.add_convergence(fit_orders(stored), sweep)
        return render_sweep(
            store,
            sweep,
            suite,
            Path(out_dir) / name,
            title=f"mechval report: {name}",
            wall_time=wall_time,
            jobs=jobs,
        )


def render_sweep(
    store: ResultsStore,
    sweep: str,
    suite: Suite,
    directory: str | Path,
    *,
    title: str,
    wall_time: float | None = None,
    jobs: int | None = None,
) -> Path:
    """Write the report of a stored sweep into ``directory`` (no engine is run)."""
    data = ReportData.load(store, sweep, suite, wall_time=wall_time, jobs=jobs)
    return write_report(directory, title, build_sections(data))


__all__ = [
    "Figure",
    "ReportData",
    "Section",
    "Suite",
    "Table",
    "build_report",
    "default_suite",
    "render_sweep",
]
