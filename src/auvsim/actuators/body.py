"""Actuators with states on a 6-DOF body: fins (rudder, stern planes) and propellers.

Each kind is a frozen configuration and three kernels (:mod:`auvsim.core.kernels`), written once for
both engines:

- ``<kind>_rate(p, o, state, command)``: the time derivative of the actuator's state (a fin's angle,
  a propeller's shaft speed) toward its command, through its limits and lag;
- ``<kind>_forces(p, o, state, u_r, tau)``: the forces and moments it adds to ``tau[0:6]`` on the
  body, from its state and the relative surge speed ``u_r``;
- ``<kind>_allocate(p, o, demand, u_r)``: the command that makes a demanded force: a propeller
  inverts its thrust for X, a fin its force on its primary row (the rudder's N, the stern planes'
  M) at the current speed;
- ``<kind>_steady(p, o, command)``: the state it settles at under a command (within its limits).

``p[o:]`` is the actuator's parameter block (:meth:`pack`).  :data:`BODY_ACTUATORS` is the registry.
A fin is a first-order lag with an angle limit and a rate limit; its force is a coefficient per row
times ``u_r |u_r| delta`` (the SNAME ``Y_uudr u^2 delta_r`` form, its sign following the flow), so a
fin at rest in the water makes no force.  A propeller's shaft follows its command with a first-order
lag within ``+-max_speed``; it gives thrust ``k_T n|n|`` along x and the torque ``k_Q n|n|`` about x.
"""

from __future__ import annotations

from collections.abc import Mapping
import math
import re
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from auvsim.core.config import FrozenMap, as_float, as_vector, check_keys
from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim.core.kernels import block_layout, kernel

__all__ = ["Fin", "Propeller", "fin_rate", "fin_forces", "fin_allocate",
           "propeller_rate", "propeller_forces", "propeller_allocate", "MIN_FIN_SPEED",
           "FIN", "PROPELLER", "ROWS"]

ROWS = ("X", "Y", "Z", "K", "M", "N")
FIN = block_layout(time_constant=1, max_angle=1, max_rate=1, force=6, primary=1)
PROPELLER = block_layout(time_constant=1, max_speed=1, k_T=1, k_Q=1, k_Tu=1, k_Qu=1)
_F_T, _F_MAX, _F_RATE, _F_FORCE, _F_PRIMARY = (FIN["time_constant"], FIN["max_angle"], FIN["max_rate"], FIN["force"],
                                               FIN["primary"])
#: Relative surge speed [m/s] below which a fin is not asked for anything (it can make no force).
MIN_FIN_SPEED = 0.05
#: Smallest largest coefficient of a fin [N/((m/s)^2 rad)]: allocation divides by it.
MIN_COEFFICIENT = 1e-6
_P_T, _P_MAX, _P_KT, _P_KQ = PROPELLER["time_constant"], PROPELLER["max_speed"], PROPELLER["k_T"], PROPELLER["k_Q"]
_P_KTU, _P_KQU = PROPELLER["k_Tu"], PROPELLER["k_Qu"]
#: The unit lift of a fin, by its plane.
_PLANES = {"vertical": (0.0, 1.0, 0.0), "horizontal": (0.0, 0.0, -1.0)}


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
    """The shaft speed [rad/s] whose thrust ``k_T n|n| + k_Tu u_r |n|`` is the demand on X.

    With ``m = |n|`` and ``s`` the demand's sign this is the positive root of
    ``k_T m^2 + s k_Tu u_r m = |X|``, taken in the form that does not cancel.
    """
    T = demand[0]
    if T == 0.0:
        return 0.0
    s = 1.0 if T > 0.0 else -1.0
    a = p[o + _P_KT]
    b = s * p[o + _P_KTU] * u_r
    root = math.sqrt(b * b + 4.0 * a * abs(T))
    if b >= 0.0:
        return s * 2.0 * abs(T) / (b + root)
    return s * (root - b) / (2.0 * a)


@kernel
def fin_steady(p, o, command):
    """The angle [rad] the fin settles at under ``command``: the command within ``+-max_angle``."""
    return clip_symmetric(command, p[o + _F_MAX])


@kernel
def propeller_steady(p, o, command):
    """The shaft speed [rad/s] the propeller settles at under ``command``: within ``+-max_speed``."""
    return clip_symmetric(command, p[o + _P_MAX])


@kernel
def propeller_rate(p, o, n, command):
    """``n_dot`` [rad/s^2]: toward the command clipped to ``+-max_speed``, lag ``time_constant``."""
    return (clip_symmetric(command, p[o + _P_MAX]) - n) / p[o + _P_T]


