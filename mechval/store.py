"""The results store: one SQLite file, written run by run.

Tables:

- ``runs``: one row per run: scenario and its version, engine and its version,
  params, dt, duration, options (JSON), status, message, divergence time, wall
  time, model facts, the sweep it belonged to and when it was stored;
- ``observables``: per run and observable, measured, reference, absolute and
  relative error (NULL where not available) and a note (why not, or what to know);
- ``trajectories``: the sampled channels of the runs a report plots (npz blob);
- ``convergence``: fitted orders of convergence per sweep, engine and option set.

Each run is committed as soon as it is added, so a sweep that is killed keeps
every run that finished.
"""

from __future__ import annotations

import io
import json
import sqlite3
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from mechval.runner import RunRecord, RunSpec
from mechval.scenarios import Comparison, Trajectory

DEFAULT_PATH = "mechval-results.sqlite"

SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY,
    sweep TEXT NOT NULL,
    stored_at TEXT NOT NULL,
    scenario TEXT NOT NULL,
    scenario_version TEXT NOT NULL,
    engine TEXT NOT NULL,
    engine_version TEXT NOT NULL,
    params TEXT NOT NULL,
    dt REAL NOT NULL,
    duration REAL NOT NULL,
    n_steps INTEGER NOT NULL,
    options TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('ok', 'diverged', 'error', 'unsupported')),
    message TEXT NOT NULL,
    diverged_at REAL,
    wall_time REAL NOT NULL,
    model_info TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS observables (
    run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    measured REAL,
    reference REAL,
    abs_error REAL,
    rel_error REAL,
    note TEXT NOT NULL,
    PRIMARY KEY (run_id, name)
);
CREATE TABLE IF NOT EXISTS trajectories (
    run_id INTEGER PRIMARY KEY REFERENCES runs(id) ON DELETE CASCADE,
    channels TEXT NOT NULL,
    data BLOB NOT NULL
);
CREATE TABLE IF NOT EXISTS convergence (
    id INTEGER PRIMARY KEY,
    sweep TEXT NOT NULL,
    scenario TEXT NOT NULL,
    engine TEXT NOT NULL,
    engine_version TEXT NOT NULL,
    options TEXT NOT NULL,
    params TEXT NOT NULL,
    observable TEXT NOT NULL,
    order_ REAL NOT NULL,
    order_stderr REAL,
    n_points INTEGER NOT NULL,
    dt_min REAL NOT NULL,
    dt_max REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS runs_by_sweep ON runs (sweep, scenario, engine);
"""


@dataclass(frozen=True)
class StoredRun:
    """A run read back from the store."""

    id: int
    """Row id."""
    sweep: str
    """Name of the sweep it belonged to."""
    record: RunRecord
    """The run as the runner produced it (without its trajectory)."""


@dataclass(frozen=True)
class ConvergenceFit:
    """Observed order of convergence: slope of log(error) against log(dt)."""

    scenario: str
    """Scenario name."""
    engine: str
    """Engine name."""
    engine_version: str
    """Version of the engine package."""
    options: dict[str, Any]
    """The engine's option set."""
    params: dict[str, float]
    """The physical case."""
    observable: str
    """Whose error was fitted (``period``, ``phase``)."""
    order: float
    """Fitted slope; 1 for Euler, 4 for RK4 in the asymptotic range."""
    order_stderr: float | None
    """Standard error of the slope from the least-squares fit; None with two points."""
    n_points: int
    """Number of (dt, error) points above the round-off floor used in the fit."""
    dt_min: float
    """Smallest time step in the fit, s."""
    dt_max: float
    """Largest time step in the fit, s."""


def _dumps(value: Any) -> str:
    return json.dumps(value, sort_keys=True)


class ResultsStore:
    """A results database file; use as a context manager or call :meth:`close`."""

    def __init__(self, path: str | Path = DEFAULT_PATH):
        self.path = Path(path)
        self._connection = sqlite3.connect(self.path)
        self._connection.execute("PRAGMA foreign_keys = ON")
        self._connection.executescript(SCHEMA)
        self._connection.commit()

    def close(self) -> None:
        """Close the file."""
        self._connection.close()

    def __enter__(self) -> ResultsStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def add_run(self, record: RunRecord, sweep: str = "adhoc") -> int:
        """Store one run (and its trajectory, if it kept one) and commit; return its id."""
        spec = record.spec
        with self._connection:  # one transaction per run: a crash keeps every earlier run
            cursor = self._connection.execute(
                "INSERT INTO runs (sweep, stored_at, scenario, scenario_version, engine, "
                "engine_version, params, dt, duration, n_steps, options, status, message, "
                "diverged_at, wall_time, model_info) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    sweep,
                    datetime.now(UTC).isoformat(timespec="seconds"),
                    spec.scenario,
                    record.scenario_version,
                    spec.engine,
                    record.engine_version,
                    _dumps(dict(spec.params)),
                    spec.dt,
                    spec.duration,
                    spec.n_steps,
                    _dumps(dict(spec.options)),
                    record.status,
                    record.message,
                    record.diverged_at,
                    record.wall_time,
                    _dumps(record.model_info),
                ),
            )
            run_id = cursor.lastrowid
            self._connection.executemany(
                "INSERT INTO observables VALUES (?, ?, ?, ?, ?, ?, ?)",
                [
                    (run_id, name, *[_real(v) for v in comparison[:4]], comparison.note)
                    for name, comparison in record.observables.items()
                ],
            )
            if record.trajectory is not None:
                self._connection.execute(
                    "INSERT INTO trajectories VALUES (?, ?, ?)",
                    (run_id, _dumps(list(record.trajectory.channels)), _pack(record.trajectory)),
                )
        return run_id

    def add_convergence(self, fits: Iterable[ConvergenceFit], sweep: str) -> None:
        """Store fitted orders of one sweep."""
        with self._connection:
            self._connection.executemany(
                "INSERT INTO convergence (sweep, scenario, engine, engine_version, options, "
                "params, observable, order_, order_stderr, n_points, dt_min, dt_max) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    (
                        sweep,
                        f.scenario,
                        f.engine,
                        f.engine_version,
                        _dumps(f.options),
                        _dumps(f.params),
                        f.observable,
                        f.order,
                        f.order_stderr,
                        f.n_points,
                        f.dt_min,
                        f.dt_max,
                    )
                    for f in fits
                ],
            )

    def runs(self, *, sweep: str | None = None, scenario: str | None = None) -> list[StoredRun]:
        """Runs in the order stored, optionally of one sweep and/or scenario."""
        clauses, args = [], []
        if sweep is not None:
            clauses.append("sweep = ?")
            args.append(sweep)
        if scenario is not None:
            clauses.append("scenario = ?")
            args.append(scenario)
        where = f"WHERE {' AND '.join(clauses)}" if clauses else ""
        rows = self._connection.execute(
            "SELECT id, sweep, scenario, scenario_version, engine, engine_version, params, dt, "
            f"duration, options, status, message, diverged_at, wall_time, model_info FROM runs "
            f"{where} ORDER BY id",
            args,
        ).fetchall()
        observables: dict[int, dict[str, Comparison]] = {}
        ids = [row[0] for row in rows]
        for run_id, name, *values in self._observable_rows(ids):
            observables.setdefault(run_id, {})[name] = Comparison(*values)
        return [self._stored_run(row, observables.get(row[0], {})) for row in rows]

    def _observable_rows(self, ids: list[int]) -> Iterator[tuple]:
        for start in range(0, len(ids), 500):  # SQLite caps the number of parameters
            chunk = ids[start : start + 500]
            marks = ",".join("?" * len(chunk))
            yield from self._connection.execute(
                "SELECT run_id, name, measured, reference, abs_error, rel_error, note "
                "FROM observables "
                f"WHERE run_id IN ({marks})",
                chunk,
            )

    @staticmethod
    def _stored_run(row: tuple, observables: dict[str, Comparison]) -> StoredRun:
        (
            run_id,
            sweep,
            scenario,
            scenario_version,
            engine,
            engine_version,
            params,
            dt,
            duration,
            options,
            status,
            message,
            diverged_at,
            wall_time,
            model_info,
        ) = row
        spec = RunSpec(
            scenario=scenario,
            engine=engine,
            params=json.loads(params),
            dt=dt,
            duration=duration,
            options=json.loads(options),
        )
        record = RunRecord(
            spec=spec,
            scenario_version=scenario_version,
            engine_version=engine_version,
            status=status,
            observables=observables,
            message=message,
            diverged_at=diverged_at,
            wall_time=wall_time,
            model_info=json.loads(model_info),
        )
        return StoredRun(id=run_id, sweep=sweep, record=record)

    def trajectory(self, run_id: int) -> Trajectory | None:
        """The stored trajectory of run ``run_id``, or None if it kept none."""
        row = self._connection.execute(
            "SELECT t.channels, t.data, r.model_info FROM trajectories t "
            "JOIN runs r ON r.id = t.run_id WHERE t.run_id = ?",
            (run_id,),
        ).fetchone()
        if row is None:
            return None
        channels, data, model_info = row
        with np.load(io.BytesIO(data)) as arrays:
            return Trajectory(
                arrays["times"],
                arrays["values"],
                tuple(json.loads(channels)),
                json.loads(model_info),
            )

    def convergence(self, *, sweep: str | None = None) -> list[ConvergenceFit]:
        """Stored order fits, optionally of one sweep."""
        where, args = ("WHERE sweep = ?", [sweep]) if sweep is not None else ("", [])
        rows = self._connection.execute(
            "SELECT scenario, engine, engine_version, options, params, observable, order_, "
            f"order_stderr, n_points, dt_min, dt_max FROM convergence {where} ORDER BY id",
            args,
        ).fetchall()
        return [
            ConvergenceFit(
                scenario=r[0],
                engine=r[1],
                engine_version=r[2],
                options=json.loads(r[3]),
                params=json.loads(r[4]),
                observable=r[5],
                order=r[6],
                order_stderr=r[7],
                n_points=r[8],
                dt_min=r[9],
                dt_max=r[10],
            )
            for r in rows
        ]

    def sweeps(self) -> list[str]:
        """Names of the sweeps stored, oldest first."""
        rows = self._connection.execute(
            "SELECT sweep FROM runs GROUP BY sweep ORDER BY MIN(id)"
        ).fetchall()
        return [row[0] for row in rows]


def _real(value: float | None) -> float | None:
    """SQLite stores inf but not NaN; an unavailable value is NULL."""
    return None if value is None or value != value else float(value)


def _pack(trajectory: Trajectory) -> bytes:
    buffer = io.BytesIO()
    np.savez_compressed(buffer, times=trajectory.times, values=trajectory.values)
    return buffer.getvalue()
