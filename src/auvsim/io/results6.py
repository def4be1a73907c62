"""Writing a 6-DOF run to disk: ``timeseries.csv``, ``summary.json`` and two figures.

The same directory rules as a 4-DOF run (:mod:`auvsim.io.outdir`): the data is in place before any
figure is drawn, a directory is replaced whole when it is auvsim's own, and ``summary.json`` carries
the keys that mark a directory as auvsim's.  The figures are ``trajectory_2d.png`` (the track, north
up) and ``states.png`` (the twelve states against time).
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np

from auvsim.io.figures import FigureError, _reason
from auvsim.io.outdir import SUMMARY_FILE, TIMESERIES_FILE, _plan, _put_data_in_place, _replace_file, _tidy
from auvsim.simulation.scenario6 import Scenario6, scenario6_to_toml
from auvsim.simulation.six_dof import Run6

__all__ = ["FIGURES6", "timeseries6_csv", "summary6_dict", "write_results6", "metrics6"]

#: The figures of a 6-DOF run, in writing order.
FIGURES6 = ("trajectory_2d.png", "states.png")
TAU6_NAMES = ("tau_X", "tau_Y", "tau_Z", "tau_K", "tau_M", "tau_N")


def timeseries6_csv(run: Run6) -> str:
    """Header ``t``, the twelve states, the six forces; one row per recorded sample, numbers as repr."""
    columns = ["t", *run.labels, *TAU6_NAMES]
    rows = np.column_stack([run.t, run.x, run.tau])
    return ",".join(columns) + "\n" + "".join(",".join(repr(float(x)) for x in row) + "\n" for row in rows)


def metrics6(run: Run6) -> dict[str, float]:
    """Final position and speed, largest roll and pitch, final heading rate."""
    x = run.x
    return {"final_x": float(x[-1, 0]), "final_y": float(x[-1, 1]), "final_z": float(x[-1, 2]),
            "final_speed": float(np.linalg.norm(x[-1, 6:9])), "max_abs_roll": float(np.abs(x[:, 3]).max()),
            "max_abs_pitch": float(np.abs(x[:, 4]).max()), "final_r": float(x[-1, 11])}


def summary6_dict(run: Run6, scenario: Scenario6, files, figures) -> dict:
    from auvsim import __version__

    def plain(v):
        return v if math.isfinite(v) else None
    return {"scenario": scenario.name, "description": scenario.description, "dof": 6, "success": bool(run.success),
            "status": "ok" if run.success else "diverged", "status_code": run.status, "message": run.message, "path": run.path, "samples": int(run.t.size),
            "metrics": {k: plain(v) for k, v in metrics6(run).items()}, "scenario_toml": scenario6_to_toml(scenario),
            "auvsim_version": __version__, "files": list(files), "figures": dict(figures)}


def _figure(run: Run6, scenario: Scenario6, name: str) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if name == "trajectory_2d.png":
        fig = Figure(figsize=(7, 7), layout="constrained")
        ax = fig.subplots()
        ax.plot(run.x[:, 1], run.x[:, 0], "r-", label="AUV")
        ax.set_xlabel("east y [m]")
        ax.set_ylabel("north x [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True)
        ax.legend()
    else:
        fig = Figure(figsize=(11, 8), layout="constrained")
        axes = fig.subplots(4, 3, sharex=True)
        for k, ax in enumerate(axes.T.flat):
            ax.plot(run.t, run.x[:, k])
            ax.set_ylabel(run.labels[k])
            ax.grid(True)
        for ax in axes[-1]:
            ax.set_xlabel("time [s]")
    fig.suptitle(f"{scenario.name}: {scenario.vehicle.name}, 6-DOF")
    buffer = io.BytesIO()
    FigureCanvasAgg(fig).print_png(buffer)
    return buffer.getvalue()


def _summary_bytes(run, scenario, files, figures) -> bytes:
    return (json.dumps(summary6_dict(run, scenario, files, figures), indent=2, allow_nan=False) + "\n").encode()


def write_results6(run: Run6, scenario: Scenario6, out_dir: str | Path, *, force: bool = False,
                   figures: bool = True) -> list[Path]:
    """Write the data, then the figures; return the paths written (see the module docstring).

    Raises
    ------
    FigureError
        When a figure could not be drawn: the data and the other figures are written, and
        ``summary.json`` says ``"failed: <reason>"`` for it.
    """
    plan = _plan(out_dir, force)
    _tidy(plan)
    status = {name: "pending" for name in (FIGURES6 if figures else ())}
    files = [TIMESERIES_FILE, SUMMARY_FILE]
    _put_data_in_place(plan, timeseries6_csv(run).encode(), _summary_bytes(run, scenario, files, status))
    failures = {}
    if figures:
        for name in FIGURES6:
            try:
                data = _figure(run, scenario, name)
            except Exception as exc:  # noqa: BLE001 - a figure never costs the data: reported, not raised here
                failures[name] = _reason(exc)
                status[name] = "failed: " + failures[name]
                continue
            _replace_file(plan.target, name, data)
            status[name] = "written"
            files.append(name)
        _replace_file(plan.target, SUMMARY_FILE, _summary_bytes(run, scenario, files, status))
    paths = [plan.given / name for name in files]
    if failures:
        raise FigureError(failures, paths)
    return paths
