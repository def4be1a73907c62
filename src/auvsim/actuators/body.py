"""Actuators with states on a 6-DOF body: fins (rudder, stern planes) and propellers.

Each kind is a frozen configuration and three kernels (:mod:`auvsim.core.kernels`), written once for
both engines:

- ``<kind>_rate(p, o, state, command)``: the time derivative of the actuator's state (a fin's angle,
  a propeller's shaft speed) toward its command, through its limits and lag;
- ``<kind>_forces(p, o, state, u_r, tau)``: the forces and moments it adds to ``tau[0:6]`` on the
  body, from its state and the relative surge speed ``u_r``;
- ``<kind>_allocate(p, o, demand, u_r)``: the command that makes a demanded force: a propeller
  inverts its thrust for X, a fin its force on its primary row (the rudder's N, the stern planes'
  M) at the current speed.

``p[o:]`` is the actuator's parameter block (:meth:`pack`).  :data:`BODY_ACTUATORS` is the registry.
A fin is a first-order lag with an angle limit and a rate limit; its force is a coefficient per row
times ``u_r |u_r| delta`` (the SNAME ``Y_uudr u^2 delta_r`` form, its sign following the flow), so a
fin at rest in the water makes no force.  A propeller's shaft follows its command with a first-order
lag within ``+-max_speed``; it gives thrust ``k_T n|n|`` along x and the torque ``k_Q n|n|`` about x.
"""

from __future__ import annotations

from collections.abc import Mapping
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from auvsim.core.config import FrozenMap, as_float, check_keys
from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim.core.kernels import block_layout, kernel

__all__ = ["Fin", "Propeller", "BODY_ACTUATORS", "REMUS100_ACTUATORS", "fin_rate", "fin_forces", "fin_allocate",
           "propeller_rate", "propeller_forces", "propeller_allocate", "MIN_FIN_SPEED",
           "FIN", "PROPELLER", "ROWS"]

ROWS = ("X", "Y", "Z", "K", "M", "N")
FIN = block_layout(time_constant=1, max_angle=1, max_rate=1, force=6, primary=1)
PROPELLER = block_layout(time_constant=1, max_speed=1, k_T=1, k_Q=1)
_F_T, _F_MAX, _F_RATE, _F_FORCE, _F_PRIMARY = (FIN["time_constant"], FIN["max_angle"], FIN["max_rate"], FIN["force"],
                                               FIN["primary"])
#: Relative surge speed [m/s] below which a fin is not asked for anything (it can make no force).
MIN_FIN_SPEED = 0.05
#: Smallest largest coefficient of a fin [N/((m/s)^2 rad)]: allocation divides by it.
MIN_COEFFICIENT = 1e-6
_P_T, _P_MAX, _P_KT, _P_KQ = PROPELLER["time_constant"], PROPELLER["max_speed"], PROPELLER["k_T"], PROPELLER["k_Q"]


@kernel
def clip_symmetric(x, hi):
    """``x`` within ``[-hi, hi]``."""
    if x > hi:
        return hi
    if x < -hi:
        return -hi
    return x


@kernel
def fin_rate(p, o, delta, command):
    """``delta_dot`` [rad/s]: toward the command clipped to ``+-max_angle``, lag ``time_constant``, within ``+-max_rate``."""
    target = clip_symmetric(command, p[o + _F_MAX])
    return clip_symmetric((target - delta) / p[o + _F_T], p[o + _F_RATE])


@kernel
def fin_forces(p, o, delta, u_r, tau):
    """Add ``c_i u_r |u_r| delta`` to each row ``i`` of ``tau`` [N, N m]."""
    q = u_r * abs(u_r) * delta
    for i in range(6):
        tau[i] += p[o + _F_FORCE + i] * q


@kernel
def fin_allocate(p, o, demand, u_r):
    """The angle [rad] that makes the demand on the fin's primary row at this speed (0 below MIN_FIN_SPEED)."""
    if abs(u_r) < MIN_FIN_SPEED:
        return 0.0
    row = int(p[o + _F_PRIMARY])
    return demand[row] / (p[o + _F_FORCE + row] * u_r * abs(u_r))


@kernel
def propeller_allocate(p, o, demand, u_r):
    """The shaft speed [rad/s] whose thrust ``k_T n|n|`` is the demand on X."""
    return math.copysign(math.sqrt(abs(demand[0]) / p[o + _P_KT]), demand[0])


@kernel
def propeller_rate(p, o, n, command):
    """``n_dot`` [rad/s^2]: toward the command clipped to ``+-max_speed``, lag ``time_constant``."""
    return (clip_symmetric(command, p[o + _P_MAX]) - n) / p[o + _P_T]


@kernel
def propeller_forces(p, o, n, u_r, tau):
    """Add thrust ``k_T n|n|`` to X and torque ``k_Q n|n|`` to K [N, N m] (``u_r`` is unused: no K_T(J) map)."""
    s = n * abs(n)
    tau[0] += p[o + _P_KT] * s
    tau[3] += p[o + _P_KQ] * s


def _positive(value, field_name: str) -> float:
    return as_float(value, field_name, positive=True, max_abs=1e9)


def _check_name(name) -> None:
    if not isinstance(name, str) or not name:
        raise ConfigTypeError(f"an actuator's name must be a non-empty string, got {name!r}", field="actuators")


