"""Path following for a 6-DOF torpedo: line-of-sight guidance and its autopilots, as one law with states.

:class:`PathFollowing6` is a law of the 6-DOF loop (:mod:`auvsim.simulation.laws6`): at each stage the
guidance (:mod:`auvsim.guidance.los`) turns the vehicle's position on its leg into a desired heading and
the vertical error into a pitch reference, and the autopilots (:mod:`auvsim.control.autopilot6`) turn
those and the held speed into the demand ``(X, 0, 0, 0, M, N)``: a torpedo has no sway, heave or roll
actuator.  Its states, integrated with the vehicle's by the same RK4 steps, are :data:`PATH_STATES`:

===================  ========================================================  ==========
``leg``              the leg followed (switched between steps, never integrated)
``guidance_state``   ILOS: the cross-track integral [s]; ALOS: the crab-angle estimate [rad]; LOS: 0
``depth_integral``   integral of the vertical error [m s]
``psi_ref``          the heading reference filter's heading [rad]
``r_ref``            its rate [rad/s]
``heading_integral`` integral of the heading error [rad s]
``surge_integral``   integral of the relative surge speed error [m]
``theta_ref``        the pitch reference the inner loop follows: ``theta_d`` lagged and rate-limited [rad]
===================  ========================================================  ==========

Its recorded outputs are :data:`PATH_OUTPUTS`: the along-track distance ``x_e`` from the leg's first
waypoint (on a circle, the arc from its north point), the cross-track error ``y_e`` and the vertical error ``z_e`` [m], the guidance's heading
``psi_d`` and the outer depth loop's pitch ``theta_d`` [rad], and the path's depth there [m].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import ClassVar

import numpy as np

from auvsim.control.autopilot6 import HEADING_AUTOPILOTS, HEADING_KINDS, heading_moment
from auvsim.core.config import FrozenMap, as_float, check_keys
from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim.core.kernels import block_layout, kernel, outlined
from auvsim.guidance.los import (GUIDANCE_KINDS, GUIDANCE_LAWS, PATH, PATHS, guidance_correction, guidance_rate,
                                 leg_errors, next_leg)
from auvsim.vehicles.body6 import Vehicle6
from auvsim.vehicles.model6 import _terms, hydrodynamic_forces

__all__ = ["PathFollowing6", "PATH_GAINS", "PATH_STATES", "PATH_OUTPUTS", "PATH_LAW", "relative_surge",
           "path_law", "path_rates", "path_step"]

#: Gains and settings of the autopilots, with their defaults (SI; tuned on REMUS 100 at 1.5 m/s).
PATH_GAINS = MappingProxyType({
    "k_u": 20.0,          # N s/m, surge P
    "k_ui": 2.0,          # N/m, surge I
    "k_psi": 100.0,       # N m/rad, heading P
    "k_r": 40.0,          # N m s/rad, yaw-rate feedback
    "k_psi_i": 5.0,       # N m/(rad s), heading I
    "smc_lambda": 1.0,    # 1/s, sliding surface sigma = e_r + lambda e_psi
    "smc_k": 40.0,        # N m s/rad, linear part
    "smc_K": 20.0,        # N m, switching part
    "smc_phi": 0.05,      # rad/s, boundary layer
    "omega_f": 0.5,       # rad/s, heading reference filter
    "zeta_f": 1.0,        # its damping ratio
    "lookahead_z": 20.0,  # m, depth outer loop's lookahead
    "k_zi": 0.002,        # rad/(m s), depth integral
    "max_pitch": 0.35,    # rad, pitch reference limit
    "pitch_time_constant": 5.0,  # s, the pitch reference's lag behind the outer loop's
    "max_pitch_rate": 0.02,      # rad/s, and its rate limit: the stern planes' authority is small
    "k_theta": 300.0,     # N m/rad, pitch P
    "k_q": 60.0,          # N m s/rad, pitch-rate feedback
})
#: The law's states and recorded outputs, in order.
PATH_STATES = ("leg", "guidance_state", "depth_integral", "psi_ref", "r_ref", "heading_integral", "surge_integral",
               "theta_ref")
PATH_OUTPUTS = ("along_track_error", "cross_track_error", "vertical_track_error", "psi_d", "theta_d", "path_depth")
_LEG, _GUIDE, _ZINT, _PSIF, _RF, _PSII, _UINT, _THF = range(len(PATH_STATES))
#: The law's block after the path's: guidance kind, Delta, kappa, gamma, held speed, X feedforward,
#: heading kind, its 4 gains, and the other gains.
PATH_LAW = block_layout(path=PATH["size"], guidance=1, lookahead=1, kappa=1, gamma=1, speed=1, X_ff=1, heading=1,
                        heading_gains=4, k_u=1, k_ui=1, omega_f=1, zeta_f=1, lookahead_z=1, k_zi=1, max_pitch=1,
                        pitch_time_constant=1, max_pitch_rate=1, k_theta=1, k_q=1)
_L = PATH_LAW
_X_FF = _L["X_ff"]
_GAMMA = _L["gamma"]
_GUIDANCE = _L["guidance"]
_HEADING = _L["heading"]
_HEADING_GAINS = _L["heading_gains"]
_K_Q = _L["k_q"]
_K_THETA = _L["k_theta"]
_K_U = _L["k_u"]
_K_UI = _L["k_ui"]
_K_ZI = _L["k_zi"]
_KAPPA = _L["kappa"]
_LOOKAHEAD = _L["lookahead"]
_LOOKAHEAD_Z = _L["lookahead_z"]
_MAX_PITCH = _L["max_pitch"]
_OMEGA_F = _L["omega_f"]
_PITCH_TIME_CONSTANT = _L["pitch_time_constant"]
_MAX_PITCH_RATE = _L["max_pitch_rate"]
_SPEED = _L["speed"]
_ZETA_F = _L["zeta_f"]
#: Slots of the law's scratch ``g`` past its outputs, which :func:`path_law` fills for :func:`path_rates`:
#: the pitch reference's saturation (+1, -1 or 0), the heading error, the surge speed error and the pitch
#: reference's rate.
_G_SAT, _G_EPSI, _G_EU, _G_THRATE = range(len(PATH_OUTPUTS), len(PATH_OUTPUTS) + 4)
#: Smallest shortfall of a row, relative to its demand, that counts as saturated.
_SATURATED = 1e-9


@kernel
def relative_surge(X, Vc):
    """``u_r = u - (R(Theta)^T V_c)_x`` [m/s]: the surge speed through the water, R's first column from the Euler angles."""
    cth = math.cos(X[4])
    return X[6] - (math.cos(X[5]) * cth * Vc[0] + math.sin(X[5]) * cth * Vc[1] - math.sin(X[4]) * Vc[2])


