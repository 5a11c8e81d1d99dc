"""Sweeps on an existing Dask cluster: each run one Dask task, each record stored as it returns.

:class:`DaskExecutor` connects to a running ``dask scheduler`` (checked before any run:
reachable within :data:`CONNECT_TIMEOUT`, with a worker by then, and workers that import this
mechval with the same engine versions) and is handed the same list of runs as the local
pool (:func:`mechval.sweep.run_sweep`); the sweep stores each record the moment it returns.

Runs are handed out in a window no wider than the cluster's worker threads, so a run waits
here, not queued on a worker: a worker that dies then holds only the run it was executing.
Dask re-runs a task whose worker died until ``distributed.scheduler.allowed-failures`` of
them have died (the scheduler's setting, 3 unless the cluster sets it); then the run is
recorded ``crashed`` with the reason. "Retried once" is ``allowed-failures: 1``, which
mechval cannot set on a cluster it does not own: :attr:`DaskExecutor.allowed_failures`
says what the scheduler does, and ``mechval`` prints it when it is not 1.

A Ctrl-C stops the sweep as with the local pool: runs that finish within
:data:`mechval.pool.STOP_GRACE` are kept, the others are cancelled. Dask cannot interrupt
a task that a worker is executing: it runs to its end there and its result is dropped.
"""

from __future__ import annotations

import dataclasses
import time
from collections import deque
from collections.abc import Callable, Sequence

from mechval.pool import STOP_GRACE, TaskFailed
from mechval.runner import RunRecord, RunSpec, crashed_record

CONNECT_TIMEOUT = 5.0
"""Seconds to reach the scheduler, and then for it to have a worker, before the address is
refused: a scheduler on a local network answers in milliseconds, and a worker restarted by
its nanny is back in a second or two."""

STOP_POLL = 0.05
"""Seconds between checks, while stopping, for runs that finished within the grace."""


class ClusterError(ValueError):
    """The cluster cannot run the sweep (unreachable, no workers, workers without mechval);
    raised before any run, the message names the address."""


def _engine_versions() -> dict[str, str]:
    """This process's mechval and engine versions (run on each worker by the check)."""
    import mechval
    from mechval.engines import ENGINES

    return {"mechval": mechval.__version__} | {n: e.version() for n, e in ENGINES.items()}


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


