"""Running a study: chunks of samples, on Dask or in-process, committed as they finish.

:func:`run_sweep` checks the output directory, works out which samples are
missing (from the committed parts), cuts them into chunks, and runs one task
per chunk with :func:`auvsim.sweep.sampling.run_samples`:

* ``workers=1``: in this process, one chunk after the other (for debugging);
* ``scheduler="tcp://HOST:PORT"``: on that existing Dask cluster;
* otherwise a :class:`distributed.LocalCluster` of ``workers`` single-threaded
  processes (default: one per CPU this process may use).

Every finished chunk is committed as a part file in the driver (so workers
need no access to the output directory) and the parts are assembled at the
end.  Rows do not depend on the engine, the worker count or the chunk size.
Dask retries a task whose worker was lost; a chunk that still fails leaves
its samples missing, the others are kept, and :class:`IncompleteSweep` says
to rerun.
"""

from __future__ import annotations

import logging
import math
import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from .sampling import run_samples
from .spec import Study
from .store import (
    FIGURE_FILE,
    PATHS_FILE,
    SAMPLES_FILE,
    SUMMARY_FILE,
    assemble,
    check_directory,
    commit_part,
    completed_samples,
    prepare_directory,
    write_bytes,
)

__all__ = [
    "SweepOutcome",
    "IncompleteSweep",
    "run_sweep",
    "plan_chunks",
    "default_workers",
    "default_chunk_size",
    "open_engine",
    "CONNECT_TIMEOUT",
    "TASK_RETRIES",
]

#: Seconds to wait for an existing scheduler to answer.
CONNECT_TIMEOUT = 3.0
#: Seconds to wait for an existing scheduler to have at least one worker.
WORKER_TIMEOUT = 30.0
#: Retries of a chunk whose task failed (Dask also reschedules tasks of lost workers).
TASK_RETRIES = 2
#: Largest default chunk [samples].
MAX_DEFAULT_CHUNK = 100
#: Chunks per worker aimed at by the default chunk size.
CHUNKS_PER_WORKER = 20


class IncompleteSweep(RuntimeError):
    """Some chunks failed on every attempt; their samples are missing, the others are saved."""


@dataclass(frozen=True)
class SweepOutcome:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    directory : Path
    samples, paths : pandas.DataFrame
        The contents of ``samples.parquet`` and ``paths.parquet``.
    summary : dict
        The contents of ``summary.json``.
    computed, reused : int
        Samples run by this call, and samples found already committed.
    files : tuple of Path
    """

    directory: Path
    samples: Any
    paths: Any
    summary: dict
    computed: int
    reused: int
    files: tuple[Path, ...]


def default_workers() -> int:
    """CPUs this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def default_chunk_size(samples: int, workers: int) -> int:
    """About :data:`CHUNKS_PER_WORKER` chunks per worker, at most :data:`MAX_DEFAULT_CHUNK` samples each.

    Many small chunks keep the workers equally busy to the end and commit
    often; each costs a task and a part file (a few milliseconds).
    """
    return max(1, min(MAX_DEFAULT_CHUNK, math.ceil(samples / (CHUNKS_PER_WORKER * max(1, workers)))))


def plan_chunks(indices: Sequence[int], chunk_size: int) -> list[list[int]]:
    """Consecutive runs of ``chunk_size`` sample indices (sorted), the last one shorter."""
    ordered = sorted(indices)
    return [ordered[k:k + chunk_size] for k in range(0, len(ordered), chunk_size)]


def _positive(value: Any, name: str) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(f"{name} must be an integer >= 1, got {value!r}", field=name)
    return value


# -- engines ----------------------------------------------------------------------------------------
Results = Iterator[tuple[list[int], Any]]


class InProcessEngine:
    """Runs the chunks here, one after the other; an exception propagates (this is for debugging)."""

    workers = 1

    def map(self, fn: Callable, identity: dict, chunks: list[list[int]]) -> Results:
        for chunk in chunks:
            yield chunk, fn(identity, chunk)


