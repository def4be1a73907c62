"""A sinusoid about a straight line: the weaving path used to test path following and steering.

Written once, as the kernel :func:`sine_path`, which both engines run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from auvsim.core.kernels import block_layout, kernel
from auvsim.guidance.trajectories.base import Trajectory

__all__ = ["SineTrajectory", "sine_path", "SINE"]

#: Float block of :func:`sine_path`: start (3), the line's direction (cos, sin of its heading), speed,
#: amplitude, the lateral rate ``2 pi speed / wavelength``, dive rate and the line's heading.
SINE = block_layout(start=3, direction=2, speed=1, amplitude=1, rate=1, dive_rate=1, heading=1)
_S, _D, _U, _A, _K, _Z, _H = (SINE[k] for k in ("start", "direction", "speed", "amplitude", "rate",
                                                "dive_rate", "heading"))


@kernel
def sine_path(p, q, t, ref):
    """The weaving path at ``t`` into the reference row; returns the line's heading.

    Along the line ``s = speed t``; across it ``l = A sin(k t)`` with
    ``k = 2 pi speed / wavelength``; the position is
    ``start + s (cos chi, sin chi) + l (-sin chi, cos chi)``.  The tangent
    turns less than pi/2 from the line's heading ``chi``, which therefore
    picks its 2 pi branch.
    """
    c = p[_D]
    s = p[_D + 1]
    u = p[_U]
    a = p[_A]
    k = p[_K]
    sn = np.sin(k * t)
    cs = np.cos(k * t)
    along = u * t
    lat = a * sn
    lat1 = a * k * cs
    lat2 = -a * k * k * sn
    lat3 = -a * k * k * k * cs
    ref[0] = p[_S] + along * c - lat * s
    ref[1] = p[_S + 1] + along * s + lat * c
    ref[2] = p[_S + 2] + p[_Z] * t
    ref[4] = u * c - lat1 * s
    ref[5] = u * s + lat1 * c
    ref[6] = p[_Z]
    ref[8] = -lat2 * s
    ref[9] = lat2 * c
    ref[10] = 0.0
    ref[12] = -lat3 * s
    ref[13] = lat3 * c
    return p[_H]


@dataclass(frozen=True)
class SineTrajectory(Trajectory):
    """A sinusoid about a straight line at constant speed along it.

    With ``chi = heading``, ``s = speed t`` and ``l = amplitude sin(2 pi s / wavelength)``:
    ``(x_d, y_d) = start + s (cos chi, sin chi) + l (-sin chi, cos chi)``,
    ``z_d = z0 + dive_rate t``.  The path weaves from one side of the line to
    the other, turning both ways, so its tangent heading swings about ``chi``.

    Attributes
    ----------
    start : tuple of 3 float
        Position ``(x0, y0, z0)`` at t = 0 [m], on the line.
    heading : float
        Direction of the line ``chi`` [rad].
    speed : float
        Speed along the line, > 0 [m/s].
    amplitude : float
        Largest distance from the line, >= 0 [m].
    wavelength : float
        Distance along the line of one full weave, > 0 [m].
    dive_rate : float
        Rate of change of depth [m/s], positive diving.
    """

    kind: ClassVar[str] = "sine"

    start: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0), metadata={
        "unit": "m", "doc": "position (x0, y0, z0) at t = 0, on the line"})
    heading: float = field(default=0.0, metadata={
        "unit": "rad", "doc": "direction of the line from north, towards east"})
    speed: float = field(default=0.5, metadata={"unit": "m/s", "doc": "speed along the line, > 0"})
    amplitude: float = field(default=5.0, metadata={"unit": "m", "doc": "largest distance from the line, >= 0"})
    wavelength: float = field(default=50.0, metadata={
        "unit": "m", "doc": "distance along the line of one full weave, > 0"})
    dive_rate: float = field(default=0.0, metadata={
        "unit": "m/s", "doc": "rate of change of depth, positive diving"})

    kernel = staticmethod(sine_path)

    def __post_init__(self) -> None:
        self._set_vector("start", 3)
        self._set_float("heading")
        self._set_float("speed", positive=True)
        self._set_float("amplitude", nonneg=True)
        self._set_float("wavelength", positive=True)
        self._set_float("dive_rate")

    def kernel_inputs(self) -> tuple[tuple[float, ...], tuple[int, ...]]:
        """The :data:`SINE` block."""
        rate = 2.0 * math.pi * self.speed / self.wavelength
        return (*self.start, math.cos(self.heading), math.sin(self.heading), self.speed, self.amplitude,
                rate, self.dive_rate, self.heading), ()

    @property
    def horizontal_period(self) -> None:
        """None: the path does not close."""
        return None

    @property
    def moves_depth(self) -> bool:
        """True when ``dive_rate`` is nonzero."""
        return self.dive_rate != 0.0
