"""The results store: one SQLite file, written run by run.

Tables:

- ``runs``: one row per run: scenario and its version, engine and its version,
  params, dt, duration, options (JSON), status, message, divergence time, wall
  time, model facts, the sweep it belonged to and when it was stored;
- ``observables``: per run and observable, measured, reference, absolute and
  relative error (NULL where not available) and a note (why not, or what to know);
- ``diagnostics``: per run and name, what the engine's solver reported (MuJoCo's solver
  iterations per step and warning counts, Bullet's and pymunk's settings: the record's
  ``diagnostics``); NULL for a value that is not finite;
- ``trajectories``: the sampled channels of the runs a report plots (npz blob);
- ``convergence``: fitted orders of convergence per sweep, engine and option set.

Each run is committed as soon as it is added, so a sweep that is killed keeps
every run that finished.

The file carries SQLite's ``application_id`` (:data:`APPLICATION_ID`) and its
schema version in ``user_version`` (:data:`SCHEMA_VERSION`). Opening checks the
file before anything is run or written: a directory, a missing folder, a file
that is not SQLite, truncated or corrupted, a read-only or locked file, another
program's database or an older mechval schema each raise :class:`StoreError`
with one line naming the file and the problem. The schema without a version
(mechval before version 2) is upgraded by :func:`migrate` (``mechval migrate``).
"""

from __future__ import annotations

import contextlib
import functools
import io
import json
import math
import sqlite3
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from mechval.runner import RunRecord, RunSpec
from mechval.scenarios import Comparison, Trajectory

DEFAULT_PATH = "mechval-results.sqlite"

APPLICATION_ID = 0x6D656376
"""SQLite ``application_id`` of a mechval store: "mecv" in ASCII."""

SCHEMA_VERSION = 4
"""``user_version`` of the schema below. 1 is the unversioned schema before it (its
``runs.status`` did not admit ``crashed``); 2 had no ``observables.reference_bound``; 3
had no ``diagnostics`` table."""

LOCK_TIMEOUT = 10.0
"""Seconds a write (and the check at opening) waits for another process's lock."""

SQLITE_HEADER = b"SQLite format 3\x00"

_RUNS_TABLE = """
CREATE TABLE IF NOT EXISTS {name} (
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
    status TEXT NOT NULL
        CHECK (status IN ('ok', 'diverged', 'error', 'unsupported', 'crashed')),
    message TEXT NOT NULL,
    diverged_at REAL,
    wall_time REAL NOT NULL,
    model_info TEXT NOT NULL
);
"""

_DIAGNOSTICS_TABLE = """
CREATE TABLE IF NOT EXISTS diagnostics (
    run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    value REAL,
    PRIMARY KEY (run_id, name)
);
"""