class DaskExecutor:
    """A connection to a Dask scheduler that runs a sweep's runs as tasks.

    Use it as a context manager (leaving it closes the connection and releases every task
    mechval submitted).

    Args:
        address: the scheduler's address, ``tcp://HOST:PORT`` (``HOST:PORT`` also works).
        timeout: seconds to wait for the scheduler to answer.

    Raises:
        ClusterError: distributed is not installed, the scheduler does not answer in
            ``timeout``, it has no workers, or a worker cannot import mechval or has other
            engine versions than this process (its records would not resume a sweep).
    """

    def __init__(self, address: str, *, timeout: float = CONNECT_TIMEOUT):
        try:
            from distributed import Client
            from distributed.comm.addressing import get_address_host_port, normalize_address
        except ImportError:
            raise ClusterError(
                "--executor dask needs the distributed package: "
                "python -m pip install 'mechval[dask]'"
            ) from None
        self.address = address
        self.timeout = timeout
        try:  # checked first: a Client refused an address lingers 10 s at the exit
            get_address_host_port(normalize_address(address))
        except (ValueError, TypeError) as problem:
            raise ClusterError(
                f"{address!r} is not a Dask scheduler's address, such as tcp://HOST:8786 "
                f"({_one_line(problem)})"
            ) from None
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError, TypeError) as problem:
            raise ClusterError(
                f"no Dask scheduler answers at {address!r} within {timeout:g} s "
                f"({type(problem).__name__}: {_one_line(problem)})"
            ) from None
        try:
            self._check_workers()
            self.allowed_failures = self._allowed_failures()
            """Worker deaths a task survives on this scheduler (a run is tried this many
            times plus one); None if the scheduler does not say."""
        except BaseException:
            self.close()
            raise

    def __enter__(self) -> DaskExecutor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Close the connection; the scheduler forgets the tasks mechval submitted."""
        self.client.close()

    def _check_workers(self) -> None:
        try:  # a worker that is starting, or restarting after a death, gets a moment
            self.client.wait_for_workers(1, timeout=self.timeout)
        except TimeoutError:
            raise ClusterError(
                f"the Dask scheduler at {self.address!r} has no workers after "
                f"{self.timeout:g} s (start some with `dask worker {self.address} --nthreads 1`)"
            ) from None
        here = _engine_versions()
        try:
            theirs = self.client.run(_engine_versions)
        except Exception as problem:  # a worker that cannot unpickle mechval's function
            raise ClusterError(
                f"a worker of the Dask scheduler at {self.address!r} cannot run mechval "
                f"({type(problem).__name__}: {_one_line(problem)}); install mechval and "
                "the engines on every worker"
            ) from None
        for worker, versions in theirs.items():
            if versions != here:
                different = ", ".join(
                    f"{name} {versions.get(name)} (here {version})"
                    for name, version in here.items()
                    if versions.get(name) != version
                )
                raise ClusterError(
                    f"worker {worker} of the Dask scheduler at {self.address!r} has "
                    f"other versions: {different}; install the same on every worker"
                )

    def _allowed_failures(self) -> int | None:
        # Defined here, so that it is pickled by value: the scheduler need not have mechval.
        def allowed(dask_scheduler) -> int:
            return dask_scheduler.allowed_failures

        try:
            return int(self.client.run_on_scheduler(allowed))
        except Exception:  # a scheduler that refuses to run functions sent to it
            return None

    def run(
        self,
        specs: Sequence[RunSpec],
        todo: Sequence[int],
        keep: Callable[[RunSpec], bool],
        task: Callable[[RunSpec, bool], RunRecord],
        finished: Callable[[int, RunRecord], None],
    ) -> None:
        """Run ``specs[todo]`` (in that order) as tasks, handing each record to ``finished``
        as it returns; ``task(spec, keep)`` is what a worker executes (picklable).

        Raises:
            mechval.pool.TaskFailed: a task raised (``execute`` does not: it records errors).
            ClusterError: the scheduler cancelled runs that mechval did not (it restarted or
                the connection was lost); the runs stored so far are kept.
        """
        from distributed import as_completed

        waiting = deque(todo)
        running: dict = {}  # future -> index in specs
        arrived = as_completed(loop=self.client.loop)

        def hand_out() -> None:
            # No more in flight than the cluster has threads: none waits queued on a worker,
            # where a death of that worker would count against it too.
            threads = max(1, sum(self.client.nthreads().values()))
            while waiting and len(running) < threads:
                index = waiting.popleft()
                spec = specs[index]
                future = self.client.submit(task, spec, keep(spec), pure=False)
                running[future] = index
                arrived.add(future)

        try:
            hand_out()
            for future in arrived:
                index = running.pop(future)
                finished(index, self._record_of(future, specs[index]))
                hand_out()
        except KeyboardInterrupt:
            waiting.clear()
            self._keep_within_grace(running, specs, finished)
            raise
        finally:
            self.client.cancel(list(running))

    def _keep_within_grace(self, running: dict, specs, finished) -> None:
        """Hand to ``finished`` the runs that end within the sweep's stop grace."""
        deadline = time.monotonic() + STOP_GRACE
        while running and time.monotonic() < deadline:
            for future in [f for f in running if f.status == "finished"]:
                finished(running.pop(future), future.result())
            time.sleep(STOP_POLL)

    def _record_of(self, future, spec: RunSpec) -> RunRecord:
        """The record a finished future carries, or ``crashed`` if its workers died."""
        from distributed import KilledWorker

        if future.status == "finished":
            return future.result()
        if future.cancelled():
            raise ClusterError(
                f"the Dask scheduler at {self.address!r} dropped a run mechval did not "
                "cancel (it restarted, or the connection was lost); rerun with the same "
                "--sweep to run the others"
            )
        failure = future.exception()
        if isinstance(failure, KilledWorker):
            tries = failure.allowed_failures + 1
            return dataclasses.replace(
                crashed_record(spec, None),
                message=(
                    f"the Dask worker process running it died, on each of its {tries} tries "
                    f"(the scheduler allows {failure.allowed_failures} worker deaths per "
                    f"task); last on worker {failure.last_worker.address}: its log names "
                    "the signal"
                ),
            )
        raise TaskFailed(f"run {spec} raised {failure!r} on a Dask worker") from failure
