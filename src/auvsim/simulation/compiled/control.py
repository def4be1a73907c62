"""The controllers in the compiled engine, and actuator saturation.

:func:`_control` applies the scenario's law at the stage state ``S[4]``
against the reference row ``R[j]`` and clips the force to the actuator limits.
A law whose configuration has a kernel (:mod:`auvsim.core.kernels`; PID and
the heading autopilot) is compiled from that kernel, the same function the
reference engine runs, and reached through a dispatch generated from the
registry :data:`auvsim.control.CONTROLLERS`.  Computed torque, sliding mode
and LQR are still written here a second time, with the arithmetic of
:mod:`auvsim.control`, operation for operation; they are to become kernels too.
"""

from __future__ import annotations

import math

from numba import njit

from auvsim.control import CONTROLLERS
from auvsim.core.kernels import compiled, dispatcher, kernel_closure
from auvsim.simulation.compiled.layout import (
    CTRL_COMPUTED_TORQUE, CTRL_KERNEL, CTRL_LQR, F_GAIN, F_K, F_MBAR, F_TAU_MAX,
    I_CTRL, I_DEPTH, I_HEADING, I_HORIZ, I_IDX1, I_IDX2, I_IR, I_IU, I_IV, I_IW, I_NACT, I_NUN,
    I_OFF_GAIN_MATRIX, I_OFF_LAW_F, I_OFF_LAW_I, I_SAT, I_TRACKED,
)
from auvsim.simulation.compiled.plant import _cd_terms

_inline = njit(inline="always")

#: The controller configurations of :data:`auvsim.control.CONTROLLERS` whose law is a kernel,
#: in registry order: kind ``CTRL_KERNEL + i`` runs ``LAW_KERNELS[i].kernel``.
LAW_KERNELS: tuple[type, ...] = tuple(cls for cls in CONTROLLERS.values() if cls.kernel is not None)
#: Every kernel those laws compile (theirs and the ones they call), for the cache's dependency stamp.
LAW_KERNEL_FUNCTIONS = tuple(kernel_closure(cls.kernel for cls in LAW_KERNELS))
_law_dispatch, LAW_DISPATCH_SOURCE = dispatcher(tuple(compiled(cls.kernel) for cls in LAW_KERNELS),
                                                "p, q, t, x, ref, tau, z_dot, w", "law_dispatch")
_laws = _inline(_law_dispatch)

_TWO_PI = 2.0 * math.pi
_PI = math.pi


@_inline
def _model_force(fb, ib, model, u0, v0, w0, r0, W, oa, U, u):
    """``tau_a = M_bar a + n1 - M12 M22^-1 n2`` with ``n = (C + D) nu`` of the model at
    ``nu = (u0, v0, w0, r0)`` and the body accelerations ``a`` at W[oa:oa + n_act], into U[u] (Eq. 18).

    The arithmetic of :func:`auvsim.control.tracking.model_force`.
    """
    n = _cd_terms(model, u0, v0, w0, r0)
    nact, nun = ib[I_NACT], ib[I_NUN]
    for i in range(nact):
        force = n[ib[I_IDX1 + i]]
        for jj in range(nun):
            force -= fb[F_K + i * nun + jj] * n[ib[I_IDX2 + jj]]
        for jj in range(nact):
            force += fb[F_MBAR + i * nact + jj] * W[oa + jj]
        U[u, i] = force


@_inline
def _lqr(fb, ib, model, S, R, j, c, s, U, u, W):
    """LQR: ``tau_a = tau_ff - K [e; eps]`` (:mod:`auvsim.control.lqr`), operation for operation.

    Reads the output errors W[0:4] (x-y earth frame, depth, wrapped heading)
    that :func:`_control` has formed as the law's ``_error_state`` does.
    W[8:8 + 2 n] the error state ``[e; eps]`` in the design's order, W[14:14 + n]
    the reference body accelerations, W[20:24] ``nu_ref`` (the reference
    velocity in the body frame on the actuated DOF, the measured one elsewhere).
    """
    uu, v, w, r = S[4, 4], S[4, 5], S[4, 6], S[4, 7]
    nact = ib[I_NACT]
    W[20], W[21], W[22], W[23] = uu, v, w, r
    if ib[I_HORIZ]:
        iu, iv = ib[I_IU], ib[I_IV]
        ex, ey, dx, dy = W[0], W[1], R[j, 4], R[j, 5]
        W[8 + iu] = c * ex + s * ey
        W[8 + iv] = -s * ex + c * ey
        W[20] = c * dx + s * dy
        W[21] = -s * dx + c * dy
        W[8 + nact + iu] = uu - W[20]
        W[8 + nact + iv] = v - W[21]
        # body_accelerations: the frame turns at the measured yaw rate, applied to the reference velocity
        px, py = R[j, 8], R[j, 9]
        W[14 + iu] = c * px + s * py + r * W[21]
        W[14 + iv] = -s * px + c * py - r * W[20]
    for row in range(2, 4):  # depth (w) and heading (r): the output is the integral of the velocity
        if ib[I_TRACKED + row]:
            col = ib[I_IW] if row == 2 else ib[I_IR]
            W[20 + row] = R[j, 4 + row]
            W[8 + col] = W[row]
            W[8 + nact + col] = S[4, 4 + row] - W[20 + row]
            W[14 + col] = R[j, 8 + row]
    _model_force(fb, ib, model, W[20], W[21], W[22], W[23], W, 14, U, u)
    # tau[i] -= sum(k * x for k, x in zip(K[i], x)): a sum from 0 in order (Python 3.11's sum of floats)
    ok = ib[I_OFF_GAIN_MATRIX]
    nx = 2 * nact
    for i in range(nact):
        acc = 0.0
        for jj in range(nx):
            acc = acc + fb[ok + i * nx + jj] * W[8 + jj]
        U[u, i] = U[u, i] - acc


