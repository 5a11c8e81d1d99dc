"""Sweeps: many runs, stored one by one, and the orders of convergence they show.

A sweep runs its specs in this process or in a pool of worker processes
(:mod:`mechval.pool`); each record is written to the store the moment it
arrives, so an interrupted sweep keeps what finished. A failed or diverged run
is recorded and the sweep goes on; so is a run whose worker process died
(``crashed``, with the signal).

A sweep name that the store already holds is resumed: the runs it holds (same
scenario and scenario version, engine and engine version, params, options, dt
and duration) are not run again, only the others.

A Ctrl-C (KeyboardInterrupt, or any signal whose handler raises one) stops a
sweep within about a second: running runs get :data:`~mechval.pool.STOP_GRACE` seconds to
finish (those that do are kept), the workers are killed and reaped, and
:class:`SweepInterrupted` says what was kept.
"""

from __future__ import annotations

import contextlib
import functools
import json
import math
import re
import signal
import threading
from collections import defaultdict, deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from mechval.engines import ENGINES
from mechval.pool import STOP_GRACE, Outcome, WorkerPool
from mechval.runner import OK, RunRecord, RunSpec, crashed_record, execute
from mechval.scenarios import SCENARIOS
from mechval.store import ConvergenceFit, ResultsStore, StoreLocked

if TYPE_CHECKING:
    from mechval.cluster import DaskExecutor

Progress = Callable[[int, int, RunRecord], None]
Execute = Callable[..., RunRecord]

_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by a signal; every run it finished is stored.

    Raised from the KeyboardInterrupt that stopped it (its ``__cause__``).
    """

    def __init__(self, records: list[RunRecord], planned: int, signum: int, sweep: str):
        super().__init__(f"sweep {sweep} stopped by signal {signum}: kept {len(records)}")
        self.sweep = sweep
        """Name of the sweep: resume it by running it again under this name."""
        self.records = records
        """The runs kept (stored, or held from before if resumed), in spec order."""
        self.planned = planned
        """Number of runs the sweep was given."""
        self.signum = signum
        """The signal that stopped it: the interrupt's ``signum`` if it has one, else SIGINT."""


def new_sweep_name(store: ResultsStore | None, prefix: str) -> str:
    """``prefix-<UTC time to the microsecond>``, a name ``store`` does not hold yet: two
    sweeps started in the same second never share a name (and so never mix their runs)."""
    while True:
        name = f"{prefix}-{datetime.now(UTC):%Y%m%dT%H%M%S.%fZ}"
        if store is None or not store.has_sweep(name):
            return name


def held_runs(store: ResultsStore, sweep: str, specs: Sequence[RunSpec]) -> dict[int, RunRecord]:
    """The runs among ``specs`` that sweep ``sweep`` already holds, by index in ``specs``.

    A stored run counts as held if it has the same scenario and scenario version,
    engine and engine version (as installed now), params, options, dt and duration.
    """
    stored = {
        _identity(run.record.spec, run.record.scenario_version, run.record.engine_version): (
            run.record
        )
        for run in store.runs(sweep=sweep)
    }
    held = {}
    for index, spec in enumerate(specs):
        versions = SCENARIOS[spec.scenario].version, ENGINES[spec.engine].version()
        record = stored.get(_identity(spec, *versions))
        if record is not None:
            held[index] = record
    return held


def _identity(spec: RunSpec, scenario_version: str, engine_version: str) -> tuple:
    return (
        spec.scenario,
        scenario_version,
        spec.engine,
        engine_version,
        spec.params_key(),
        spec.options_key(),
        spec.dt,
        spec.duration,
    )