@kernel
def propeller_forces(p, o, n, u_r, tau):
    """Add thrust ``k_T n|n| + k_Tu u_r |n|`` to X and torque ``k_Q n|n| + k_Qu u_r |n|`` to K [N, N m]."""
    s = n * abs(n)
    a = u_r * abs(n)
    tau[0] += p[o + _P_KT] * s + p[o + _P_KTU] * a
    tau[3] += p[o + _P_KQ] * s + p[o + _P_KQU] * a


def positive(value, field_name: str) -> float:
    return as_float(value, field_name, positive=True, max_abs=1e9)


#: Names an actuator may not take: they are columns of a 6-DOF run's ``timeseries.csv`` already.
RESERVED_NAMES = frozenset(("t", "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
                            *(f"tau_{row}" for row in ROWS)))
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,63}")


def check_name(name) -> None:
    """An actuator's name: a letter, then up to 63 letters, digits or underscores, not a column's name."""
    if not isinstance(name, str) or not name:
        raise ConfigTypeError(f"an actuator's name must be a non-empty string, got {name!r}", field="actuators")
    if _NAME.fullmatch(name) is None:
        raise ConfigError(f"actuator name {name!r}: use a letter, then letters, digits or underscores (bow_thruster), "
                          "at most 64 characters", field=f"actuators.{name}")
    if name in RESERVED_NAMES or name.endswith(("_command", "_demand")):
        raise ConfigError(f"actuator name {name!r} is taken by a column of the run's data; choose another",
                          field=f"actuators.{name}")


class _SymmetricLimit:
    """The range ``[-limit, limit]`` of an actuator's state (a fin's angle, a shaft speed), and its tests."""

    limit: float  # a property of each kind

    @property
    def bounds(self) -> tuple[float, float]:
        """The state's range."""
        return -self.limit, self.limit

    def beyond(self, value: np.ndarray) -> np.ndarray:
        """Where ``value`` (states or commands) lies beyond ``+-limit``."""
        return np.abs(value) > self.limit

    def saturated(self, command: np.ndarray) -> np.ndarray:
        """Where the allocated ``command`` asks for more than the limit allows."""
        return self.beyond(command)


@dataclass(frozen=True)
class Fin(_SymmetricLimit):
    """A control surface: ``forces`` maps rows (X .. N) to coefficients [N/((m/s)^2 rad), N m/((m/s)^2 rad)].

    ``max_angle`` [rad], ``max_rate`` [rad/s] and ``time_constant`` [s] are positive.
    """

    kind: ClassVar[str] = "fin"
    unit: ClassVar[str] = "rad"  # of the state, an angle
    name: str
    forces: Mapping[str, float]
    max_angle: float
    max_rate: float
    time_constant: float
    rate_kernel: ClassVar = staticmethod(fin_rate)
    forces_kernel: ClassVar = staticmethod(fin_forces)
    allocate_kernel: ClassVar = staticmethod(fin_allocate)
    steady_kernel: ClassVar = staticmethod(fin_steady)

    def __post_init__(self):
        check_name(self.name)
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
            object.__setattr__(self, key, positive(getattr(self, key), f"actuators.{self.name}.{key}"))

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

    @classmethod
    def from_lift(cls, name: str, *, plane: str, area: float, lift_slope: float, position, max_angle: float,
                  max_rate: float, time_constant: float, rho: float = 1025.0) -> Fin:
        """A fin from its lift: ``L = 1/2 rho area lift_slope u_r^2 delta`` at ``position`` [m] (body axes).

        ``plane`` ``"vertical"`` (a rudder: the lift along +y) or ``"horizontal"`` (stern planes or
        bow planes: the lift along -z, so that a positive angle pitches the bow down when the
        surface is aft).  The coefficients are ``c = 1/2 rho area lift_slope`` on the force row and
        ``r x`` that force on the moment rows; ``area`` [m^2] is the total of the surfaces that move
        together, ``lift_slope`` [1/rad].
        """
        f = f"actuators.{name}"
        if plane not in _PLANES:
            raise ConfigError(f"{f}.plane must be one of {', '.join(_PLANES)}, got {plane!r}", field=f"{f}.plane")
        c = 0.5 * positive(rho, f"{f}.rho") * positive(area, f"{f}.area") * positive(lift_slope, f"{f}.lift_slope")
        r = np.array(as_vector(position, f"{f}.position", 3))
        force = c * np.array(_PLANES[plane])
        column = np.concatenate([force, np.cross(r, force)])
        return cls(name, forces={row: float(x) for row, x in zip(ROWS, column) if x != 0.0}, max_angle=max_angle,
                   max_rate=max_rate, time_constant=time_constant)

    def pack(self) -> np.ndarray:
        return np.array([self.time_constant, self.max_angle, self.max_rate,
                         *(self.forces.get(row, 0.0) for row in ROWS), float(self.primary)])