@kernel
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@outlined  # compiled once, called from the stages and the records (it would double the compile time inlined)
@kernel
def _pitch_ref_rate(q, theta_d, theta_ref):
    """The pitch reference's rate: a lag of ``pitch_time_constant`` toward ``theta_d``, within ``+-max_pitch_rate``."""
    rate = (theta_d - theta_ref) / q[_PITCH_TIME_CONSTANT]
    top = q[_MAX_PITCH_RATE]
    if rate > top:
        return top
    if rate < -top:
        return -top
    return rate


@kernel
def path_law(q, Vc, t, X, o, d, e, g):
    """The demand ``d = (X, 0, 0, 0, M, N)`` at ``(t, X)``; the outputs :data:`PATH_OUTPUTS` into ``g``.

    ``X[o:]`` are the law's states :data:`PATH_STATES`; ``e`` is unused scratch.
    """
    k = int(X[o + _LEG])
    x_e, y_e, z_e, pi_h, pi_v, length, z_path = leg_errors(q, 0, k, X[0], X[1], X[2])
    psi_d = pi_h - guidance_correction(int(q[_GUIDANCE]), q[_LOOKAHEAD], q[_KAPPA],
                                       q[_GAMMA], y_e, X[o + _GUIDE])
    # depth: outer loop to a pitch reference within +-max_pitch, inner loop on pitch
    theta_d = pi_v + math.atan(z_e / q[_LOOKAHEAD_Z]) + q[_K_ZI] * X[o + _ZINT]
    top = q[_MAX_PITCH]
    g[_G_SAT] = 0.0
    if theta_d > top:
        theta_d = top
        g[_G_SAT] = 1.0
    elif theta_d < -top:
        theta_d = -top
        g[_G_SAT] = -1.0
    h = _HEADING_GAINS
    e_psi = _wrap(X[o + _PSIF] - X[5])
    e_u = q[_SPEED] - relative_surge(X, Vc)
    theta_rate = _pitch_ref_rate(q, theta_d, X[o + _THF])
    d[0] = q[_X_FF] + q[_K_U] * e_u + q[_K_UI] * X[o + _UINT]
    d[1] = 0.0
    d[2] = 0.0
    d[3] = 0.0
    # the inner loop follows the lagged, rate-limited reference and its rate
    d[4] = q[_K_THETA] * (X[o + _THF] - X[4]) + q[_K_Q] * (theta_rate - X[10])
    d[5] = heading_moment(int(q[_HEADING]), q[h], q[h + 1], q[h + 2], q[h + 3], e_psi, X[o + _RF] - X[11],
                          X[o + _PSII])
    g[_G_EPSI] = e_psi
    g[_G_EU] = e_u
    g[_G_THRATE] = theta_rate
    g[0] = x_e
    g[1] = y_e
    g[2] = z_e
    g[3] = psi_d
    g[4] = theta_d
    g[5] = z_path


