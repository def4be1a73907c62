"""Sweeps of a 6-DOF scenario: the names it can vary, the scenario of a sample, a sample's row.

Names that can be varied (:func:`sweep_parameters6`)
---------------------------------------------------
* ``current.speed`` [m/s] and ``current.direction`` [rad, the direction the water flows toward,
  from north toward east] of the horizontal current, and its components ``current.velocity[0]``
  (north), ``[1]`` (east), ``[2]`` (down) [m/s];
  (the two forms are not varied together: the polar one would override the components);
* ``x0.<state>``, ``duration``, ``ballast``;
* the guidance's numbers: ``guidance.lookahead``, ``guidance.kappa``, ``guidance.gamma``,
  ``guidance.speed``, ``guidance.path.acceptance_radius`` (a circle's ``guidance.path.radius`` and
  ``.depth``), ``guidance.gains.<gain>``;
* the autopilot's: ``autopilot.speed``, ``autopilot.heading_rate``, ``autopilot.depth``,
  ``autopilot.gains.<gain>``;
* the vehicle's scalars: ``W``, ``B`` [N], ``m`` [kg].

A sample's row holds the 6-DOF metrics (:func:`auvsim.analysis.metrics6.metrics6`) and, with guidance,
the path metrics (:func:`auvsim.analysis.guidance6.path_metrics`); its stored path is the x-y track
with the cross-track error as its error (NaN without guidance).
"""

from __future__ import annotations

import math
import tomllib
from typing import Any

import numpy as np

from auvsim.analysis.metrics6 import scenario_metrics6
from auvsim.core.errors import ConfigError
from auvsim.simulation.scenario6 import Scenario6, _set, scenario6_from_dict, scenario6_to_toml
from auvsim.vehicles.model6 import STATE6_NAMES

__all__ = ["sweep_parameters6", "sample_scenario6", "metric_names6", "run_sample6", "scenario6_identity",
           "scenario6_from_identity"]

_CURRENT_POLAR = ("current.speed", "current.direction")


def sweep_parameters6(s: Scenario6) -> dict[str, float]:
    """Every name a sweep of 6-DOF scenario ``s`` can vary, mapped to its nominal value (module docstring)."""
    vc = s.current
    out: dict[str, float] = {"current.speed": math.hypot(vc[0], vc[1]),
                             "current.direction": math.atan2(vc[1], vc[0])}
    out.update({f"current.velocity[{i}]": float(v) for i, v in enumerate(vc)})
    out.update({f"x0.{n}": float(v) for n, v in zip(STATE6_NAMES, s.x0)})
    out.update({"duration": s.duration, "ballast": s.ballast, "W": s.vehicle.W, "B": s.vehicle.B, "m": s.vehicle.m})
    if s.guidance is not None:
        g = s.guidance
        out.update({"guidance.lookahead": g.lookahead, "guidance.kappa": g.kappa, "guidance.gamma": g.gamma,
                    "guidance.speed": g.speed})
        out.update({f"guidance.path.{k}": float(v) for k, v in g.path.table().items()
                    if k in ("acceptance_radius", "radius", "depth")})
        out.update({f"guidance.gains.{k}": v for k, v in g.gains.items()})
    if s.autopilot is not None:
        a = s.autopilot
        out.update({"autopilot.speed": a.speed, "autopilot.heading_rate": a.heading_rate,
                    "autopilot.depth": a.depth})
        out.update({f"autopilot.gains.{k}": v for k, v in a.gains.items()})
    return out


def sample_scenario6(s: Scenario6, draws: dict[str, float]) -> Scenario6:
    """``s`` with the drawn values set (``current.speed`` and ``.direction`` keep each other's nominal value).

    Raises
    ------
    ValueError, TypeError
        When a drawn value is invalid (a negative lookahead...).
    """
    data = tomllib.loads(scenario6_to_toml(s))
    velocity = list(s.current)
    speed, direction = math.hypot(velocity[0], velocity[1]), math.atan2(velocity[1], velocity[0])
    for name, value in draws.items():
        if name == "current.speed":
            speed = value
        elif name == "current.direction":
            direction = value
        elif name.startswith("current.velocity["):
            velocity[int(name[len("current.velocity["):-1])] = value
        elif name in ("W", "B", "m"):
            data["vehicle"]["rigid_body"][name] = value
        else:
            _set(data, name, value)
    if any(n in draws for n in _CURRENT_POLAR):
        if not speed >= 0.0:
            raise ConfigError(f"current.speed = {speed!r} m/s drawn; a speed is not negative (the direction says "
                              "where the water goes)", field="current.speed")
        velocity[0], velocity[1] = speed * math.cos(direction), speed * math.sin(direction)
    data["current"] = {"velocity": velocity}
    return scenario6_from_dict(data)


def scenario6_identity(s: Scenario6) -> dict[str, Any]:
    """The scenario's part of a study's identity: plain JSON that rebuilds it exactly."""
    return {"dof": 6, "toml": scenario6_to_toml(s)}


def scenario6_from_identity(data: dict[str, Any]) -> Scenario6:
    if not isinstance(data.get("toml"), str):
        raise ConfigError("sweep identity: a 6-DOF scenario is stored as its TOML text", field="scenario")
    return scenario6_from_dict(tomllib.loads(data["toml"]))


def metric_names6(s: Scenario6) -> list[str]:
    """The metric columns of a sample of ``s``, in order: those of a one-step run of it (no list kept apart)."""
    return list(scenario_metrics6(s.replace(duration=s.dt).run(), s))


def run_sample6(s: Scenario6, points: int) -> tuple[str, str, dict[str, float], dict[str, np.ndarray]]:
    """Run ``s``: its status (``ok`` or ``diverged``), message, metrics and path on ``points`` times."""
    run = s.run()
    metrics = scenario_metrics6(run, s)
    grid = np.linspace(0.0, s.duration, points)
    inside = grid <= run.t[-1] * (1.0 + 1e-12)
    error = (np.abs(run.signal("cross_track_error")) if s.guidance is not None else np.full(run.t.size, np.nan))
    path = {"path_t": grid.astype(np.float32)}
    for name, series in (("path_x", run.x[:, 0]), ("path_y", run.x[:, 1]), ("path_error", error)):
        path[name] = np.where(inside, np.interp(grid, run.t, series), np.nan).astype(np.float32)
    return ("ok" if run.success else "diverged"), run.message, metrics, path
