"""Running a study: the missing samples, cut into chunks, committed as they finish; a rerun resumes.

:func:`run_sweep` checks the output directory, works out which samples are
missing (from the committed parts), cuts them into chunks, and runs one task
per chunk with :func:`auvsim.sweep.sampling.run_samples` on the engine of
:func:`auvsim.sweep.engine.open_engine` (in this process, a local Dask
cluster, or an existing one).

Every finished chunk is committed as a part file in the driver (so workers
need no access to the output directory) and the parts are assembled at the
end.  Rows do not depend on the engine, the worker count or the chunk size.
Dask retries a task whose worker was lost; a chunk that still fails leaves
its samples missing, the others are kept, and :class:`IncompleteSweep` says
to rerun.  So does a cluster left without workers for ``worker_timeout``
seconds while chunks wait.

Nothing is sized by N up front: the committed samples are read as runs of
consecutive indices (:func:`auvsim.sweep.store.scan_parts`), the missing
ones are cut into chunks lazily (:func:`missing_chunks`), and at most
:data:`~auvsim.sweep.engine.IN_FLIGHT_PER_WORKER` tasks per worker thread are
submitted at a time.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from auvsim.core.errors import ConfigError
from auvsim.sweep.engine import (
    CONNECT_TIMEOUT,
    MAX_WORKERS_PER_CPU,
    TASK_RETRIES,
    _ClusterGone,
    default_workers,
    open_engine,
)
from auvsim.sweep.sampling import run_samples
from auvsim.sweep.spec import Study
from auvsim.sweep.store import (
    FIGURE_FILE,
    PARTS_DIR,
    PATHS_FILE,
    REJECTED_SUFFIX,
    SAMPLES_FILE,
    SUMMARY_FILE,
    assemble,
    check_directory,
    commit_part,
    prepare_directory,
    scan_parts,
    write_bytes,
)

__all__ = [
    "SweepOutcome",
    "IncompleteSweep",
    "SweepWarning",
    "run_sweep",
    "plan_chunks",
    "missing_chunks",
    "default_chunk_size",
    "MAX_CHUNK_SIZE",
]

#: Largest default chunk [samples].
MAX_DEFAULT_CHUNK = 100
#: Largest chunk [samples]: a chunk's rows (about 4 kB each with their paths) are held in memory.
MAX_CHUNK_SIZE = 10_000
#: Chunks per worker aimed at by the default chunk size.
CHUNKS_PER_WORKER = 20


class IncompleteSweep(RuntimeError):
    """The sweep could not finish (chunks failed on every attempt, or no worker was left).

    The samples of the unfinished chunks are missing; the committed ones are
    saved, and rerunning the same sweep computes the rest.
    """


class SweepWarning(UserWarning):
    """Something a sweep set right on its own (a part file set aside); the message says what."""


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
    rejected : tuple of str
        One line for each part file this call set aside (unreadable or of
        another study) and computed again.
    """

    directory: Path
    samples: Any
    paths: Any
    summary: dict
    computed: int
    reused: int
    files: tuple[Path, ...]
    rejected: tuple[str, ...] = ()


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


def missing_chunks(runs: Iterable[tuple[int, int]], samples: int, chunk_size: int) -> Iterator[list[int]]:
    """The indices of ``0 .. samples-1`` outside ``runs``, in ascending chunks of ``chunk_size``, lazily.

    ``runs`` are the committed samples as sorted, disjoint ``[start, stop)``
    pairs (:attr:`auvsim.sweep.store.PartScan.runs`).  The chunks are those of
    :func:`plan_chunks` on the missing indices, but only the chunk being
    handed out is ever held: memory does not grow with ``samples``.
    """
    chunk: list[int] = []
    start = 0
    for lo, hi in itertools.chain(runs, [(samples, samples)]):
        while start < lo:
            take = min(chunk_size - len(chunk), lo - start)
            chunk.extend(range(start, start + take))
            start += take
            if len(chunk) == chunk_size:
                yield chunk
                chunk = []
        start = max(start, hi)
    if chunk:
        yield chunk


