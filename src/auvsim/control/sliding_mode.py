"""Sliding-mode tracking law with a boundary layer."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from auvsim.core.config import as_float
from auvsim.core.kernels import block_layout, kernel
from auvsim.control.base import MAX_GAIN, ControlContext, ControllerConfig, LawInputs, tracked_outputs
from auvsim.control.tracking import (
    MODEL, OUTPUTS, model_force_kernel, pack_model, realised_accelerations, tracking_errors,
)

__all__ = ["SlidingMode", "sliding_mode_law", "PARAMS"]


#: Float block of :func:`sliding_mode_law`: lam, k, phi, eta, then the model
#: (:data:`~auvsim.control.tracking.MODEL`).
PARAMS = block_layout(gains=4, model=MODEL["size"])
_M = PARAMS["model"]
_TRACKED = OUTPUTS["tracked"]


@kernel
def sliding_mode_law(p, q, t, x, ref, tau, z_dot, w):
    """Sliding mode: ``s = e' + lam e``, output accelerations ``y_d'' - lam e' - eta s - k sat(s / phi)``
    (``w[8:12]``), realised as body accelerations (``w[12:16]``) through the model's force of Eq. (18)."""
    tracking_errors(q, x, ref, w)
    lam = p[0]
    k = p[1]
    phi = p[2]
    eta = p[3]
    for row in range(4):
        if q[_TRACKED + row]:
            e = w[row]
            de = w[4 + row]
            sv = de + lam * e
            ratio = sv / phi
            m = ratio if ratio > -1.0 else -1.0
            w[8 + row] = ref[8 + row] - lam * de - eta * sv - k * (m if m < 1.0 else 1.0)
    realised_accelerations(q, x, w, 8, 12)
    model_force_kernel(p, _M, q, x[4], x[5], x[6], x[7], w, 12, tau)


@dataclass(frozen=True)
class SlidingMode(ControllerConfig):
    """Sliding-mode control on the computed-torque structure, with a boundary layer.

    Per tracked output the sliding variable is ``s = e' + lam e``; the commanded
    output acceleration is ``y_d'' - lam e' - eta s - k sat(s / phi)``, mapped to
    forces as in :class:`~auvsim.control.ComputedTorque`.  Outside the layer
    ``|s| <= phi`` the switching term ``k`` dominates any matched disturbance of
    acceleration below ``k`` and drives ``s`` to the layer in finite time;
    inside, ``sat`` is linear, so the force is continuous (no chattering) and the
    residual error is of order ``phi / lam`` times the disturbance-to-``k`` ratio.

    Attributes
    ----------
    lam : float
        Sliding-surface slope [1/s], default 1.
    k : float
        Switching gain [m/s^2 or rad/s^2], default 1.
    phi : float
        Boundary-layer half width [m/s or rad/s], default 0.02.
    eta : float
        Extra linear reaching gain [1/s], default 1.
    """

    name: ClassVar[str] = "sliding-mode"
    lam: float = 1.0
    k: float = 1.0
    phi: float = 0.02
    eta: float = 1.0

    def __post_init__(self) -> None:
        for key in ("lam", "k", "phi"):
            value = as_float(getattr(self, key), f"controller.{key}", positive=True, max_abs=MAX_GAIN)
            object.__setattr__(self, key, value)
        object.__setattr__(self, "eta", as_float(self.eta, "controller.eta", nonneg=True, max_abs=MAX_GAIN))

    kernel = staticmethod(sliding_mode_law)

    def kernel_inputs(self, ctx: ControlContext) -> LawInputs:
        """The gains and the model (:data:`PARAMS`), the tracked outputs and DOF indices; no state."""
        floats, ints = pack_model(ctx.partition, tracked_outputs(ctx.actuated, self.name))
        return LawInputs((self.lam, self.k, self.phi, self.eta, *floats), tuple(ints), 0)