SCHEMA = (
    _RUNS_TABLE.format(name="runs")
    + """
CREATE TABLE IF NOT EXISTS observables (
    run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    measured REAL,
    reference REAL,
    abs_error REAL,
    rel_error REAL,
    note TEXT NOT NULL,
    reference_bound REAL,
    PRIMARY KEY (run_id, name)
);
"""
    + _DIAGNOSTICS_TABLE
    + """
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
)

SCHEMA_1_TABLES = frozenset({"runs", "observables", "trajectories", "convergence"})
"""The tables of a mechval store of schema 1 (to 3; 4 adds ``diagnostics``)."""

RUN_COLUMNS = (
    "id",
    "sweep",
    "stored_at",
    "scenario",
    "scenario_version",
    "engine",
    "engine_version",
    "params",
    "dt",
    "duration",
    "n_steps",
    "options",
    "status",
    "message",
    "diverged_at",
    "wall_time",
    "model_info",
)
"""Columns of ``runs``, in order, of every schema version alike."""


class StoreError(ValueError):
    """The results file cannot be used; the message names the file and says why (one line)."""


class StoreLocked(StoreError):
    """Another process held the results file's lock for longer than the lock timeout."""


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


@dataclass(frozen=True)
class SweepTiming:
    """When the runs of one or more sweeps were stored, and how long they took, as stored."""

    runs: int
    """Number of runs."""
    run_time: float
    """Sum of the runs' stored wall-clock times, s (what the workers spent, together)."""
    first_stored: datetime
    """When the first run was stored (UTC, to the second)."""
    last_stored: datetime
    """When the last run was stored (UTC, to the second)."""


def _dumps(value: Any) -> str:
    return json.dumps(value, sort_keys=True)


class ResultsStore:
    """A results database file; use as a context manager or call :meth:`close`.

    Args:
        path: the SQLite file; created (with its schema) if it does not exist.
        lock_timeout: seconds to wait for another process's lock, at opening and on
            each write.

    Raises:
        StoreError: the file cannot be used as a mechval store (see the module's
            docstring); nothing has been written to it.
    """

    def __init__(self, path: str | Path = DEFAULT_PATH, *, lock_timeout: float = LOCK_TIMEOUT):
        self.path = Path(path)
        self.lock_timeout = lock_timeout
        self._connection, version = _open_checked(self.path, lock_timeout)
        if version != SCHEMA_VERSION:
            self._connection.close()
            raise StoreError(
                f"results file {self.path} has mechval's schema version {version} (this "
                f"mechval uses {SCHEMA_VERSION}): upgrade it with "
                f"`mechval migrate --db {self.path}`"
            )

    def close(self) -> None:
        """Close the file."""
        self._connection.close()

    def __enter__(self) -> ResultsStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @contextlib.contextmanager
    def _writing(self) -> Iterator[sqlite3.Connection]:
        """One write transaction: committed at the end, rolled back on any failure (a signal
        included), so that a run is stored whole or not at all."""
        try:
            self._connection.execute("BEGIN IMMEDIATE")
            yield self._connection
            self._connection.execute("COMMIT")
        except BaseException as failure:
            if self._connection.in_transaction:
                self._connection.execute("ROLLBACK")
            if isinstance(failure, sqlite3.OperationalError):
                raise _store_error(self.path, failure, self.lock_timeout) from None
            raise

    def _read(self, sql: str, args: Iterable = ()) -> list[tuple]:
        """Rows of a query; a lock past the timeout is :class:`StoreLocked`, as for writes."""
        try:
            return self._connection.execute(sql, tuple(args)).fetchall()
        except sqlite3.OperationalError as failure:
            raise _store_error(self.path, failure, self.lock_timeout) from None

    def add_run(self, record: RunRecord, sweep: str = "adhoc") -> int:
        """Store one run (and its trajectory, if it kept one) and commit; return its id.

        Raises:
            StoreLocked: another process held the lock past :attr:`lock_timeout`;
                nothing of the run was written, so the caller may add it again later.
        """
        spec = record.spec
        with self._writing() as connection:  # one transaction per run: a crash keeps the rest
            cursor = connection.execute(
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
            connection.executemany(
                "INSERT INTO observables (run_id, name, measured, reference, abs_error, "
                "rel_error, note, reference_bound) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    (
                        run_id,
                        name,
                        *[_real(v) for v in comparison[:4]],
                        comparison.note,
                        _real(comparison.reference_bound),
                    )
                    for name, comparison in record.observables.items()
                ],
            )
            connection.executemany(
                "INSERT INTO diagnostics (run_id, name, value) VALUES (?, ?, ?)",
                [(run_id, name, _real(value)) for name, value in record.diagnostics.items()],
            )
            if record.trajectory is not None:
                connection.execute(
                    "INSERT INTO trajectories VALUES (?, ?, ?)",
                    (run_id, _dumps(list(record.trajectory.channels)), _pack(record.trajectory)),
                )
        return run_id

    def add_convergence(self, fits: Iterable[ConvergenceFit], sweep: str) -> None:
        """Store the fitted orders of one sweep, replacing any it had (a resumed sweep is
        fitted again over all its runs)."""
        with self._writing() as connection:
            connection.execute("DELETE FROM convergence WHERE sweep = ?", (sweep,))
            connection.executemany(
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

    def has_sweep(self, sweep: str) -> bool:
        """Whether any run of sweep ``sweep`` is stored."""
        return bool(self._read("SELECT 1 FROM runs WHERE sweep = ? LIMIT 1", (sweep,)))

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
        rows = self._read(
            "SELECT id, sweep, scenario, scenario_version, engine, engine_version, params, dt, "
            f"duration, options, status, message, diverged_at, wall_time, model_info FROM runs "
            f"{where} ORDER BY id",
            args,
        )
        observables: dict[int, dict[str, Comparison]] = {}
        ids = [row[0] for row in rows]
        columns = "name, measured, reference, abs_error, rel_error, note, reference_bound"
        for run_id, name, *values in self._rows_of("observables", columns, ids):
            observables.setdefault(run_id, {})[name] = Comparison(*values)
        # Runs stored before schema 4 have none: their diagnostics read as {}.
        diagnostics: dict[int, dict[str, float]] = {}
        for run_id, name, value in self._rows_of("diagnostics", "name, value", ids):
            diagnostics.setdefault(run_id, {})[name] = math.nan if value is None else value
        return [
            self._stored_run(row, observables.get(row[0], {}), diagnostics.get(row[0], {}))
            for row in rows
        ]

    def _rows_of(self, table: str, columns: str, ids: list[int]) -> Iterator[tuple]:
        """(run_id, columns...) of ``table``'s rows of the runs ``ids``."""
        for start in range(0, len(ids), 500):  # SQLite caps the number of parameters
            chunk = ids[start : start + 500]
            marks = ",".join("?" * len(chunk))
            yield from self._read(
                f"SELECT run_id, {columns} FROM {table} WHERE run_id IN ({marks})", chunk
            )

    @staticmethod
    def _stored_run(
        row: tuple, observables: dict[str, Comparison], diagnostics: dict[str, float]
    ) -> StoredRun:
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
            diagnostics=diagnostics,
        )
        return StoredRun(id=run_id, sweep=sweep, record=record)

    def trajectory(self, run_id: int) -> Trajectory | None:
        """The stored trajectory of run ``run_id``, or None if it kept none."""
        rows = self._read(
            "SELECT t.channels, t.data, r.model_info FROM trajectories t "
            "JOIN runs r ON r.id = t.run_id WHERE t.run_id = ?",
            (run_id,),
        )
        if not rows:
            return None
        ((channels, data, model_info),) = rows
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
        rows = self._read(
            "SELECT scenario, engine, engine_version, options, params, observable, order_, "
            f"order_stderr, n_points, dt_min, dt_max FROM convergence {where} ORDER BY id",
            args,
        )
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

    def sweep_timing(self, sweeps: Iterable[str]) -> SweepTiming | None:
        """The stored runs of ``sweeps`` together: their count, the sum of their wall
        times and the first and last ``stored_at``; None if none is stored."""
        names = list(sweeps)
        marks = ",".join("?" * len(names))
        ((count, run_time, first, last),) = self._read(
            "SELECT count(*), sum(wall_time), min(stored_at), max(stored_at) FROM runs "
            f"WHERE sweep IN ({marks})",
            names,
        )
        if not count:
            return None
        return SweepTiming(
            count, run_time, datetime.fromisoformat(first), datetime.fromisoformat(last)
        )

    def sweeps(self) -> list[str]:
        """Names of the sweeps stored, oldest first."""
        rows = self._read("SELECT sweep FROM runs GROUP BY sweep ORDER BY MIN(id)")
        return [row[0] for row in rows]


