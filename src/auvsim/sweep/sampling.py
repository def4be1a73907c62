"""Running the samples of one chunk: the function every worker executes.

:func:`run_samples` rebuilds the study from its identity, builds each
sample's scenario, simulates them (through ``auvsim.simulate_batch``, or one
:func:`~auvsim.simulation.simulator.simulate` call each when the batch raises
for a bad sample: both give the same numbers) and returns one row per sample.
It never raises for a bad sample: a scenario that cannot be built or a run
that fails is a row with status ``error`` and the error in ``message``; a run
that leaves the state envelope is a row with status ``diverged``.  A compiled
engine that cannot be built (:class:`~auvsim.core.errors.KernelBuildError`) is
no sample's fault: it fails the chunk, and nothing is stored for it.  NumPy's
floating-point warnings (overflow in a diverging run) and other
RuntimeWarnings are off while the samples run: the rows say what happened.

Each row also carries the sample's path decimated to :data:`PATH_POINTS`
points on a uniform time grid (:data:`PATH_COLUMNS`), for the envelope figure;
they are split off into ``paths.parquet`` when the results are assembled.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from auvsim.core.errors import KernelBuildError
from auvsim.simulation.metrics import position_error
from auvsim.simulation.result import SimulationResult
from auvsim.simulation.scenario import Scenario
from auvsim.simulation.simulator import simulate, simulate_batch
from auvsim.sweep.spec import Study, metric_names

__all__ = ["STATUSES", "PATH_POINTS", "PATH_COLUMNS", "metric_names", "run_samples", "decimate"]

#: Status of a sample: completed, left the state envelope, or could not be built or run.
STATUSES = ("ok", "diverged", "error")
#: Points of each stored path.
PATH_POINTS = 200
#: Path columns of a part file: time [s], x, y [m] and position error [m] on the path grid.
PATH_COLUMNS = ("path_t", "path_x", "path_y", "path_error")


def decimate(result: SimulationResult, points: int = PATH_POINTS) -> dict[str, np.ndarray]:
    """The x-y path and position error of ``result`` on ``points`` times from 0 to the scenario's end.

    Times after the last recorded sample (a diverged run) are NaN.  Values are
    float32: they are for drawing.
    """
    s = result.scenario
    grid = np.linspace(0.0, s.n_steps * s.dt, points)
    if result.t.size == 0:
        nan = np.full(points, np.nan, dtype=np.float32)
        return dict(zip(PATH_COLUMNS, (grid.astype(np.float32), nan, nan, nan)))
    inside = grid <= result.t[-1] * (1.0 + 1e-12)
    error = position_error(result.eta, result.reference, s.actuated)
    out = {"path_t": grid.astype(np.float32)}
    for name, series in (("path_x", result.eta[:, 0]), ("path_y", result.eta[:, 1]), ("path_error", error)):
        out[name] = np.where(inside, np.interp(grid, result.t, series), np.nan).astype(np.float32)
    return out


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def _simulate_all(scenarios: Sequence[Scenario]) -> list[SimulationResult | Exception]:
    """Results (or the exception raised) of every scenario, in order."""
    if scenarios:
        try:
            return list(simulate_batch(list(scenarios), workers=1))
        except KernelBuildError:  # not a bad sample: the chunk fails, loudly, and is not stored
            raise
        except Exception:  # noqa: BLE001 - one bad scenario: find it below, one run at a time
            pass
    out: list[SimulationResult | Exception] = []
    for s in scenarios:
        try:
            out.append(simulate(s))
        except KernelBuildError:
            raise
        except Exception as exc:  # noqa: BLE001 - a failing sample is a row, never a crashed study
            out.append(exc)
    return out


def _row(index: int, seed: int, draws: Mapping[str, float], metrics: list[str],
         outcome: SimulationResult | BaseException) -> dict[str, Any]:
    row: dict[str, Any] = {"sample": index, "seed": seed, **draws}
    if isinstance(outcome, SimulationResult):
        row.update({m: float(outcome.metrics.get(m, math.nan)) for m in metrics})
        row.update({m: float(v) for m, v in outcome.metrics.items() if m not in row})
        row.update(status=outcome.status, message=outcome.message, **decimate(outcome))
    else:
        row.update({m: math.nan for m in metrics})
        empty = np.zeros(0, dtype=np.float32)
        row.update(status="error", message=_one_line(outcome), **{c: empty for c in PATH_COLUMNS})
    return row


def _row6(index: int, study: Study, metrics: list[str]) -> dict[str, Any]:
    """The row of sample ``index`` of a 6-DOF study: a run that cannot be built or fails is an error row."""
    from auvsim.sweep.six_dof import run_sample6

    draws = study.draws(index)
    row: dict[str, Any] = {"sample": index, "seed": study.sample_seed(index), **draws}
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            status, message, values, path = run_sample6(study.sample_scenario(index, draws), PATH_POINTS)
    except KernelBuildError:  # not the sample's fault: the chunk fails, loudly
        raise
    except Exception as exc:  # noqa: BLE001 - a failing sample is a row, never a crashed study
        row.update({m: math.nan for m in metrics})
        empty = np.zeros(0, dtype=np.float32)
        row.update(status="error", message=_one_line(exc), **{c: empty for c in PATH_COLUMNS})
        return row
    row.update({m: float(values.get(m, math.nan)) for m in metrics})
    row.update(status=status, message=message, **path)
    return row


def run_samples(identity: Mapping[str, Any], indices: Sequence[int]) -> list[dict[str, Any]]:
    """Rows of the samples ``indices`` of the study with :meth:`Study.identity` ``identity``.

    Each row has ``sample``, ``seed``, one column per varied name, every metric
    (NaN when absent), ``status``, ``message`` and the :data:`PATH_COLUMNS`.
    The rows do not depend on which other samples share the call.
    """
    study = Study.from_identity(identity)
    metrics = study.metric_names()
    if study.six_dof:
        return [_row6(int(i), study, metrics) for i in indices]
    prepared: list[tuple[int, dict[str, float], Scenario | BaseException]] = []
    for i in indices:
        draws = study.draws(int(i))
        try:
            prepared.append((int(i), draws, study.sample_scenario(int(i), draws)))
        except Exception as exc:  # noqa: BLE001 - an invalid drawn value is an error row
            prepared.append((int(i), draws, exc))
    runnable = [s for _, _, s in prepared if isinstance(s, Scenario)]
    # A sample that overflows is reported by its row (status diverged, inf or NaN metrics), so
    # NumPy's floating-point warnings would only repeat that as extra stderr lines, from any worker.
    # errstate covers this thread; the filter also covers the threads of simulate_batch, which do
    # not inherit errstate (it changes the process's warning filters while the chunk runs: a worker
    # runs one chunk at a time).
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        results = iter(_simulate_all(runnable))
        return [
            _row(i, study.sample_seed(i), draws, metrics, next(results) if isinstance(s, Scenario) else s)
            for i, draws, s in prepared
        ]
