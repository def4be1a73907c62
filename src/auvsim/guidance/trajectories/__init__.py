"""Reference trajectories ``eta_d(t) = [x_d, y_d, z_d, psi_d]`` for tracking, one module per kind.

* :mod:`~auvsim.guidance.trajectories.base`: :class:`Trajectory`, the pose and
  its derivatives from a kind's path, and the tangent heading (:data:`SPEED_EPS`);
* :mod:`~auvsim.guidance.trajectories.orbits`: :class:`CircleTrajectory`,
  :class:`HelixTrajectory` (the paper's Section V references) and
  :class:`FigureEightTrajectory`;
* :mod:`~auvsim.guidance.trajectories.line`: :class:`LineTrajectory`;
* :mod:`~auvsim.guidance.trajectories.waypoints`: :class:`WaypointTrajectory`;
* :mod:`~auvsim.guidance.trajectories.sine`: :class:`SineTrajectory`, a weave about a line;
* :mod:`~auvsim.guidance.trajectories.registry`: :data:`TRAJECTORIES` (kind ->
  class) and :func:`trajectory_from_dict`, which reads a scenario's table.

Adding a kind: a module with a frozen dataclass subclass of :class:`Trajectory`
whose path is a kernel (``kernel`` and ``kernel_inputs``; it then runs on both
engines), one entry in :data:`TRAJECTORIES`, and its name re-exported here.
"""

from auvsim.guidance.trajectories.base import SPEED_EPS, Trajectory
from auvsim.guidance.trajectories.line import LineTrajectory
from auvsim.guidance.trajectories.orbits import CircleTrajectory, FigureEightTrajectory, HelixTrajectory
from auvsim.guidance.trajectories.registry import TRAJECTORIES, trajectory_from_dict
from auvsim.guidance.trajectories.sine import SineTrajectory
from auvsim.guidance.trajectories.waypoints import WaypointTrajectory

__all__ = [
    "SPEED_EPS",
    "Trajectory",
    "CircleTrajectory",
    "HelixTrajectory",
    "FigureEightTrajectory",
    "LineTrajectory",
    "WaypointTrajectory",
    "SineTrajectory",
    "TRAJECTORIES",
    "trajectory_from_dict",
]
