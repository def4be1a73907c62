"""Line-of-sight guidance along straight legs between waypoints: LOS, ILOS and ALOS.

A path is a list of waypoints ``p_k = (N_k, E_k, D_k)`` [m] (:class:`WaypointPath`).  On leg ``k``
(from ``p_k`` to ``p_k+1``) the vehicle's horizontal position is expressed in the leg's frame, rotated
by the leg's azimuth ``pi_h = atan2(E_k+1 - E_k, N_k+1 - N_k)`` (Fossen 2021, Sec. 12.4):

    x_e =  (N - N_k) cos(pi_h) + (E - E_k) sin(pi_h)     along-track distance from p_k
    y_e = -(N - N_k) sin(pi_h) + (E - E_k) cos(pi_h)     cross-track error (positive: right of the leg)

The depth of the path along the leg is linear in ``x_e``, its elevation
``pi_v = atan2(-(D_k+1 - D_k), L_k)`` (positive: climbing) and the vertical error is
``z_e = (z - z_path) cos(pi_v)`` (positive: below the path).  Before the leg's start and past its end
the depth is held at the end's and the path is level there (``pi_v = 0``).

The laws (registry :data:`GUIDANCE_LAWS`) give the desired heading from ``y_e`` and their own state
``s``, which the run integrates with the vehicle (``Delta``: lookahead distance [m]):

- ``los``:  ``psi_d = pi_h - atan(y_e / Delta)``; no state;
- ``ilos`` (Borhaug, Pavlov and Pettersen 2008): ``psi_d = pi_h - atan((y_e + kappa s) / Delta)``,
  ``s_dot = Delta y_e / (Delta^2 + (y_e + kappa s)^2)``; ``s`` is the integral of the cross-track error;
- ``alos`` (Fossen 2023): ``psi_d = pi_h - s - atan(y_e / Delta)``,
  ``s_dot = gamma Delta y_e / sqrt(Delta^2 + y_e^2)``; ``s`` is the estimate of the crab angle.

Legs switch by the along-track rule: to leg ``k + 1`` once ``L_k - x_e <= R`` (the acceptance radius),
which a vehicle inside the circle of radius ``R`` about ``p_k+1`` has met.

A circle (:class:`CirclePath`) is a path too: about a centre ``c`` of radius ``R_c``, flown clockwise
(``d = +1``, seen from above: north, east, south) or counter-clockwise (``d = -1``), at one depth.
At position angle ``theta = atan2(E - c_E, N - c_N)`` its tangent is ``pi_h = theta + d pi / 2``, the
cross-track error ``y_e = d (R_c - rho)`` (``rho`` the distance from the centre: positive right of the
direction of travel), ``x_e = d R_c theta`` and ``z_e = z - depth``; it has no end.  :data:`PATHS`
is the registry of the kinds the kernels read; :data:`PATH_TABLES` that of a scenario's
``[guidance.path]`` kinds, which adds ``trajectory``: one of the 4-DOF scenarios' smooth curves
(:data:`auvsim.guidance.trajectories.TRAJECTORIES`) sampled into straight legs
(:func:`trajectory_path`).  All angles are radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar

import numpy as np

from auvsim.core.config import as_float
from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim.core.kernels import block_layout, dispatcher, kernel

__all__ = ["WaypointPath", "CirclePath", "PATHS", "PATH_TABLES", "trajectory_path", "LOS", "ILOS", "ALOS", "GUIDANCE_LAWS", "GUIDANCE_KINDS", "PATH", "MAX_WAYPOINTS",
           "leg_errors", "los_offset", "guidance_correction", "guidance_rate"]

#: Most waypoints of a path.
MAX_WAYPOINTS = 128
#: A path's block: its kind (0 waypoints, 1 circle), number of waypoints, acceptance radius [m], 1 to end at the
#: last waypoint, the waypoints (a circle: centre north and east, depth, radius, direction).
PATH = block_layout(kind=1, n=1, radius=1, finish=1, wp=3 * MAX_WAYPOINTS)
_KIND, _N, _R, _FINISH, _WP = PATH["kind"], PATH["n"], PATH["radius"], PATH["finish"], PATH["wp"]
#: The length of a leg that never ends (a circle's) [m].
ENDLESS = 1e300
#: Shortest horizontal leg [m].
MIN_LEG = 1e-3


@dataclass(frozen=True)
class WaypointPath:
    """Straight legs through ``waypoints`` (north, east, down [m]), switched within ``acceptance_radius`` [m].

    ``finish``: the mission ends when the last waypoint is reached; otherwise the last leg is
    followed on beyond it.
    """

    north: tuple
    east: tuple
    down: tuple | None = None
    acceptance_radius: float = 5.0
    finish: bool = True

    def __post_init__(self):
        columns = []
        for name in ("north", "east", "down"):
            value = getattr(self, name)
            if name == "down" and value is None:
                value = (0.0,) * len(columns[0])
            if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
                raise ConfigTypeError(f"guidance.path.{name} must be a list of numbers [m], got {value!r}",
                                      field=f"guidance.path.{name}")
            if not 2 <= len(value) <= MAX_WAYPOINTS:
                raise ConfigError(f"guidance.path.{name}: a path has 2 to {MAX_WAYPOINTS} waypoints, got {len(value)}",
                                  field=f"guidance.path.{name}")
            columns.append(tuple(as_float(x, f"guidance.path.{name}[{i}]", max_abs=1e7) for i, x in enumerate(value)))
            object.__setattr__(self, name, columns[-1])
        if not len(columns[0]) == len(columns[1]) == len(columns[2]):
            raise ConfigError(f"guidance.path: north, east and down must have as many waypoints, got "
                              f"{len(columns[0])}, {len(columns[1])} and {len(columns[2])}", field="guidance.path")
        object.__setattr__(self, "acceptance_radius",
                           as_float(self.acceptance_radius, "guidance.path.acceptance_radius", positive=True,
                                    max_abs=1e6))
        if not isinstance(self.finish, bool):
            raise ConfigTypeError(f"guidance.path.finish must be true or false, got {self.finish!r}",
                                  field="guidance.path.finish")
        wp = self.waypoints
        lengths = np.hypot(*np.diff(wp[:, :2], axis=0).T)
        for k, length in enumerate(lengths):
            if not length >= MIN_LEG:
                raise ConfigError(f"guidance.path: leg {k} (waypoint {k} to {k + 1}) has no horizontal length; a leg "
                                  "must move at least 1 mm north or east", field="guidance.path")

    @property
    def waypoints(self) -> np.ndarray:
        """The waypoints, shape (n, 3): north, east, down [m]."""
        return np.column_stack([self.north, self.east, self.down])

    kind: ClassVar[str] = "waypoints"

    @property
    def legs(self) -> int:
        return len(self.north) - 1

    def outline(self) -> np.ndarray:
        """Points to draw the path through (north, east, down), shape (n, 3)."""
        return self.waypoints

    def table(self) -> dict:
        """The ``[guidance.path]`` table that builds it again."""
        return {"kind": self.kind, "north": list(self.north), "east": list(self.east), "down": list(self.down),
                "acceptance_radius": self.acceptance_radius, "finish": self.finish}

    def pack(self) -> np.ndarray:
        """The block :data:`PATH`."""
        block = np.zeros(PATH["size"])
        block[_N], block[_R], block[_FINISH] = len(self.north), self.acceptance_radius, float(self.finish)
        block[_WP:_WP + 3 * len(self.north)] = self.waypoints.ravel()
        return block


@dataclass(frozen=True)
class CirclePath:
    """A circle about ``center`` (north, east [m]) of ``radius`` [m] at ``depth`` [m], flown ``clockwise``
    (seen from above) or ``counterclockwise``; it has no end."""

    center: tuple = (0.0, 0.0)
    radius: float = 50.0
    depth: float = 0.0
    direction: str = "clockwise"

    kind: ClassVar[str] = "circle"
    legs: ClassVar[int] = 0
    finish: ClassVar[bool] = False

    def __post_init__(self):
        if isinstance(self.center, (str, bytes)) or not hasattr(self.center, "__len__") or len(self.center) != 2:
            raise ConfigTypeError(f"guidance.path.center must be [north, east] in metres, got {self.center!r}",
                                  field="guidance.path.center")
        object.__setattr__(self, "center", tuple(as_float(c, f"guidance.path.center[{i}]", max_abs=1e7)
                                                 for i, c in enumerate(self.center)))
        object.__setattr__(self, "radius", as_float(self.radius, "guidance.path.radius", positive=True, max_abs=1e6))
        object.__setattr__(self, "depth", as_float(self.depth, "guidance.path.depth", max_abs=1e4))
        if not isinstance(self.direction, str) or self.direction not in _DIRECTIONS:
            raise ConfigError(f"guidance.path.direction must be one of {', '.join(_DIRECTIONS)}, got "
                              f"{self.direction!r}", field="guidance.path.direction")

    @property
    def waypoints(self) -> np.ndarray:
        """None to mark: shape (0, 3)."""
        return np.zeros((0, 3))

    def outline(self, points: int = 361) -> np.ndarray:
        a = np.linspace(0.0, 2.0 * math.pi, points)
        return np.column_stack([self.center[0] + self.radius * np.cos(a), self.center[1] + self.radius * np.sin(a),
                                np.full(points, self.depth)])

    def table(self) -> dict:
        return {"kind": self.kind, "center": list(self.center), "radius": self.radius, "depth": self.depth,
                "direction": self.direction}

    def pack(self) -> np.ndarray:
        block = np.zeros(PATH["size"])
        block[_KIND] = 1.0
        block[_WP:_WP + 5] = (*self.center, self.depth, self.radius, _DIRECTIONS[self.direction])
        return block


_DIRECTIONS = MappingProxyType({"clockwise": 1.0, "counterclockwise": -1.0})
#: Registry: a packed path's ``kind`` -> its class.
PATHS = MappingProxyType({cls.kind: cls for cls in (WaypointPath, CirclePath)})


def trajectory_path(trajectory, duration: float, points: int = 64, acceptance_radius: float = 2.0,
                    finish: bool = True) -> WaypointPath:
    """A smooth curve of the 4-DOF scenarios, ``trajectory`` (a table such as ``{kind = "figure-eight", ...}``
    or a :class:`~auvsim.guidance.trajectories.base.Trajectory`), sampled at ``points`` times from 0 to
    ``duration`` [s] into straight legs; samples closer than a millimetre to the one before are dropped.
    """
    from auvsim.guidance.trajectories.base import Trajectory
    from auvsim.guidance.trajectories.registry import trajectory_from_dict

    if not isinstance(trajectory, Trajectory):
        try:
            trajectory = trajectory_from_dict(trajectory)
        except ConfigError as exc:  # named as this table's key
            raise type(exc)(f"guidance.path: {exc}", field=f"guidance.path.{exc.field}") from None
    duration = as_float(duration, "guidance.path.duration", positive=True, max_abs=1e7)
    if isinstance(points, bool) or not isinstance(points, int) or not 2 <= points <= MAX_WAYPOINTS:
        raise ConfigError(f"guidance.path.points must be an integer from 2 to {MAX_WAYPOINTS}, got {points!r}",
                          field="guidance.path.points")
    eta = trajectory.evaluate(np.linspace(0.0, duration, points))[0]
    keep = [0]
    for i in range(1, len(eta)):
        if math.hypot(eta[i, 0] - eta[keep[-1], 0], eta[i, 1] - eta[keep[-1], 1]) >= MIN_LEG:
            keep.append(i)
    if len(keep) < 2:
        raise ConfigError(f"guidance.path: the trajectory does not move over {duration:g} s", field="guidance.path")
    e = eta[keep]
    return WaypointPath(north=tuple(e[:, 0]), east=tuple(e[:, 1]), down=tuple(e[:, 2]),
                        acceptance_radius=acceptance_radius, finish=finish)


#: Registry: a scenario's ``[guidance.path]`` ``kind`` -> what builds it from the table's other keys.
PATH_TABLES = MappingProxyType({"waypoints": WaypointPath, "circle": CirclePath, "trajectory": trajectory_path})


@kernel
def circle_errors(q, o, x, y, z):
    """:func:`leg_errors` of the circle of block ``q[o:]`` (module docstring); its length is :data:`ENDLESS`."""
    a = o + _WP
    dn = x - q[a]
    de = y - q[a + 1]
    direction = q[a + 4]
    theta = math.atan2(de, dn)
    x_e = direction * q[a + 3] * theta
    y_e = direction * (q[a + 3] - math.sqrt(dn * dn + de * de))
    return x_e, y_e, z - q[a + 2], theta + direction * 0.5 * math.pi, 0.0, ENDLESS, q[a + 2]


@kernel
def leg_errors(q, o, k, x, y, z):
    """On leg ``k`` of the path block ``q[o:]``: ``(x_e, y_e, z_e, pi_h, pi_v, L, z_path)`` at position ``(x, y, z)``.

    ``L`` is the leg's horizontal length [m], ``z_path`` the path's depth there [m]; the other symbols
    are the module docstring's.  A circle's block gives :func:`circle_errors`.
    """
    if q[o + _KIND] == 1.0:
        return circle_errors(q, o, x, y, z)
    a = o + _WP + 3 * k
    dn = q[a + 3] - q[a]
    de = q[a + 4] - q[a + 1]
    dd = q[a + 5] - q[a + 2]
    length = math.sqrt(dn * dn + de * de)
    pi_h = math.atan2(de, dn)
    c = dn / length
    s = de / length
    x_e = (x - q[a]) * c + (y - q[a + 1]) * s
    y_e = -(x - q[a]) * s + (y - q[a + 1]) * c
    f = x_e / length
    pi_v = math.atan2(-dd, length)
    if f < 0.0:  # before the leg or past its end the path's depth is held: level there
        f = 0.0
        pi_v = 0.0
    elif f > 1.0:
        f = 1.0
        pi_v = 0.0
    z_path = q[a + 2] + f * dd
    z_e = (z - z_path) * math.cos(pi_v)
    return x_e, y_e, z_e, pi_h, pi_v, length, z_path


@kernel
def next_leg(q, o, k, x, y):
    """The leg after the along-track rule at ``(x, y)`` on leg ``k``; ``-1`` when the path is finished."""
    x_e, y_e, z_e, pi_h, pi_v, length, z_path = leg_errors(q, o, k, x, y, 0.0)
    if length - x_e > q[o + _R]:
        return k
    if k + 2 < int(q[o + _N]):
        return k + 1
    if q[o + _FINISH] != 0.0:
        return -1
    return k


@dataclass(frozen=True)
class LOS:
    """Proportional line of sight: ``psi_d = pi_h - atan(y_e / Delta)``."""

    name: ClassVar[str] = "los"
    state_label: ClassVar[str] = ""

    @staticmethod
    @kernel
    def correction_kernel(lookahead, kappa, gamma, y_e, s):
        return math.atan(y_e / lookahead)

    @staticmethod
    @kernel
    def rate_kernel(lookahead, kappa, gamma, y_e, s):
        return 0.0


@dataclass(frozen=True)
class ILOS:
    """Integral line of sight (Borhaug, Pavlov and Pettersen 2008); its state is the cross-track integral [s]
    (its rate is about ``y_e / Delta`` near the path; ``kappa`` [m/s] turns it into metres)."""

    name: ClassVar[str] = "ilos"
    state_label: ClassVar[str] = "ilos_integral"

    @staticmethod
    @kernel
    def correction_kernel(lookahead, kappa, gamma, y_e, s):
        return math.atan((y_e + kappa * s) / lookahead)

    @staticmethod
    @kernel
    def rate_kernel(lookahead, kappa, gamma, y_e, s):
        a = y_e + kappa * s
        return lookahead * y_e / (lookahead * lookahead + a * a)


@dataclass(frozen=True)
class ALOS:
    """Adaptive line of sight (Fossen 2023); its state is the crab-angle estimate [rad]."""

    name: ClassVar[str] = "alos"
    state_label: ClassVar[str] = "crab_angle_estimate"

    @staticmethod
    @kernel
    def correction_kernel(lookahead, kappa, gamma, y_e, s):
        return s + math.atan(y_e / lookahead)

    @staticmethod
    @kernel
    def rate_kernel(lookahead, kappa, gamma, y_e, s):
        return gamma * lookahead * y_e / math.sqrt(lookahead * lookahead + y_e * y_e)


#: Registry: name -> guidance law.  Kind ``i`` of the compiled dispatch is ``GUIDANCE_KINDS[i]``.
GUIDANCE_LAWS = MappingProxyType({cls.name: cls for cls in (LOS, ILOS, ALOS)})
GUIDANCE_KINDS = tuple(GUIDANCE_LAWS)
guidance_correction, _SRC_CORRECTION = dispatcher(tuple(c.correction_kernel for c in GUIDANCE_LAWS.values()),
                                                  "lookahead, kappa, gamma, y_e, s", "guidance_correction",
                                                  default=0.0)
guidance_rate, _SRC_RATE = dispatcher(tuple(c.rate_kernel for c in GUIDANCE_LAWS.values()),
                                      "lookahead, kappa, gamma, y_e, s", "guidance_rate", default=0.0)
guidance_correction, guidance_rate = kernel(guidance_correction), kernel(guidance_rate)
#: The generated dispatch sources, for the compiled engine's cache stamp.
GUIDANCE_DISPATCH_SOURCES = (_SRC_CORRECTION, _SRC_RATE)


def los_offset(lookahead: float, current_across: float, speed_through_water: float) -> float:
    """The steady cross-track error [m] of proportional LOS: ``Delta V_c / sqrt(U_r^2 - V_c^2)``.

    A vehicle moving through the water at ``U_r`` along its heading, in a current ``V_c`` across the
    leg (positive toward positive ``y_e``), holds the course of the leg only with its heading turned
    by ``-asin(V_c / U_r)`` into the current; proportional LOS asks for that heading only at
    ``y_e = Delta tan(asin(V_c / U_r))`` (docs/guidance.md).
    """
    lookahead = as_float(lookahead, "lookahead", positive=True)
    speed_through_water = as_float(speed_through_water, "speed_through_water", positive=True)
    current_across = as_float(current_across, "current_across")
    if not abs(current_across) < speed_through_water:
        raise ConfigError(f"a current of {current_across:g} m/s across the leg is not slower than the speed through "
                          f"the water, {speed_through_water:g} m/s: no heading holds the leg", field="current_across")
    return lookahead * current_across / math.sqrt(speed_through_water ** 2 - current_across ** 2)
