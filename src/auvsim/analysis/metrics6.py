"""The metrics of a 6-DOF run: final position and speed, attitude, the force the actuators fell short of;
with a path-following law, its path metrics too (:func:`scenario_metrics6`)."""

from __future__ import annotations

import numpy as np

from auvsim.analysis.guidance6 import path_metrics

__all__ = ["metrics6", "scenario_metrics6"]


def metrics6(run) -> dict[str, float]:
    """Final position and speed, largest roll and pitch, final heading rate, largest shortfall of the force.

    ``max_force_shortfall`` is the largest ``|tau_demand - tau|`` over the rows and samples [N or N m]:
    0 without actuators; with them, what saturation, lags and unserved rows cost.
    """
    x = run.x
    return {"final_x": float(x[-1, 0]), "final_y": float(x[-1, 1]), "final_z": float(x[-1, 2]),
            "final_speed": float(np.linalg.norm(x[-1, 6:9])), "max_abs_roll": float(np.abs(x[:, 3]).max()),
            "max_abs_pitch": float(np.abs(x[:, 4]).max()), "final_r": float(x[-1, 11]),
            "max_force_shortfall": float(np.abs(run.tau_demand - run.tau).max())}


def scenario_metrics6(run, scenario) -> dict[str, float]:
    """:func:`metrics6` of ``run``, and with the scenario's guidance its :func:`~auvsim.analysis.guidance6.path_metrics`."""
    out = metrics6(run)
    if scenario.guidance is not None:
        out.update(path_metrics(run, scenario.guidance))
    return out
