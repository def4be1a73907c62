"""What a finished sweep reports: ``summary.json`` and the ``sweep.png`` figure.

``summary.json`` holds the study (scenario name, N, S, variations,
fingerprint), the count of each status, the failure count (``diverged`` plus
``error``), the part files set aside as unusable (``rejected_parts``) and,
for every metric, the 5 %, 50 % and 95 % quantiles (NumPy's default linear
interpolation) over the ``ok`` samples whose value is finite, with that
count as ``n``; a quantile without data is ``null``.

``sweep.png`` shows the x-y paths of the ``ok`` samples (at most
:data:`MAX_PATHS`, evenly spread) over the nominal
desired path, the envelope of the position error over time (median, 5-95 %
band and min-max band across samples) and histograms of the
:data:`MAIN_METRICS`.
"""

from __future__ import annotations

import math
import warnings
from types import MappingProxyType
from typing import Any

import numpy as np

from auvsim.sweep.sampling import STATUSES
from auvsim.sweep.spec import Study

__all__ = ["QUANTILES", "MAIN_METRICS", "MAX_PATHS", "summarize", "plot_sweep"]

#: Quantiles of each metric in ``summary.json``, name -> level.
QUANTILES = MappingProxyType({"q05": 0.05, "q50": 0.5, "q95": 0.95})
#: Most sample paths drawn in the x-y panel (an evenly spread subset of the ok samples).
MAX_PATHS = 200
#: Metrics drawn as histograms: name -> axis label with unit.
MAIN_METRICS = MappingProxyType({
    "rmse_position": "RMSE position [m]",
    "final_position_error": "final position error [m]",
    "settling_time": "settling time [s]",
    "control_energy": "control energy [N$^2$ s]",
})
#: Those of a 6-DOF sweep (a path-following scenario's; NaN panels for one without guidance).
MAIN_METRICS6 = MappingProxyType({
    "cross_track_rmse": "cross-track RMS [m]",
    "cross_track_max": "largest cross-track error [m]",
    "cross_track_steady": "steady cross-track error [m]",
    "mission_time": "mission time [s]",
})


