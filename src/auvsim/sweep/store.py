"""The output directory of a sweep: identity, committed chunks, assembled results.

Layout of ``DIR``
-----------------
``sweep.json``
    The study's identity (:meth:`Study.identity`) and its fingerprint.  A
    rerun whose fingerprint differs is refused unless ``fresh``.
``parts/part-<first sample>-<count>.parquet``
    One file per finished chunk, with the scalar columns and the path columns
    of its rows, and the study's fingerprint in its Parquet schema metadata
    (key :data:`FINGERPRINT_KEY`).  Each is written under a hidden temporary
    name and moved into place with :func:`os.replace`, so a part is either
    complete or absent: the set of committed samples is read from the parts
    themselves, which is what makes resuming exact whatever the chunk size of
    either run.  :func:`scan_parts` checks every part before a run; one that
    cannot be read, belongs to another study or holds impossible rows is
    renamed ``<name>.rejected`` (never deleted) and its samples are computed
    again.
``samples.parquet``
    One row per sample, sorted by ``sample``, scalar columns only:
    ``sample``, ``seed``, the drawn values, the metrics, ``status``, ``message``.
``paths.parquet``
    ``sample`` and the decimated path of every sample as list columns
    ``t``, ``x``, ``y``, ``position_error`` (float32; empty for error rows).
``summary.json``, ``sweep.png``
    See :mod:`auvsim.sweep.report`.

The sweep's own entries (``sweep.json``, ``parts/``, the part files and the
results) must be real files and folders: a symbolic link among them is
refused, so nothing is ever read or written outside ``DIR`` through one.
``DIR`` itself may be a link.
"""

from __future__ import annotations

import json
import os
import shutil
import uuid
from collections.abc import Iterable, Mapping, Sequence
from contextlib import suppress
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from auvsim.core.errors import ConfigError
from auvsim.io.outdir import unwritable
from auvsim.sweep.sampling import PATH_COLUMNS
from auvsim.sweep.spec import Study

__all__ = [
    "SWEEP_FILE",
    "PARTS_DIR",
    "SAMPLES_FILE",
    "PATHS_FILE",
    "SUMMARY_FILE",
    "FIGURE_FILE",
    "FINGERPRINT_KEY",
    "REJECTED_SUFFIX",
    "PartScan",
    "check_directory",
    "prepare_directory",
    "scan_parts",
    "completed_samples",
    "saved_count",
    "commit_part",
    "assemble",
    "write_bytes",
]

SWEEP_FILE = "sweep.json"
PARTS_DIR = "parts"
SAMPLES_FILE = "samples.parquet"
PATHS_FILE = "paths.parquet"
SUMMARY_FILE = "summary.json"
FIGURE_FILE = "sweep.png"
_OWN_FILES = (SWEEP_FILE, SAMPLES_FILE, PATHS_FILE, SUMMARY_FILE, FIGURE_FILE)
#: Key of the study's fingerprint (:meth:`Study.fingerprint`) in the schema metadata of every part.
FINGERPRINT_KEY = b"auvsim.sweep.fingerprint"
#: Suffix given to a part file that was set aside (it no longer matches ``part-*.parquet``).
REJECTED_SUFFIX = ".rejected"
#: Path columns of a part -> their names in ``paths.parquet``.
_PATH_NAMES = dict(zip(PATH_COLUMNS, ("t", "x", "y", "position_error")))
_INTEGER_COLUMNS = ("sample", "seed")
_TEXT_COLUMNS = ("status", "message")


def _read_record(directory: Path) -> dict[str, Any] | None:
    path = directory / SWEEP_FILE
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{path}: unreadable sweep record ({exc}); pass --fresh to start again",
                          field="out") from None


