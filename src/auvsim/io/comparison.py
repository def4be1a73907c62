"""Files of a model comparison (``auvsim compare-models``): a CSV of the drift and one figure.

The CSV is written first and the figure after it, each atomically (a temporary file renamed into
place), so a failed figure never costs the data.  The output directory must be missing, empty or
hold only these two files, unless ``force``; nothing else in it is touched.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from auvsim.analysis.compare_models import DRIFT_NAMES, ModelComparison
from auvsim.core.errors import ConfigError

__all__ = ["COMPARISON_FILES", "write_comparison", "comparison_figure", "prepare_flat_directory"]

COMPARISON_FILES = ("comparison.csv", "comparison.png")


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _csv(runs: Sequence[ModelComparison]) -> bytes:
    header = ["manoeuvre", "t", *(f"{k}_drift [{u}]" for k, u in DRIFT_NAMES.items())]
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")  # a scenario's name may hold a comma or a quote
    writer.writerow(header)
    for run in runs:
        columns = np.column_stack([run.t, *(run.drift[k] for k in DRIFT_NAMES)])
        writer.writerows([run.manoeuvre, *(f"{x:.10g}" for x in row)] for row in columns)
    return out.getvalue().encode()


def comparison_figure(runs: Sequence[ModelComparison]):
    """Position and heading drift, speed differences, and the 6-DOF roll and pitch, against time."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 7), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    panels = [("position", "distance between the positions [m]"), ("heading", "heading difference [rad]"),
              ("u", "speed differences [m/s]"), ("roll", "6-DOF roll and pitch [rad]")]
    for ax, (key, label) in zip(axes.flat, panels):
        for run in runs:
            if key == "u":
                for k, style in (("u", "-"), ("v", "--"), ("w", ":")):
                    ax.plot(run.t, run.drift[k], style, label=f"{run.manoeuvre}: {k}")
            elif key == "roll":
                ax.plot(run.t, run.drift["roll"], "-", label=f"{run.manoeuvre}: phi")
                ax.plot(run.t, run.drift["pitch"], "--", label=f"{run.manoeuvre}: theta")
            else:
                ax.plot(run.t, run.drift[key], label=run.manoeuvre)
        ax.set_ylabel(label)
        ax.grid(True)
        ax.legend(fontsize="small")
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"{runs[0].vehicle}: 6-DOF model minus its 4-DOF truncation, same closed loop")
    return fig


def prepare_flat_directory(out_dir: str | Path, names: Sequence[str], *, force: bool = False) -> Path:
    """The directory ``out_dir``, created if missing; refused when it holds files other than ``names``, unless ``force``."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: not a directory", field="out")
    if out.is_dir() and not force:
        foreign = sorted(p.name for p in out.iterdir() if p.name not in names)
        if foreign:
            raise ConfigError(f"{out} holds files auvsim did not write ({', '.join(foreign[:3])}); choose another "
                              "--out or pass --force to write beside them", field="out")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{out}: cannot create: {exc.strerror or exc}", field="out") from None
    return out


def write_comparison(runs: Sequence[ModelComparison], out_dir: str | Path, *, force: bool = False,
                     figure: bool = True) -> list[Path]:
    """Write ``comparison.csv`` and (unless ``figure`` is False) ``comparison.png``; return the paths."""
    out = prepare_flat_directory(out_dir, COMPARISON_FILES, force=force)
    written = [out / COMPARISON_FILES[0]]
    _write_atomic(written[0], _csv(runs))
    if figure:
        buffer = io.BytesIO()
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        fig = comparison_figure(runs)
        FigureCanvasAgg(fig).print_png(buffer)
        written.append(out / COMPARISON_FILES[1])
        _write_atomic(written[1], buffer.getvalue())
    return written
