"""Computed-torque (partial feedback linearisation) tracking law."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from auvsim.core.config import as_float
from auvsim.core.kernels import block_layout, kernel
from auvsim.control.base import MAX_GAIN, ControlContext, ControllerConfig, LawInputs, tracked_outputs
from auvsim.control.tracking import (
    MODEL, OUTPUTS, model_force_kernel, pack_model, realised_accelerations, tracking_errors,
)

__all__ = ["ComputedTorque", "computed_torque_law", "PARAMS"]


#: Float block of :func:`computed_torque_law`: kp, kd, then the model (:data:`~auvsim.control.tracking.MODEL`).
PARAMS = block_layout(gains=2, model=MODEL["size"])
_M = PARAMS["model"]
_TRACKED = OUTPUTS["tracked"]


@kernel
def computed_torque_law(p, q, t, x, ref, tau, z_dot, w):
    """Computed torque: output accelerations ``y_d'' - kd e' - kp e`` (``w[8:12]``), realised as body
    accelerations (``w[12:16]``) through the model's force of Eq. (18)."""
    tracking_errors(q, x, ref, w)
    kp = p[0]
    kd = p[1]
    for row in range(4):
        if q[_TRACKED + row]:
            w[8 + row] = ref[8 + row] - kd * w[4 + row] - kp * w[row]
    realised_accelerations(q, x, w, 8, 12)
    model_force_kernel(p, _M, q, x[4], x[5], x[6], x[7], w, 12, tau)


@dataclass(frozen=True)
class ComputedTorque(ControllerConfig):
    """Computed torque: exact cancellation of the model on the actuated rows.

    With ``e = p - p_d`` the commanded horizontal output acceleration is
    ``p_d'' - kd e' - kp e``, mapped to body accelerations
    ``a = J11^T (p_d'' - kd e' - kp e) - r S nu1``; heave (when actuated) uses
    ``a_w = z_d'' - kd e_z' - kp e_z`` and yaw (when actuated) the same on the
    wrapped heading error.  The force is ``tau_a = M_bar a + C1_bar nu1 + C2_bar nu2``
    (Eq. 18), so with a perfect model every tracked error obeys
    ``e'' + kd e' + kp e = 0``.

    Attributes
    ----------
    kp : float
        Stiffness [1/s^2], default 1.
    kd : float
        Damping [1/s], default 2 (critically damped at 1 rad/s).
    """

    name: ClassVar[str] = "computed-torque"
    kp: float = 1.0
    kd: float = 2.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", as_float(self.kp, "controller.kp", positive=True, max_abs=MAX_GAIN))
        object.__setattr__(self, "kd", as_float(self.kd, "controller.kd", positive=True, max_abs=MAX_GAIN))

    kernel = staticmethod(computed_torque_law)

    def kernel_inputs(self, ctx: ControlContext) -> LawInputs:
        """The gains and the model (:data:`PARAMS`), the tracked outputs and DOF indices; no state."""
        floats, ints = pack_model(ctx.partition, tracked_outputs(ctx.actuated, self.name))
        return LawInputs((self.kp, self.kd, *floats), tuple(ints), 0)
