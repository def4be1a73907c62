"""The compiled RK4 integration: :func:`advance` for the closed loop, :func:`advance_held` for the plant.

:func:`advance` integrates a packed scenario's closed loop (see
:mod:`auvsim.simulation.compiled.pack`) from step ``n0`` to step ``n1`` and writes the
recorded samples into preallocated arrays.  It is the same algorithm as the
reference path's ``_run_rk4`` (classic RK4 with the stage times ``t``,
``t + dt/2``, ``t + dt/2``, ``t + dt``; the controller evaluated at every stage
in continuous control, or every ``control_period`` with a zero-order hold and
``z += period * z_dot`` at the hold boundaries in sampled control), written
with scalars and fixed work arrays, with the same order of floating-point
operations, so that both paths agree to round-off.  ``fastmath`` is off.

:func:`advance_held` integrates the plant alone, with an actuated force held
from outside (a Gymnasium agent's action), through the same stage and plant
code (:func:`~auvsim.simulation.compiled.plant._plant`: disturbance, current,
Eq. 10-14) as :func:`advance`.

The stages call the components' kernels, all inlined: the reference
(:mod:`~auvsim.simulation.compiled.paths`), the controller
(:mod:`~auvsim.simulation.compiled.control`) and the plant
(:mod:`~auvsim.simulation.compiled.plant`), reading the packed arrays by the
offsets of :mod:`~auvsim.simulation.compiled.layout`.

Numba's disk cache notices edits of this file only.  The kernels compile code
from other files: the reference path's scalar functions
(:data:`SHARED_FUNCTIONS`, from :mod:`auvsim.vehicles.model`), the component
modules of this package (:data:`KERNEL_MODULES`), and the kernels of the
controller and trajectory registries with the dispatches generated from them.  So :data:`DEPENDENCY_STAMP`
(a hash of their source) is compiled into the cache and checked on import; a
mismatch recompiles every function of :data:`CACHED_FUNCTIONS`.
"""

from __future__ import annotations

import math

from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from auvsim.core.kernels import source_stamp
from auvsim.simulation.compiled import actuation as _actuation_module
from auvsim.simulation.compiled import control as _control_module
from auvsim.simulation.compiled import layout as _layout_module
from auvsim.simulation.compiled import paths as _paths_module
from auvsim.simulation.compiled import plant as _plant_module
from auvsim.simulation.compiled.control import _control
from auvsim.simulation.compiled.layout import (
    F_DT, F_DT6, F_H2, F_LIMIT, F_PERIOD, F_PLANT, I_EVERY, I_HOLD, I_IDX1, I_N, I_NACT, I_NX,
    I_SAMPLED, NX_MAX,
)
from auvsim.simulation.compiled.paths import _reference
from auvsim.simulation.compiled.plant import _plant, _vehicle
from auvsim.vehicles.model import coriolis_damping_terms, current_terms

__all__ = ["advance", "advance_held", "SHARED_FUNCTIONS", "KERNEL_MODULES", "DEPENDENCY_STAMP",
           "CACHED_FUNCTIONS"]


#: The reference path's scalar functions that the kernel compiles (from auvsim.vehicles.model).
SHARED_FUNCTIONS = (coriolis_damping_terms, current_terms)
#: The modules of this package whose kernels :func:`advance` and :func:`advance_held` compile.
KERNEL_MODULES = (_layout_module, _paths_module, _control_module, _actuation_module, _plant_module)
#: Hash of their source, of :data:`SHARED_FUNCTIONS`, of the law and path kernels and of the dispatches
#: generated from the controller and trajectory registries, compiled into the cache by :func:`_compiled_stamp`.
DEPENDENCY_STAMP = source_stamp((*SHARED_FUNCTIONS, *KERNEL_MODULES, *_control_module.LAW_KERNEL_FUNCTIONS,
                                 _control_module.LAW_DISPATCH_SOURCE, *_paths_module.PATH_KERNEL_FUNCTIONS,
                                 _paths_module.PATH_DISPATCH_SOURCE, *_actuation_module.ACTUATOR_KERNEL_FUNCTIONS,
                                 _actuation_module.ACTUATOR_DISPATCH_SOURCE))


# Every helper is inlined into :func:`advance` (inline="always"), which is compiled
# without Numba's reference counting (_nrt=False): it allocates nothing on the
# heap, its work arrays live on the stack, and passing arrays to the helpers
# costs no atomic reference-count updates.
_inline = njit(inline="always")


@njit(cache=True)
def _compiled_stamp():
    return DEPENDENCY_STAMP