def _real(value: float | None) -> float | None:
    """SQLite stores inf but not NaN; an unavailable value is NULL."""
    return None if value is None or value != value else float(value)


def _pack(trajectory: Trajectory) -> bytes:
    buffer = io.BytesIO()
    np.savez_compressed(buffer, times=trajectory.times, values=trajectory.values)
    return buffer.getvalue()


# --- opening: every problem of the file is found here, before anything runs --------------


def _open_checked(path: Path, lock_timeout: float) -> tuple[sqlite3.Connection, int]:
    """A connection to ``path`` checked to be a usable mechval store, and its schema version.

    A missing file is created with the current schema; every other problem raises
    :class:`StoreError`. Versions other than :data:`SCHEMA_VERSION` are returned, not
    refused, so that :func:`migrate` can use this too.
    """
    _check_file(path)
    existed = path.exists()
    try:
        # isolation_level=None: transactions are explicit (BEGIN ... COMMIT), nothing implicit.
        connection = sqlite3.connect(
            str(path.absolute()), timeout=lock_timeout, isolation_level=None
        )
    except sqlite3.Error as failure:
        raise _store_error(path, failure, lock_timeout) from None
    try:
        version = _check_contents(path, connection, lock_timeout)
        connection.execute("PRAGMA foreign_keys = ON")
    except BaseException:
        connection.close()
        if not existed:
            path.unlink(missing_ok=True)  # leave nothing behind that was not there
        raise
    return connection, version