def check_directory(out: str | Path, study: Study, *, fresh: bool = False) -> Path:
    """Check that ``study`` may run in ``out``; nothing is written.

    Raises
    ------
    ConfigError
        When ``out`` is a file, holds a different sweep, or holds other files
        and no sweep, unless ``fresh`` (which allows replacing a sweep, never
        a file); and, even with ``fresh``, when one of the sweep's own entries
        in ``out`` is a symbolic link or ``parts`` is not a folder.
    """
    directory = Path(out)
    if directory.exists() and not directory.is_dir():
        raise ConfigError(f"output directory {directory} exists and is not a directory", field="out")
    if not directory.is_dir():
        return directory
    _refuse_links(directory)
    if fresh:
        return directory
    record = _read_record(directory)
    if record is None:
        if any(directory.iterdir()):
            raise ConfigError(f"output directory {directory} is not empty and holds no sweep; "
                              "choose another --out or pass --fresh", field="out")
        return directory
    if record.get("fingerprint") != study.fingerprint():
        old = record.get("study", {})
        new = study.identity()
        changed = [k for k in new if old.get(k) != new[k]] or ["identity"]
        raise ConfigError(
            f"output directory {directory} holds a different sweep (changed: {', '.join(changed)}); "
            "rerun with the same settings to resume it, or pass --fresh to discard it", field="out")
    return directory


def _refuse_links(directory: Path) -> None:
    """Refuse a symbolic link, or a ``parts`` that is not a folder, among the sweep's own entries."""
    def refuse(path: Path, what: str) -> ConfigError:
        return ConfigError(f"{path} is {what}; a sweep writes only real files and folders inside {directory}: "
                           "remove it or choose another --out", field="out")

    for name in (*_OWN_FILES, PARTS_DIR):
        if (directory / name).is_symlink():
            raise refuse(directory / name, "a symbolic link")
    parts = directory / PARTS_DIR
    if parts.exists() and not parts.is_dir():
        raise refuse(parts, "not a folder")
    for part in _part_files(directory):
        if part.is_symlink():
            raise refuse(part, "a symbolic link")