@intrinsic
def _scratch(typingctx, rows, cols):
    """A C-contiguous float64 array of literal shape ``(rows, cols)`` on the stack (uninitialised).

    Memory that is local to :func:`advance` lets LLVM keep the parameters it
    has loaded in registers across stores to the work arrays.
    """
    if not (isinstance(rows, types.IntegerLiteral) and isinstance(cols, types.IntegerLiteral)):
        return None
    shape = (rows.literal_value, cols.literal_value)
    array_type = types.Array(types.float64, 2, "C")

    def codegen(context, builder, signature, args):
        item = context.get_value_type(types.float64)
        itemsize = context.get_abi_sizeof(item)
        data = cgutils.alloca_once(builder, item, size=shape[0] * shape[1])
        array = context.make_array(array_type)(context, builder)
        intp = lambda v: context.get_constant(types.intp, v)  # noqa: E731
        context.populate_array(array, data=data, shape=[intp(shape[0]), intp(shape[1])],
                               strides=[intp(shape[1] * itemsize), intp(itemsize)],
                               itemsize=intp(itemsize), meminfo=None)
        return array._getvalue()

    return array_type(rows, cols), codegen


# -- RK4: stage states and the update, shared by advance and advance_held -------------------
@_inline
def _stage_state(X, S, st, nx, h2, dt):
    """The state of RK4 stage ``st`` into S[4, 0:nx]: X, X + h2 k1, X + h2 k2, X + dt k3."""
    if st == 0:
        for i in range(nx):
            S[4, i] = X[i]
    elif st == 3:
        for i in range(nx):
            S[4, i] = X[i] + dt * S[2, i]
    else:
        for i in range(nx):
            S[4, i] = X[i] + h2 * S[st - 1, i]


@_inline
def _rk4_update(X, S, nx, dt6):
    """``X += dt/6 (k1 + 2 k2 + 2 k3 + k4)`` in place, summed left to right as NumPy does."""
    for i in range(nx):
        X[i] = X[i] + dt6 * (S[0, i] + 2.0 * S[1, i] + 2.0 * S[2, i] + S[3, i])


_SIGNATURE = types.UniTuple(types.int64, 2)(
    types.float64[::1], types.int64[::1], types.float64[::1], types.float64[::1],
    types.int64, types.int64,
    types.float64[::1], types.float64[:, ::1], types.float64[:, ::1], types.float64[:, ::1],
    types.int64,
)


