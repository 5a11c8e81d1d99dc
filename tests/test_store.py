"""The results store on a real SQLite file, including a sweep killed midway."""

import math
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from mechval.runner import OK, execute, make_spec
from mechval.store import SCHEMA_VERSION, ResultsStore, StoreError, migrate
from mechval.sweep import fit_orders, run_sweep


def test_round_trip_of_a_run_with_its_trajectory(tmp_path):
    spec = make_spec("pendulum", "pymunk", dt=0.01, duration=3, params={"theta0": 0.5})
    record = execute(spec, keep_trajectory=True)
    with ResultsStore(tmp_path / "r.sqlite") as store:
        run_id = store.add_run(record, sweep="s1")
        (stored,) = store.runs(sweep="s1")
        trajectory = store.trajectory(run_id)
    assert stored.id == run_id
    assert stored.record.spec == spec
    assert stored.record.engine_version == record.engine_version
    assert stored.record.scenario_version == record.scenario_version
    assert stored.record.status == OK
    assert stored.record.observables == record.observables
    assert stored.record.model_info == record.model_info
    assert np.array_equal(trajectory.values, record.trajectory.values, equal_nan=True)
    assert np.array_equal(trajectory.times, record.trajectory.times)


def test_diagnostics_round_trip(tmp_path):
    record = execute(make_spec("incline", "mujoco", dt=1e-3, duration=0.5))
    assert record.diagnostics["solver_iterations_max"] > 0
    record.diagnostics["not_finite"] = math.nan  # as Bullet's residual can be: stored NULL
    with ResultsStore(tmp_path / "r.sqlite") as store:
        run_id = store.add_run(record)
        (stored,) = store.runs()
    diagnostics = stored.record.diagnostics
    assert math.isnan(diagnostics.pop("not_finite"))
    del record.diagnostics["not_finite"]
    assert diagnostics == record.diagnostics
    with sqlite3.connect(tmp_path / "r.sqlite") as db:  # one row per name, queryable in SQL
        (value,) = db.execute(
            "SELECT value FROM diagnostics WHERE run_id = ? AND name = 'solver_iterations_max'",
            (run_id,),
        ).fetchone()
    db.close()
    assert value == record.diagnostics["solver_iterations_max"]


def test_unavailable_values_are_null(tmp_path):
    record = execute(make_spec("pendulum", "textbook", dt=0.01, duration=1))
    with ResultsStore(tmp_path / "r.sqlite") as store:
        run_id = store.add_run(record)
    with sqlite3.connect(tmp_path / "r.sqlite") as db:
        row = db.execute(
            "SELECT measured, reference, abs_error, rel_error FROM observables "
            "WHERE run_id = ? AND name = 'tension'",
            (run_id,),
        ).fetchone()
    assert row == (None, None, None, None)


def test_convergence_fits_are_stored(tmp_path):
    specs = [
        make_spec("pendulum", "textbook", dt=dt, duration=10, options={"method": "rk4"})
        for dt in (0.02, 0.01, 0.005, 0.0025)
    ]
    with ResultsStore(tmp_path / "r.sqlite") as store:
        records = run_sweep(specs, store=store, sweep="dt")
        store.add_convergence(fit_orders(records), sweep="dt")
        fits = {f.observable: f for f in store.convergence(sweep="dt")}
    assert fits["period"].order == pytest.approx(4.0, abs=0.2)
    assert fits["period"].n_points == 4
    assert fits["period"].order_stderr is not None


def test_sweep_in_worker_processes_matches_serial(tmp_path):
    specs = [make_spec("pendulum", engine, dt=0.01, duration=2) for engine in ("mujoco", "pymunk")]
    serial = run_sweep(specs)
    with ResultsStore(tmp_path / "r.sqlite") as store:
        parallel = run_sweep(specs, store=store, jobs=2)
        assert len(store.runs()) == 2
    assert [r.observables for r in serial] == [r.observables for r in parallel]


def test_killed_sweep_keeps_every_finished_run(tmp_path):
    db = tmp_path / "killed.sqlite"
    # Twelve runs of ~0.3 s each; the process is killed (SIGKILL: no cleanup at all)
    # once at least three are stored.
    # (each dt a whole number of steps in 20 s, as every run must be).
    dts = [repr(20 / (20_000 - 20 * i)) for i in range(12)]
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "mechval.cli",
            "run",
            "--engine",
            "textbook",
            "--option",
            "textbook.method=rk4",
            "--duration",
            "20",
            "--quiet",
            "--db",
            str(db),
            "--dt",
            *dts,
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 120
        stored = 0
        while stored < 3 and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.05)
            if db.exists():
                try:
                    with sqlite3.connect(db) as connection:
                        stored = connection.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
                except sqlite3.OperationalError:  # schema not created yet
                    pass
        process.send_signal(signal.SIGKILL)
    finally:
        process.wait(timeout=30)
    assert process.returncode == -signal.SIGKILL, "the sweep ended before it could be killed"
    with sqlite3.connect(db) as connection:
        assert connection.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    with ResultsStore(db) as store:
        runs = store.runs()
    assert 3 <= len(runs) < 12
    for run in runs:  # every stored run is whole: status and all its observables
        assert run.record.status == OK
        assert set(run.record.observables) == {
            "period",
            "energy_drift",
            "tension",
            "tension_residual",
            "constraint_violation",
            "phase",
        }
        assert run.record.observables["period"].abs_error is not None


