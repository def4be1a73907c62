"""The engines that run a sweep's chunks: in this process, on a local Dask cluster, or on an existing one.

:func:`open_engine` gives the engine for the options:

* ``workers=1``: in this process, one chunk after the other (for debugging);
* ``scheduler="tcp://HOST:PORT"``: on that existing Dask cluster;
* otherwise a :class:`distributed.LocalCluster` of ``workers`` single-threaded
  processes (default: one per CPU this process may use).

An engine's ``map(fn, identity, chunks)`` yields each chunk with its rows, or
with the exception of a chunk that failed on every attempt, as the tasks
finish.  Dask retries a task whose worker was lost; the Dask engine takes
chunks from the iterator lazily (at most :data:`IN_FLIGHT_PER_WORKER` tasks per
worker thread at a time), and gives up when the cluster is left without
workers for ``worker_timeout`` seconds while chunks wait.

The local cluster binds every socket (scheduler, nannies, workers and the
scheduler's HTTP endpoints) to 127.0.0.1 and serves no dashboard.
"""

from __future__ import annotations

import itertools
import logging
import math
import os
import queue
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager, suppress
from typing import Any

from auvsim.core.errors import ConfigError, ConfigTypeError

__all__ = [
    "open_engine",
    "InProcessEngine",
    "DaskEngine",
    "default_workers",
    "CONNECT_TIMEOUT",
    "WORKER_TIMEOUT",
    "TASK_RETRIES",
    "MAX_WORKERS_PER_CPU",
    "IN_FLIGHT_PER_WORKER",
    "SHUTDOWN_TIMEOUT",
    "LOOPBACK",
]

#: Seconds to wait for an existing scheduler to answer.
CONNECT_TIMEOUT = 3.0
#: Seconds a cluster may have no worker, at start-up or while chunks wait, before the sweep gives up.
WORKER_TIMEOUT = 30.0
#: Retries of a chunk whose task failed (Dask also reschedules tasks of lost workers).
TASK_RETRIES = 2
#: Largest local cluster, in worker processes per CPU this process may use.
MAX_WORKERS_PER_CPU = 4
#: Tasks submitted ahead per worker thread (more are submitted as chunks finish).
IN_FLIGHT_PER_WORKER = 4
#: Seconds a local cluster's worker process may take to stop after the cluster closed, before it is killed.
SHUTDOWN_TIMEOUT = 5.0
#: The only address the local cluster listens on.
LOOPBACK = "127.0.0.1"


class _ClusterGone(RuntimeError):
    """The cluster had no worker for ``worker_timeout`` seconds, or the scheduler was lost, while chunks waited."""