def _positive(value: Any, name: str, maximum: int | None = None, why: str = "") -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(f"{name} must be an integer >= 1, got {value!r}", field=name)
    if maximum is not None and value > maximum:
        raise ConfigError(f"{name} must be <= {maximum}{why}, got {value}", field=name)
    return value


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
    worker_timeout: float | None = None,
    warn: Callable[[str], None] | None = None,
) -> SweepOutcome:
    """Run (or finish) ``study`` into the directory ``out``.

    Parameters
    ----------
    study : Study
    out : str or Path
        Output directory (see :mod:`auvsim.sweep.store`); an earlier run of the
        same study there is resumed, a different one is refused unless ``fresh``.
    workers, scheduler, timeout, worker_timeout
        See :func:`~auvsim.sweep.engine.open_engine`.
    chunk_size : int, optional
        Samples per task, at most :data:`MAX_CHUNK_SIZE`; default
        :func:`default_chunk_size`.  It does not change the rows.
    fresh : bool
        Discard an earlier sweep in ``out`` first.
    figures : bool
        Also draw ``sweep.png``.
    progress : callable, optional
        Called as ``progress(done, total)`` with the number of samples saved, once
        before the work starts and after every committed chunk.
    warn : callable, optional
        Called with one line for each part file set aside (unreadable, or of
        another study) before the work starts; by default a :class:`SweepWarning`.

    Returns
    -------
    SweepOutcome

    Raises
    ------
    ConfigError
        Bad options, a refused directory, an unreachable scheduler.
    IncompleteSweep
        When some chunks failed on every attempt, or the cluster had no worker
        for ``worker_timeout`` seconds (rerun to compute the rest).
    KeyboardInterrupt
        Passed on after the running tasks are cancelled; committed chunks stay.
    """
    workers = _positive(workers, "workers", MAX_WORKERS_PER_CPU * default_workers(),
                        f" ({MAX_WORKERS_PER_CPU} per CPU this process may use)")
    chunk_size = _positive(chunk_size, "chunk_size", MAX_CHUNK_SIZE, " (a chunk's rows are held in memory)")
    directory = check_directory(out, study, fresh=fresh)
    scan = scan_parts(directory, study) if directory.is_dir() and not fresh else None
    done = scan.count if scan is not None else 0
    for line in scan.rejected if scan is not None else ():
        if warn is None:
            warnings.warn(line, SweepWarning, stacklevel=2)
        else:
            warn(line)
    missing = study.samples - done
    failed, first_failure = 0, ""
    with open_engine(workers, scheduler, timeout, worker_timeout) if missing else nullcontext() as engine:
        prepare_directory(directory, study, fresh=fresh)
        saved = done
        if progress is not None:
            progress(saved, study.samples)
        if missing:
            size = chunk_size or default_chunk_size(study.samples, engine.workers)
            chunks = missing_chunks(scan.runs if scan is not None else (), study.samples, size)
            fingerprint = study.fingerprint()
            try:
                for chunk, rows in engine.map(run_samples, study.identity(), chunks):
                    if isinstance(rows, BaseException):
                        failed += 1
                        first_failure = first_failure or (f"samples {chunk[0]}-{chunk[-1]}: "
                                                          f"{type(rows).__name__}: {rows}")
                        continue
                    commit_part(directory, rows, fingerprint=fingerprint)
                    saved += len(rows)
                    if progress is not None:
                        progress(saved, study.samples)
            except _ClusterGone as exc:
                raise IncompleteSweep(f"{exc}; {saved} of {study.samples} samples are saved in {directory}; "
                                      "rerun the same command to compute the rest") from None
    if failed:
        raise IncompleteSweep(f"{failed} chunk(s) failed after {TASK_RETRIES} retries "
                              f"({first_failure}); {saved} of {study.samples} samples are saved in "
                              f"{directory}; rerun the same command to retry the rest")
    return _finish(directory, study, figures, computed=missing, reused=done,
                   rejected=scan.rejected if scan is not None else ())


def _finish(directory: Path, study: Study, figures: bool, *, computed: int, reused: int,
            rejected: tuple[str, ...] = ()) -> SweepOutcome:
    import json

    from auvsim.sweep.report import plot_sweep, summarize

    samples, paths = assemble(directory, study)
    names = [SAMPLES_FILE, PATHS_FILE, SUMMARY_FILE] + ([FIGURE_FILE] if figures else [])
    set_aside = sorted(f"{PARTS_DIR}/{p.name}" for p in (directory / PARTS_DIR).glob(f"*{REJECTED_SUFFIX}*"))
    summary = summarize(samples, study, names, rejected=set_aside)
    write_bytes(directory, SUMMARY_FILE, (json.dumps(summary, indent=2, allow_nan=False) + "\n").encode())
    if figures:
        import io

        from auvsim.io.plotting import save_figure

        buffer = io.BytesIO()
        save_figure(plot_sweep(samples, paths, study), buffer)
        write_bytes(directory, FIGURE_FILE, buffer.getvalue())
    return SweepOutcome(directory, samples, paths, summary, computed, reused,
                        tuple(directory / n for n in names), tuple(rejected))
