"""The controllers in the compiled engine.

:func:`_control` applies the scenario's law at the stage state ``S[4]``
against the reference row ``R[j]`` and turns its commands into forces through
the actuators (:mod:`~auvsim.simulation.compiled.actuation`).
Every built-in law is a kernel (:mod:`auvsim.core.kernels`) beside its
configuration in :mod:`auvsim.control`: it is compiled from the function the
reference engine runs, and reached through a dispatch generated from the
registry :data:`auvsim.control.CONTROLLERS`.  A law reads its own blocks ``p``
(in ``fb``) and ``q`` (in ``ib``), at the offsets ``I_OFF_LAW_F`` and
``I_OFF_LAW_I``.
"""

from __future__ import annotations

from numba import njit

from auvsim.control import CONTROLLERS
from auvsim.control.base import W_COS, W_SIN
from auvsim.core.kernels import compiled, dispatcher, kernel_closure
from auvsim.simulation.compiled.actuation import _actuate
from auvsim.simulation.compiled.layout import I_CTRL, I_OFF_LAW_F, I_OFF_LAW_I

_inline = njit(inline="always")

#: The controller configurations of :data:`auvsim.control.CONTROLLERS` whose law is a kernel,
#: in registry order: kind ``i`` runs ``LAW_KERNELS[i].kernel``.
LAW_KERNELS: tuple[type, ...] = tuple(cls for cls in CONTROLLERS.values() if cls.kernel is not None)
#: Every kernel those laws compile (theirs and the ones they call), for the cache's dependency stamp.
LAW_KERNEL_FUNCTIONS = tuple(kernel_closure(cls.kernel for cls in LAW_KERNELS))
_law_dispatch, LAW_DISPATCH_SOURCE = dispatcher(tuple(compiled(cls.kernel) for cls in LAW_KERNELS),
                                                "p, q, t, x, ref, tau, z_dot, w", "law_dispatch")
_laws = _inline(_law_dispatch)


@_inline
def _control(fb, ib, t, S, R, j, c, s, U, u, W):
    """Actuated force U[u, 0:4] and controller-state derivative U[u, 4:8] at the stage state
    S[4], time ``t`` and reference row ``R[j]``; ``c``, ``s`` are cos and sin of its heading, handed to
    the law in W, its scratch."""
    W[W_COS] = c
    W[W_SIN] = s
    _laws(ib[I_CTRL], fb[ib[I_OFF_LAW_F]:], ib[ib[I_OFF_LAW_I]:], t, S[4], R[j], U[u, 0:4], U[u, 4:8], W)
    _actuate(fb, ib, U, u)
