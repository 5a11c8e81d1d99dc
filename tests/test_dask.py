"""Sweeps on a real Dask cluster: a `dask scheduler` and two `dask worker` processes started
on 127.0.0.1 by the tests (killed at the end, however the tests end).

The scheduler runs with ``distributed.scheduler.allowed-failures: 1``, the setting the
README asks of a user's cluster for "a run whose worker died is retried once".
"""

from __future__ import annotations

import contextlib
import ctypes
import faulthandler
import functools
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from distributed import Client

from mechval.cli import main
from mechval.cluster import CONNECT_TIMEOUT, DaskExecutor
from mechval.runner import CRASHED, OK, execute, make_spec
from mechval.store import ResultsStore
from mechval.sweep import run_sweep

ROOT = Path(__file__).resolve().parents[1]
DASK = [sys.executable, "-m", "dask"]
STARTUP = 90
"""Seconds the scheduler and workers get to come up (importing distributed on a loaded
two-core machine takes a few seconds each; this only bounds a hung start)."""


def _stop(process: subprocess.Popen) -> None:
    """Stop a process this module started, and every process of its group (a worker's
    nanny and the worker it forked)."""
    if process.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGKILL)  # the worker of a nanny that exited first
    process.wait()


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """The address of a scheduler with two one-thread workers, each a nanny that restarts
    its worker process when it dies."""
    folder = tmp_path_factory.mktemp("dask")
    scheduler_file = folder / "scheduler.json"
    environment = {
        **os.environ,
        "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1",
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    processes = []

    def start(*args: str, name: str) -> None:
        log = (folder / f"{name}.log").open("w")
        processes.append(
            subprocess.Popen(
                [*DASK, *args],
                cwd=folder,
                env=environment,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        )

    try:
        start(
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",  # a free port, written to the scheduler file
            "--no-dashboard",
            "--scheduler-file",
            str(scheduler_file),
            "--idle-timeout",
            "600",  # gone by itself should this module's finalizer never run
            name="scheduler",
        )
        deadline = time.monotonic() + STARTUP
        while not scheduler_file.exists():
            assert processes[0].poll() is None, (folder / "scheduler.log").read_text()
            assert time.monotonic() < deadline, "the scheduler did not start"
            time.sleep(0.1)
        time.sleep(0.2)  # the file is written in one go, but let it land
        address = json.loads(scheduler_file.read_text())["address"]
        for number in range(2):
            start(
                "worker",
                address,
                "--nthreads",
                "1",
                "--nworkers",
                "1",
                "--host",
                "127.0.0.1",
                "--no-dashboard",
                "--death-timeout",
                "60",
                "--name",
                f"worker-{number}",
                name=f"worker-{number}",
            )
        with Client(address, timeout=STARTUP, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=STARTUP)
        yield address
    finally:
        for process in reversed(processes):
            _stop(process)


def _small_sweep():
    """Three scenarios in every engine at two steps, short: 24 runs, some unsupported."""
    # MuJoCo's contact of the bounce needs a fine step (bounce.check_run says why).
    dts = {"pendulum": (0.002, 0.001), "bounce": (5e-4, 2.5e-4), "oscillator": (0.002, 0.001)}
    return [
        make_spec(scenario, engine, dt=dt, duration=1.0)
        for scenario, steps in dts.items()
        for engine in ("mujoco", "bullet", "pymunk", "textbook")
        for dt in steps
    ]


def _keeps(spec) -> bool:
    return spec.engine in ("mujoco", "textbook")  # some runs keep their channels, some not


def _stored(store: ResultsStore, sweep: str) -> dict:
    """Each stored run of ``sweep`` as JSON without its wall time, and its channels."""
    stored = {}
    for run in store.runs(sweep=sweep):
        record = run.record.to_json()
        del record["wall_time"]  # the one field that is measured, not computed
        key = (record["scenario"], record["engine"], record["dt"])
        stored[key] = (record, store.trajectory(run.id))
    return stored


def test_a_dask_sweep_stores_what_the_local_pool_stores(scheduler, tmp_path):
    specs = _small_sweep()
    with ResultsStore(tmp_path / "r.sqlite") as store:
        run_sweep(specs, store=store, sweep="local", jobs=2, keep_trajectory=_keeps)
        with DaskExecutor(scheduler) as cluster:
            assert cluster.allowed_failures == 1
            run_sweep(specs, store=store, sweep="dask", keep_trajectory=_keeps, executor=cluster)
        local, dask = _stored(store, "local"), _stored(store, "dask")
    assert len(local) == len(specs)
    assert dask.keys() == local.keys()
    statuses = {record["status"] for record, _ in local.values()}
    assert OK in statuses and "unsupported" in statuses  # textbook cannot bounce
    for key, (record, channels) in local.items():
        dask_record, dask_channels = dask[key]
        assert dask_record == record, key  # every observable, status and message, exactly
        kept = key[1] in ("mujoco", "textbook") and record["status"] != "unsupported"
        assert (channels is not None) == kept
        if channels is not None:
            assert dask_channels.channels == channels.channels
            np.testing.assert_array_equal(dask_channels.times, channels.times)
            np.testing.assert_array_equal(dask_channels.values, channels.values)  # NaN = NaN


def segfault_on_coarse_dt(attempts: str, spec, *, keep_trajectory=False):
    """Execute ``spec``, but where dt >= 0.02 note the attempt in ``attempts`` and die of a
    real segmentation fault (tests only)."""
    if spec.dt >= 0.02:
        with open(attempts, "a") as file:
            file.write(f"{os.getpid()}\n")
        faulthandler.disable()  # a traceback dump on SIGSEGV is noise here
        ctypes.string_at(0)  # reads address 0: SIGSEGV in this worker process
    return execute(spec, keep_trajectory=keep_trajectory)


def test_a_dying_worker_costs_only_its_run_retried_once(scheduler, tmp_path):
    dts = (0.01, 0.02, 0.005, 0.0025, 0.002)  # 0.02 kills every worker that runs it
    specs = [make_spec("pendulum", "textbook", dt=dt, duration=2) for dt in dts]
    attempts = tmp_path / "attempts"
    crashing = functools.partial(segfault_on_coarse_dt, str(attempts))
    with ResultsStore(tmp_path / "r.sqlite") as store, DaskExecutor(scheduler) as cluster:
        records = run_sweep(specs, store=store, sweep="s", execute=crashing, executor=cluster)
        stored = {run.record.spec.dt: run.record for run in store.runs(sweep="s")}
    assert [r.status for r in records] == [OK, CRASHED, OK, OK, OK]
    assert {dt: r.status for dt, r in stored.items()} == {r.spec.dt: r.status for r in records}
    pids = attempts.read_text().split()
    assert len(pids) == 2 and pids[0] != pids[1]  # tried, retried once in another process
    crashed = stored[0.02]
    assert "died, on each of its 2 tries" in crashed.message
    assert all(c.measured is None for c in crashed.observables.values())
    with Client(scheduler, timeout=STARTUP, set_as_default=False) as client:
        client.wait_for_workers(2, timeout=STARTUP)  # the nannies restart both workers


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _mechval(*args: str, capsys, monkeypatch, scheduler: str | None = None):
    """``mechval ARGS`` in this process (as the console script calls it), with
    MECHVAL_SCHEDULER set to ``scheduler`` or unset; its exit status, stdout and stderr."""
    if scheduler is None:
        monkeypatch.delenv("MECHVAL_SCHEDULER", raising=False)
    else:
        monkeypatch.setenv("MECHVAL_SCHEDULER", scheduler)
    capsys.readouterr()
    status = main(list(args))
    out, err = capsys.readouterr()
    return status, out, err


RUN = ["run", "--scenario", "pendulum", "--engine", "textbook", "--duration", "2", "--dt"]


def test_the_command_runs_on_the_cluster_given_by_flag_or_environment(
    scheduler, tmp_path, capsys, monkeypatch
):
    db = str(tmp_path / "r.sqlite")
    flags = ["--executor", "dask", "--db", db]
    status, out, err = _mechval(
        *RUN, "0.01", "0.005", *flags, "--scheduler", scheduler, "--format", "json",
        capsys=capsys, monkeypatch=monkeypatch,
    )  # fmt: skip
    assert status == 0, err
    assert [r["status"] for r in json.loads(out)] == [OK, OK]
    assert "allowed-failures" not in err  # this scheduler retries once: no note
    status, out, err = _mechval(
        *RUN, "0.01", *flags, "--sweep", "env", capsys=capsys, monkeypatch=monkeypatch,
        scheduler=scheduler,
    )  # fmt: skip
    assert status == 0, err
    with ResultsStore(db) as store:
        assert [run.record.status for run in store.runs(sweep="env")] == [OK]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--executor", "dask"], "--executor dask needs the scheduler's address"),
        (["--scheduler", "tcp://127.0.0.1:8786"], "--scheduler 'tcp://127.0.0.1:8786' is for"),
        (
            ["--executor", "local", "--scheduler", "tcp://127.0.0.1:8786"],
            "and the executor is local",
        ),
        (["--executor", "dask", "--scheduler", " "], "needs the scheduler's address"),
    ],
    ids=["dask-without-scheduler", "scheduler-without-dask", "scheduler-with-local", "blank"],
)
@pytest.mark.parametrize("command", ["run", "report"])
def test_executor_flags_that_disagree_are_refused(
    command, args, message, tmp_path, capsys, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    status, _, err = _mechval(command, *args, capsys=capsys, monkeypatch=monkeypatch)
    assert status == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []  # no results file, no report folder


def test_an_unreachable_scheduler_is_refused_within_seconds_before_any_run(
    tmp_path, capsys, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    address = f"tcp://127.0.0.1:{_free_port()}"  # nothing listens there
    started = time.monotonic()
    status, _, err = _mechval(
        *RUN, "0.01", "--executor", "dask", "--scheduler", address,
        capsys=capsys, monkeypatch=monkeypatch,
    )  # fmt: skip
    elapsed = time.monotonic() - started
    print(f"unreachable scheduler refused in {elapsed:.1f} s")
    assert status == 2
    assert f"no Dask scheduler answers at '{address}' within {CONNECT_TIMEOUT:g} s" in err
    assert elapsed < 2 * CONNECT_TIMEOUT  # measured: the timeout and a few ms
    assert list(tmp_path.iterdir()) == []  # no results file, no run


def test_ctrl_c_stops_a_dask_sweep_keeping_its_runs_and_it_resumes(scheduler, tmp_path):
    from tests.test_reliability import N_RUNS, _check_store, _run_command, _start_and_signal

    db = tmp_path / "stopped.sqlite"
    dask = ["--executor", "dask", "--scheduler", scheduler]
    process, stderr, latency, _ = _start_and_signal(
        _run_command(db, *dask), db, signal.SIGINT, group=True
    )
    print(f"dask sweep stopped {latency:.2f} s after SIGINT")
    assert process.returncode == 128 + signal.SIGINT, stderr
    line = stderr.strip().splitlines()[-1]
    assert line.startswith("mechval: stopped by SIGINT: kept "), stderr
    kept = int(line.split(" kept ")[1].split()[0])
    assert kept == len(_check_store(db)) and 1 <= kept < N_RUNS
    # The grace (0.5 s) and the interpreter's exit; the local pool's bound (test_reliability).
    assert latency < 5.0
    sweep = line.split("(sweep ")[1].split(")")[0]
    resumed = subprocess.run(
        _run_command(db, *dask, "--sweep", sweep), capture_output=True, text=True, timeout=300
    )
    assert resumed.returncode == 0, resumed.stderr
    assert f"{kept} of {N_RUNS} runs already stored, running the other" in resumed.stderr
    runs = _check_store(db)  # every run whole and stored once
    assert len(runs) == N_RUNS and {run.sweep for run in runs} == {sweep}


@pytest.mark.parametrize("address", ["nonsense", "foo://host:8786", "host:port"])
def test_a_malformed_scheduler_address_is_refused_naming_it(address, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, _, err = _mechval(
        *RUN, "0.01", "--executor", "dask", "--scheduler", address,
        capsys=capsys, monkeypatch=monkeypatch,
    )  # fmt: skip
    assert status == 2
    assert f"--scheduler: {address!r} is not a Dask scheduler's address" in err
    assert list(tmp_path.iterdir()) == []


def test_drawing_a_stored_sweep_refuses_the_dask_executor(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, _, err = _mechval(
        "report", "--sweep", "s", "--executor", "dask", "--scheduler", "tcp://127.0.0.1:8786",
        capsys=capsys, monkeypatch=monkeypatch,
    )  # fmt: skip
    assert status == 2
    assert "--executor dask runs a new report's runs; a stored --sweep is drawn here" in err
    assert list(tmp_path.iterdir()) == []


def test_a_scheduler_without_workers_is_refused_naming_it():
    from distributed import LocalCluster

    from mechval.cluster import ClusterError

    # A real scheduler, in this process, with no worker at all.
    with LocalCluster(
        n_workers=0, processes=False, protocol="tcp", host="127.0.0.1", dashboard_address=":0"
    ) as empty:
        address = empty.scheduler_address
        with pytest.raises(ClusterError, match="has no workers after 0.5 s") as refused:
            DaskExecutor(address, timeout=0.5)
    assert repr(address) in str(refused.value)
