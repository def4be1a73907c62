"""Writing a 6-DOF run to disk: ``timeseries.csv``, ``summary.json`` and two figures.

The same directory rules as a 4-DOF run (:mod:`auvsim.io.outdir`): the data is in place before any
figure is drawn, a directory is replaced whole when it is auvsim's own, and ``summary.json`` carries
the keys that mark a directory as auvsim's.  The figures are ``trajectory_2d.png`` (the track, north
up), ``states.png`` (the twelve states against time) and ``inputs.png`` (the forces demanded and
made; with actuators, each actuator's state and command against its limits).  With actuators,
``timeseries.csv`` has a column for each actuator's state (its name) and command
(``<name>_command``), and ``summary.json`` their saturation and rate-limited fractions
(:func:`auvsim.analysis.actuation6.actuator_metrics`).  A path-following run adds the law's signals as
columns (the leg, the guidance's state, the integrals and reference filters, ``along_track_error``,
``cross_track_error``, ``vertical_track_error``, ``psi_d``, ``theta_d``), its path metrics to
``summary.json`` (:func:`auvsim.analysis.guidance6.path_metrics`) and two figures: ``path.png`` (the
track over the waypoints, legs and acceptance circles) and ``cross_track.png`` (the errors and the
guidance's state against time).
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np

from auvsim.analysis.actuation6 import actuator_metrics
from auvsim.analysis.guidance6 import crab_angle, path_metrics
from auvsim.analysis.metrics6 import metrics6
from auvsim.io.figures import FigureError, _reason
from auvsim.io.outdir import SUMMARY_FILE, TIMESERIES_FILE, _plan, _put_data_in_place, _replace_file, _tidy
from auvsim.simulation.scenario6 import Scenario6, scenario6_to_toml
from auvsim.simulation.six_dof import Run6

__all__ = ["FIGURES6", "PATH_FIGURES6", "figures6", "fit_to_tracks", "timeseries6_csv", "summary6_dict", "write_results6", "metrics6"]

#: The figures of a 6-DOF run, in writing order; a path-following run adds :data:`PATH_FIGURES6`.
FIGURES6 = ("trajectory_2d.png", "states.png", "inputs.png")
PATH_FIGURES6 = ("path.png", "cross_track.png")


def figures6(scenario: Scenario6) -> tuple[str, ...]:
    """The figures of ``scenario``'s run, in writing order."""
    return FIGURES6 + (PATH_FIGURES6 if scenario.guidance is not None else ())
TAU6_NAMES = ("tau_X", "tau_Y", "tau_Z", "tau_K", "tau_M", "tau_N")
DEMAND6_NAMES = tuple(f"{name}_demand" for name in TAU6_NAMES)


def timeseries6_csv(run: Run6) -> str:
    """Header ``t``, the twelve states, the six forces made and demanded, each actuator's state and command, then
    the law's signals.

    One row per recorded sample, numbers as repr.
    """
    columns = ["t", *run.labels, *TAU6_NAMES, *DEMAND6_NAMES, *run.actuators,
               *(f"{name}_command" for name in run.actuators), *run.law_labels]
    parts = [run.t, run.x, run.tau, run.tau_demand]
    if run.actuators:
        parts += [run.actuator_states, run.commands]
    if run.law_labels:
        parts.append(run.law_signals)
    rows = np.column_stack(parts)
    return ",".join(columns) + "\n" + "".join(",".join(repr(float(x)) for x in row) + "\n" for row in rows)


