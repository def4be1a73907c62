"""Metrics of a 6-DOF path-following run: cross-track errors, waypoints reached, the crab angle.

From the signals the path-following law recorded (:class:`auvsim.control.path_following6.PathFollowing6`):
the errors are the law's own, on the leg it was following at each sample, so that no second copy of
the guidance's geometry exists.
"""

from __future__ import annotations

import math

import numpy as np

from auvsim.vehicles.model6 import J

__all__ = ["path_metrics", "course_angle", "crab_angle", "STEADY_FRACTION"]

#: The part of a run, at its end, over which ``cross_track_steady`` and the steady crab angle are averaged.
STEADY_FRACTION = 0.2


def course_angle(x: np.ndarray) -> np.ndarray:
    """The course ``chi = atan2(E_dot, N_dot)`` [rad] of states ``x`` (rows of 12), from ``eta_dot = J(eta) nu``."""
    x = np.atleast_2d(np.asarray(x, dtype=float))
    out = np.empty(len(x))
    for i, row in enumerate(x):
        p_dot = J(row[:6])[:3, :3] @ row[6:9]
        out[i] = math.atan2(p_dot[1], p_dot[0])
    return out


def crab_angle(x: np.ndarray) -> np.ndarray:
    """The crab angle ``chi - psi`` [rad], wrapped to [-pi, pi): what ALOS estimates."""
    x = np.atleast_2d(np.asarray(x, dtype=float))
    return (course_angle(x) - x[:, 5] + math.pi) % (2.0 * math.pi) - math.pi


def _steady(t: np.ndarray) -> np.ndarray:
    """The samples of the last :data:`STEADY_FRACTION` of the run's time."""
    return t >= t[0] + (1.0 - STEADY_FRACTION) * (t[-1] - t[0])


def path_metrics(run, law) -> dict[str, float]:
    """Cross-track RMS, largest and steady (mean of ``|y_e|`` over the last 20 %), the vertical errors, the
    waypoints reached and the mission time, and for ALOS its crab-angle estimate beside the true crab angle.

    ``waypoints_reached`` counts the waypoints after the first that the run switched past (and the last,
    when the run ended there); ``mission_time`` is the time it reached the last one, NaN if it did not.
    """
    from auvsim.simulation.integrate6 import STATUS_COMPLETE6

    y_e = run.signal("cross_track_error")
    z_e = run.signal("vertical_track_error")
    steady = _steady(run.t)
    complete = run.status == STATUS_COMPLETE6
    legs = int(run.signal("leg")[-1])
    out = {"cross_track_rmse": float(np.sqrt(np.mean(y_e ** 2))), "cross_track_max": float(np.abs(y_e).max()),
           "cross_track_steady": float(np.mean(np.abs(y_e[steady]))),
           "vertical_track_rmse": float(np.sqrt(np.mean(z_e ** 2))), "vertical_track_max": float(np.abs(z_e).max()),
           "waypoints_reached": float(legs + (1 if complete else 0)), "waypoints": float(law.path.legs),
           "mission_time": float(run.t[-1]) if complete else math.nan,
           "crab_angle_steady": float(np.mean(crab_angle(run.x[steady])))}
    if "crab_angle_estimate" in run.law_labels:
        out["crab_angle_estimate"] = float(run.signal("crab_angle_estimate")[-1])
    return out