@dataclass(frozen=True)
class Fin:
    """A control surface: ``forces`` maps rows (X .. N) to coefficients [N/((m/s)^2 rad), N m/((m/s)^2 rad)].

    ``max_angle`` [rad], ``max_rate`` [rad/s] and ``time_constant`` [s] are positive.
    """

    kind: ClassVar[str] = "fin"
    name: str
    forces: Mapping[str, float]
    max_angle: float
    max_rate: float
    time_constant: float
    rate_kernel: ClassVar = staticmethod(fin_rate)
    forces_kernel: ClassVar = staticmethod(fin_forces)
    allocate_kernel: ClassVar = staticmethod(fin_allocate)

    def __post_init__(self):
        _check_name(self.name)
        if not isinstance(self.forces, Mapping) or not self.forces:
            raise ConfigTypeError(f"actuators.{self.name}.forces must be a table of rows (X .. N) to coefficients",
                                  field=f"actuators.{self.name}.forces")
        check_keys(self.forces, ROWS, f"actuators.{self.name}.forces")
        object.__setattr__(self, "forces", FrozenMap(
            {k: as_float(v, f"actuators.{self.name}.forces.{k}", max_abs=1e9) for k, v in self.forces.items()}))
        if max(abs(v) for v in self.forces.values()) < MIN_COEFFICIENT:
            raise ConfigError(f"actuators.{self.name}.forces: a fin needs a coefficient of at least "
                              f"{MIN_COEFFICIENT:g} in magnitude on some row", field=f"actuators.{self.name}.forces")
        for key in ("max_angle", "max_rate", "time_constant"):
            object.__setattr__(self, key, _positive(getattr(self, key), f"actuators.{self.name}.{key}"))

    @property
    def primary(self) -> int:
        """The row the fin is allocated to: its largest moment coefficient (N, M or K), else its largest force."""
        moments = [(abs(self.forces.get(r, 0.0)), ROWS.index(r)) for r in ("K", "M", "N")]
        forces = [(abs(self.forces.get(r, 0.0)), ROWS.index(r)) for r in ("X", "Y", "Z")]
        best = max(moments)
        return best[1] if best[0] > 0 else max(forces)[1]

    @property
    def limit(self) -> float:
        """The state's limit (the angle)."""
        return self.max_angle

    @property
    def served_row(self) -> int:
        return self.primary

    def pack(self) -> np.ndarray:
        return np.array([self.time_constant, self.max_angle, self.max_rate,
                         *(self.forces.get(row, 0.0) for row in ROWS), float(self.primary)])


@dataclass(frozen=True)
class Propeller:
    """A propeller on the x axis: thrust ``k_T n|n|`` [N/(rad/s)^2], torque ``k_Q n|n|`` [N m/(rad/s)^2].

    ``k_T``, ``max_speed`` [rad/s] and ``time_constant`` [s] are positive.
    """

    kind: ClassVar[str] = "propeller"
    name: str
    k_T: float
    k_Q: float
    max_speed: float
    time_constant: float
    rate_kernel: ClassVar = staticmethod(propeller_rate)
    forces_kernel: ClassVar = staticmethod(propeller_forces)
    allocate_kernel: ClassVar = staticmethod(propeller_allocate)

    def __post_init__(self):
        _check_name(self.name)
        object.__setattr__(self, "k_Q", as_float(self.k_Q, f"actuators.{self.name}.k_Q", max_abs=1e9))
        for key in ("max_speed", "time_constant", "k_T"):
            object.__setattr__(self, key, _positive(getattr(self, key), f"actuators.{self.name}.{key}"))

    @property
    def limit(self) -> float:
        """The state's limit (the shaft speed)."""
        return self.max_speed

    served_row: ClassVar[int] = 0  # X

    def pack(self) -> np.ndarray:
        return np.array([self.time_constant, self.max_speed, self.k_T, self.k_Q])


#: Registry: kind -> class, for actuators with states on a 6-DOF body.
BODY_ACTUATORS: dict[str, type] = {cls.kind: cls for cls in (Fin, Propeller)}


#: The actuators of the ``remus100`` preset (until the 6-DOF vehicle format holds them).  Fin
#: coefficients from Prestero (2001) as transcribed (docs/six_dof.md): rudder ``Y_uudr`` 9.64,
#: ``N_uudr`` -6.15; stern planes ``Z_uuds`` -9.64, ``M_uuds`` -6.15.  The sources give no fin limits:
#: +-15 deg and a 0.1 s lag as in Fossen's Python simulator, and 30 deg/s (an assumption).  The
#: propeller's ``n|n|`` fit is the pair (1.5698e-4 N, -2.242e-5 N m per (rad/s)^2) that gives the
#: thesis's cruise thrust 3.86 N and torque -0.543 N m at one shaft speed, 156.8 rad/s (1497 rpm);
#: the other transcribed pair gives 0.069 N m there.  Its limit, 1525 rpm, and its 0.5 s lag are
#: assumptions.
REMUS100_ACTUATORS = (
    Propeller("propeller", k_T=1.5698e-4, k_Q=-2.242e-5, max_speed=1525 * 2 * math.pi / 60, time_constant=0.5),
    Fin("rudder", forces={"Y": 9.64, "N": -6.15}, max_angle=math.radians(15.0), max_rate=math.radians(30.0),
        time_constant=0.1),
    Fin("stern_planes", forces={"Z": -9.64, "M": -6.15}, max_angle=math.radians(15.0), max_rate=math.radians(30.0),
        time_constant=0.1),
)
