"""Reliability: what a user owns is not overwritten, sweeps stop cleanly, survive a crashed
worker and resume, the store keeps every run through a lock, and the exit status says
what happened.

Everything here is real: `mechval` subprocesses receiving real signals, SQLite files,
worker processes that really segfault. Timing is never assumed: the tests poll the store
with generous deadlines and assert latency bounds well above what they measure (printed,
see ``pytest -s``).
"""

from __future__ import annotations

import ctypes
import dataclasses
import faulthandler
import json
import math
import os
import signal
import sqlite3
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import mechval.runner
from mechval.report.render import MARKER, Section, check_report_dir, write_report
from mechval.runner import CRASHED, DIVERGED, OK, execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.pendulum import Pendulum
from mechval.store import SCHEMA_VERSION, ResultsStore, StoreLocked
from mechval.sweep import new_sweep_name, run_sweep

ROOT = Path(__file__).resolve().parents[1]
MECHVAL = [sys.executable, "-m", "mechval.cli"]
OBSERVABLES = {
    "period",
    "energy_drift",
    "tension",
    "tension_residual",
    "constraint_violation",
    "phase",
}


# --- 1. nothing a user owns is overwritten --------------------------------------------------


def test_report_into_the_project_root_leaves_its_readme_alone(tmp_path):
    (tmp_path / "README.md").write_text("the project's own README\n")
    result = subprocess.run(
        [*MECHVAL, "report", "--out", ".", "--name", ".", "--quiet"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2
    assert "report name" in result.stderr and "'.'" in result.stderr
    assert (tmp_path / "README.md").read_text() == "the project's own README\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["README.md"]


def test_report_folder_is_marked_and_can_be_rewritten(tmp_path):
    sections = [Section("One", ("text",))]
    folder = write_report(tmp_path / "out" / "mine", "title", sections)
    assert (folder / MARKER).is_file()
    (folder / "README.md").write_text("stale")
    write_report(folder, "title", sections)  # its own folder: rewritten without --force
    assert "title" in (folder / "README.md").read_text()


def test_foreign_folder_needs_force_and_is_marked_after(tmp_path):
    folder = tmp_path / "users"
    folder.mkdir()
    (folder / "thesis.tex").write_text("years of work")
    with pytest.raises(ValueError, match="not written by mechval"):
        write_report(folder, "title", [Section("One", ("text",))])
    assert sorted(p.name for p in folder.iterdir()) == ["thesis.tex"]
    write_report(folder, "title", [Section("One", ("text",))], force=True)
    assert (folder / "thesis.tex").read_text() == "years of work"
    assert (folder / MARKER).is_file()


def test_a_symlink_in_the_report_folder_is_replaced_not_followed(tmp_path):
    folder = write_report(tmp_path / "r", "title", [Section("One", ("text",))])
    outside = tmp_path / "precious.md"
    outside.write_text("keep me")
    (folder / "README.md").unlink()
    (folder / "README.md").symlink_to(outside)
    write_report(folder, "title", [Section("One", ("text",))])
    assert outside.read_text() == "keep me"
    assert not (folder / "README.md").is_symlink()


def test_the_committed_reference_report_is_marked():
    from mechval.report import report_folders
    from mechval.report.suite import plan_suites

    # Raises if `mechval report` could not rewrite the committed pages in place.
    report_folders(ROOT / "reports", plan_suites(None, quick=True)[0])
    check_report_dir(ROOT / "reports" / "pendulum")


# --- 2. the store: migration, and no run lost to a lock ---------------------------------


def _record(dt: float = 0.01, duration: float = 1.0):
    return execute(make_spec("pendulum", "textbook", dt=dt, duration=duration))


def test_schema_1_is_migrated_with_every_row(tmp_path):
    from tests.test_bad_inputs import V1_SCHEMA

    old = tmp_path / "old.sqlite"
    with sqlite3.connect(old) as connection:
        connection.executescript(V1_SCHEMA)
    connection.close()
    # Fill it as mechval 1 did: same columns, so rows are copied from a current store.
    current = tmp_path / "current.sqlite"
    with ResultsStore(current) as store:
        for _ in range(3):
            store.add_run(_record(), "s")
    with sqlite3.connect(old) as connection:
        connection.execute("ATTACH ? AS src", (str(current),))
        for table in ("runs", "trajectories", "convergence"):
            connection.execute(f"INSERT INTO {table} SELECT * FROM src.{table}")
        connection.execute(  # schema 1 had no reference_bound
            "INSERT INTO observables SELECT run_id, name, measured, reference, abs_error, "
            "rel_error, note FROM src.observables"
        )
    connection.close()

    result = subprocess.run(
        [*MECHVAL, "migrate", "--db", str(old)], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    assert f"schema version 1 upgraded to {SCHEMA_VERSION}" in result.stdout
    with ResultsStore(old) as store:
        runs = store.runs(sweep="s")
        assert len(runs) == 3
        assert all(set(run.record.observables) == OBSERVABLES for run in runs)
        crashed = mechval.runner.crashed_record(runs[0].record.spec, -signal.SIGSEGV)
        store.add_run(crashed, "s")  # the new CHECK admits it
    with sqlite3.connect(old) as connection:
        assert connection.execute("PRAGMA foreign_key_check").fetchall() == []
        assert connection.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    connection.close()
    again = subprocess.run([*MECHVAL, "migrate", "--db", str(old)], capture_output=True, text=True)
    assert again.returncode == 0 and "nothing to do" in again.stdout


def _hold_lock(path: Path, seconds: float, *, until: threading.Event | None = None):
    """Hold a read transaction on ``path`` from another connection, in a thread: a reader
    that keeps every writer from committing (as a database browser left open does)."""
    taken = threading.Event()

    def hold():
        connection = sqlite3.connect(path, isolation_level=None, check_same_thread=False)
        connection.execute("BEGIN")
        connection.execute("SELECT COUNT(*) FROM runs").fetchone()  # the shared lock
        taken.set()
        if until is not None:
            until.wait(60)
        else:
            time.sleep(seconds)
        connection.execute("ROLLBACK")
        connection.close()

    thread = threading.Thread(target=hold, daemon=True)
    thread.start()
    assert taken.wait(10)
    return thread


def test_writes_wait_for_a_lock_and_lose_no_run(tmp_path):
    db = tmp_path / "r.sqlite"
    specs = [make_spec("pendulum", "textbook", dt=0.01 / 2**i, duration=2) for i in range(4)]
    with ResultsStore(db, lock_timeout=0.2) as store:
        # Locked for longer than one write waits: the first writes give up, their runs wait
        # in memory and are stored once the lock is released.
        holder = _hold_lock(db, 1.0)
        records = run_sweep(specs, store=store, sweep="s")
        holder.join()
        stored = store.runs(sweep="s")
    assert len(records) == 4
    assert sorted(run.record.spec.dt for run in stored) == sorted(spec.dt for spec in specs)


def test_a_lock_held_to_the_end_saves_the_runs_beside_the_store(tmp_path):
    db = tmp_path / "r.sqlite"
    specs = [make_spec("pendulum", "textbook", dt=dt, duration=1) for dt in (0.01, 0.005)]
    release = threading.Event()
    with ResultsStore(db, lock_timeout=0.2) as store:
        holder = _hold_lock(db, 0, until=release)
        try:
            with pytest.raises(StoreLocked, match="2 runs not stored are saved in") as locked:
                run_sweep(specs, store=store, sweep="s")
        finally:
            release.set()
            holder.join()
        assert store.runs() == []
    aside = Path(str(locked.value).rsplit(" saved in ", 1)[1])
    lines = [json.loads(line) for line in aside.read_text().splitlines()]
    assert [line["dt"] for line in lines] == [0.01, 0.005]
    assert all(line["sweep"] == "s" and line["status"] == OK for line in lines)


# --- 5. a crashed worker loses only its own run ------------------------------------------


def segfault_on_coarse_dt(spec, *, keep_trajectory=False):
    """Execute ``spec``, but die of a real segmentation fault where dt >= 0.02 (tests only)."""
    if spec.dt >= 0.02:
        faulthandler.disable()  # pytest's traceback dump on SIGSEGV is noise here
        ctypes.string_at(0)  # reads address 0: SIGSEGV in this worker process
    return execute(spec, keep_trajectory=keep_trajectory)


def test_a_segfaulting_worker_costs_only_its_run(tmp_path):
    dts = (0.01, 0.02, 0.005, 0.04, 0.0025, 0.002)  # two of them crash their worker
    specs = [make_spec("pendulum", "textbook", dt=dt, duration=2) for dt in dts]
    with ResultsStore(tmp_path / "r.sqlite") as store:
        records = run_sweep(specs, store=store, sweep="s", jobs=2, execute=segfault_on_coarse_dt)
        stored = {run.record.spec.dt: run.record for run in store.runs(sweep="s")}
    assert [r.status for r in records] == [OK, CRASHED, OK, CRASHED, OK, OK]
    for record in records:
        assert stored[record.spec.dt].status == record.status
    crashed = stored[0.02]
    assert "SIGSEGV" in crashed.message and "signal 11" in crashed.message
    assert all(c.measured is None for c in crashed.observables.values())


# --- 4 and 6: signals to real parallel sweeps, and resuming them --------------------------

# Eight runs of ~0.2 s each (RK4 over 10 s): long enough to signal in the middle.
N_RUNS = 8
DTS = [repr(10 / (10_000 - 10 * i)) for i in range(N_RUNS)]


def _run_command(db: Path, *extra: str) -> list[str]:
    return [
        *MECHVAL,
        "run",
        "--scenario",
        "pendulum",
        "--engine",
        "textbook",
        "--option",
        "textbook.method=rk4",
        "--duration",
        "10",
        "--quiet",
        "--db",
        str(db),
        *extra,
        "--dt",
        *DTS,
    ]


def _count_runs(db: Path) -> int:
    try:
        with sqlite3.connect(db, timeout=5) as connection:
            count = connection.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
        connection.close()
        return count
    except sqlite3.Error:  # not created yet
        return 0


def _group_members(pgid: int) -> list[int]:
    """Live (non-zombie) processes of process group ``pgid``."""
    members = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[2]) == pgid and fields[0] != "Z":
            members.append(int(entry))
    return members


def _start_and_signal(command: list[str], db: Path, signum: int, *, group: bool):
    """Start ``command`` in its own process group, wait until a run is stored, signal it;
    return the process, its stderr, the seconds from the signal to its exit and the
    processes of its group just before the signal."""
    process = subprocess.Popen(
        command,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while _count_runs(db) < 1:
            assert process.poll() is None, process.stderr.read()
            assert time.monotonic() < deadline, "no run was stored in 120 s"
            time.sleep(0.05)
        members = _group_members(process.pid)
        sent = time.monotonic()
        # A terminal's Ctrl-C reaches the whole group; kill(1) reaches the parent alone.
        (os.killpg if group else os.kill)(process.pid, signum)
        process.wait(timeout=60)
        latency = time.monotonic() - sent
        return process, process.stderr.read(), latency, members
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def _check_store(db: Path) -> list:
    with sqlite3.connect(db) as connection:
        assert connection.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    connection.close()
    with ResultsStore(db) as store:
        runs = store.runs()
    for run in runs:  # every stored run is whole
        assert run.record.status == OK
        assert set(run.record.observables) == OBSERVABLES
    keys = [(run.sweep, run.record.spec.dt) for run in runs]
    assert len(keys) == len(set(keys)), "a run was stored twice"
    return runs


STOP_CASES = [
    pytest.param(signal.SIGINT, True, "2", True, id="SIGINT-to-group-jobs-2-then-resume"),
    pytest.param(signal.SIGTERM, False, "2", False, id="SIGTERM-to-parent-jobs-2"),
    pytest.param(signal.SIGINT, True, "1", False, id="SIGINT-to-group-jobs-1"),
]


@pytest.mark.parametrize(("signum", "group", "jobs", "resume"), STOP_CASES)
def test_a_signal_stops_the_sweep_within_a_second_keeping_its_runs(
    tmp_path, signum, group, jobs, resume
):
    repeats = 3 if jobs == "2" else 1
    latencies = []
    for attempt in range(repeats):
        db = tmp_path / f"stopped-{attempt}.sqlite"
        process, stderr, latency, members = _start_and_signal(
            _run_command(db, "--jobs", jobs), db, signum, group=group
        )
        assert len(members) == 1 + (int(jobs) if jobs != "1" else 0)  # the workers were there
        latencies.append(latency)
        assert process.returncode == 128 + signum, stderr
        lines = stderr.strip().splitlines()
        assert len(lines) == 1, stderr
        name = signal.Signals(signum).name
        assert lines[0].startswith(f"mechval: stopped by {name}: kept "), lines[0]
        runs = _check_store(db)
        kept = int(lines[0].split(" kept ")[1].split()[0])
        assert kept == len(runs) and 1 <= kept < N_RUNS
        assert _group_members(process.pid) == [], "a worker outlived the sweep"
        assert latency < 5.0, f"stopped {latency:.2f} s after {name}"
    print(
        f"\n{signal.Signals(signum).name} jobs={jobs}: stop latencies "
        f"{', '.join(f'{t:.3f}' for t in latencies)} s, median {statistics.median(latencies):.3f} s"
    )

    if not resume:
        return
    # Resuming the stopped sweep by its name runs only the rest: every run, once.
    sweep = lines[0].split("(sweep ")[1].split(")")[0]
    resumed = subprocess.run(
        _run_command(db, "--jobs", "2", "--sweep", sweep),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert resumed.returncode == 0, resumed.stderr
    expected = f"{kept} of {N_RUNS} runs already stored, running the other {N_RUNS - kept}"
    assert expected in resumed.stderr
    runs = _check_store(db)
    assert len(runs) == N_RUNS and {run.sweep for run in runs} == {sweep}


def test_report_stops_on_ctrl_c_and_writes_no_report(tmp_path):
    db = tmp_path / "r.sqlite"
    command = [
        *MECHVAL,
        "report",
        "--jobs",
        "2",
        "--quiet",
        "--db",
        str(db),
        "--out",
        str(tmp_path / "reports"),
    ]
    process, stderr, latency, _ = _start_and_signal(command, db, signal.SIGINT, group=True)
    print(f"\nreport SIGINT: stopped after {latency:.3f} s")
    assert process.returncode == 130, stderr
    (line,) = stderr.strip().splitlines()
    assert "stopped by SIGINT: kept " in line and "no report written" in line
    assert not (tmp_path / "reports" / "index.html").exists()
    assert not (tmp_path / "reports" / "pendulum" / "index.html").exists()
    with ResultsStore(db) as store:
        assert int(line.split(" kept ")[1].split()[0]) == len(store.runs())
    assert _group_members(process.pid) == []
    assert latency < 5.0


def test_workers_exit_by_themselves_after_sigkill_of_the_parent(tmp_path):
    db = tmp_path / "killed.sqlite"
    process, _, latency, members = _start_and_signal(
        _run_command(db, "--jobs", "2"), db, signal.SIGKILL, group=False
    )
    assert process.returncode == -signal.SIGKILL
    assert len(members) == 3  # the parent and its two workers, just before the kill
    reaped = time.monotonic()
    while _group_members(process.pid) and time.monotonic() < reaped + 30:
        time.sleep(0.01)
    orphaned_for = latency + time.monotonic() - reaped  # from the signal
    print(f"\nworkers gone {orphaned_for:.3f} s after the parent's SIGKILL")
    assert _group_members(process.pid) == [], "workers still alive 30 s after the parent died"
    assert orphaned_for < 5.0
    runs = _check_store(db)  # the store is whole: the killed parent was its only writer
    assert 1 <= len(runs) < N_RUNS


def test_resume_in_the_api_runs_only_what_is_missing(tmp_path):
    specs = [make_spec("pendulum", "textbook", dt=0.01 / 2**i, duration=2) for i in range(4)]
    with ResultsStore(tmp_path / "r.sqlite") as store:
        run_sweep(specs[:2], store=store, sweep="s")
        ran = []
        records = run_sweep(
            specs, store=store, sweep="s", progress=lambda d, p, r: ran.append(r.spec.dt)
        )
        assert ran == [specs[2].dt, specs[3].dt]
        assert [r.spec for r in records] == specs
        assert len(store.runs(sweep="s")) == 4
        run_sweep(specs, store=store, sweep="s")  # all held: nothing runs, nothing is added
        assert len(store.runs(sweep="s")) == 4
        run_sweep(specs[:1], store=store, sweep="other")  # another sweep runs its own
        assert len(store.runs()) == 5


def test_sweep_names_never_collide(tmp_path):
    with ResultsStore(tmp_path / "r.sqlite") as store:
        names = []
        for _ in range(50):
            name = new_sweep_name(store, "run")
            store.add_run(_record(), name)
            names.append(name)
    assert len(set(names)) == 50
    # Two real `mechval run` started together into one file: two sweeps, nobody waits long.
    db = tmp_path / "shared.sqlite"
    command = [
        *MECHVAL,
        "run",
        "--scenario",
        "pendulum",
        "--engine",
        "textbook",
        "--dt",
        "0.01",
        "--duration",
        "1",
        "--quiet",
        "--db",
        str(db),
    ]
    with ResultsStore(db):
        pass  # created before, so that neither start races the other to create it
    both = [
        subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        for _ in range(2)
    ]
    for process in both:
        assert process.wait(timeout=120) == 0, process.stderr.read()
    with ResultsStore(db) as store:
        assert len(store.sweeps()) == 2 and len(store.runs()) == 2


# --- 7. divergence judged on the state ------------------------------------------------------


def test_a_rod_stretched_past_its_length_is_diverged_with_the_reason():
    # pymunk at dt = 5 s keeps a bounded energy on a 205 m rod (l = 1 m).
    record = execute(make_spec("pendulum", "pymunk", dt=5.0, duration=20))
    assert record.status == DIVERGED
    assert "rod is stretched or compressed by more than 50% of its length" in record.message
    assert record.diverged_at is not None and record.diverged_at <= 20


class _PendulumTurningNaN(Pendulum):
    """The pendulum whose textbook ODE returns NaN past the bottom: a non-finite state."""

    name = "nan_pendulum"

    @staticmethod
    def _nan_textbook(params, options):
        ode = Pendulum.builders["textbook"](params, options)

        def acceleration(q, v):
            return np.full_like(q, math.nan) if abs(q[0]) < 0.2 else ode.acceleration(q, v)

        return dataclasses.replace(ode, acceleration=acceleration)

    builders = {**Pendulum.builders, "textbook": _nan_textbook}


def test_a_non_finite_state_is_diverged_not_an_error(monkeypatch):
    monkeypatch.setitem(SCENARIOS, "nan_pendulum", _PendulumTurningNaN())
    record = execute(make_spec("nan_pendulum", "textbook", dt=0.01, duration=5))
    assert record.status == DIVERGED, record.message
    assert record.message.startswith("non-finite state at t = ")
    assert 0 < record.diverged_at < 1  # it reaches the bottom within a quarter period


# --- 8. the exit status says what happened --------------------------------------------------


def test_run_exits_1_when_no_run_ended_ok(tmp_path):
    result = subprocess.run(
        [
            *MECHVAL,
            "run",
            "--scenario",
            "pendulum",
            "--engine",
            "textbook",
            "--option",
            "textbook.method=explicit_euler",
            "--dt",
            "1",
            "--duration",
            "2000",
            "--quiet",
            "--db",
            str(tmp_path / "r.sqlite"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 1
    assert (
        result.stderr.strip().splitlines()[-1].startswith("mechval: no run ended ok (1 diverged)")
    )


def test_run_exits_1_when_the_only_engine_is_not_installed(tmp_path):
    # A module named pybullet that fails to import, first on the path: to mechval it is
    # exactly an engine that is not installed.
    blocked = tmp_path / "blocked"
    blocked.mkdir()
    (blocked / "pybullet.py").write_text("raise ImportError('pybullet is not installed here')\n")
    result = subprocess.run(
        [
            *MECHVAL,
            "run",
            "--scenario",
            "pendulum",
            "--engine",
            "bullet",
            "--dt",
            "0.01",
            "--duration",
            "1",
            "--quiet",
            "--db",
            str(tmp_path / "r.sqlite"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": os.pathsep.join([str(blocked), str(ROOT)])},
    )
    assert result.returncode == 1, result.stderr
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("mechval: no run ended ok (1 error)")
    assert "pip install pybullet" in last