def run_sweep(
    specs: Sequence[RunSpec],
    *,
    store: ResultsStore | None = None,
    sweep: str = "adhoc",
    jobs: int = 1,
    keep_trajectory: Callable[[RunSpec], bool] | None = None,
    progress: Progress | None = None,
    execute: Execute = execute,
    executor: DaskExecutor | None = None,
) -> list[RunRecord]:
    """Execute ``specs``, store each record as it completes, return them in spec order.

    Args:
        specs: validated runs (from :func:`mechval.runner.make_spec`).
        store: where each record is written as soon as it exists; if it already holds
            sweep ``sweep``, the runs it holds are returned as stored and not run again.
        sweep: name stored with every run of this sweep.
        jobs: worker processes; 1 runs in this process (where a crash of the engine
            ends the sweep: only workers can die alone).
        keep_trajectory: which runs keep their sampled channels (for plots).
        progress: called as progress(done, planned, record) after each run.
        execute: what runs one spec, called as ``execute(spec, keep_trajectory=...)``;
            :func:`mechval.runner.execute` unless a test needs another. With jobs > 1 it
            must be a module-level function (workers may import it by name).
        executor: a Dask cluster (:class:`mechval.cluster.DaskExecutor`) to run the runs
            on instead of ``jobs`` local processes.

    Raises:
        SweepInterrupted: a KeyboardInterrupt (Ctrl-C, or a SIGTERM handler raising one)
            stopped the sweep; the records kept are on the exception.
        StoreLocked: a lock held past the store's timeout even at the end kept some runs
            out of the store; their records are saved beside it (the message says where).
    """
    keep = keep_trajectory or (lambda spec: False)
    records: list[RunRecord | None] = [None] * len(specs)
    if store is not None:
        for index, record in held_runs(store, sweep, specs).items():
            records[index] = record
    todo = [index for index, record in enumerate(records) if record is None]
    writer = _Writer(store, sweep)

    def finished(index: int, record: RunRecord) -> None:
        if records[index] is not None:  # already recorded before an interrupt cut in
            return
        with _signals_deferred():  # counted and queued for the store together, or neither
            records[index] = record
            writer.waiting.append(record)
        writer.flush()
        if progress is not None:
            progress(sum(r is not None for r in records), len(specs), record)

    try:
        _run_todo(specs, todo, jobs, executor, keep, execute, finished)
        writer.flush(final=True)
    except KeyboardInterrupt as interrupt:
        writer.flush(final=True)
        kept = [record for record in records if record is not None]
        signum = getattr(interrupt, "signum", signal.SIGINT)
        raise SweepInterrupted(kept, len(specs), signum, sweep) from interrupt
    return [record for record in records if record is not None]


def _run_todo(specs, todo, jobs, executor, keep, execute, finished) -> None:
    """The one place the executor is chosen: ``specs[todo]`` run on the Dask cluster, in
    ``jobs`` local worker processes, or here, each record handed to ``finished``."""
    if not todo:
        return
    if executor is None and jobs <= 1:
        for index in todo:
            finished(index, execute(specs[index], keep_trajectory=keep(specs[index])))
        return
    # In parallel, the longest runs first: a long run handed out last would run alone at
    # the end while the other workers idle. The number of steps is the estimate (the cost
    # of a step differs between engines and models too, but less than n_steps does).
    todo = sorted(todo, key=lambda index: -specs[index].n_steps)
    if executor is not None:
        executor.run(specs, todo, keep, functools.partial(_execute_one, execute), finished)
    else:
        _run_in_workers(specs, todo, min(jobs, len(todo)), keep, execute, finished)


def _execute_one(execute: Execute, spec: RunSpec, keep: bool) -> RunRecord:
    """One task of a worker: ``execute`` with keyword arguments, which tasks cannot carry."""
    return execute(spec, keep_trajectory=keep)


def _run_in_workers(specs, todo, jobs, keep, execute, finished) -> None:
    """Run ``specs[todo]`` in ``jobs`` workers, handing each outcome to ``finished``."""

    def record_of(outcome: Outcome) -> tuple[int, RunRecord]:
        index = todo[outcome.index]
        if outcome.crashed:
            return index, crashed_record(specs[index], outcome.exitcode)
        return index, outcome.result

    arrived: deque[Outcome] = deque()
    with WorkerPool(functools.partial(_execute_one, execute), jobs) as pool:
        pool.submit((specs[index], keep(specs[index])) for index in todo)
        try:
            while pool.busy or arrived:
                if not arrived:
                    arrived.extend(pool.outcomes())
                while arrived:
                    finished(*record_of(arrived[0]))
                    arrived.popleft()
        except KeyboardInterrupt:
            # Keep what had arrived and what finishes within the grace; drop the rest.
            arrived.extend(pool.stop(STOP_GRACE))
            for outcome in arrived:
                finished(*record_of(outcome))
            raise


