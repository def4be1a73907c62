"""Thrusters on a 6-DOF body: a fixed unit of thrust along a direction, at a position.

A thruster's state is its thrust [N]; it follows its command with a first-order lag within
``[min_thrust, max_thrust]`` (a tunnel thruster is symmetric, a main thruster may push more than it
pulls).  Its force on the body is ``thrust * b`` with the column ``b = [d, r x d]`` of its unit
direction ``d`` and position ``r`` (body axes, from the origin of the vehicle's model).

Thrusters are allocated together (:mod:`auvsim.actuators.allocation`): the thrusts that come
nearest to the demand in least squares within their limits, since a set of thrusters may be
redundant (more thrusters than rows they serve) or may not reach the demand.  The per-actuator
``thruster_allocate`` kernel is therefore only a placeholder the dispatch needs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from auvsim.actuators.body import check_name, positive
from auvsim.core.config import as_float, as_vector
from auvsim.core.errors import ConfigError
from auvsim.core.kernels import block_layout, kernel

__all__ = ["Thruster", "THRUSTER", "thruster_rate", "thruster_forces", "thruster_allocate", "thruster_steady"]

THRUSTER = block_layout(time_constant=1, min_thrust=1, max_thrust=1, column=6)
_T, _LO, _HI, _COL = THRUSTER["time_constant"], THRUSTER["min_thrust"], THRUSTER["max_thrust"], THRUSTER["column"]
#: Largest thrust magnitude a file may give [N].
MAX_THRUST = 1e7


@kernel
def thruster_rate(p, o, thrust, command):
    """``thrust_dot`` [N/s]: toward the command clipped to ``[min_thrust, max_thrust]``, lag ``time_constant``."""
    return (thruster_steady(p, o, command) - thrust) / p[o + _T]


@kernel
def thruster_steady(p, o, command):
    """The thrust [N] the thruster settles at under ``command``: within ``[min_thrust, max_thrust]``."""
    if command > p[o + _HI]:
        return p[o + _HI]
    if command < p[o + _LO]:
        return p[o + _LO]
    return command


@kernel
def thruster_forces(p, o, thrust, u_r, tau):
    """Add ``thrust * [d, r x d]`` to ``tau`` [N, N m] (``u_r`` is unused: no thrust deduction)."""
    for i in range(6):
        tau[i] += p[o + _COL + i] * thrust


@kernel
def thruster_allocate(p, o, demand, u_r):
    """0: thrusters are allocated together, by :func:`auvsim.actuators.allocation.allocate_thrusters`."""
    return 0.0


@dataclass(frozen=True)
class Thruster:
    """A fixed thruster: unit ``direction`` and ``position`` [m] in body axes, thrust limits [N], lag [s].

    ``direction`` is normalised unless it is a unit vector already (it must not be zero);
    ``min_thrust < max_thrust``, with 0 in between.
    """

    kind: ClassVar[str] = "thruster"
    unit: ClassVar[str] = "N"  # of the state, a thrust
    name: str
    direction: tuple
    position: tuple
    min_thrust: float
    max_thrust: float
    time_constant: float
    rate_kernel: ClassVar = staticmethod(thruster_rate)
    forces_kernel: ClassVar = staticmethod(thruster_forces)
    allocate_kernel: ClassVar = staticmethod(thruster_allocate)
    steady_kernel: ClassVar = staticmethod(thruster_steady)
    served_row: ClassVar[None] = None  # allocated as a set, not to one row

    def __post_init__(self):
        check_name(self.name)
        f = f"actuators.{self.name}"
        d = np.array(as_vector(self.direction, f"{f}.direction", 3))
        norm = float(np.linalg.norm(d))
        if not norm > 1e-9 or norm > 1e9:
            raise ConfigError(f"{f}.direction must be a non-zero vector, got {list(d)}", field=f"{f}.direction")
        if abs(norm - 1.0) > 1e-12:  # a unit vector is kept as given, so that a file reads back equal
            d = d / norm
        object.__setattr__(self, "direction", tuple(d.tolist()))
        r = as_vector(self.position, f"{f}.position", 3)
        if max(abs(x) for x in r) > 1e3:
            raise ConfigError(f"{f}.position must lie within 1000 m of the origin, got {list(r)}",
                              field=f"{f}.position")
        object.__setattr__(self, "position", tuple(r))
        lo = as_float(self.min_thrust, f"{f}.min_thrust", max_abs=MAX_THRUST)
        hi = as_float(self.max_thrust, f"{f}.max_thrust", max_abs=MAX_THRUST)
        if not lo <= 0.0 <= hi or not lo < hi:
            raise ConfigError(f"{f}: need min_thrust <= 0 <= max_thrust and min_thrust < max_thrust, got "
                              f"{lo:g} and {hi:g}", field=f"{f}.min_thrust")
        object.__setattr__(self, "min_thrust", lo)
        object.__setattr__(self, "max_thrust", hi)
        object.__setattr__(self, "time_constant", positive(self.time_constant, f"{f}.time_constant"))

    @property
    def column(self) -> np.ndarray:
        """``[d, r x d]``: the force and moment of one newton of thrust."""
        d, r = np.array(self.direction), np.array(self.position)
        return np.concatenate([d, np.cross(r, d)])

    @property
    def limit(self) -> float:
        """The largest thrust magnitude."""
        return max(-self.min_thrust, self.max_thrust)

    @property
    def bounds(self) -> tuple[float, float]:
        """The state's range."""
        return self.min_thrust, self.max_thrust

    def beyond(self, value: np.ndarray) -> np.ndarray:
        """Where ``value`` (thrusts or commands) lies beyond the limits."""
        return (value < self.min_thrust) | (value > self.max_thrust)

    def saturated(self, command: np.ndarray) -> np.ndarray:
        """Where the allocated ``command`` is held at a non-zero limit (allocation never asks for more).

        A limit of zero (a thruster that only pushes) does not count: a command of 0 is also what no
        demand gives.
        """
        margin = 1e-9 * (self.max_thrust - self.min_thrust)
        low = (command <= self.min_thrust + margin) & (self.min_thrust < 0.0)
        high = (command >= self.max_thrust - margin) & (self.max_thrust > 0.0)
        return low | high

    def pack(self) -> np.ndarray:
        return np.array([self.time_constant, self.min_thrust, self.max_thrust, *self.column])
