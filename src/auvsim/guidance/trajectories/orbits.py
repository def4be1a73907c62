"""Closed orbits at a steady rate: the circle and the helix of the paper's Section V, and the figure eight.

:class:`CircleTrajectory` and :class:`HelixTrajectory` are the paper's 2-D and
3-D references; :class:`FigureEightTrajectory` (a lemniscate of Gerono) turns
both ways, so its heading swings instead of winding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from auvsim.core.kernels import block_layout, kernel
from auvsim.guidance.trajectories.base import Trajectory

__all__ = ["CircleTrajectory", "HelixTrajectory", "FigureEightTrajectory", "circle_path", "figure_eight_path",
           "CIRCLE", "FIGURE_EIGHT"]

_TWO_PI = 2.0 * math.pi

#: Float block of :func:`circle_path`: centre (2), radius, rate, phase, depth, dive rate, the heading's
#: offset from the polar angle (``sign(omega) pi/2``), and the amplitudes of the derivatives
#: ``(-R w, R w)``, ``-R w^2`` and ``(R w^3, -R w^3)``, formed once from the fields.
CIRCLE = block_layout(center=2, radius=1, omega=1, phase=1, depth=1, dive_rate=1, offset=1,
                      velocity=2, acceleration=1, jerk=2)
_CC, _CR, _CW, _CP, _CD, _CZ, _CO, _CV, _CA, _CJ = (CIRCLE[k] for k in (
    "center", "radius", "omega", "phase", "depth", "dive_rate", "offset", "velocity", "acceleration", "jerk"))
#: Float block of :func:`figure_eight_path`: centre (2), half-widths a and b, rate, depth, the heading
#: reference ``-sign(omega) pi/2``, and the amplitudes of the derivatives ``(a w, 2 b w)``,
#: ``(-a w^2, -4 b w^2)`` and ``(-a w^3, -8 b w^3)``.
FIGURE_EIGHT = block_layout(center=2, a=1, b=1, omega=1, depth=1, heading=1, velocity=2, acceleration=2,
                            jerk=2)
_EC, _EA, _EB, _EW, _ED, _EH, _EV, _EAC, _EJ = (FIGURE_EIGHT[k] for k in (
    "center", "a", "b", "omega", "depth", "heading", "velocity", "acceleration", "jerk"))


@kernel
def circle_path(p, q, t, ref):
    """The circle (or helix) at ``t`` into the reference row; returns the polar angle plus the offset."""
    theta = p[_CW] * t + p[_CP]
    c = np.cos(theta)
    s = np.sin(theta)
    ref[0] = p[_CC] + p[_CR] * c
    ref[1] = p[_CC + 1] + p[_CR] * s
    ref[2] = p[_CD] + p[_CZ] * t
    ref[4] = p[_CV] * s
    ref[5] = p[_CV + 1] * c
    ref[6] = p[_CZ]
    ref[8] = p[_CA] * c
    ref[9] = p[_CA] * s
    ref[10] = 0.0
    ref[12] = p[_CJ] * s
    ref[13] = p[_CJ + 1] * c
    return theta + p[_CO]


@kernel
def figure_eight_path(p, q, t, ref):
    """The figure eight at ``t`` into the reference row; returns its constant heading reference."""
    w = p[_EW]
    s1 = np.sin(w * t)
    c1 = np.cos(w * t)
    s2 = np.sin(2.0 * w * t)
    c2 = np.cos(2.0 * w * t)
    ref[0] = p[_EC] + p[_EA] * s1
    ref[1] = p[_EC + 1] + p[_EB] * s2
    ref[2] = p[_ED]
    ref[4] = p[_EV] * c1
    ref[5] = p[_EV + 1] * c2
    ref[6] = 0.0
    ref[8] = p[_EAC] * s1
    ref[9] = p[_EAC + 1] * s2
    ref[10] = 0.0
    ref[12] = p[_EJ] * c1
    ref[13] = p[_EJ + 1] * c2
    return p[_EH]


@dataclass(frozen=True)
class CircleTrajectory(Trajectory):
    """Circular orbit at constant depth (the paper's Section V reference).

    ``x_d = cx + R cos(omega t + phase)``, ``y_d = cy + R sin(omega t + phase)``,
    ``z_d = depth``; the heading is ``psi_d = omega t + phase + sign(omega) pi/2``
    and ``psi_d' = omega``.

    Attributes
    ----------
    center : tuple of 2 float
        Centre ``(cx, cy)`` [m].
    radius : float
        Radius ``R`` > 0 [m].
    omega : float
        Angular rate [rad/s], nonzero; negative for a clockwise orbit.
    phase : float
        Angle of the start point seen from the centre [rad].
    depth : float
        Depth ``z_d`` [m], positive down.
    """

    kind: ClassVar[str] = "circle"

    center: tuple[float, float] = field(default=(0.0, 0.0), metadata={
        "unit": "m", "doc": "centre (cx, cy), north and east"})
    radius: float = field(default=10.0, metadata={"unit": "m", "doc": "radius R, > 0"})
    omega: float = field(default=0.05, metadata={
        "unit": "rad/s", "doc": "angular rate, nonzero; positive turns from north (x) towards east (y)"})
    phase: float = field(default=0.0, metadata={
        "unit": "rad", "doc": "angle of the start point seen from the centre, from north (x) towards east (y)"})
    depth: float = field(default=0.0, metadata={"unit": "m", "doc": "depth z_d, positive down"})

    def __post_init__(self) -> None:
        self._set_vector("center", 2)
        self._set_float("radius", positive=True)
        self._set_rate("omega")
        self._set_float("phase")
        self._set_float("depth")

    def _dive_rate(self) -> float:
        return 0.0

    kernel = staticmethod(circle_path)

    def kernel_inputs(self) -> tuple[tuple[float, ...], tuple[int, ...]]:
        """The :data:`CIRCLE` block."""
        rad, w = self.radius, self.omega
        return (*self.center, rad, w, self.phase, self.depth, self._dive_rate(), math.copysign(math.pi / 2, w),
                -rad * w, rad * w, -rad * w**2, rad * w**3, -rad * w**3), ()

    @property
    def period(self) -> float | None:
        """``2 pi / |omega|`` [s] (None for a helix that changes depth)."""
        return None if self._dive_rate() else _TWO_PI / abs(self.omega)

    @property
    def horizontal_period(self) -> float:
        """``2 pi / |omega|`` [s]."""
        return _TWO_PI / abs(self.omega)

    @property
    def moves_depth(self) -> bool:
        """True when the depth changes (a helix with nonzero ``dive_rate``)."""
        return self._dive_rate() != 0.0


@dataclass(frozen=True)
class HelixTrajectory(CircleTrajectory):
    """Helix: the circular orbit of :class:`CircleTrajectory` with a steady dive.

    ``z_d = depth + dive_rate t``; everything else as for the circle (the
    paper's 3-D orbit of Section V).  :attr:`period` is None unless
    ``dive_rate`` is 0; :attr:`horizontal_period` is ``2 pi / |omega|``.

    Attributes
    ----------
    dive_rate : float
        Rate of change of depth [m/s], positive diving (z down), negative rising.
    """

    kind: ClassVar[str] = "helix"

    dive_rate: float = field(default=0.02, metadata={
        "unit": "m/s", "doc": "rate of change of depth, positive diving; z_d = depth + dive_rate t"})

    def __post_init__(self) -> None:
        super().__post_init__()
        self._set_float("dive_rate")

    def _dive_rate(self) -> float:
        return self.dive_rate


@dataclass(frozen=True)
class FigureEightTrajectory(Trajectory):
    """Figure eight (lemniscate of Gerono) at constant depth.

    ``x_d = cx + a sin(omega t)``, ``y_d = cy + b sin(2 omega t)``,
    ``z_d = depth``: a smooth closed curve through the centre with a lobe on
    each side of it along x, half-width ``a`` along x and ``b`` along y,
    traversed once per period ``2 pi / |omega|``.  With ``omega > 0`` it
    leaves the centre towards ``+x, +y`` and runs the ``x > 0`` lobe
    clockwise and the ``x < 0`` lobe counter-clockwise.  Its tangent heading
    swings between two extremes and returns to the same value after every
    period (the turning number of a figure eight is 0).

    Attributes
    ----------
    center : tuple of 2 float
        Crossing point ``(cx, cy)`` [m].
    a, b : float
        Half-widths along x and y, > 0 [m].
    omega : float
        Rate of the parameter ``omega t`` [rad/s], nonzero; its sign sets the
        direction of travel.
    depth : float
        Depth ``z_d`` [m], positive down.
    """

    kind: ClassVar[str] = "figure-eight"

    center: tuple[float, float] = field(default=(0.0, 0.0), metadata={
        "unit": "m", "doc": "crossing point (cx, cy), north and east"})
    a: float = field(default=10.0, metadata={"unit": "m", "doc": "half-width along x (north), > 0"})
    b: float = field(default=5.0, metadata={"unit": "m", "doc": "half-width along y (east), > 0"})
    omega: float = field(default=0.05, metadata={
        "unit": "rad/s", "doc": "rate of the parameter omega t, nonzero; its sign sets the direction"})
    depth: float = field(default=0.0, metadata={"unit": "m", "doc": "depth z_d, positive down"})

    def __post_init__(self) -> None:
        self._set_vector("center", 2)
        self._set_float("a", positive=True)
        self._set_float("b", positive=True)
        self._set_rate("omega")
        self._set_float("depth")

    kernel = staticmethod(figure_eight_path)

    def kernel_inputs(self) -> tuple[tuple[float, ...], tuple[int, ...]]:
        """The :data:`FIGURE_EIGHT` block.  The heading reference is ``-sign(omega) pi/2``: the
        velocity never points along +y for omega > 0 (x' = 0 forces y' = -2 b omega), nor along -y
        for omega < 0, so the tangent heading stays strictly within pi of it."""
        a, b, w = self.a, self.b, self.omega
        return (*self.center, a, b, w, self.depth, -math.copysign(math.pi / 2, w),
                a * w, 2 * b * w, -a * w**2, -4 * b * w**2, -a * w**3, -8 * b * w**3), ()

    @property
    def period(self) -> float:
        """``2 pi / |omega|`` [s]."""
        return _TWO_PI / abs(self.omega)

    @property
    def moves_depth(self) -> bool:
        """False: the depth is constant."""
        return False
