"""The actuators in the compiled engine: commands to forces on the actuated DOF.

:func:`_actuate` runs the scenario's actuator kind on the law's commands in
``U[u, 0:n_act]``, in place, when some limit is finite.  Every kind is a kernel
(:mod:`auvsim.core.kernels`) beside its configuration in
:mod:`auvsim.actuators`, compiled from the function the reference engine runs
and reached through a dispatch generated from :data:`auvsim.actuators.ACTUATORS`.
"""

from __future__ import annotations

from numba import njit

from auvsim.actuators import ACTUATORS
from auvsim.core.kernels import compiled, dispatcher, kernel_closure
from auvsim.simulation.compiled.layout import I_ACT, I_OFF_ACT_F, I_OFF_ACT_I, I_SAT

_inline = njit(inline="always")

#: The actuator classes of :data:`auvsim.actuators.ACTUATORS`, in registry order: kind ``i`` runs
#: ``ACTUATOR_KINDS[i].kernel``.
ACTUATOR_KINDS: tuple[type, ...] = tuple(ACTUATORS.values())
#: Every kernel the actuators compile, for the cache's dependency stamp.
ACTUATOR_KERNEL_FUNCTIONS = tuple(kernel_closure(cls.kernel for cls in ACTUATOR_KINDS))
_actuator_dispatch, ACTUATOR_DISPATCH_SOURCE = dispatcher(
    tuple(compiled(cls.kernel) for cls in ACTUATOR_KINDS), "p, q, command, tau", "actuator_dispatch")
_actuators = _inline(_actuator_dispatch)


@_inline
def _actuate(fb, ib, U, u):
    """The forces of the commands U[u, 0:n_act], in place, when some actuator limit is finite."""
    if ib[I_SAT]:
        _actuators(ib[I_ACT], fb[ib[I_OFF_ACT_F]:], ib[ib[I_OFF_ACT_I]:], U[u, 0:4], U[u, 0:4])
