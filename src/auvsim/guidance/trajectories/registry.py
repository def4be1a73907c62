"""The registry of trajectory kinds, and building a trajectory from a scenario table.

Scenario files describe a trajectory as a table with a ``kind`` key (a name in
:data:`TRAJECTORIES`) plus the fields of that kind, read by
:func:`trajectory_from_dict`; :meth:`~auvsim.guidance.trajectories.base.Trajectory.params`
writes them back.  A new kind is a module of this package and one entry here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import MISSING, fields
from typing import Any

from auvsim.core.config import check_keys
from auvsim.core.errors import ConfigError, ConfigTypeError, unknown_name
from auvsim.guidance.trajectories.base import Trajectory
from auvsim.guidance.trajectories.line import LineTrajectory
from auvsim.guidance.trajectories.orbits import CircleTrajectory, FigureEightTrajectory, HelixTrajectory
from auvsim.guidance.trajectories.sine import SineTrajectory
from auvsim.guidance.trajectories.waypoints import WaypointTrajectory

__all__ = ["TRAJECTORIES", "trajectory_from_dict"]

#: Registry: trajectory kind -> class.
TRAJECTORIES: dict[str, type[Trajectory]] = {
    cls.kind: cls
    for cls in (
        CircleTrajectory, HelixTrajectory, FigureEightTrajectory, LineTrajectory, WaypointTrajectory,
        SineTrajectory,
    )
}


def trajectory_from_dict(data: Mapping[str, Any]) -> Trajectory:
    """Build a trajectory from a scenario table: ``kind`` plus that kind's fields.

    Parameters
    ----------
    data : Mapping
        For example ``{"kind": "circle", "radius": 10.0, "omega": 0.05}``;
        missing fields take their defaults (SI units, radians).

    Raises
    ------
    ConfigError
        For a missing ``kind``, an unknown kind or field (with a close-match
        suggestion) or an invalid value; the message names
        ``trajectory.<field>``.
    """
    if not isinstance(data, Mapping):
        raise ConfigTypeError(f"trajectory must be a table, got {data!r}", field="trajectory")
    if "kind" not in data:
        raise ConfigError(
            f"missing key 'trajectory.kind'; choose one of: {', '.join(sorted(TRAJECTORIES))}",
            field="trajectory.kind",
        )
    kind = data["kind"]
    if not isinstance(kind, str):
        raise ConfigTypeError(f"trajectory.kind must be a string, got {kind!r}", field="trajectory.kind")
    if kind not in TRAJECTORIES:
        raise unknown_name("trajectory", kind, TRAJECTORIES)
    cls = TRAJECTORIES[kind]
    init = [f for f in fields(cls) if f.init]
    required = [f.name for f in init if f.default is MISSING and f.default_factory is MISSING]
    check_keys(data, ["kind", *(f.name for f in init)], "trajectory", required=required)
    return cls(**{k: v for k, v in data.items() if k != "kind"})