def default_workers() -> int:
    """CPUs this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


# -- engines ----------------------------------------------------------------------------------------
Results = Iterator[tuple[list[int], Any]]


class InProcessEngine:
    """Runs the chunks here, one after the other; an exception propagates (this is for debugging)."""

    workers = 1

    def map(self, fn: Callable, identity: dict, chunks: Iterable[list[int]]) -> Results:
        for chunk in chunks:
            yield chunk, fn(identity, chunk)


class DaskEngine:
    """Runs one task per chunk on a Dask client and yields them as they finish.

    Parameters
    ----------
    client : distributed.Client
    worker_timeout : float
        Seconds the cluster may have no worker while chunks wait (or a result
        is being fetched); then :meth:`map` stops with ``_ClusterGone``, as it
        does when the client loses its scheduler.
    """

    def __init__(self, client, worker_timeout: float = WORKER_TIMEOUT) -> None:
        self.client = client
        self.worker_timeout = float(worker_timeout)
        self.poll = min(1.0, self.worker_timeout / 4)  # seconds between two looks at the cluster while waiting
        self.address = client.scheduler.address

    @property
    def workers(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def _gone(self) -> bool:
        return self.client.status in ("closing", "closed")

    def _idle(self, since: float | None) -> float | None:
        """When the cluster was first seen without a worker (None while it has some); raise past the timeout."""
        if self._gone():
            raise _ClusterGone(f"lost the connection to the Dask scheduler at {self.address}")
        try:
            has_workers = bool(self.client.nthreads())
        except Exception:  # noqa: BLE001 - the scheduler does not answer: no worker can be reached either
            has_workers = False
        if has_workers:
            return None
        now = time.monotonic()
        if since is not None and now - since >= self.worker_timeout:
            raise _ClusterGone(f"the Dask scheduler at {self.address} has had no workers for "
                               f"{self.worker_timeout:g} s")
        return now if since is None else since

    def _outcome(self, future) -> Any:
        """The rows of a finished task, or the exception of a failed one, fetched without waiting forever.

        A result can be lost with its worker after the task finished; Dask then
        computes it again, which needs a worker.
        """
        idle_since = None
        while True:
            if future.status == "error":
                return future.exception()
            if future.status == "cancelled":
                if self._gone():
                    raise _ClusterGone(f"lost the connection to the Dask scheduler at {self.address}")
                return RuntimeError("the task was cancelled by the Dask scheduler")
            try:
                return future.result(timeout=self.poll)
            except TimeoutError:
                idle_since = self._idle(idle_since)
            except Exception:  # noqa: BLE001 - the task failed, or was cancelled: status says which
                if future.status not in ("error", "cancelled"):
                    raise

    def map(self, fn: Callable, identity: dict, chunks: Iterable[list[int]]) -> Results:
        """Yield ``(chunk, rows)``, or ``(chunk, exception)`` for a chunk that failed every retry.

        At most :data:`IN_FLIGHT_PER_WORKER` tasks per worker thread are
        pending at a time; ``chunks`` is consumed as they finish.
        """
        finished: queue.Queue = queue.Queue()  # filled by the futures' done callbacks (another thread)
        pending: dict[Any, list[int]] = {}
        chunks = iter(chunks)
        threads = [self.workers, time.monotonic()]  # worker threads, and when they were counted

        def room() -> int:
            """Tasks to submit now: the cluster's size is counted again at most once a second."""
            if time.monotonic() - threads[1] > 1.0:
                with suppress(Exception):  # keep the last count if the scheduler does not answer
                    threads[0] = self.workers
                threads[1] = time.monotonic()
            return IN_FLIGHT_PER_WORKER * threads[0] - len(pending)

        def submit(count: int) -> None:
            if self._gone():
                raise _ClusterGone(f"lost the connection to the Dask scheduler at {self.address}")
            for chunk in itertools.islice(chunks, max(0, count)):
                future = self.client.submit(fn, identity, chunk, retries=TASK_RETRIES, pure=False)
                pending[future] = chunk
                future.add_done_callback(finished.put)

        try:
            submit(room())
            idle_since = None
            while pending:
                try:
                    future = finished.get(timeout=self.poll)
                except queue.Empty:
                    idle_since = self._idle(idle_since)
                    continue
                idle_since = None
                outcome = self._outcome(future)
                chunk = pending.pop(future)
                future.release()
                yield chunk, outcome
                submit(room())
        finally:
            if pending and not self._gone():
                with suppress(Exception):  # the connection may drop meanwhile; the tasks die with it
                    self.client.cancel(list(pending))


def _check_address(address: str) -> None:
    """Refuse an address Dask cannot parse before a Client is built for it.

    (A Client whose constructor fails on a malformed address prints a
    traceback from its ``__del__`` and waits for seconds on exit.)
    """
    from distributed.comm import get_address_host_port

    if not isinstance(address, str):
        raise ConfigTypeError(f"scheduler must be an address string like tcp://HOST:8786, got {address!r}",
                              field="scheduler")
    try:
        get_address_host_port(address)
    except Exception as exc:  # noqa: BLE001 - ValueError and friends: Dask cannot use the address
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: {_one_line(exc)} "
                          "(expected tcp://HOST:PORT)", field="scheduler") from None
    if address.startswith("tls://"):
        from distributed.security import Security

        if Security().get_connection_args("client").get("ssl_context") is None:
            raise ConfigError(f"cannot reach the Dask scheduler at {address}: tls:// needs Dask's TLS "
                              "settings (distributed.comm.tls in the Dask configuration)", field="scheduler")


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _connect(address: str, timeout: float, worker_timeout: float):
    from distributed import Client

    _check_address(address)
    try:
        client = Client(address, timeout=f"{timeout}s", set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - OSError, ValueError, TimeoutError: all mean "cannot use it"
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: {_one_line(exc)}",
                          field="scheduler") from None
    try:
        client.wait_for_workers(1, timeout=worker_timeout)
    except Exception:  # noqa: BLE001 - TimeoutError
        client.close()
        raise ConfigError(f"the Dask scheduler at {address} has no workers (waited {worker_timeout:g} s)",
                          field="scheduler") from None
    return client


@contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Ignore SIGINT in the block (child processes started in it inherit that); main thread only."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextmanager
def _quiet_logs(names: Sequence[str] = ("distributed", "distributed.client", "asyncio")) -> Iterator[None]:
    """Only CRITICAL records from these loggers in the block: the sweep reports faults itself.

    (A lost worker or scheduler otherwise prints Dask's own warnings and, from
    an abandoned fetch of a lost result, asyncio's "Task exception was never
    retrieved" traceback.)
    """
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


@contextmanager
def open_engine(workers: int | None = None, scheduler: str | None = None,
                timeout: float = CONNECT_TIMEOUT,
                worker_timeout: float | None = None) -> Iterator[InProcessEngine | DaskEngine]:
    """The engine for these options, closed (cluster shut down) on exit.

    Parameters
    ----------
    workers : int, optional
        1 runs in-process; more starts a local cluster of that many processes
        (at most :data:`MAX_WORKERS_PER_CPU` per CPU), listening on 127.0.0.1
        only; ``None`` means :func:`default_workers`.
    scheduler : str, optional
        Address of an existing Dask scheduler (excludes ``workers``).
    timeout : float
        Seconds to wait for the scheduler to answer.
    worker_timeout : float, optional
        Seconds the cluster may have no worker, at start-up or while chunks
        wait (default :data:`WORKER_TIMEOUT`).
    """
    if scheduler is not None and workers is not None:
        raise ConfigError("give either workers or scheduler, not both", field="scheduler")
    worker_timeout = WORKER_TIMEOUT if worker_timeout is None else worker_timeout
    if isinstance(worker_timeout, bool) or not isinstance(worker_timeout, (int, float)) \
            or not 0 < worker_timeout < math.inf:
        raise ConfigError(f"worker_timeout must be a positive number of seconds, got {worker_timeout!r}",
                          field="worker_timeout")
    n = default_workers() if workers is None else workers
    if scheduler is None and n == 1:
        yield InProcessEngine()
        return
    with _quiet_logs(), _dask_engine(n, scheduler, timeout, worker_timeout) as engine:
        yield engine


@contextmanager
def _dask_engine(n: int, scheduler: str | None, timeout: float, worker_timeout: float) -> Iterator[DaskEngine]:
    if scheduler is not None:
        client, cluster = _connect(scheduler, timeout, worker_timeout), None
    else:
        from distributed import Client, LocalCluster

        # Every socket on loopback: the scheduler, the nannies and workers (host), and the scheduler's
        # HTTP endpoints (health, metrics), which it serves even without a dashboard, on a free port.
        # The worker processes are spawned ignoring SIGINT, so that Ctrl-C on a terminal reaches
        # this process only, which then shuts them down cleanly.
        with _sigint_ignored():
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host=LOOPBACK,
                                   dashboard_address=None, worker_dashboard_address=None,
                                   scheduler_kwargs={"dashboard_address": f"{LOOPBACK}:0"},
                                   silence_logs=logging.CRITICAL)
        client = Client(cluster, set_as_default=False)
    try:
        yield DaskEngine(client, worker_timeout)
    finally:
        processes = _worker_processes(cluster)
        try:
            client.close()
            if cluster is not None:
                cluster.close()
        finally:
            _reap(processes)


def _worker_processes(cluster) -> list:
    """The worker processes of a local cluster (none for a remote scheduler), as they are now."""
    import psutil  # a dependency of distributed

    processes = []
    for nanny in getattr(cluster, "workers", {}).values():
        pid = getattr(getattr(nanny, "process", None), "pid", None)
        if pid is not None:
            with suppress(psutil.Error):
                processes.append(psutil.Process(pid))
    return processes


def _reap(processes: list, timeout: float = SHUTDOWN_TIMEOUT) -> list:
    """Kill what is left of ``processes`` ``timeout`` seconds after the cluster closed; return those killed.

    A worker busy in a long task (a first compilation of the kernel) can outlive
    the cluster's own shutdown; Python's exit would then wait for it without a
    bound.  Processes that were already gone are skipped.
    """
    import psutil

    _, alive = psutil.wait_procs(processes, timeout=timeout)
    for process in alive:
        with suppress(psutil.Error):
            process.kill()
    psutil.wait_procs(alive, timeout=timeout)
    return alive
