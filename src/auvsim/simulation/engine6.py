"""The compiled 6-DOF engine: the kernels of :mod:`auvsim.simulation.integrate6`, compiled and cached on disk.

:func:`advance6` is :func:`~auvsim.simulation.integrate6.integrate6` with every kernel it calls compiled
and inlined (:func:`auvsim.core.kernels.compiled`), releasing the GIL, and cached by Numba
(``cache=True``: ``__pycache__`` beside this file or ``NUMBA_CACHE_DIR``), so only the first use on
a machine pays the compile time.  Numba's cache notices edits of this file only; the kernels and the
constants they read live in other modules, so a hash of those modules' source is compiled into the
cache as well (:func:`_compiled_stamp6`) and checked on import: a cache built from other sources is
recompiled, never used.  This module imports Numba; :mod:`auvsim.simulation.six_dof` imports it
only when the compiled engine is first asked for.
"""

from __future__ import annotations

from numba import njit

import auvsim.actuators.allocation as _actuators_allocation
import auvsim.actuators.body as _actuators_body
import auvsim.actuators.thruster as _actuators_thruster
import auvsim.control.autopilot6 as _autopilot6
import auvsim.control.path_following6 as _path_following6
import auvsim.guidance.los as _los
import auvsim.core.kernels as _kernels_module
import auvsim.vehicles.body6 as _body6
import auvsim.vehicles.kernels6 as _kernels6
import auvsim.vehicles.model6 as _model6
from auvsim.core.kernels import compiled, source_stamp
from auvsim.simulation import integrate6 as _integrate6
from auvsim.simulation import laws6 as _laws6

__all__ = ["advance6", "DEPENDENCY_STAMP6", "DISPATCH_SOURCES6", "DEPENDENCY_MODULES6", "CACHED_FUNCTIONS6"]

#: Every module whose source the compiled engine depends on (kernels and the constants they read).
DEPENDENCY_MODULES6 = (_integrate6, _kernels6, _model6, _body6, _kernels_module, _actuators_body,
                       _actuators_thruster, _actuators_allocation, _laws6, _path_following6, _autopilot6, _los)
#: Hash of their source and of the actuator dispatches generated from the registry, compiled into the
#: cache by :func:`_compiled_stamp6`.
#: The dispatches generated from the registries (actuators, laws, guidance laws, heading autopilots).
DISPATCH_SOURCES6 = (*_integrate6.ACTUATOR_DISPATCH_SOURCES6, *_laws6.LAW_DISPATCH_SOURCES6,
                     *_los.GUIDANCE_DISPATCH_SOURCES, *_autopilot6.HEADING_DISPATCH_SOURCES)
DEPENDENCY_STAMP6 = source_stamp((*DEPENDENCY_MODULES6, *DISPATCH_SOURCES6))

_STEP = compiled(_integrate6.integrate6)


@njit(cache=True)
def _compiled_stamp6():
    return DEPENDENCY_STAMP6


@njit(nogil=True, cache=True, _nrt=False)  # no kernel allocates: without the runtime's reference counting
def advance6(p, q, pa, ia, Vc, x0, dt, n_steps, record_every, records, limits, w):
    """:func:`~auvsim.simulation.integrate6.integrate6`, compiled (same arguments and returns)."""
    return _STEP(p, q, pa, ia, Vc, x0, dt, n_steps, record_every, records, limits, w)


#: The cached functions of this module: all are recompiled when a dependency changed.
CACHED_FUNCTIONS6 = (_compiled_stamp6, advance6)

if _compiled_stamp6() != DEPENDENCY_STAMP6:  # the disk cache predates an edit of a dependency
    for _function in CACHED_FUNCTIONS6:
        _function.recompile()
    del _function