# --- the reference's error bound, and the schema 2 -> 3 migration ------------------------

V2_STORE = Path(__file__).parent / "data" / "store_v2.sql"
"""A real store of schema 2, written by mechval at commit 0a80388 (three textbook pendulum
runs of sweep 'v2-sweep', dt 0.01 and 0.005 s, 2 s; the last keeps its trajectory), kept
as its SQL dump with its PRAGMAs: text in git, the same tables and rows restored."""


def test_every_observable_of_a_run_stores_its_reference_bound(tmp_path):
    record = execute(make_spec("pendulum", "textbook", dt=0.01, duration=10))
    with ResultsStore(tmp_path / "r.sqlite") as store:
        store.add_run(record)
        (stored,) = store.runs()
    period = stored.record.observables["period"]
    # The exact period is a closed form (K(k)): 8 ulps of it, as base.closed_form_bound says.
    assert period.reference_bound == 8 * math.ulp(max(period.measured, period.reference))
    assert stored.record.observables == record.observables
    assert record.to_json()["observables"]["period"]["reference_bound"] == period.reference_bound


def test_a_real_schema_2_file_is_migrated_keeping_every_run(tmp_path):
    path = tmp_path / "v2.sqlite"
    with sqlite3.connect(path) as restoring:
        restoring.executescript(V2_STORE.read_text(encoding="utf-8"))
    restoring.close()
    with pytest.raises(StoreError, match="schema version 2.*mechval migrate"):
        ResultsStore(path)
    with sqlite3.connect(path) as connection:
        before = connection.execute(
            "SELECT run_id, name, measured, reference, abs_error, rel_error, note "
            "FROM observables ORDER BY run_id, name"
        ).fetchall()
    connection.close()
    assert migrate(path) == 2
    with ResultsStore(path) as store:
        runs = store.runs(sweep="v2-sweep")
        assert [run.record.spec.dt for run in runs] == [0.01, 0.005, 0.01]
        assert store.trajectory(runs[2].id) is not None
        # Bounds were not kept before schema 3: NULL, which the verdicts read as unknown.
        assert all(c.reference_bound is None for c in runs[0].record.observables.values())
        # Diagnostics were not recorded before schema 4: none.
        assert all(run.record.diagnostics == {} for run in runs)
        store.add_run(execute(make_spec("pendulum", "textbook", dt=0.01, duration=2)), "new")
        added = execute(make_spec("pendulum", "mujoco", dt=0.01, duration=2))
        store.add_run(added, "new")
        assert store.runs(sweep="new")[-1].record.diagnostics == added.diagnostics
    with sqlite3.connect(path) as connection:
        after = connection.execute(
            "SELECT run_id, name, measured, reference, abs_error, rel_error, note "
            "FROM observables WHERE run_id <= 3 ORDER BY run_id, name"
        ).fetchall()
        assert connection.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
        assert connection.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    connection.close()
    assert after == before
    assert migrate(path) == SCHEMA_VERSION  # nothing left to do


def test_a_schema_3_file_is_migrated_keeping_every_run(tmp_path):
    # Schema 3 as users have it: the real schema-2 file upgraded by mechval 3's migrate,
    # which added observables.reference_bound and stamped version 3 (and nothing else).
    path = tmp_path / "v3.sqlite"
    with sqlite3.connect(path) as restoring:
        restoring.executescript(V2_STORE.read_text(encoding="utf-8"))
        restoring.executescript(
            "ALTER TABLE observables ADD COLUMN reference_bound REAL; PRAGMA user_version = 3;"
        )
    restoring.close()
    with pytest.raises(StoreError, match="schema version 3.*mechval migrate"):
        ResultsStore(path)
    assert migrate(path) == 3
    with ResultsStore(path) as store:
        runs = store.runs(sweep="v2-sweep")
        assert [run.record.spec.dt for run in runs] == [0.01, 0.005, 0.01]
        assert all(run.record.diagnostics == {} for run in runs)
        record = execute(make_spec("incline", "mujoco", dt=1e-3, duration=0.2))
        store.add_run(record, "new")
        assert store.runs(sweep="new")[0].record.diagnostics == record.diagnostics
    with sqlite3.connect(path) as connection:
        assert connection.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
        assert connection.execute("PRAGMA foreign_key_check").fetchall() == []
        assert connection.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    connection.close()
    assert migrate(path) == SCHEMA_VERSION