@kernel
def _pushes(short, demand, error):
    """1.0 when a row falls ``short`` of its ``demand`` in the direction ``error`` pushes it (anti-windup), else 0."""
    if abs(short) > _SATURATED * (1.0 + abs(demand)) and short * error > 0.0:
        return 1.0
    return 0.0


@outlined
@kernel
def path_rates(q, Vc, t, X, o, d, short, g, out):
    """The rates of the law's states into ``out[o:]``, after :func:`path_law` filled ``d`` and ``g``.

    ``short`` is each row's demand less what the actuators make once settled at their commands:
    an integral whose row falls short in the direction it pushes is held (conditional integration).
    """
    y_e = g[1]
    z_e = g[2]
    out[o + _LEG] = 0.0
    out[o + _GUIDE] = guidance_rate(int(q[_GUIDANCE]), q[_LOOKAHEAD], q[_KAPPA], q[_GAMMA],
                                    y_e, X[o + _GUIDE])
    # deep (z_e > 0) asks for nose up: held when the pitch reference is at its top or M falls short upward
    held = 0.0
    if g[_G_SAT] * z_e > 0.0:
        held = 1.0
    if _pushes(short[4], d[4], z_e) != 0.0:
        held = 1.0
    out[o + _ZINT] = 0.0 if held != 0.0 else z_e
    w = q[_OMEGA_F]
    out[o + _PSIF] = X[o + _RF]
    out[o + _RF] = w * w * _wrap(g[3] - X[o + _PSIF]) - 2.0 * q[_ZETA_F] * w * X[o + _RF]
    e_psi = g[_G_EPSI]
    out[o + _PSII] = 0.0 if _pushes(short[5], d[5], e_psi) != 0.0 else e_psi
    e_u = g[_G_EU]
    out[o + _UINT] = 0.0 if _pushes(short[0], d[0], e_u) != 0.0 else e_u
    out[o + _THF] = g[_G_THRATE]


@kernel
def path_step(q, X, o):
    """Between steps: switch legs by the along-track rule; 1 when the last waypoint is reached, else 0."""
    k = next_leg(q, 0, int(X[o + _LEG]), X[0], X[1])
    if k < 0:
        return 1
    X[o + _LEG] = float(k)
    return 0


