"""Generalized actuation: a force applied directly on each actuated DOF, within its limit.

This is the paper's actuation (its "vectored" split, Eq. 15-21): whatever the
controller commands on an actuated DOF is the force on that DOF, clipped to
the DOF's limit.  It has no state and no lag.  Written once, as the kernel
:func:`generalized_forces`, which both engines run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from auvsim.core.errors import ConfigError
from auvsim.core.kernels import block_layout, kernel

__all__ = ["GeneralizedActuators", "generalized_forces", "PARAMS", "INDICES"]

#: Float block of :func:`generalized_forces`: the limit of each actuated DOF (room for 4).
PARAMS = block_layout(limit=4)
#: Integer block: the number of actuated DOF.
INDICES = block_layout(n_act=1)
_LIMIT, _NACT = PARAMS["limit"], INDICES["n_act"]


@kernel
def generalized_forces(p, q, command, tau):
    """The force on each actuated DOF [N, N m]: its command clipped to ``[-limit, limit]``.

    ``command`` and ``tau`` may be the same array (each entry is read before it is written).
    """
    for i in range(q[_NACT]):
        x = command[i]
        hi = p[_LIMIT + i]
        if x < -hi:
            x = -hi
        if x > hi:
            x = hi
        tau[i] = x


@dataclass(frozen=True)
class GeneralizedActuators:
    """Forces applied directly on the actuated DOF, each within a limit (the paper's actuation).

    Attributes
    ----------
    limits : tuple of float
        Largest force magnitude of each actuated DOF, in model order [N, N m];
        ``inf`` for none.
    """

    kind: ClassVar[str] = "generalized"
    limits: tuple[float, ...]

    kernel = staticmethod(generalized_forces)

    def __post_init__(self) -> None:
        try:
            limits = tuple(float(v) for v in self.limits)
        except (TypeError, ValueError):
            raise ConfigError(f"tau_max: the actuator limits must be numbers, got {self.limits!r}",
                              field="tau_max") from None
        if not 1 <= len(limits) <= 3:
            raise ConfigError(f"tau_max: generalized actuation has 1 to 3 actuated DOF, got {len(limits)}",
                              field="tau_max")
        if any(not v > 0 for v in limits):  # NaN fails too
            raise ConfigError(f"tau_max: every actuator limit must be > 0 (inf for none), got {list(limits)}",
                              field="tau_max")
        object.__setattr__(self, "limits", limits)

    @property
    def saturates(self) -> bool:
        """True when some limit is finite."""
        return any(math.isfinite(v) for v in self.limits)

    def kernel_inputs(self) -> tuple[tuple[float, ...], tuple[int, ...]]:
        """The :data:`PARAMS` and :data:`INDICES` blocks."""
        return (*self.limits, *[math.inf] * (4 - len(self.limits))), (len(self.limits),)

    def forces(self, command) -> list[float]:
        """The forces of ``command`` (one per actuated DOF), by the kernel run in Python."""
        p, q = self.kernel_inputs()
        tau = [0.0] * len(self.limits)
        generalized_forces(p, q, list(command), tau)
        return tau