def write_bytes(directory: Path, name: str, data: bytes) -> Path:
    """Write ``directory/name`` atomically: a hidden temporary file, fsync, then :func:`os.replace`.

    Readers see the old file or the complete new one, never a partial file;
    a crash leaves at most a ``.<name>.<token>.tmp`` file behind.
    """
    target = directory / name
    tmp = directory / f".{name}.{os.getpid()}.{uuid.uuid4().hex}.tmp"
    try:
        with open(tmp, "xb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    finally:
        with suppress(FileNotFoundError):
            tmp.unlink()
    return target


def prepare_directory(out: str | Path, study: Study, *, fresh: bool = False) -> Path:
    """Create ``out`` for ``study``: discard an earlier sweep when ``fresh``, record the identity.

    Only the sweep's own files are removed; leftover temporary files of an
    interrupted commit are cleaned up.  A folder that cannot be created or
    written raises :class:`~auvsim.core.errors.ConfigError` (field ``out``), worded as
    :func:`auvsim.io.outdir.check_output_dir` words it.
    """
    directory = check_directory(out, study, fresh=fresh)
    try:
        directory.mkdir(parents=True, exist_ok=True)
        if fresh:
            shutil.rmtree(directory / PARTS_DIR, ignore_errors=True)
            for name in _OWN_FILES:
                with suppress(FileNotFoundError):
                    (directory / name).unlink()
        parts = directory / PARTS_DIR
        parts.mkdir(exist_ok=True)
        for stale in parts.glob(".*.tmp"):
            with suppress(FileNotFoundError):
                stale.unlink()
        if _read_record(directory) is None:
            record = {"fingerprint": study.fingerprint(), "study": study.identity()}
            write_bytes(directory, SWEEP_FILE, (json.dumps(record, indent=2) + "\n").encode("utf-8"))
    except OSError as exc:  # /proc/x, a read-only or full disk: as `auvsim simulate` words it
        raise unwritable(out, exc, directory) from None
    return directory


def _part_files(directory: Path) -> list[Path]:
    return sorted((directory / PARTS_DIR).glob("part-*.parquet"))


@dataclass(frozen=True)
class PartScan:
    """What :func:`scan_parts` found in ``parts/``.

    Attributes
    ----------
    runs : tuple of (int, int)
        The committed samples as sorted, disjoint ``[start, stop)`` runs (one per
        stretch of consecutive indices, not one entry per sample).
    count : int
        Number of committed samples (distinct indices).
    rejected : tuple of str
        One line for each part set aside by this scan: its name, why, its new name.
    """

    runs: tuple[tuple[int, int], ...] = ()
    count: int = 0
    rejected: tuple[str, ...] = ()


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def _part_problem(part: Path, study: Study) -> tuple[str | None, np.ndarray]:
    """Why ``part`` cannot be used for ``study`` (None when it can), and its sorted sample indices."""
    import pyarrow.parquet as pq

    none = np.zeros(0, dtype=np.int64)
    try:
        handle = pq.ParquetFile(part)
        fingerprint = (handle.schema_arrow.metadata or {}).get(FINGERPRINT_KEY)
        if fingerprint is None:
            return "carries no study fingerprint (written by another program or an older auvsim)", none
        if fingerprint.decode("ascii", "replace") != study.fingerprint():
            return (f"belongs to another study (fingerprint {fingerprint[:12].decode('ascii', 'replace')}..., "
                    f"this study's is {study.fingerprint()[:12]}...)"), none
        table = handle.read()  # every page: a part that reads here also assembles
    except Exception as exc:  # noqa: BLE001 - ArrowInvalid, OSError...: all mean "not a usable part file"
        return f"is not a readable Parquet file ({_one_line(exc)})", none
    missing = [c for c in ("sample", *_TEXT_COLUMNS, *PATH_COLUMNS) if c not in table.column_names]
    if missing:
        return f"has no column {missing[0]!r}", none
    index = np.asarray(table.column("sample").to_numpy(zero_copy_only=False))
    if index.dtype != np.int64 or index.size == 0:
        return "has a sample column that is not a non-empty int64 column", none
    index = np.sort(index)
    if index[0] < 0 or index[-1] >= study.samples or np.any(np.diff(index) == 0):
        return f"has sample indices that are not distinct values in 0..{study.samples - 1}", none
    return None, index


def _set_aside(part: Path) -> Path:
    """Rename ``part`` to ``<name>.rejected`` (``.rejected.2``... when taken); nothing is deleted."""
    target, k = part.with_name(part.name + REJECTED_SUFFIX), 1
    while target.exists() or target.is_symlink():
        k += 1
        target = part.with_name(f"{part.name}{REJECTED_SUFFIX}.{k}")
    os.rename(part, target)
    return target


def _runs(index: np.ndarray) -> list[tuple[int, int]]:
    """Sorted distinct indices -> ``[start, stop)`` runs of consecutive values."""
    breaks = np.flatnonzero(np.diff(index) != 1)
    starts = index[np.concatenate(([0], breaks + 1))]
    stops = index[np.concatenate((breaks, [index.size - 1]))] + 1
    return list(zip(starts.tolist(), stops.tolist()))


def _merge(runs: list[tuple[int, int]]) -> tuple[tuple[int, int], ...]:
    out: list[tuple[int, int]] = []
    for start, stop in sorted(runs):
        if out and start <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], stop))
        else:
            out.append((start, stop))
    return tuple(out)


def scan_parts(out: str | Path, study: Study) -> PartScan:
    """Check every part file in ``out`` for ``study``; set aside the unusable ones.

    A part is used when it reads completely, carries ``study``'s fingerprint and
    holds distinct sample indices in ``0 .. N-1``.  Any other part file is
    renamed ``<name>.rejected`` (see :func:`_set_aside`) and reported in
    :attr:`PartScan.rejected`, so that its samples count as missing.  Memory
    is one part at a time plus one entry per run of consecutive samples.
    """
    directory = Path(out)
    runs: list[tuple[int, int]] = []
    rejected: list[str] = []
    for part in _part_files(directory):
        problem, index = _part_problem(part, study)
        if problem is None:
            runs.extend(_runs(index))
            continue
        moved = _set_aside(part)
        rejected.append(f"part file {part} {problem}; renamed to {moved.name}, its samples are computed again")
    merged = _merge(runs)
    return PartScan(merged, sum(stop - start for start, stop in merged), tuple(rejected))


def completed_samples(out: str | Path) -> set[int]:
    """Indices of the samples in the part files of ``out`` (empty when there is nothing); nothing is checked.

    This holds one integer per sample: for large sweeps use :func:`saved_count`
    or :func:`scan_parts`.
    """
    import pyarrow.parquet as pq

    done: set[int] = set()
    for part in _part_files(Path(out)):
        done.update(pq.read_table(part, columns=["sample"]).column("sample").to_pylist())
    return done