def _check_file(path: Path) -> None:
    """What can be told from the file system and the 100-byte SQLite header alone."""
    if str(path) == "":
        raise StoreError("results file name is empty")
    if path.is_dir():
        raise StoreError(f"results file {path} is a directory, not a file")
    folder = path.absolute().parent
    if not folder.exists():
        raise StoreError(f"results file {path}: its folder {folder} does not exist")
    if not folder.is_dir():
        raise StoreError(f"results file {path}: {folder} is not a folder")
    if not path.exists():
        return
    if not path.is_file():
        raise StoreError(f"results file {path} is not a regular file")
    try:
        size = path.stat().st_size
        with path.open("rb") as file:
            header = file.read(100)
    except OSError as failure:
        raise StoreError(f"results file {path} cannot be read: {failure.strerror}") from None
    if size == 0:
        return  # an empty file is an empty database to SQLite: it gets the schema
    if not (header.startswith(SQLITE_HEADER) or SQLITE_HEADER.startswith(header)):
        raise StoreError(
            f"results file {path} is not an SQLite database (it starts with {header[:16]!r})"
        )
    if len(header) < 100:
        raise StoreError(f"results file {path} is truncated: {size} bytes, less than its header")
    (page_size,) = struct.unpack(">H", header[16:18])
    page_size = 65536 if page_size == 1 else page_size
    change_counter, pages = struct.unpack(">II", header[24:32])
    (valid_for,) = struct.unpack(">I", header[92:96])
    # The page count in the header is valid when written by SQLite >= 3.7.0, which also
    # stores the change counter it belongs to.
    if valid_for == change_counter and size < pages * page_size:
        raise StoreError(
            f"results file {path} is truncated: {size} bytes, its header says "
            f"{pages * page_size} ({pages} pages of {page_size})"
        )


def _check_contents(path: Path, connection: sqlite3.Connection, lock_timeout: float) -> int:
    """Integrity, whose database it is, and whether it can be written; return its version."""
    try:
        problems = [
            " ".join(str(row[0]).split())  # SQLite's report spans lines: one line here
            for row in connection.execute("PRAGMA quick_check").fetchall()
        ]
        application_id = connection.execute("PRAGMA application_id").fetchone()[0]
        version = connection.execute("PRAGMA user_version").fetchone()[0]
        tables = {
            row[0]
            for row in connection.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'"
            )
        }
        # Views, triggers and indexes are another program's too: a database that holds
        # only a view is not empty.
        others = {
            f"{row[1]} {row[0]}"
            for row in connection.execute(
                "SELECT name, type FROM sqlite_master WHERE type != 'table' "
                "AND name NOT LIKE 'sqlite_%'"
            )
        }
    except sqlite3.Error as failure:
        raise _store_error(path, failure, lock_timeout) from None
    if problems != ["ok"]:
        raise StoreError(
            f"results file {path} is corrupted (SQLite's quick_check: {problems[0]}"
            + (f", and {len(problems) - 1} more problems)" if len(problems) > 1 else ")")
        )
    if not tables and not others and application_id == 0 and version == 0:  # new: the schema
        _write(path, connection, lock_timeout, SCHEMA + _STAMP)
        return SCHEMA_VERSION
    if application_id == APPLICATION_ID:
        if version > SCHEMA_VERSION:
            raise StoreError(
                f"results file {path} has mechval's schema version {version}, newer than this "
                f"mechval's {SCHEMA_VERSION}: upgrade mechval to use it"
            )
        if version == SCHEMA_VERSION:
            _check_tables(path, connection)
    elif not (application_id == 0 and version == 0 and _is_schema_1(connection, tables)):
        listed = ", ".join([*sorted(tables), *sorted(others)]) or "none"
        raise StoreError(
            f"results file {path} is a database of another program (application_id "
            f"{application_id:#x}, user_version {version}, holding: {listed}): mechval will not "
            "add its tables to it; choose another results file"
        )
    else:
        version = 1
    # A write that changes nothing, rolled back: it needs the lock and a writable file and
    # folder (for the journal), as every later write will.
    _write(path, connection, lock_timeout, f"PRAGMA user_version = {version};", commit=False)
    return version


_STAMP = f"PRAGMA application_id = {APPLICATION_ID}; PRAGMA user_version = {SCHEMA_VERSION};"


@functools.cache
def _schema_columns() -> dict[str, tuple[str, ...]]:
    """Every table of :data:`SCHEMA` and its columns, read from a database made with it."""
    fresh = sqlite3.connect(":memory:")
    try:
        fresh.executescript(SCHEMA)
        names = [r[0] for r in fresh.execute("SELECT name FROM sqlite_master WHERE type='table'")]
        return {
            name: tuple(row[1] for row in fresh.execute(f"PRAGMA table_info({name})"))
            for name in names
        }
    finally:
        fresh.close()


