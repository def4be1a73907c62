"""The output directory of a sweep: identity, committed chunks, assembled results.

Layout of ``DIR``
-----------------
``sweep.json``
    The study's identity (:meth:`Study.identity`) and its fingerprint.  A
    rerun whose fingerprint differs is refused unless ``fresh``.
``parts/part-<first sample>-<count>.parquet``
    One file per finished chunk, with the scalar columns and the path columns
    of its rows.  Each is written under a hidden temporary name and moved into
    place with :func:`os.replace`, so a part is either complete or absent:
    the set of committed samples is read from the parts themselves, which is
    what makes resuming exact whatever the chunk size of either run.
``samples.parquet``
    One row per sample, sorted by ``sample``, scalar columns only:
    ``sample``, ``seed``, the drawn values, the metrics, ``status``, ``message``.
``paths.parquet``
    ``sample`` and the decimated path of every sample as list columns
    ``t``, ``x``, ``y``, ``position_error`` (float32; empty for error rows).
``summary.json``, ``sweep.png``
    See :mod:`auvsim.sweep.report`.
"""

from __future__ import annotations

import json
import os
import shutil
import uuid
from collections.abc import Iterable, Mapping, Sequence
from contextlib import suppress
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from .sampling import PATH_COLUMNS, metric_names
from .spec import Study

__all__ = [
    "SWEEP_FILE",
    "PARTS_DIR",
    "SAMPLES_FILE",
    "PATHS_FILE",
    "SUMMARY_FILE",
    "FIGURE_FILE",
    "check_directory",
    "prepare_directory",
    "completed_samples",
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
        a file).
    """
    directory = Path(out)
    if directory.exists() and not directory.is_dir():
        raise ConfigError(f"output directory {directory} exists and is not a directory", field="out")
    if fresh or not directory.is_dir():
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
    interrupted commit are cleaned up.
    """
    directory = check_directory(out, study, fresh=fresh)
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
    return directory


def _part_files(directory: Path) -> list[Path]:
    return sorted((directory / PARTS_DIR).glob("part-*.parquet"))


def completed_samples(out: str | Path) -> set[int]:
    """Indices of the samples committed in ``out`` (empty when there is nothing)."""
    import pyarrow.parquet as pq

    done: set[int] = set()
    for part in _part_files(Path(out)):
        done.update(pq.read_table(part, columns=["sample"]).column("sample").to_pylist())
    return done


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


def commit_part(out: str | Path, rows: Sequence[Mapping[str, Any]]) -> Path:
    """Write the rows of one finished chunk as a part file, atomically."""
    import io

    import pyarrow.parquet as pq

    rows = sorted(rows, key=lambda r: r["sample"])
    buffer = io.BytesIO()
    pq.write_table(_table(rows), buffer)
    name = f"part-{rows[0]['sample']:09d}-{len(rows)}.parquet"
    return write_bytes(Path(out) / PARTS_DIR, name, buffer.getvalue())


def _column_order(study: Study, present: Iterable[str]) -> list[str]:
    """``sample``, ``seed``, drawn values, metrics (known order, then others sorted), status, message."""
    known = ["sample", "seed", *study.names, *metric_names(study.scenario.actuated)]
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
    tables = [pq.read_table(p) for p in _part_files(directory)]
    if not tables:
        raise ConfigError(f"{directory}: no committed samples to assemble", field="out")
    table = pa.concat_tables(tables, promote_options="default")
    index = np.asarray(table.column("sample").to_numpy())
    unique, first = np.unique(index, return_index=True)
    if unique.size != study.samples or unique[0] != 0 or unique[-1] != study.samples - 1:
        raise ConfigError(f"{directory}: the parts hold {unique.size} distinct samples, expected "
                          f"{study.samples}", field="out")
    table = table.take(pa.array(first))  # sorted by sample, one row each
    scalars = table.select(_column_order(study, table.column_names))
    paths = table.select(["sample", *PATH_COLUMNS]).rename_columns(["sample", *_PATH_NAMES.values()])
    for name, data in ((SAMPLES_FILE, scalars), (PATHS_FILE, paths)):
        buffer = io.BytesIO()
        pq.write_table(data, buffer)
        write_bytes(directory, name, buffer.getvalue())
    return scalars.to_pandas(), paths.to_pandas()