@dataclass(frozen=True)
class Propeller(_SymmetricLimit):
    """A propeller on the x axis with shaft speed ``n`` [rad/s] and relative surge speed ``u_r`` [m/s].

    Thrust ``k_T n|n| + k_Tu u_r |n|`` and torque about x ``k_Q n|n| + k_Qu u_r |n|``: the ``n|n|``
    fit (``k_Tu = k_Qu = 0``), or a linear open-water map ``K_T(J)``, ``K_Q(J)``
    (:meth:`open_water`).  ``k_T`` [N/(rad/s)^2], ``max_speed`` [rad/s] and ``time_constant`` [s]
    are positive; ``k_Tu`` [N s/(m rad)] and the torque coefficients may have either sign.
    """

    kind: ClassVar[str] = "propeller"
    unit: ClassVar[str] = "rad/s"  # of the state, a shaft speed
    name: str
    k_T: float
    k_Q: float
    max_speed: float
    time_constant: float
    k_Tu: float = 0.0
    k_Qu: float = 0.0
    rate_kernel: ClassVar = staticmethod(propeller_rate)
    forces_kernel: ClassVar = staticmethod(propeller_forces)
    allocate_kernel: ClassVar = staticmethod(propeller_allocate)
    steady_kernel: ClassVar = staticmethod(propeller_steady)

    def __post_init__(self):
        check_name(self.name)
        for key in ("k_Q", "k_Tu", "k_Qu"):
            object.__setattr__(self, key, as_float(getattr(self, key), f"actuators.{self.name}.{key}", max_abs=1e9))
        for key in ("max_speed", "time_constant", "k_T"):
            object.__setattr__(self, key, positive(getattr(self, key), f"actuators.{self.name}.{key}"))

    @classmethod
    def open_water(cls, name: str, *, diameter: float, K_T: tuple, K_Q: tuple, max_speed: float,
                   time_constant: float, wake_fraction: float = 0.0, rho: float = 1025.0) -> Propeller:
        """A propeller from its open-water curves ``K_T(J) = K_T[0] + K_T[1] J`` and ``K_Q(J)`` likewise.

        Thrust ``rho D^4 K_T(J) n_s|n_s|`` and torque ``rho D^5 K_Q(J) n_s|n_s|`` with ``n_s`` in
        revolutions per second and the advance ratio ``J = V_a / (n_s D)``, ``V_a = (1 - w) u_r``:
        that is ``k_T n|n| + k_Tu u_r |n|`` with ``k_T = rho D^4 K_T[0] / (2 pi)^2`` and
        ``k_Tu = rho D^3 K_T[1] (1 - w) / (2 pi)``, and the same for the torque with ``D^5``, ``D^4``.
        The torque's sign is the roll moment on the body (the reaction to the shaft's torque).
        """
        f = f"actuators.{name}"
        D = positive(diameter, f"{f}.diameter")
        rho = positive(rho, f"{f}.rho")
        w = as_float(wake_fraction, f"{f}.wake_fraction", nonneg=True, max_abs=0.99)
        kt = [as_float(x, f"{f}.K_T", max_abs=1e3) for x in _pair(K_T, f"{f}.K_T")]
        kq = [as_float(x, f"{f}.K_Q", max_abs=1e3) for x in _pair(K_Q, f"{f}.K_Q")]
        two_pi = 2.0 * math.pi
        return cls(name, k_T=rho * D**4 * kt[0] / two_pi**2, k_Q=rho * D**5 * kq[0] / two_pi**2,
                   k_Tu=rho * D**3 * kt[1] * (1.0 - w) / two_pi, k_Qu=rho * D**4 * kq[1] * (1.0 - w) / two_pi,
                   max_speed=max_speed, time_constant=time_constant)

    @property
    def limit(self) -> float:
        """The state's limit (the shaft speed)."""
        return self.max_speed

    served_row: ClassVar[int] = 0  # X

    def pack(self) -> np.ndarray:
        return np.array([self.time_constant, self.max_speed, self.k_T, self.k_Q, self.k_Tu, self.k_Qu])


def _pair(value, field_name: str) -> tuple:
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ConfigTypeError(f"{field_name} must be two numbers [K0, K1] of K(J) = K0 + K1 J, got {value!r}",
                              field=field_name)
    return tuple(value)