def saved_count(out: str | Path) -> int:
    """Rows in the part files of ``out``, from their footers (0 when there are none or one is unreadable)."""
    import pyarrow.parquet as pq

    try:
        return sum(pq.read_metadata(part).num_rows for part in _part_files(Path(out)))
    except Exception:  # noqa: BLE001 - only for a message; the next run checks and sets bad parts aside
        return 0


def _column(name: str, values: list[Any]):
    import pyarrow as pa

    if name in PATH_COLUMNS:
        return pa.array([np.asarray(v, dtype=np.float32) for v in values], type=pa.list_(pa.float32()))
    if name in _INTEGER_COLUMNS:
        return pa.array(values, type=pa.int64())
    if name in _TEXT_COLUMNS:
        return pa.array(values, type=pa.string())
    return pa.array(values, type=pa.float64())


def _table(rows: Sequence[Mapping[str, Any]]):
    """A pyarrow table of ``rows`` with fixed column types (int64, float64, string, list<float32>)."""
    import pyarrow as pa

    names = list(dict.fromkeys(k for row in rows for k in row))
    return pa.table({n: _column(n, [row.get(n, np.nan) for row in rows]) for n in names})


def commit_part(out: str | Path, rows: Sequence[Mapping[str, Any]], *, fingerprint: str) -> Path:
    """Write the rows of one finished chunk as a part file of the study ``fingerprint``, atomically."""
    import io

    import pyarrow.parquet as pq

    rows = sorted(rows, key=lambda r: r["sample"])
    buffer = io.BytesIO()
    pq.write_table(_table(rows).replace_schema_metadata({FINGERPRINT_KEY: fingerprint.encode("ascii")}), buffer)
    name = f"part-{rows[0]['sample']:09d}-{len(rows)}.parquet"
    return write_bytes(Path(out) / PARTS_DIR, name, buffer.getvalue())


def _column_order(study: Study, present: Iterable[str]) -> list[str]:
    """``sample``, ``seed``, drawn values, metrics (known order, then others sorted), status, message."""
    known = ["sample", "seed", *study.names, *study.metric_names()]
    present = list(present)
    extra = sorted(c for c in present if c not in known and c not in _TEXT_COLUMNS and c not in PATH_COLUMNS)
    return [c for c in known if c in present] + extra + list(_TEXT_COLUMNS)


def assemble(out: str | Path, study: Study):
    """Join the parts into ``samples.parquet`` and ``paths.parquet``; return both as DataFrames.

    Raises
    ------
    ConfigError
        When the parts do not hold exactly the samples ``0 .. N-1``.
    """
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq

    directory = Path(out)
    tables = []
    for part in _part_files(directory):
        try:
            tables.append(pq.read_table(part))
        except Exception as exc:  # noqa: BLE001 - changed since scan_parts checked it
            raise ConfigError(f"{part}: unreadable part file ({_one_line(exc)}); rerun the same command to "
                              "set it aside and compute its samples again", field="out") from None
    if not tables:
        raise ConfigError(f"{directory}: no committed samples to assemble", field="out")
    table = pa.concat_tables(tables, promote_options="default")
    index = np.asarray(table.column("sample").to_numpy())
    unique, first = np.unique(index, return_index=True)
    if unique.size != study.samples or unique[0] != 0 or unique[-1] != study.samples - 1:
        raise ConfigError(f"{directory}: the parts hold {unique.size} distinct samples, expected "
                          f"{study.samples}", field="out")
    table = table.take(pa.array(first))  # sorted by sample, one row each
    table = table.replace_schema_metadata({FINGERPRINT_KEY: study.fingerprint().encode("ascii")})
    scalars = table.select(_column_order(study, table.column_names))
    paths = table.select(["sample", *PATH_COLUMNS]).rename_columns(["sample", *_PATH_NAMES.values()])
    for name, data in ((SAMPLES_FILE, scalars), (PATHS_FILE, paths)):
        buffer = io.BytesIO()
        pq.write_table(data, buffer)
        write_bytes(directory, name, buffer.getvalue())
    return scalars.to_pandas(), paths.to_pandas()