class _Writer:
    """Writes records to the store in order. One that a lock kept out (past the store's
    timeout) waits here and is tried again after the next run and at the end, so that no
    computed run is lost to another process's lock."""

    def __init__(self, store: ResultsStore | None, sweep: str):
        self.store = store
        self.sweep = sweep
        self.waiting: list[RunRecord] = []

    def flush(self, *, final: bool = False) -> None:
        """Store what waits; at the end (``final``) a lock that persists is an error."""
        if self.store is None:
            self.waiting.clear()
            return
        while self.waiting:
            with _signals_deferred():  # stored and taken off the list together, or neither
                try:
                    self.store.add_run(self.waiting[0], self.sweep)
                except StoreLocked as locked:
                    if final:
                        raise self._save_aside(locked) from None
                    return
                self.waiting.pop(0)

    def _save_aside(self, locked: StoreLocked) -> StoreLocked:
        """Write the records that could not be stored as JSON lines beside the store."""
        safe = re.sub(r"[^\w.-]", "_", self.sweep)
        aside = Path(f"{self.store.path}.unsaved-{safe}.jsonl")
        with aside.open("a", encoding="utf-8") as file:
            for record in self.waiting:
                file.write(json.dumps({"sweep": self.sweep, **record.to_json()}) + "\n")
        return StoreLocked(f"{locked}; {len(self.waiting)} runs not stored are saved in {aside}")


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM for a moment: a signal then lands before or after the block,
    never halfway through it. Python runs signal handlers in the main thread whichever
    thread the signal reached (the Dask client's, say), so masking the signal in this
    thread is not enough: the block swaps in handlers that only note the signal, then
    restores the old ones and raises what was noted. (A store write waits for a lock in
    SQLite's C code, where no Python signal handler runs anyway, so holding them costs no
    responsiveness.)"""
    if threading.current_thread() is not threading.main_thread():
        yield  # handlers run in the main thread: none can cut into this block
        return
    noted: list[int] = []
    previous = {}
    for signum in _STOP_SIGNALS:
        handler = signal.getsignal(signum)
        if handler is not None:  # None: set outside Python, left alone
            previous[signum] = signal.signal(signum, lambda number, frame: noted.append(number))
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if noted:
            signal.raise_signal(noted[0])


def fit_orders(records: Iterable[RunRecord]) -> list[ConvergenceFit]:
    """Observed orders: log-log slope of each convergent observable's error against dt.

    Runs are grouped by scenario, engine, option set and physical case. Only runs
    that ended ``ok`` count, and only errors above the observable's round-off floor
    (``ObservableSpec.convergence_floor``): below it the error is noise, not the
    method's. A group needs three distinct time steps to be fitted.
    """
    groups: dict[tuple, list[RunRecord]] = defaultdict(list)
    for record in records:
        spec = record.spec
        groups[(spec.scenario, spec.engine, spec.options_key(), spec.params_key())].append(record)
    fits = []
    for (scenario_name, _, _, _), members in groups.items():
        scenario = SCENARIOS[scenario_name]
        for observable in scenario.observables:
            if observable.convergence_floor is None:
                continue
            points = {}
            for record in members:
                error = record.observables.get(observable.name)
                if (
                    record.status == OK
                    and error is not None
                    and error.abs_error is not None
                    and math.isfinite(error.abs_error)
                    and error.abs_error > observable.convergence_floor
                    and (
                        observable.convergence_ceiling is None
                        or error.abs_error < observable.convergence_ceiling
                    )
                ):
                    points[record.spec.dt] = error.abs_error
            if len(points) < 3:
                continue
            fits.append(_fit(members[0], observable.name, points))
    return fits


def _fit(example: RunRecord, observable: str, points: dict[float, float]) -> ConvergenceFit:
    dts = np.array(sorted(points))
    errors = np.array([points[dt] for dt in dts])
    if len(dts) > 3:  # numpy's covariance estimate needs more points than degree + 2
        (slope, _), covariance = np.polyfit(np.log(dts), np.log(errors), 1, cov=True)
        stderr = float(np.sqrt(covariance[0, 0]))
    else:
        slope, _ = np.polyfit(np.log(dts), np.log(errors), 1)
        stderr = None
    return ConvergenceFit(
        scenario=example.spec.scenario,
        engine=example.spec.engine,
        engine_version=example.engine_version,
        options=dict(example.spec.options),
        params=dict(example.spec.params),
        observable=observable,
        order=float(slope),
        order_stderr=stderr,
        n_points=len(dts),
        dt_min=float(dts[0]),
        dt_max=float(dts[-1]),
    )