def _number(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _ok_values(samples, name: str) -> np.ndarray:
    values = samples.loc[samples["status"] == "ok", name].to_numpy(dtype=float)
    return values[np.isfinite(values)]


def summarize(samples, study: Study, files: list[str] | tuple[str, ...] = (),
              rejected: list[str] | tuple[str, ...] = ()) -> dict[str, Any]:
    """The content of ``summary.json`` for the assembled ``samples`` DataFrame (plain JSON types).

    ``rejected`` names the part files set aside in ``parts/`` (``rejected_parts``).
    """
    from auvsim import __version__

    counts = {s: int((samples["status"] == s).sum()) for s in STATUSES}
    known = study.metric_names()
    skip = {"sample", "seed", "status", "message", *study.names}
    names = [c for c in known if c in samples] + [c for c in samples if c not in skip and c not in known]
    metrics = {}
    for name in names:
        values = _ok_values(samples, name)
        q = np.quantile(values, list(QUANTILES.values())) if values.size else [math.nan] * len(QUANTILES)
        metrics[name] = {**{k: _number(v) for k, v in zip(QUANTILES, q)}, "n": int(values.size)}
    return {
        "scenario": study.scenario.name,
        "samples": study.samples,
        "seed": study.seed,
        "vary": [str(v) for v in study.variations],
        "fingerprint": study.fingerprint(),
        "status": counts,
        "failures": counts["diverged"] + counts["error"],
        "metrics": metrics,
        "auvsim_version": __version__,
        "files": list(files),
        "rejected_parts": list(rejected),
    }


def _envelope(ax, paths, ok: np.ndarray, label: str = "position error [m]") -> None:
    """Median, 5-95 % and min-max of the position error (6-DOF: the cross-track error) over time, across the ok
    samples."""
    t_all = [np.asarray(t, float) for t, good in zip(paths["t"], ok) if good and len(t)]
    if not t_all:
        ax.text(0.5, 0.5, "no completed sample", ha="center", va="center", transform=ax.transAxes)
        return
    grid = np.linspace(0.0, max(t[-1] for t in t_all), max(len(t) for t in t_all))
    curves = np.array([
        np.interp(grid, np.asarray(t, float), np.asarray(e, float), right=np.nan)
        for t, e, good in zip(paths["t"], paths["position_error"], ok) if good and len(t)
    ])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns past a shorter run's end
        lo, q05, q50, q95, hi = np.nanquantile(curves, [0.0, 0.05, 0.5, 0.95, 1.0], axis=0)
    ax.fill_between(grid, lo, hi, color="tab:blue", alpha=0.15, linewidth=0, label="min-max")
    ax.fill_between(grid, q05, q95, color="tab:blue", alpha=0.35, linewidth=0, label="5-95 %")
    ax.plot(grid, q50, color="tab:blue", linewidth=1.5, label="median")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(label)
    ax.set_title("tracking error envelope")
    ax.legend(loc="upper right")


def _paths(ax, paths, ok: np.ndarray, study: Study) -> None:
    """The x-y path of every ok sample, and the nominal desired path."""
    from matplotlib.collections import LineCollection

    from auvsim.io.plotting import DESIRED_STYLE

    lines = [np.column_stack([x, y]) for x, y, good in zip(paths["x"], paths["y"], ok) if good and len(x)]
    if len(lines) > MAX_PATHS:  # an evenly spread subset keeps the figure fast to draw
        lines = [lines[k] for k in np.linspace(0, len(lines) - 1, MAX_PATHS).round().astype(int)]
    if lines:
        ax.add_collection(LineCollection(lines, colors="tab:blue", alpha=min(1.0, max(0.05, 8.0 / len(lines))),
                                         linewidths=0.8, label=f"{len(lines)} of {int(ok.sum())} ok paths"))
    s = study.scenario
    if study.six_dof:  # the path's waypoints, if it has guidance
        if s.guidance is not None:
            wp = s.guidance.path.outline()
            ax.plot(wp[:, 0], wp[:, 1], **{**DESIRED_STYLE, "label": "path"})
    else:
        eta_d = s.trajectory.evaluate(np.linspace(0.0, s.duration, 800))[0]
        ax.plot(eta_d[:, 0], eta_d[:, 1], **{**DESIRED_STYLE, "label": "nominal desired path"})
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("x-y paths (ok samples)")
    ax.legend(loc="upper right")


def _histogram(ax, samples, name: str, label: str) -> None:
    values = _ok_values(samples, name) if name in samples else np.zeros(0)
    ax.set_xlabel(label)
    ax.set_ylabel("samples")
    if values.size == 0:
        ax.text(0.5, 0.5, "no finite value", ha="center", va="center", transform=ax.transAxes)
        return
    ax.hist(values, bins=min(40, max(5, int(np.sqrt(values.size)))), color="tab:gray", histtype="stepfilled")
    for level, style in zip(np.quantile(values, list(QUANTILES.values())), (":", "-", ":")):
        ax.axvline(level, color="black", linestyle=style, linewidth=1.0)
    ax.set_title(f"median {np.median(values):.4g} (5-95 % dotted)")


def plot_sweep(samples, paths, study: Study):
    """The sweep figure: paths, error envelope, metric histograms.  Returns a Matplotlib Figure."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(15, 9))
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 3)
    ok = (samples["status"] == "ok").to_numpy()
    _paths(axes[0, 0], paths, ok, study)
    _envelope(axes[0, 1], paths, ok, "cross-track error [m]" if study.six_dof else "position error [m]")
    main = MAIN_METRICS6 if study.six_dof else MAIN_METRICS
    for ax, (name, label) in zip([axes[0, 2], *axes[1]], main.items()):
        _histogram(ax, samples, name, label)
    for ax in axes.flat:
        ax.grid(True, alpha=0.4)
    failed = int((~ok).sum())
    fig.suptitle(f"{study.scenario.name}: {study.samples} samples, {failed} failed "
                 f"(vary: {', '.join(study.names) or 'seed only'})")
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.07, top=0.91, hspace=0.32, wspace=0.28)
    return fig