@_inline
def _control(fb, ib, model, t, S, R, j, c, s, U, u, W):
    """Saturated actuated force and controller-state derivative at the stage state S[4] and time t.

    ``R[j]`` is the reference, ``c``, ``s`` cos and sin of the heading.  A law
    with a kernel (kind ``CTRL_KERNEL`` on) runs it on its own blocks.  For
    the others W[0:4] holds the output errors, W[4:8] their rates; for the
    tracking laws W[8:12] the commanded output accelerations and W[12:16] the
    body accelerations; :func:`_lqr` says what else it uses.
    """
    kind = ib[I_CTRL]
    if kind >= CTRL_KERNEL:
        _laws(kind - CTRL_KERNEL, fb[ib[I_OFF_LAW_F]:], ib[ib[I_OFF_LAW_I]:], t, S[4], R[j],
              U[u, 0:4], U[u, 4:8], W)
        _saturate(fb, ib, U, u)
        return
    g = F_GAIN
    uu, v, w, r = S[4, 4], S[4, 5], S[4, 6], S[4, 7]
    # output errors e = y - y_d and their rates: x, y, z, psi
    if ib[I_HORIZ]:
        W[0] = S[4, 0] - R[j, 0]
        W[1] = S[4, 1] - R[j, 1]
        W[4] = (c * uu - s * v) - R[j, 4]
        W[5] = (s * uu + c * v) - R[j, 5]
    if ib[I_DEPTH]:
        W[2] = S[4, 2] - R[j, 2]
        W[6] = w - R[j, 6]
    if ib[I_HEADING]:
        W[3] = (S[4, 3] - R[j, 3] + _PI) % _TWO_PI - _PI
        W[7] = r - R[j, 7]
    if kind == CTRL_LQR:
        _lqr(fb, ib, model, S, R, j, c, s, U, u, W)
    else:
        for row in range(4):
            if ib[I_TRACKED + row]:
                e, de, ydd = W[row], W[4 + row], R[j, 8 + row]
                if kind == CTRL_COMPUTED_TORQUE:
                    W[8 + row] = ydd - fb[g + 1] * de - fb[g] * e
                else:
                    lam, k, phi, eta = fb[g], fb[g + 1], fb[g + 2], fb[g + 3]
                    sv = de + lam * e
                    q = sv / phi
                    m = q if q > -1.0 else -1.0
                    W[8 + row] = ydd - lam * de - eta * sv - k * (m if m < 1.0 else 1.0)
        # body accelerations that realise the output accelerations
        if ib[I_HORIZ]:
            px, py = W[8], W[9]
            W[12 + ib[I_IU]] = c * px + s * py + r * v
            W[12 + ib[I_IV]] = -s * px + c * py - r * uu
        if ib[I_DEPTH]:
            W[12 + ib[I_IW]] = W[10]
        if ib[I_HEADING]:
            W[12 + ib[I_IR]] = W[11]
        _model_force(fb, ib, model, uu, v, w, r, W, 12, U, u)
    _saturate(fb, ib, U, u)


@_inline
def _saturate(fb, ib, U, u):
    """Clip the actuated force U[u, 0:n_act] to the actuator limits, when some limit is finite."""
    if ib[I_SAT]:
        for i in range(ib[I_NACT]):
            hi = fb[F_TAU_MAX + i]
            x = U[u, i]
            if x < -hi:
                x = -hi
            if x > hi:
                x = hi
            U[u, i] = x