@njit(_SIGNATURE, cache=True, nogil=True, _nrt=False)
def advance(fb, ib, X, hold, n0, n1, out_t, out_eta, out_nu, out_tau, k):
    """Integrate steps ``n0 <= n < n1`` of a packed scenario in place.

    Parameters
    ----------
    fb, ib : ndarray
        The packed scenario (float64 and int64).
    X : ndarray, shape (12,)
        State ``[x, z]`` at step ``n0``; the state after the last step done on return.
    hold : ndarray, shape (8,)
        Held actuated force [0:4] and controller-state derivative [4:8] of
        sampled control, carried from one call to the next.
    n0, n1 : int
        Step range, ``n1 <= N + 1``; step ``N`` only records the final sample.
    out_t, out_eta, out_nu, out_tau : ndarray
        Preallocated history: t (n_rec,), eta, nu, tau (n_rec, 4).
    k : int
        Number of samples recorded so far.

    Returns
    -------
    (status, k) : (int, int)
        ``status`` is -1, or the step ``n`` whose update left the state
        envelope (the state at ``t = (n + 1) dt`` is in X); ``k`` is the number
        of samples recorded.
    """
    N = ib[I_N]
    every = ib[I_EVERY]
    sampled = ib[I_SAMPLED] != 0
    hold_every = ib[I_HOLD]
    nx = ib[I_NX]
    nz = nx - 8
    nact = ib[I_NACT]
    dt, h2, dt6, period = fb[F_DT], fb[F_H2], fb[F_DT6], fb[F_PERIOD]
    plant = _vehicle(fb, F_PLANT)
    S = _scratch(5, NX_MAX)   # rows 0-3: k1..k4, row 4: the stage state
    R = _scratch(3, 14)       # reference at t, t + dt/2, t + dt
    U = _scratch(2, 8)        # row 0: stage-1 (or held) force and z_dot, row 1: stages 2-4
    W = _scratch(1, 40)[0]    # scratch: the law's [0:32], the plant's [32:40]
    for i in range(5):
        for j in range(NX_MAX):
            S[i, j] = 0.0
    for i in range(3):
        for j in range(14):
            R[i, j] = 0.0
    for i in range(40):
        W[i] = 0.0
    for i in range(8):
        U[1, i] = 0.0
    for i in range(8):
        U[0, i] = hold[i]
    next_rec = ((n0 + every - 1) // every) * every
    next_hold = ((n0 + hold_every - 1) // hold_every) * hold_every
    status = -1
    done = False
    for n in range(n0, n1):
        t = n * dt
        hold_step = sampled and n == next_hold
        if hold_step:
            next_hold += hold_every
        # reference at the stage times (2n + j) dt/2 (the end of one step starts the next)
        j0 = 0 if hold_step or (not sampled and n == n0) else 1
        j1 = 3 if not sampled else 1
        for j in range(j0, j1):
            _reference(fb, ib, (2 * n + j) * h2, R, j)
        for st in range(4):
            _stage_state(X, S, st, nx, h2, dt)
            if st == 0:
                ts, j = t, 0
            elif st == 3:
                ts, j = t + dt, 2
            else:
                ts, j = t + h2, 1
            c = math.cos(S[4, 3])
            s = math.sin(S[4, 3])
            u = 0 if sampled or st == 0 else 1
            if hold_step or not sampled:
                if st == 0 or not sampled:
                    _control(fb, ib, ts, S, R, j, c, s, U, u, W)
            if st == 0:
                if n == next_rec or n == N:
                    if n == next_rec:
                        next_rec += every
                    out_t[k] = t
                    for i in range(4):
                        out_eta[k, i] = X[i]
                        out_nu[k, i] = X[4 + i]
                        out_tau[k, i] = 0.0
                    for i in range(nact):
                        out_tau[k, ib[I_IDX1 + i]] = U[0, i]
                    k += 1
                if n == N:
                    done = True
                    break
            _plant(fb, ib, plant, ts, S, c, s, U, u, W, st)
            for i in range(8, nx):
                S[st, i] = 0.0 if sampled else U[u, i - 4]
        if done:
            break
        _rk4_update(X, S, nx, dt6)
        if sampled and nz > 0 and n + 1 == next_hold:
            for i in range(nz):
                X[8 + i] = X[8 + i] + period * U[0, 4 + i]
        diverged = False
        for i in range(8):
            if not abs(X[i]) <= fb[F_LIMIT + i]:
                diverged = True
        if diverged:
            status = n
            break
        if not sampled:
            for i in range(14):
                R[0, i] = R[2, i]
    for i in range(8):
        hold[i] = U[0, i]
    return status, k


_HELD_SIGNATURE = types.void(
    types.float64[::1], types.int64[::1], types.float64[::1], types.float64[::1],
    types.float64, types.float64, types.int64,
)


@njit(_HELD_SIGNATURE, cache=True, nogil=True, _nrt=False)
def advance_held(fb, ib, X, tau_a, t0, dt, n_sub):
    """Integrate the plant over ``n_sub`` RK4 steps with the actuated force held, in place.

    Step ``k`` starts at ``t0 + k dt``; its stages are those of
    :func:`advance` (:func:`_stage_state`, :func:`_plant` with the
    disturbance and the current at the stage time, :func:`_rk4_update`)
    without a controller.  Only the plant's part of the packed arrays is read
    (:func:`auvsim.simulation.compiled.pack.pack_plant`).

    Parameters
    ----------
    fb, ib : ndarray
        The packed plant (float64 and int64).
    X : ndarray, shape (8,)
        State ``[x, y, z, psi, u, v, w, r]`` at ``t0``; on return the state at ``t0 + n_sub dt``.
    tau_a : ndarray, shape (n_actuated,)
        Force on the actuated DOF, in model order [N, N m].
    t0, dt : float
        Start time and step [s].
    n_sub : int
        Number of RK4 steps.
    """
    nact = ib[I_NACT]
    h2 = 0.5 * dt
    dt6 = dt / 6.0
    plant = _vehicle(fb, F_PLANT)
    S = _scratch(5, NX_MAX)
    U = _scratch(2, 8)
    W = _scratch(1, 40)[0]
    for i in range(5):
        for j in range(NX_MAX):
            S[i, j] = 0.0
    for i in range(40):
        W[i] = 0.0
    for i in range(8):
        U[0, i] = 0.0
        U[1, i] = 0.0
    for i in range(nact):
        U[0, i] = tau_a[i]
    for k in range(n_sub):
        tk = t0 + k * dt
        for st in range(4):
            _stage_state(X, S, st, 8, h2, dt)
            ts = tk if st == 0 else tk + dt if st == 3 else tk + h2
            _plant(fb, ib, plant, ts, S, math.cos(S[4, 3]), math.sin(S[4, 3]), U, 0, W, st)
        _rk4_update(X, S, 8, dt6)


#: Every cached compiled function of this module: all are recompiled when a dependency changed.
CACHED_FUNCTIONS = (_compiled_stamp, advance, advance_held)

if _compiled_stamp() != DEPENDENCY_STAMP:  # the disk cache predates an edit of a dependency
    for _function in CACHED_FUNCTIONS:
        _function.recompile()
    del _function
