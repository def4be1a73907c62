"""Heading autopilot: PID on the heading with yaw-rate feedback, surge-speed and depth loops, anti-windup.

The law of a vehicle that steers rather than translates: it needs yaw (r)
actuated, and works for any split that has it, the torpedo's ``u, r`` among
them, where the position-tracking laws refuse to run.  It is written once, as
the kernel :func:`heading_autopilot_law`, which both engines run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from auvsim.core.config import as_float
from auvsim.core.errors import ConfigError
from auvsim.core.kernels import block_layout, kernel
from auvsim.control.base import MAX_GAIN, ControlContext, ControllerConfig, LawInputs

__all__ = ["HeadingAutopilot", "heading_autopilot_law", "PARAMS", "INDICES"]

#: Float block: heading gains (kp_psi, ki_psi, kd_psi), surge gains (kp_u, ki_u), depth gains
#: (kp_z, ki_z, kd_z), the anti-windup time t_track, then the actuator limits.
PARAMS = block_layout(heading=3, surge=2, depth=3, t_track=1, tau_max=4, lookahead=1)
#: Integer block: where the yaw moment, surge force and heave force go in the actuated vector
#: (-1 when that DOF is not actuated), and the number of actuated DOF.
INDICES = block_layout(column_r=1, column_u=1, column_w=1, n_act=1)

_PH, _PU, _PZ, _PT, _PL, _PLA = (PARAMS[k] for k in ("heading", "surge", "depth", "t_track", "tau_max", "lookahead"))
_CR, _CU, _CW, _NACT = (INDICES[k] for k in ("column_r", "column_u", "column_w", "n_act"))
_TWO_PI = 2.0 * math.pi


@kernel
def _loop(force, limit, error, ki, t_track):
    """The integral's derivative of one loop with back-calculation: ``e + (F - sat(F)) / (ki t_track)``."""
    m = force if force > -limit else -limit
    excess = force - (m if m < limit else limit)
    return error + excess / (ki * t_track)


@kernel
def heading_autopilot_law(p, q, t, x, ref, tau, z_dot, w):
    """Yaw moment, surge force and heave force of the autopilot (see :class:`HeadingAutopilot`).

    States, in this order: the surge integral (when u is actuated), the depth
    integral (when w is), the heading integral.
    """
    for col in range(q[_NACT]):
        tau[col] = 0.0
    i = 0
    cu = q[_CU]
    if cu >= 0:  # surge speed: the speed of the reference along its path
        u_d = math.sqrt(ref[4] * ref[4] + ref[5] * ref[5])
        e = x[4] - u_d
        force = -(p[_PU] * e + p[_PU + 1] * x[8 + i])
        tau[cu] = force
        z_dot[i] = _loop(force, p[_PL + cu], e, p[_PU + 1], p[_PT])
        i += 1
    cw = q[_CW]
    if cw >= 0:  # depth
        e = x[2] - ref[2]
        force = -(p[_PZ] * e + p[_PZ + 1] * x[8 + i] + p[_PZ + 2] * (x[6] - ref[6]))
        tau[cw] = force
        z_dot[i] = _loop(force, p[_PL + cw], e, p[_PZ + 1], p[_PT])
        i += 1
    cr = q[_CR]  # heading: the wrapped error, its integral and the yaw-rate error
    psi_ref = ref[3]
    if p[_PLA] > 0.0:  # line of sight to the line through the reference point along its velocity
        pi_h = math.atan2(ref[5], ref[4])
        y_e = -(x[0] - ref[0]) * math.sin(pi_h) + (x[1] - ref[1]) * math.cos(pi_h)
        psi_ref = pi_h - math.atan(y_e / p[_PLA])
    e = (x[3] - psi_ref + math.pi) % _TWO_PI - math.pi
    moment = -(p[_PH] * e + p[_PH + 1] * x[8 + i] + p[_PH + 2] * (x[7] - ref[7]))
    tau[cr] = moment
    z_dot[i] = _loop(moment, p[_PL + cr], e, p[_PH + 1], p[_PT])


