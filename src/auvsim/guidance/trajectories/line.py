"""The straight line at constant speed (and steady dive), e.g. for linear (LQR) tracking."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

from auvsim.core.kernels import block_layout, kernel
from auvsim.guidance.trajectories.base import Trajectory

__all__ = ["LineTrajectory", "line_path", "LINE"]

#: Float block of :func:`line_path`: start (x0, y0, z0), velocity (3) and heading.
LINE = block_layout(start=3, velocity=3, heading=1)
_S, _V, _H = LINE["start"], LINE["velocity"], LINE["heading"]


@kernel
def line_path(p, q, t, ref):
    """The line at ``t`` into the reference row: ``start + t velocity``; returns its heading."""
    for j in range(3):
        ref[j] = p[_S + j] + t * p[_V + j]
        ref[4 + j] = p[_V + j]
        ref[8 + j] = 0.0
    ref[12] = 0.0
    ref[13] = 0.0
    return p[_H]


@dataclass(frozen=True)
class LineTrajectory(Trajectory):
    """Straight line at constant speed, e.g. for linear (LQR) tracking demos.

    ``x_d = x0 + speed cos(heading) t``, ``y_d = y0 + speed sin(heading) t``,
    ``z_d = z0 + dive_rate t``; ``psi_d = heading`` always (also when
    ``speed`` is 0, a point held or a vertical dive).

    Attributes
    ----------
    start : tuple of 3 float
        Position ``(x0, y0, z0)`` at t = 0 [m].
    heading : float
        Direction of travel in the horizontal plane [rad], returned as given.
    speed : float
        Horizontal speed >= 0 [m/s].
    dive_rate : float
        Rate of change of depth [m/s], positive diving.
    """

    kind: ClassVar[str] = "line"

    start: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0), metadata={
        "unit": "m", "doc": "position (x0, y0, z0) at t = 0"})
    heading: float = field(default=0.0, metadata={
        "unit": "rad", "doc": "direction of travel from north, towards east; also psi_d"})
    speed: float = field(default=0.5, metadata={"unit": "m/s", "doc": "horizontal speed, >= 0"})
    dive_rate: float = field(default=0.0, metadata={
        "unit": "m/s", "doc": "rate of change of depth, positive diving"})

    def __post_init__(self) -> None:
        self._set_vector("start", 3)
        self._set_float("heading")
        self._set_float("speed", nonneg=True)
        self._set_float("dive_rate")

    kernel = staticmethod(line_path)

    def kernel_inputs(self) -> tuple[tuple[float, ...], tuple[int, ...]]:
        """Start, velocity ``(speed cos(heading), speed sin(heading), dive_rate)`` and heading (:data:`LINE`)."""
        velocity = (self.speed * math.cos(self.heading), self.speed * math.sin(self.heading), self.dive_rate)
        return (*self.start, *velocity, self.heading), ()

    @property
    def moves_depth(self) -> bool:
        """True when ``dive_rate`` is nonzero."""
        return self.dive_rate != 0.0