@dataclass(frozen=True)
class PathFollowing6:
    """Follow ``path`` at ``speed`` [m/s] through the water with guidance ``guidance`` and heading autopilot ``heading``.

    Attributes
    ----------
    path : WaypointPath or CirclePath
    guidance : {"los", "ilos", "alos"}
        :data:`auvsim.guidance.los.GUIDANCE_LAWS`.
    lookahead : float
        ``Delta`` [m].
    kappa : float
        ILOS integral gain [m/s] (docs/guidance.md: damping ratio ``sqrt(U / kappa) / 2``).
    gamma : float
        ALOS adaptation gain [1/(m s)].
    speed : float
        Relative surge speed held [m/s].
    heading : {"pid", "smc"}
        :data:`auvsim.control.autopilot6.HEADING_AUTOPILOTS`.
    gains : mapping
        Any of :data:`PATH_GAINS`.
    """

    path: object
    guidance: str = "los"
    lookahead: float = 10.0
    kappa: float = 1.0
    gamma: float = 0.001
    speed: float = 1.5
    heading: str = "pid"
    gains: Mapping[str, float] = field(default_factory=lambda: dict(PATH_GAINS))

    states: ClassVar[tuple] = PATH_STATES
    outputs: ClassVar[tuple] = PATH_OUTPUTS
    scratch: ClassVar[int] = 4  # slots of g past the outputs, from path_law to path_rates
    law_kernel: ClassVar = staticmethod(path_law)
    rates_kernel: ClassVar = staticmethod(path_rates)
    step_kernel: ClassVar = staticmethod(path_step)

    def __post_init__(self):
        if type(self.path) not in PATHS.values():
            raise ConfigTypeError(f"guidance.path must be one of {', '.join(c.__name__ for c in PATHS.values())}, got "
                                  f"{type(self.path).__name__}", field="guidance.path")
        if not isinstance(self.guidance, str) or self.guidance not in GUIDANCE_LAWS:
            raise ConfigError(f"guidance.law must be one of {', '.join(GUIDANCE_LAWS)}, got {self.guidance!r}",
                              field="guidance.law")
        if not isinstance(self.heading, str) or self.heading not in HEADING_AUTOPILOTS:
            raise ConfigError(f"guidance.heading must be one of {', '.join(HEADING_AUTOPILOTS)}, got "
                              f"{self.heading!r}", field="guidance.heading")
        object.__setattr__(self, "lookahead", as_float(self.lookahead, "guidance.lookahead", positive=True,
                                                       max_abs=1e6))
        object.__setattr__(self, "kappa", as_float(self.kappa, "guidance.kappa", nonneg=True, max_abs=1e6))
        object.__setattr__(self, "gamma", as_float(self.gamma, "guidance.gamma", nonneg=True, max_abs=1e6))
        object.__setattr__(self, "speed", as_float(self.speed, "guidance.speed", positive=True, max_abs=100.0))
        if not isinstance(self.gains, Mapping):
            raise ConfigTypeError("guidance.gains must be a table of gains", field="guidance.gains")
        check_keys(self.gains, PATH_GAINS, "guidance.gains")
        gains = dict(PATH_GAINS)
        gains.update({k: as_float(v, f"guidance.gains.{k}", nonneg=True, max_abs=1e9) for k, v in self.gains.items()})
        for name in ("lookahead_z", "smc_phi", "omega_f", "zeta_f", "max_pitch", "pitch_time_constant",
                     "max_pitch_rate"):
            if not gains[name] > 0.0:
                raise ConfigError(f"guidance.gains.{name} must be positive, got {gains[name]!r}",
                                  field=f"guidance.gains.{name}")
        if not gains["max_pitch"] < math.pi / 2:
            raise ConfigError(f"guidance.gains.max_pitch must be below pi/2, got {gains['max_pitch']!r}",
                              field="guidance.gains.max_pitch")
        object.__setattr__(self, "gains", FrozenMap(gains))

    def replace(self, **changes) -> PathFollowing6:
        import dataclasses

        return dataclasses.replace(self, **changes)

    def pack(self, vehicle: Vehicle6) -> np.ndarray:
        """The block :data:`PATH_LAW` for ``vehicle`` (its surge drag at ``speed`` fed forward)."""
        if not isinstance(vehicle, Vehicle6):
            raise ConfigTypeError(f"vehicle must be a Vehicle6, got {type(vehicle).__name__}", field="vehicle")
        g = self.gains
        q = np.zeros(_L["size"])
        q[_L["path"]:_L["path"] + PATH["size"]] = self.path.pack()
        q[_L["guidance"]] = GUIDANCE_KINDS.index(self.guidance)
        q[_L["lookahead"]], q[_L["kappa"]], q[_L["gamma"]] = self.lookahead, self.kappa, self.gamma
        q[_L["speed"]] = self.speed
        q[_L["X_ff"]] = -hydrodynamic_forces(_terms(vehicle), np.array([self.speed, 0, 0, 0, 0, 0.0]))[0]
        q[_L["heading"]] = HEADING_KINDS.index(self.heading)
        names = HEADING_AUTOPILOTS[self.heading][1]
        q[_L["heading_gains"]:_L["heading_gains"] + 4] = [g[n] if n else 0.0 for n in names]
        for name in ("k_u", "k_ui", "omega_f", "zeta_f", "lookahead_z", "k_zi", "max_pitch", "pitch_time_constant",
                     "max_pitch_rate", "k_theta", "k_q"):
            q[_L[name]] = g[name]
        return q

    def labels(self) -> tuple:
        """The names of the recorded states and outputs: :data:`PATH_STATES` with the guidance's state named for
        what it is (``ilos_integral``, ``crab_angle_estimate``), then :data:`PATH_OUTPUTS`."""
        label = GUIDANCE_LAWS[self.guidance].state_label or "guidance_state"
        return tuple(label if s == "guidance_state" else s for s in PATH_STATES) + PATH_OUTPUTS

    def start(self, x0) -> np.ndarray:
        """The law's states at the start: on leg 0, integrals zero, the reference filters at the vehicle's heading,
        yaw rate and pitch."""
        s = np.zeros(len(PATH_STATES))
        s[_PSIF], s[_RF], s[_THF] = x0[5], x0[11], x0[4]
        return s