def _check_tables(path: Path, connection: sqlite3.Connection) -> None:
    """Raise StoreError unless every table of the schema is there with its columns: a store
    that lost one would pass the other checks and fail at the first run's write, after the
    run was computed."""
    problems = []
    for table, columns in _schema_columns().items():
        found = tuple(row[1] for row in connection.execute(f"PRAGMA table_info({table})"))
        if not found:
            problems.append(f"no table {table}")
        elif found != columns:
            problems.append(f"table {table} has columns {', '.join(found)}")
    if problems:
        raise StoreError(
            f"results file {path} has mechval's schema version {SCHEMA_VERSION} but "
            f"{'; '.join(problems)}: it is damaged; choose another results file"
        )


def _is_schema_1(connection: sqlite3.Connection, tables: set[str]) -> bool:
    """Whether the tables are those of mechval's unversioned schema (version 1)."""
    if tables != SCHEMA_1_TABLES:
        return False
    columns = tuple(row[1] for row in connection.execute("PRAGMA table_info(runs)"))
    return columns == RUN_COLUMNS


def _write(
    path: Path, connection: sqlite3.Connection, lock_timeout: float, script: str, *, commit=True
) -> None:
    """Run ``script`` in one exclusive transaction (rolled back unless ``commit``)."""
    # BEGIN inside the script: executescript() commits any transaction open before it.
    # EXCLUSIVE waits for readers too, up to the timeout, as a commit would.
    end = "COMMIT;" if commit else "ROLLBACK;"
    try:
        connection.executescript(f"BEGIN EXCLUSIVE; {script} {end}")
    except sqlite3.Error as failure:
        if connection.in_transaction:
            connection.execute("ROLLBACK")
        raise _store_error(path, failure, lock_timeout) from None


def _store_error(path: Path, failure: sqlite3.Error, lock_timeout: float) -> StoreError:
    """SQLite's error as one line that names the file and what is wrong."""
    name = getattr(failure, "sqlite_errorname", "")
    if name.startswith(("SQLITE_BUSY", "SQLITE_LOCKED")):
        return StoreLocked(
            f"results file {path} is locked by another process (waited {lock_timeout:g} s); "
            "close the program that holds it, or wait for it, and retry"
        )
    if name.startswith("SQLITE_READONLY"):
        return StoreError(f"results file {path} is read-only: mechval must write its runs there")
    if name.startswith("SQLITE_CANTOPEN"):
        return StoreError(
            f"results file {path} cannot be opened for writing (SQLite needs to write the "
            "file and a journal beside it: is its folder read-only?)"
        )
    if name.startswith(("SQLITE_CORRUPT", "SQLITE_NOTADB")):
        return StoreError(f"results file {path} is corrupted (SQLite: {failure})")
    if name.startswith("SQLITE_FULL"):
        return StoreError(f"results file {path}: the disk is full")
    return StoreError(f"results file {path}: {failure}")


def migrate(path: str | Path, *, lock_timeout: float = LOCK_TIMEOUT) -> int:
    """Upgrade the store at ``path`` to :data:`SCHEMA_VERSION` in place, keeping every row.

    Version 1 to 2 rebuilds ``runs`` so that its status admits ``crashed`` (SQLite cannot
    alter a CHECK constraint); 2 to 3 adds ``observables.reference_bound`` (NULL for the
    runs stored before: their references' bounds were not kept, and the verdicts say so);
    3 to 4 adds the ``diagnostics`` table (empty: the runs stored before recorded none, so
    their diagnostics read as ``{}``).
    Each file is upgraded in one transaction: it happens entirely or not at all.

    Returns:
        The version the store had (:data:`SCHEMA_VERSION` if there was nothing to do).

    Raises:
        StoreError: the file is not a mechval store, or cannot be written.
    """
    path = Path(path)
    connection, version = _open_checked(path, lock_timeout)
    try:
        if version == SCHEMA_VERSION:
            return version
        # Foreign keys off while runs is rebuilt: dropping the old table must not cascade
        # into observables and trajectories, which point at the new one once it is renamed.
        connection.execute("PRAGMA foreign_keys = OFF")
        script = ""
        if version < 2:
            script += (
                _RUNS_TABLE.format(name="runs_v2")
                + "INSERT INTO runs_v2 SELECT * FROM runs;"
                + "DROP TABLE runs;"
                + "ALTER TABLE runs_v2 RENAME TO runs;"
                + "CREATE INDEX IF NOT EXISTS runs_by_sweep ON runs (sweep, scenario, engine);"
            )
        if version < 3:
            script += "ALTER TABLE observables ADD COLUMN reference_bound REAL;"
        if version < 4:
            script += _DIAGNOSTICS_TABLE
        _write(path, connection, lock_timeout, script + _STAMP)
        return version
    finally:
        connection.close()