@dataclass(frozen=True)
class HeadingAutopilot(ControllerConfig):
    """Heading autopilot with yaw-rate feedback, for vehicles that steer with a yaw moment.

    ``N = -(kp_psi e_psi + ki_psi integral(e_psi) + kd_psi (r - r_d))`` on the
    wrapped heading error ``e_psi = psi - psi_d`` (``psi_d``, ``r_d`` the
    reference's heading and its rate: the tangent of the path).  When surge is
    actuated, ``X = -(kp_u (u - u_d) + ki_u integral(u - u_d))`` holds the
    reference's speed along its path ``u_d = |(x_d', y_d')|``; when heave is,
    ``Z = -(kp_z e_z + ki_z integral(e_z) + kd_z (w - w_d))`` holds its depth.
    Sway, when actuated, gets no force.  No model is used.  Anti-windup by
    back-calculation: while a loop's actuator saturates its integral is bled
    at ``(F - F_sat) / (ki t_track)``.  With ``lookahead`` (Delta) > 0 the
    heading target is proportional line of sight instead, to the line through
    the reference point along its velocity: ``psi_d = pi_h - atan(y_e / Delta)``
    with ``pi_h = atan2(y_d', x_d')`` and ``y_e`` the cross-track error from
    that line, so that a torpedo (``u, r``) follows the reference's path
    (docs/guidance.md; its offset in a cross current is derived there).

    Attributes
    ----------
    kp_psi, ki_psi, kd_psi : float
        Heading gains [N m/rad, N m/(rad s), N m s/rad]; defaults 10, 1, 20.
    kp_u, ki_u : float
        Surge-speed gains [N s/m, N/m]; defaults 40, 4.
    kp_z, ki_z, kd_z : float
        Depth gains [N/m, N/(m s), N s/m]; defaults 40, 4, 80.
    t_track : float
        Anti-windup tracking time [s], default 1.
    lookahead : float
        LOS lookahead Delta [m]; 0 (the default) steers to the reference's heading.
    """

    name: ClassVar[str] = "heading-autopilot"
    kp_psi: float = 10.0
    ki_psi: float = 1.0
    kd_psi: float = 20.0
    kp_u: float = 40.0
    ki_u: float = 4.0
    kp_z: float = 40.0
    ki_z: float = 4.0
    kd_z: float = 80.0
    t_track: float = 1.0
    lookahead: float = 0.0

    kernel = staticmethod(heading_autopilot_law)

    def __post_init__(self) -> None:
        for key in ("kp_psi", "ki_psi", "kd_psi", "kp_u", "ki_u", "kp_z", "ki_z", "kd_z", "t_track"):
            value = as_float(getattr(self, key), f"controller.{key}", positive=True, max_abs=MAX_GAIN)
            object.__setattr__(self, key, value)
        object.__setattr__(self, "lookahead", as_float(self.lookahead, "controller.lookahead", nonneg=True,
                                                       max_abs=MAX_GAIN))

    def kernel_inputs(self, ctx: ControlContext) -> LawInputs:
        """Gains and limits (:data:`PARAMS`), where the forces go (:data:`INDICES`), one integral per loop.

        Raises
        ------
        ConfigError
            When yaw (r) is not actuated (field ``actuated``).
        """
        pos = {d: i for i, d in enumerate(ctx.actuated)}
        if "r" not in pos:
            raise ConfigError(
                f"{self.name} steers with a yaw moment, so it needs r actuated; got actuated={list(ctx.actuated)}",
                field="actuated",
            )
        n = len(ctx.actuated)
        gains = [self.kp_psi, self.ki_psi, self.kd_psi, self.kp_u, self.ki_u,
                 self.kp_z, self.ki_z, self.kd_z, self.t_track]
        limits = [*np.asarray(ctx.tau_max, dtype=float).tolist(), *[math.inf] * (4 - n)]
        columns = (pos["r"], pos.get("u", -1), pos.get("w", -1), n)
        return LawInputs((*gains, *limits, self.lookahead), columns, 1 + ("u" in pos) + ("w" in pos))
