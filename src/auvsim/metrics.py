"""Performance metrics of a run (``result.metrics`` and ``summary.json``).

The position error is measured on the outputs the split can command: x-y,
plus z when heave is actuated.  Integrals use the trapezoidal rule over the
recorded samples.
"""

from __future__ import annotations

import math

import numpy as np

from .state import DOF, ETA_NAMES

__all__ = ["compute_metrics", "position_error", "SETTLING_FRACTION", "SETTLING_FLOOR"]

#: Settling band: this fraction of the peak position error ...
SETTLING_FRACTION = 0.02
#: ... but never tighter than this [m].
SETTLING_FLOOR = 1e-3


def position_error(eta: np.ndarray, reference: np.ndarray, actuated: tuple[str, ...]) -> np.ndarray:
    """Euclidean error of the commanded position outputs, shape (N,) [m]."""
    cols = [0, 1] + ([2] if "w" in actuated else [])
    return np.linalg.norm(eta[:, cols] - reference[:, cols], axis=1)


def _trapezoid(y: np.ndarray, t: np.ndarray) -> float:
    return float(np.trapezoid(y, t)) if t.size > 1 else 0.0


def compute_metrics(t, eta, nu, tau, reference, actuated) -> dict[str, float]:
    """Tracking, effort and unactuated-state metrics.

    Returns
    -------
    dict
        ``rmse_position``, ``max_position_error``, ``final_position_error``,
        ``steady_rmse_position`` (second half of the run), ``settling_time``
        (first time after which the error stays within
        ``max(SETTLING_FRACTION * peak, SETTLING_FLOOR)``; NaN if never),
        ``control_energy`` (integral of ``|tau|^2`` [N^2 s]), ``tau_total_variation``
        (sum of ``|delta tau|`` over recorded samples [N], a chattering measure),
        ``heading_drift_rate`` (slope of psi over the second half [rad/s]), and
        ``<state>_min`` / ``<state>_max`` for the position and velocity of every
        unactuated DOF.
    """
    t = np.asarray(t, dtype=float)
    e = position_error(eta, reference, actuated)
    n = t.size
    half = t >= t[-1] / 2.0 if n else np.zeros(0, bool)
    band = max(SETTLING_FRACTION * float(e.max()), SETTLING_FLOOR) if n else math.nan
    outside = np.nonzero(e > band)[0]
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == n - 1:
        settling = math.nan
    else:
        settling = float(t[outside[-1] + 1])
    m = {
        "rmse_position": float(np.sqrt(np.mean(e**2))),
        "max_position_error": float(e.max()),
        "final_position_error": float(e[-1]),
        "steady_rmse_position": float(np.sqrt(np.mean(e[half] ** 2))),
        "settling_time": settling,
        "control_energy": _trapezoid(np.sum(tau**2, axis=1), t),
        "tau_total_variation": float(np.abs(np.diff(tau, axis=0)).sum()),
    }
    if half.sum() >= 2:
        m["heading_drift_rate"] = float(np.polyfit(t[half], eta[half, 3], 1)[0])
    else:
        m["heading_drift_rate"] = math.nan
    for i, d in enumerate(DOF):
        if d not in actuated:
            for name, series in ((ETA_NAMES[i], eta[:, i]), (d, nu[:, i])):
                m[f"{name}_min"] = float(series.min())
                m[f"{name}_max"] = float(series.max())
    return m
