"""Sweeps: many runs, stored one by one, and the orders of convergence they show.

A sweep runs its specs in this process or in a pool of worker processes; each
record is written to the store the moment it arrives, so an interrupted sweep
keeps what finished. A failed or diverged run is recorded and the sweep goes on.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed

import numpy as np

from mechval.runner import OK, RunRecord, RunSpec, execute
from mechval.scenarios import SCENARIOS
from mechval.store import ConvergenceFit, ResultsStore

Progress = Callable[[int, int, RunRecord], None]


def run_sweep(
    specs: Sequence[RunSpec],
    *,
    store: ResultsStore | None = None,
    sweep: str = "adhoc",
    jobs: int = 1,
    keep_trajectory: Callable[[RunSpec], bool] | None = None,
    progress: Progress | None = None,
) -> list[RunRecord]:
    """Execute ``specs``, store each record as it completes, return them in spec order.

    Args:
        specs: validated runs (from :func:`mechval.runner.make_spec`).
        store: where each record is written as soon as it exists.
        sweep: name stored with every run of this sweep.
        jobs: worker processes; 1 runs in this process.
        keep_trajectory: which runs keep their sampled channels (for plots).
        progress: called as progress(done, planned, record) after each run.
    """
    keep = keep_trajectory or (lambda spec: False)
    records: list[RunRecord | None] = [None] * len(specs)

    def finished(index: int, record: RunRecord) -> None:
        records[index] = record
        if store is not None:
            store.add_run(record, sweep)
        if progress is not None:
            progress(sum(r is not None for r in records), len(specs), record)

    if jobs <= 1:
        for index, spec in enumerate(specs):
            finished(index, execute(spec, keep_trajectory=keep(spec)))
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {
                pool.submit(execute, spec, keep_trajectory=keep(spec)): index
                for index, spec in enumerate(specs)
            }
            for future in as_completed(futures):
                finished(futures[future], future.result())
    return [record for record in records if record is not None]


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