def summary6_dict(run: Run6, scenario: Scenario6, files, figures) -> dict:
    from auvsim import __version__

    def plain(v):
        return v if math.isfinite(v) else None
    actuators = scenario.actuators()
    return {"scenario": scenario.name, "description": scenario.description, "dof": 6, "success": bool(run.success),
            "status": "ok" if run.success else "diverged", "status_code": run.status, "message": run.message,
            "path": run.path, "samples": int(run.t.size),
            "metrics": {k: plain(v) for k, v in metrics6(run).items()},
            "path_following": ({k: plain(v) for k, v in path_metrics(run, scenario.guidance).items()}
                               if scenario.guidance is not None else None),
            "actuators": {name: {k: plain(v) for k, v in m.items()}
                          for name, m in (actuator_metrics(run, actuators).items() if actuators else ())},
            "scenario_toml": scenario6_to_toml(scenario),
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
    elif name == "states.png":
        fig = Figure(figsize=(11, 8), layout="constrained")
        axes = fig.subplots(4, 3, sharex=True)
        for k, ax in enumerate(axes.T.flat):
            ax.plot(run.t, run.x[:, k])
            ax.set_ylabel(run.labels[k])
            ax.grid(True)
        for ax in axes[-1]:
            ax.set_xlabel("time [s]")
    elif name == "inputs.png":
        fig = _inputs_figure(run, scenario)
    elif name == "path.png":
        fig = _path_figure(run, scenario)
    else:
        fig = _cross_track_figure(run, scenario)
    fig.suptitle(f"{scenario.name}: {scenario.vehicle.name}, 6-DOF")
    buffer = io.BytesIO()
    FigureCanvasAgg(fig).print_png(buffer)
    return buffer.getvalue()


def _inputs_figure(run: Run6, scenario: Scenario6):
    """The six forces demanded and made; below, each actuator's state and command with its limits."""
    from matplotlib.figure import Figure

    actuators = scenario.actuators()
    rows = 2 + (len(actuators) + 2) // 3
    fig = Figure(figsize=(11, 2.4 * rows), layout="constrained")
    grid = fig.add_gridspec(rows, 3)
    for k, label in enumerate(TAU6_NAMES):
        ax = fig.add_subplot(grid[k // 3, k % 3])
        ax.plot(run.t, run.tau_demand[:, k], "k--", lw=1, label="demanded")
        ax.plot(run.t, run.tau[:, k], "b-", lw=1.2, label="made")
        ax.set_ylabel(label + (" [N m]" if k >= 3 else " [N]"))
        ax.grid(True)
        if k == 0:
            ax.legend(fontsize=8)
    for j, a in enumerate(actuators):
        ax = fig.add_subplot(grid[2 + j // 3, j % 3])
        ax.plot(run.t, run.commands[:, j], "k--", lw=1, label="command")
        ax.plot(run.t, run.actuator_states[:, j], "r-", lw=1.2, label="state")
        lo, hi = a.bounds
        for level in (lo, hi):
            ax.axhline(level, color="gray", lw=0.8, ls=":")
        span = max(hi - lo, 1e-12)
        ax.set_ylim(lo - 0.25 * span, hi + 0.25 * span)
        ax.set_ylabel(f"{a.name} [{a.unit}]")
        ax.grid(True)
        if j == 0:
            ax.legend(fontsize=8)
    for ax in fig.axes[-3:]:
        ax.set_xlabel("time [s]")
    return fig


def fit_to_tracks(ax, tracks) -> None:
    """Limit ``ax`` (east across, north up) to the tracks (state rows) with a margin; equal scales unless one
    side is more than 20 times the other (a long straight leg), where the cross-track detail would vanish."""
    east = np.concatenate([x[:, 1] for x in tracks])
    north = np.concatenate([x[:, 0] for x in tracks])
    span_e, span_n = max(np.ptp(east), 1.0), max(np.ptp(north), 1.0)
    ax.set_xlim(east.min() - 0.1 * span_e, east.max() + 0.1 * span_e)
    ax.set_ylim(north.min() - 0.1 * span_n, north.max() + 0.1 * span_n)
    if max(span_e, span_n) <= 20.0 * min(span_e, span_n):
        ax.set_aspect("equal", adjustable="box")


def _path_figure(run: Run6, scenario: Scenario6):
    """The track, north up, over the waypoints, the legs and the acceptance circles; the depth beside it in 3-D."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    path = scenario.guidance.path
    wp, outline = path.waypoints, path.outline()
    three_d = bool(np.ptp(outline[:, 2]) > 0.0)
    fig = Figure(figsize=(12 if three_d else 8, 7), layout="constrained")
    axes = fig.subplots(1, 2, width_ratios=(3, 2)) if three_d else [fig.subplots()]
    ax = axes[0]
    ax.plot(outline[:, 1], outline[:, 0], "k--", lw=1, label="legs" if len(wp) else "path")
    if len(wp):
        ax.plot(wp[:, 1], wp[:, 0], "ko", ms=4, label="waypoints")
    for k, (n, e) in enumerate(wp[:, :2]):
        ax.add_patch(Circle((e, n), path.acceptance_radius, fill=False, color="gray", lw=0.8))
        ax.annotate(str(k), (e, n), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.plot(run.x[:, 1], run.x[:, 0], "r-", lw=1.2, label=f"AUV ({scenario.guidance.guidance.upper()})")
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    fit_to_tracks(ax, [run.x, outline[:, :2] if path.finish or not len(wp) else run.x])
    ax.grid(True)
    ax.legend(fontsize=8)
    if three_d:
        ax = axes[1]
        ax.plot(run.t, run.x[:, 2], "r-", lw=1.2, label="depth")
        ax.plot(run.t, run.signal("path_depth"), "k--", lw=1, label="path's depth")
        ax.invert_yaxis()
        ax.set_xlabel("time [s]")
        ax.set_ylabel("depth z [m]")
        ax.grid(True)
        ax.legend(fontsize=8)
    return fig


def _cross_track_figure(run: Run6, scenario: Scenario6):
    """Cross-track and vertical errors, and the guidance's state (with ALOS, beside the true crab angle)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 8), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    axes[0].plot(run.t, run.signal("cross_track_error"), "b-", lw=1.2)
    axes[0].set_ylabel("cross-track y_e [m]")
    axes[1].plot(run.t, run.signal("vertical_track_error"), "g-", lw=1.2)
    axes[1].set_ylabel("vertical z_e [m]")
    label = run.law_labels[1]
    axes[2].plot(run.t, run.law_signals[:, 1], "k-", lw=1.2, label=label)
    if label == "crab_angle_estimate":
        axes[2].plot(run.t, crab_angle(run.x), "r--", lw=1, label="crab angle chi - psi")
    axes[2].set_ylabel(label + {"crab_angle_estimate": " [rad]", "ilos_integral": " [s]"}.get(label, ""))
    axes[2].legend(fontsize=8)
    for ax in axes:
        ax.grid(True)
    axes[-1].set_xlabel("time [s]")
    return fig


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
    names = figures6(scenario)
    status = {name: "pending" for name in (names if figures else ())}
    files = [TIMESERIES_FILE, SUMMARY_FILE]
    _put_data_in_place(plan, timeseries6_csv(run).encode(), _summary_bytes(run, scenario, files, status))
    failures = {}
    if figures:
        for name in names:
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
