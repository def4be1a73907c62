"""Writing a run to disk: ``timeseries.csv``, ``summary.json`` and the figures.

:func:`write_results` is all-or-nothing: every file is first written to a
hidden temporary file in the output directory, and only when all of them are
complete are they moved into place with :func:`os.replace` (atomic on one file
system).  Bad input, a failing figure or a crash therefore never leaves a
half-written file nor destroys the results already there.  A directory that
holds anything is only written into with ``force=True``.  For long runs the
figures are drawn by a forked helper process while this one formats the time
series (:class:`FigureProcess`, ``parallel`` of :func:`write_results`).

Files
-----
``timeseries.csv``
    One header line with the names of :meth:`SimulationResult.columns` (``t``,
    the eight states, ``tau_X`` .. ``tau_N``, ``x_d`` .. ``psi_d``), then one row
    per recorded sample; each number is Python's shortest repr, so it reads back
    bit for bit (``nan``/``inf`` where they occur).
``summary.json``
    Scenario name and description, ``success``, ``status``, ``message``, the
    execution ``path``, the number of samples, ``metrics`` (NaN and infinities as
    ``null``), the scenario's ``warnings()``, the scenario as TOML text
    (``scenario_toml``, which :func:`auvsim.scenario.load_scenario` reads back),
    the auvsim version and the list of files.
``*.png``
    The figures of :data:`auvsim.plotting.FIGURES` (unless ``figures=False``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import uuid
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager, suppress
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import ConfigError, ConfigTypeError

if TYPE_CHECKING:  # pragma: no cover
    from .result import SimulationResult

__all__ = [
    "TIMESERIES_FILE",
    "SUMMARY_FILE",
    "FIGURE_FILES",
    "check_output_dir",
    "timeseries_csv",
    "summary_dict",
    "write_results",
    "FigureProcess",
    "PARALLEL_MIN_SAMPLES",
]

TIMESERIES_FILE = "timeseries.csv"
SUMMARY_FILE = "summary.json"
#: Names of the figure files, in writing order (the keys of ``auvsim.plotting.FIGURES``,
#: repeated here so that listing them does not import matplotlib).
FIGURE_FILES = ("trajectory_2d.png", "trajectory_3d.png", "tracking_error.png", "inputs.png", "states.png")


def check_output_dir(out_dir: str | Path, *, force: bool = False) -> Path:
    """Check that results may be written to ``out_dir``; return it as a :class:`~pathlib.Path`.

    Nothing is created or written.  Call it before a long computation so that a
    run is not wasted on a directory that would be refused.

    Raises
    ------
    ConfigError
        When ``out_dir`` exists but is not a directory, or holds anything and
        ``force`` is False.
    """
    path = Path(out_dir)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"output directory {path} exists and is not a directory", field="out")
    if not force and path.is_dir() and any(path.iterdir()):
        raise ConfigError(
            f"output directory {path} is not empty; pass --force (force=True) to overwrite it", field="out"
        )
    return path


def timeseries_csv(result: "SimulationResult") -> str:
    """The CSV text of :meth:`SimulationResult.columns`: a header, then one row per sample."""
    cols = result.columns()
    table = np.column_stack([np.asarray(c, dtype=float) for c in cols.values()]).tolist()
    rows = [",".join(cols)] + [",".join(map(repr, row)) for row in table]
    return "\n".join(rows) + "\n"


def _json_number(value: Any) -> float | None:
    """A metric as a JSON number, ``None`` (null) when it is NaN or infinite."""
    value = float(value)
    return value if math.isfinite(value) else None


def summary_dict(result: "SimulationResult", files: list[str] | tuple[str, ...] = ()) -> dict[str, Any]:
    """The content of ``summary.json`` for ``result`` (plain JSON types, no NaN)."""
    from . import __version__
    from .scenario import scenario_to_toml

    s = result.scenario
    try:
        toml_text, toml_error = scenario_to_toml(s), None
    except ConfigTypeError as exc:  # a Python callable controller has no TOML form
        toml_text, toml_error = None, str(exc)
    out: dict[str, Any] = {
        "scenario": s.name,
        "description": s.description,
        "success": bool(result.success),
        "status": result.status,
        "message": result.message,
        "path": result.path,
        "samples": int(result.t.size),
        "final_time": _json_number(result.t[-1]) if result.t.size else None,
        "metrics": {k: _json_number(v) for k, v in result.metrics.items()},
        "warnings": list(s.warnings()),
        "scenario_toml": toml_text,
        "auvsim_version": __version__,
        "files": list(files),
    }
    if toml_error is not None:
        out["scenario_toml_error"] = toml_error
    return out


@contextmanager
def _staging(directory: Path) -> Iterator[Callable[[str], Path]]:
    """Reserve temporary names for files; move them all into place at the end.

    Yields ``reserve(name) -> Path``, a hidden temporary path in ``directory``
    for the final file ``name``.  When the block completes, every reserved file
    is moved to its final name with :func:`os.replace`; if the block raises,
    every temporary file is removed and no final file is touched.
    """
    staged: dict[str, Path] = {}
    token = f"{os.getpid()}.{uuid.uuid4().hex}"

    def reserve(name: str) -> Path:
        staged[name] = directory / f".{name}.{token}.tmp"
        return staged[name]

    try:
        yield reserve
        for name, tmp in staged.items():
            os.replace(tmp, directory / name)
    finally:
        for tmp in staged.values():
            with suppress(FileNotFoundError):
                tmp.unlink()


def _write_new(path: Path, data: bytes) -> None:
    with open(path, "xb") as fh:  # a new file; honours the umask, unlike tempfile's 0600 files
        fh.write(data)


def _render_figures(result: "SimulationResult", targets: dict[str, Path]) -> None:
    """Draw every figure of :data:`auvsim.plotting.FIGURES` named in ``targets`` to its path."""
    from . import plotting

    for name, path in targets.items():
        fig = plotting.FIGURES[name](result)
        with open(path, "xb") as fh:
            plotting.save_figure(fig, fh)


def _figure_worker(scenario, conn) -> None:
    """Body of a :class:`FigureProcess`: import matplotlib, wait for one run, draw it, reply.

    The reply is ``None`` on success or the exception raised.
    """
    reply: BaseException | None = None
    try:
        from . import plotting  # noqa: F401 - the slow import, done while the parent computes
        from .result import SimulationResult

        fields, targets = conn.recv()
        _render_figures(SimulationResult(**fields, scenario=scenario), targets)
    except BaseException as exc:  # noqa: BLE001 - everything goes back to the parent
        reply = exc
    with suppress(Exception):
        try:
            conn.send(reply)
        except Exception:  # an exception that cannot be pickled
            conn.send(RuntimeError(f"{type(reply).__name__}: {reply}"))
    conn.close()


#: Fewest samples for which :func:`write_results` draws the figures in a separate
#: process by default: below this the time series is quick to format and a second
#: process does not pay.
PARALLEL_MIN_SAMPLES = 10_000


class FigureProcess:
    """A helper process that draws the figures of one run while this process does other work.

    It is forked when created and imports matplotlib at once, so creating it
    before a simulation hides that import behind the simulation; hand it to
    ``write_results(..., parallel=process)``, which sends it the run and writes
    the time series while it draws.  Use it as a context manager (or call
    :meth:`close`) so that the process is stopped if it is not used.

    Parameters
    ----------
    scenario : Scenario
        The scenario of the run it will draw (the child keeps its copy, so only
        the arrays are sent later).

    Raises
    ------
    ConfigError
        When :meth:`available` is False.
    """

    def __init__(self, scenario) -> None:
        if not self.available():
            raise ConfigError("figures cannot be drawn in a forked process here (no fork, one CPU, "
                              "or other threads running)", field="parallel")
        import multiprocessing
        import sys

        ctx = multiprocessing.get_context("fork")
        self.scenario = scenario
        self._conn, child_end = ctx.Pipe()
        for stream in (sys.stdout, sys.stderr):  # or the child would flush our buffered text a second time
            with suppress(Exception):
                stream.flush()
        self._process = ctx.Process(target=_figure_worker, args=(scenario, child_end), daemon=True)
        self._process.start()
        child_end.close()
        self._submitted = self._replied = False

    @staticmethod
    def available() -> bool:
        """True where a forked helper is cheap and safe: POSIX fork, two or more CPUs,
        a single thread (forking a threaded process can deadlock), and not inside a
        daemonic multiprocessing worker (which may not have children)."""
        import multiprocessing
        import threading

        return ("fork" in multiprocessing.get_all_start_methods() and (os.cpu_count() or 1) > 1
                and threading.active_count() == 1 and not multiprocessing.current_process().daemon)

    def submit(self, result: "SimulationResult", targets: dict[str, Path]) -> None:
        """Send ``result`` (of this process's scenario) to be drawn to ``targets`` (name -> path)."""
        if self._submitted:
            raise ConfigError("a FigureProcess draws one run only", field="parallel")
        if result.scenario is not self.scenario and result.scenario != self.scenario:
            raise ConfigError("the result is not of the FigureProcess's scenario", field="parallel")
        fields = {f.name: getattr(result, f.name) for f in dataclasses.fields(result) if f.name != "scenario"}
        self._submitted = True
        self._conn.send((fields, dict(targets)))

    def wait(self) -> None:
        """Wait until the figures are drawn; raise what the helper raised, if anything."""
        try:
            error = self._conn.recv()
            self._replied = True
        except EOFError:  # it died without replying
            error = None
        finally:
            self.close()
        if not self._replied:
            raise RuntimeError(f"the figure process died (exit code {self._process.exitcode})")
        if error is not None:
            raise error

    def close(self) -> None:
        """Stop the helper (if it is still running) and release it; it has written nothing but
        temporary files, which :func:`write_results` removes."""
        if self._replied:
            self._process.join(timeout=1.0)  # it is exiting by itself
        if self._process.is_alive():  # unused, or drawing a run nobody waits for any more
            self._process.terminate()
        self._process.join()
        self._conn.close()

    def __enter__(self) -> "FigureProcess":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@contextmanager
def _figures_alongside(
    result: "SimulationResult", targets: dict[str, Path], process: FigureProcess | None
) -> Iterator[None]:
    """Draw the figures to ``targets`` while the block runs (in ``process``) or after it (here).

    An error of the helper is raised when the block ends; if the block raises,
    the helper is stopped.
    """
    if not targets:
        yield
        return
    if process is None:
        yield
        _render_figures(result, targets)
        return
    process.submit(result, targets)
    try:
        yield
    except BaseException:
        process.close()
        raise
    process.wait()


def write_results(
    result: "SimulationResult",
    out_dir: str | Path,
    *,
    force: bool = False,
    figures: bool = True,
    parallel: bool | FigureProcess | None = None,
) -> list[Path]:
    """Write the time series, the summary and (optionally) the figures of a run.

    Parameters
    ----------
    result : SimulationResult
        A finished (or diverged) run; a diverged run's partial history is written too.
    out_dir : str or Path
        Output directory, created (with its parents) when missing.
    force : bool
        Write into a directory that is not empty, replacing auvsim's files there;
        figure files from an earlier run that this call does not write are removed.
    figures : bool
        Also draw the PNG figures of :data:`auvsim.plotting.FIGURES` (imports matplotlib).
    parallel : bool or FigureProcess, optional
        Draw the figures in a forked :class:`FigureProcess` while this process
        writes the time series: ``True`` wherever :meth:`FigureProcess.available`,
        ``False`` never, a :class:`FigureProcess` started earlier to use that one.
        By default, for runs of at least :data:`PARALLEL_MIN_SAMPLES` samples
        where it is available.

    Returns
    -------
    list of Path
        The files written, in the order of the module docstring.

    Raises
    ------
    ConfigError
        When ``out_dir`` is not empty and ``force`` is False, or is not a directory.
    """
    directory = check_output_dir(out_dir, force=force)
    names = [TIMESERIES_FILE, SUMMARY_FILE] + (list(FIGURE_FILES) if figures else [])
    with ExitStack() as stack:
        process = parallel if isinstance(parallel, FigureProcess) else None
        if parallel is None:
            parallel = result.t.size >= PARALLEL_MIN_SAMPLES
        if process is None and parallel and figures and FigureProcess.available():
            process = stack.enter_context(FigureProcess(result.scenario))
        directory.mkdir(parents=True, exist_ok=True)
        with _staging(directory) as reserve:
            targets = {name: reserve(name) for name in FIGURE_FILES} if figures else {}
            with _figures_alongside(result, targets, process):
                _write_new(reserve(TIMESERIES_FILE), timeseries_csv(result).encode("utf-8"))
                summary = json.dumps(summary_dict(result, names), indent=2, allow_nan=False) + "\n"
                _write_new(reserve(SUMMARY_FILE), summary.encode("utf-8"))
    if force and not figures:
        for name in FIGURE_FILES:
            with suppress(FileNotFoundError):
                (directory / name).unlink()
    return [directory / name for name in names]
