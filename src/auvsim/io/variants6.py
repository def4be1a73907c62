"""Files of ``auvsim compare``: ``variants.csv`` (one row of metrics per variant) and ``variants.png``.

The CSV is written first and the figure after it, each atomically, so a failed figure never costs the
data.  The output directory must be missing, empty or hold only these two files, unless ``force``.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from auvsim.io.comparison import _write_atomic, prepare_flat_directory
from auvsim.io.results6 import fit_to_tracks

__all__ = ["VARIANT_FILES", "write_variants", "variants_figure", "variants_table"]

VARIANT_FILES = ("variants.csv", "variants.png")


def variants_table(variants) -> tuple[list[str], list[list]]:
    """The header and rows of the table: variant, success, message, then every metric any variant has."""
    keys: list[str] = []
    for v in variants:
        keys += [k for k in v.metrics if k not in keys]
    rows = [[v.label, v.run.success, v.run.message,
             *(v.metrics.get(k, math.nan) for k in keys)] for v in variants]
    return ["variant", "success", "message", *keys], rows


def _csv(variants) -> bytes:
    header, rows = variants_table(variants)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow([row[0], str(row[1]).lower(), row[2], *(repr(float(x)) for x in row[3:])])
    return out.getvalue().encode()


def variants_figure(variants):
    """The tracks overlaid (north up, with the path's waypoints), and the cross-track error of each against time."""
    from matplotlib.figure import Figure

    guided = [v for v in variants if v.scenario.guidance is not None]
    fig = Figure(figsize=(13, 6), layout="constrained")
    axes = fig.subplots(1, 2 if guided else 1, width_ratios=(1, 1) if guided else None)
    axes = np.atleast_1d(axes)
    ax = axes[0]
    if guided:
        path = guided[0].scenario.guidance.path
        outline, wp = path.outline(), path.waypoints
        ax.plot(outline[:, 1], outline[:, 0], "k--", lw=1, label="path")
        if len(wp):
            ax.plot(wp[:, 1], wp[:, 0], "ko", ms=4)
    for v in variants:
        ax.plot(v.run.x[:, 1], v.run.x[:, 0], lw=1.2, label=v.label)
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    fit_to_tracks(ax, [v.run.x for v in variants])
    ax.grid(True)
    ax.legend(fontsize=8)
    if guided:
        for v in guided:
            axes[1].plot(v.run.t, v.run.signal("cross_track_error"), lw=1.2, label=v.label)
        axes[1].set_xlabel("time [s]")
        axes[1].set_ylabel("cross-track error y_e [m]")
        axes[1].grid(True)
        axes[1].legend(fontsize=8)
    fig.suptitle(f"{variants[0].scenario.name}: {len(variants)} variants")
    return fig


def write_variants(variants: Sequence, out_dir: str | Path, *, force: bool = False, figure: bool = True) -> list[Path]:
    """Write ``variants.csv`` and (unless ``figure`` is False) ``variants.png``; return the paths."""
    out = prepare_flat_directory(out_dir, VARIANT_FILES, force=force)
    written = [out / VARIANT_FILES[0]]
    _write_atomic(written[0], _csv(variants))
    if figure:
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        buffer = io.BytesIO()
        FigureCanvasAgg(variants_figure(variants)).print_png(buffer)
        written.append(out / VARIANT_FILES[1])
        _write_atomic(written[1], buffer.getvalue())
    else:  # an earlier comparison's figure would not be this table's
        (out / VARIANT_FILES[1]).unlink(missing_ok=True)
    return written
