"""Model-free PID tracking baseline with back-calculation anti-windup."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import math

import numpy as np

from auvsim.core.config import as_float
from auvsim.core.kernels import block_layout, kernel
from auvsim.control.base import MAX_GAIN, W_COS, W_SIN, ControlContext, ControllerConfig, LawInputs, tracked_outputs
from auvsim.control.tracking import OUTPUTS, pack_outputs, tracking_errors

__all__ = ["PID", "pid_law", "PARAMS"]


#: Float block of :func:`pid_law`: the seven gains in field order, then the actuator limits.
PARAMS = block_layout(gains=7, tau_max=4)
_TAU_MAX = PARAMS["tau_max"]
_TRACKED, _COLUMN, _NACT = OUTPUTS["tracked"], OUTPUTS["column"], OUTPUTS["n_act"]


@kernel
def pid_law(p, q, t, x, ref, tau, z_dot, w):
    """PID on the earth-frame output errors, with back-calculation anti-windup.

    ``F = -(kp e + ki z + kd e')`` per tracked output (x, y and z with the
    position gains ``p[0:3]``, psi with ``p[3:6]``), the x-y force rotated into
    the body (``J11^T F``); the integral of each output is bled at
    ``(F - F_sat) / (ki t_track)`` while its actuator saturates, the excess
    rotated back to the earth frame where the integrals live.  ``w[8:12]``
    the earth-frame force, ``w[12:16]`` the body force, ``w[16:20]`` its excess
    over the limit.
    """
    tracking_errors(q, x, ref, w)
    i = 0
    for row in range(4):
        w[8 + row] = 0.0
        if q[_TRACKED + row]:
            o = 3 if row == 3 else 0
            w[8 + row] = -(p[o] * w[row] + p[o + 1] * x[8 + i] + p[o + 2] * w[4 + row])
            i += 1
    for row in range(4):
        w[12 + row] = w[8 + row]
    c = w[W_COS]
    s = w[W_SIN]
    if q[_TRACKED]:
        w[12] = c * w[8] + s * w[9]
        w[13] = -s * w[8] + c * w[9]
    for col in range(q[_NACT]):
        tau[col] = 0.0
    for row in range(4):
        w[16 + row] = 0.0
        if q[_TRACKED + row]:
            col = q[_COLUMN + row]
            limit = p[_TAU_MAX + col]
            b = w[12 + row]
            m = b if b > -limit else -limit
            w[16 + row] = b - (m if m < limit else limit)
            tau[col] = b
    if q[_TRACKED]:
        e0 = w[16]
        e1 = w[17]
        w[16] = c * e0 - s * e1
        w[17] = s * e0 + c * e1
    i = 0
    for row in range(4):
        if q[_TRACKED + row]:
            ki = p[4] if row == 3 else p[1]
            z_dot[i] = w[row] + w[16 + row] / (ki * p[6])
            i += 1


@dataclass(frozen=True)
class PID(ControllerConfig):
    """PID on the earth-frame position errors, rotated into the body frame.

    ``F = -(kp e + ki integral(e) + kd e')`` for x-y (and z when heave is
    actuated), ``tau_xy = J11^T F``; heading (when yaw is actuated) uses its
    own gains on the wrapped heading error.  It uses no model.  Anti-windup
    by back-calculation: while an actuator saturates the integral is bled at
    rate ``(F - F_sat) / (ki t_track)``.

    Attributes
    ----------
    kp, ki, kd : float
        Position gains [N/m, N/(m s), N s/m]; defaults 40, 4, 80.
    kp_psi, ki_psi, kd_psi : float
        Heading gains [N m/rad, N m/(rad s), N m s/rad]; defaults 10, 1, 20.
    t_track : float
        Anti-windup tracking time [s], default 1.
    """

    name: ClassVar[str] = "pid"
    kp: float = 40.0
    ki: float = 4.0
    kd: float = 80.0
    kp_psi: float = 10.0
    ki_psi: float = 1.0
    kd_psi: float = 20.0
    t_track: float = 1.0

    def __post_init__(self) -> None:
        for key in ("kp", "ki", "kd", "kp_psi", "ki_psi", "kd_psi", "t_track"):
            value = as_float(getattr(self, key), f"controller.{key}", positive=True, max_abs=MAX_GAIN)
            object.__setattr__(self, key, value)

    kernel = staticmethod(pid_law)

    def kernel_inputs(self, ctx: ControlContext) -> LawInputs:
        """Gains and limits (:data:`PARAMS`), the tracked outputs, one integral per tracked output."""
        out = tracked_outputs(ctx.actuated, self.name)
        n = len(ctx.actuated)
        gains = [self.kp, self.ki, self.kd, self.kp_psi, self.ki_psi, self.kd_psi, self.t_track]
        limits = [*np.asarray(ctx.tau_max, dtype=float).tolist(), *[math.inf] * (4 - n)]
        n_states = 2 * out.horizontal + out.depth + out.heading
        return LawInputs((*gains, *limits), pack_outputs(out, n), n_states)