class DaskEngine:
    """Runs one task per chunk on a Dask client and yields them as they finish."""

    def __init__(self, client) -> None:
        self.client = client

    @property
    def workers(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def map(self, fn: Callable, identity: dict, chunks: list[list[int]]) -> Results:
        """Yield ``(chunk, rows)``, or ``(chunk, exception)`` for a chunk that failed every retry."""
        from distributed import as_completed

        futures = {self.client.submit(fn, identity, chunk, retries=TASK_RETRIES, pure=False): chunk
                   for chunk in chunks}
        try:
            for future in as_completed(futures, loop=self.client.loop):
                chunk = futures[future]
                if future.status == "error":
                    yield chunk, future.exception()
                else:
                    yield chunk, future.result()
                future.release()
        finally:
            self.client.cancel([f for f in futures if not f.done()])


def _connect(address: str, timeout: float):
    from distributed import Client

    try:
        client = Client(address, timeout=f"{timeout}s", set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - OSError, ValueError, TimeoutError: all mean "cannot use it"
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: {text}", field="scheduler") from None
    try:
        client.wait_for_workers(1, timeout=WORKER_TIMEOUT)
    except Exception:  # noqa: BLE001 - TimeoutError
        client.close()
        raise ConfigError(f"the Dask scheduler at {address} has no workers (waited {WORKER_TIMEOUT:g} s)",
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
def open_engine(workers: int | None = None, scheduler: str | None = None,
                timeout: float = CONNECT_TIMEOUT) -> Iterator[InProcessEngine | DaskEngine]:
    """The engine for these options, closed (cluster shut down) on exit.

    Parameters
    ----------
    workers : int, optional
        1 runs in-process; more starts a local cluster of that many processes;
        ``None`` means :func:`default_workers`.
    scheduler : str, optional
        Address of an existing Dask scheduler (excludes ``workers``).
    timeout : float
        Seconds to wait for the scheduler to answer.
    """
    if scheduler is not None and workers is not None:
        raise ConfigError("give either workers or scheduler, not both", field="scheduler")
    if scheduler is not None:
        client, cluster = _connect(scheduler, timeout), None
    else:
        n = default_workers() if workers is None else workers
        if n == 1:
            yield InProcessEngine()
            return
        from distributed import Client, LocalCluster

        # No dashboard; the scheduler's HTTP endpoints (health, metrics) on a free port, not 8787.
        # The worker processes are spawned ignoring SIGINT, so that Ctrl-C on a terminal reaches
        # this process only, which then shuts them down cleanly.
        with _sigint_ignored():
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                   scheduler_kwargs={"dashboard_address": ":0"}, silence_logs=logging.CRITICAL)
        client = Client(cluster, set_as_default=False)
    try:
        yield DaskEngine(client)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# -- the driver -------------------------------------------------------------------------------------
def run_sweep(
    study: Study,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    chunk_size: int | None = None,
    fresh: bool = False,
    figures: bool = True,
    progress: Callable[[int, int], None] | None = None,
    timeout: float = CONNECT_TIMEOUT,
) -> SweepOutcome:
    """Run (or finish) ``study`` into the directory ``out``.

    Parameters
    ----------
    study : Study
    out : str or Path
        Output directory (see :mod:`auvsim.sweep.store`); an earlier run of the
        same study there is resumed, a different one is refused unless ``fresh``.
    workers, scheduler, timeout
        See :func:`open_engine`.
    chunk_size : int, optional
        Samples per task; default :func:`default_chunk_size`.  It does not change the rows.
    fresh : bool
        Discard an earlier sweep in ``out`` first.
    figures : bool
        Also draw ``sweep.png``.
    progress : callable, optional
        Called as ``progress(done, total)`` with the number of samples saved, once
        before the work starts and after every committed chunk.

    Returns
    -------
    SweepOutcome

    Raises
    ------
    ConfigError
        Bad options, a refused directory, an unreachable scheduler.
    IncompleteSweep
        When some chunks failed on every attempt (rerun to retry them).
    KeyboardInterrupt
        Passed on after the running tasks are cancelled; committed chunks stay.
    """
    workers, chunk_size = _positive(workers, "workers"), _positive(chunk_size, "chunk_size")
    directory = check_directory(out, study, fresh=fresh)
    done = set() if fresh else completed_samples(directory)
    missing = [i for i in range(study.samples) if i not in done]
    failures: list[str] = []
    with open_engine(workers, scheduler, timeout) if missing else nullcontext() as engine:
        prepare_directory(directory, study, fresh=fresh)
        saved = len(done)
        if progress is not None:
            progress(saved, study.samples)
        if missing:
            size = chunk_size or default_chunk_size(study.samples, engine.workers)
            for chunk, rows in engine.map(run_samples, study.identity(), plan_chunks(missing, size)):
                if isinstance(rows, BaseException):
                    failures.append(f"samples {chunk[0]}-{chunk[-1]}: {type(rows).__name__}: {rows}")
                    continue
                commit_part(directory, rows)
                saved += len(rows)
                if progress is not None:
                    progress(saved, study.samples)
    if failures:
        raise IncompleteSweep(f"{len(failures)} chunk(s) failed after {TASK_RETRIES} retries "
                              f"({failures[0]}); {saved} of {study.samples} samples are saved in "
                              f"{directory}; rerun the same command to retry the rest")
    return _finish(directory, study, figures, computed=len(missing), reused=len(done))


def _finish(directory: Path, study: Study, figures: bool, *, computed: int, reused: int) -> SweepOutcome:
    import json

    from .report import plot_sweep, summarize

    samples, paths = assemble(directory, study)
    names = [SAMPLES_FILE, PATHS_FILE, SUMMARY_FILE] + ([FIGURE_FILE] if figures else [])
    summary = summarize(samples, study, names)
    write_bytes(directory, SUMMARY_FILE, (json.dumps(summary, indent=2, allow_nan=False) + "\n").encode())
    if figures:
        import io

        from ..plotting import save_figure

        buffer = io.BytesIO()
        save_figure(plot_sweep(samples, paths, study), buffer)
        write_bytes(directory, FIGURE_FILE, buffer.getvalue())
    return SweepOutcome(directory, samples, paths, summary, computed, reused,
                        tuple(directory / n for n in names))
