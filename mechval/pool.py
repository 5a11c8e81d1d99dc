"""Worker processes for sweeps that survive the death of one of them.

``concurrent.futures.ProcessPoolExecutor`` breaks entirely when a worker dies
(``BrokenProcessPool``: every pending run is lost). Here each worker runs one task
at a time over its own pipe, so a worker that dies (a segfault inside an engine,
say) costs only the task it held: the parent sees its exit code, reports the task
as crashed and starts a new worker for the remaining tasks.

Workers ignore SIGINT and SIGTERM: a Ctrl-C reaches the whole process group, and
only the parent decides what to keep; it stops them itself. A worker whose parent
died (SIGKILL leaves no chance to stop it) notices within
:data:`ORPHAN_CHECK_INTERVAL` and exits, rather than computing on for nobody.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

ORPHAN_CHECK_INTERVAL = 0.25
"""Seconds between a worker's checks that its parent is still alive."""

STOP_GRACE = 0.5
"""Seconds a stopping sweep waits for the runs in progress (those that finish are kept):
long enough to keep a run that was about to end, short enough to stop within a second.
Both executors stop with it, the local pool (:meth:`WorkerPool.stop`) and the Dask one
(:mod:`mechval.cluster`), so it lives here, below both and :mod:`mechval.sweep`."""


@dataclass(frozen=True)
class Outcome:
    """What became of one task."""

    index: int
    """The task's index in the order given to :meth:`WorkerPool.run`."""
    result: Any = None
    """The function's return value; None if the worker died."""
    exitcode: int | None = None
    """Set if the worker died running it: its exit code, -N for death by signal N."""

    @property
    def crashed(self) -> bool:
        """Whether the worker died before it reported a result."""
        return self.exitcode is not None


class TaskFailed(RuntimeError):
    """The function raised in a worker; the original exception is the ``__cause__``."""


def _exit_when_orphaned(parent: int) -> None:
    """Exit the worker once its parent is gone (the pid it was started from changed)."""
    while True:
        time.sleep(ORPHAN_CHECK_INTERVAL)
        if os.getppid() != parent:
            os._exit(1)  # nobody will read the result; do not linger holding resources


_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}


def _worker(connection: Connection, function: Callable, parent: int) -> None:
    """A worker's life: take a task, run it, send back the result, until told to stop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):  # blocked by the parent while it started us
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)
    threading.Thread(target=_exit_when_orphaned, args=(parent,), daemon=True).start()
    while True:
        try:
            task = connection.recv()
        except (EOFError, OSError):  # the parent closed its end, or died
            return
        if task is None:
            return
        index, args = task
        try:
            result = function(*args)
        except Exception as failure:  # the parent re-raises it, as a serial sweep would
            connection.send((index, False, failure))
        else:
            connection.send((index, True, result))


class _Worker:
    """One worker process, its pipe, and the task it holds (None when idle)."""

    def __init__(self, context, function: Callable):
        self.connection, child = context.Pipe()
        self.process = context.Process(
            target=_worker, args=(child, function, os.getpid()), daemon=True
        )
        # Started with SIGINT and SIGTERM blocked (the mask is inherited), so that a Ctrl-C
        # cannot kill the worker before it has set them to be ignored.
        masked = hasattr(signal, "pthread_sigmask")
        if masked:
            old = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
        try:
            self.process.start()
        finally:
            if masked:
                signal.pthread_sigmask(signal.SIG_SETMASK, old)
        child.close()  # the parent keeps only its end, so that a dead worker reads as EOF
        self.task: int | None = None

    def give(self, index: int, args: tuple) -> bool:
        """Send a task; False if the worker is already gone."""
        try:
            self.connection.send((index, args))
        except (BrokenPipeError, OSError):
            return False
        self.task = index
        return True

    def kill(self) -> None:
        """End the process now (it ignores SIGTERM) and reap it."""
        if self.process.is_alive():
            self.process.kill()
        self.process.join()
        self.connection.close()


class WorkerPool:
    """``jobs`` worker processes running ``function(*args)`` for each task, one at a time.

    Use it as a context manager: leaving it kills and reaps every worker, so that no
    process outlives the pool however it is left (an exception, a signal).

    Args:
        function: a picklable module-level function; it should not raise (an exception
            is re-raised in the parent as :class:`TaskFailed`).
        jobs: number of worker processes.
    """

    def __init__(self, function: Callable, jobs: int):
        self._function = function
        self._jobs = jobs
        self._context = multiprocessing.get_context()
        self._queue: deque[tuple[int, tuple]] = deque()
        self._workers: list[_Worker] = []
        self._submitted = 0

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def busy(self) -> bool:
        """Whether any task is queued or running."""
        return bool(self._queue) or any(w.task is not None for w in self._workers)

    def submit(self, tasks: Iterable[tuple]) -> None:
        """Queue tasks (argument tuples); their outcomes carry their index in this order."""
        for args in tasks:  # numbered across calls, so that indices never repeat
            self._queue.append((self._submitted, args))
            self._submitted += 1
        self._dispatch()

    def outcomes(self, timeout: float | None = None) -> list[Outcome]:
        """Wait (up to ``timeout``) until some task ends; return the outcomes that arrived.

        A worker that died is replaced while tasks remain; the task it held is returned
        with its exit code.
        """
        ready = wait(self._waitables(), timeout)
        done = self._collect(ready)
        self._dispatch()
        return done

    def stop(self, grace: float) -> list[Outcome]:
        """Hand out nothing more; return the results that running tasks deliver within
        ``grace`` seconds, then kill every worker. Unfinished tasks are dropped, and so are
        workers that die meanwhile: their tasks were not run, and a resumed sweep runs them."""
        self._queue.clear()
        done: list[Outcome] = []
        deadline = time.monotonic() + grace
        try:
            while any(w.task is not None for w in self._workers):
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                arrived = self._collect(wait(self._waitables(), left))
                done.extend(outcome for outcome in arrived if not outcome.crashed)
        finally:
            self.close()
        return done

    def close(self) -> None:
        """Kill and reap every worker."""
        workers, self._workers = self._workers, []
        for worker in workers:
            worker.kill()

    def _waitables(self) -> list:
        return [w.connection for w in self._workers] + [w.process.sentinel for w in self._workers]

    def _collect(self, ready: list) -> list[Outcome]:
        done = []
        for worker in list(self._workers):
            died = worker.process.sentinel in ready
            # A worker may have sent its result and died right after: read it first.
            if worker.connection in ready or (died and worker.connection.poll()):
                try:
                    index, succeeded, value = worker.connection.recv()
                except (EOFError, OSError):
                    died = True
                else:
                    worker.task = None
                    if not succeeded:
                        raise TaskFailed(f"task {index} raised {value!r}") from value
                    done.append(Outcome(index, result=value))
            if died or not worker.process.is_alive():
                worker.process.join()
                if worker.task is not None:
                    done.append(Outcome(worker.task, exitcode=worker.process.exitcode))
                worker.task = None
                worker.kill()
                self._workers.remove(worker)
        return done

    def _dispatch(self) -> None:
        """Give queued tasks to idle workers, starting workers up to ``jobs``."""
        for worker in self._workers:
            if worker.task is None and self._queue:
                index, args = self._queue.popleft()
                if not worker.give(index, args):
                    self._queue.appendleft((index, args))  # collected as dead next time
        while self._queue and len(self._workers) < self._jobs:
            worker = _Worker(self._context, self._function)
            self._workers.append(worker)
            index, args = self._queue.popleft()
            if not worker.give(index, args):
                self._queue.appendleft((index, args))
                break
