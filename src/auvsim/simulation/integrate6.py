"""The 6-DOF closed loop as kernels: RK4 on the model kernel under a linear state-feedback law.

:func:`integrate6` is what both engines of :mod:`auvsim.simulation.six_dof` run: the reference engine
calls it as plain Python, the compiled engine (:mod:`auvsim.simulation.engine6`) compiles it.  The
law's parameter block is :data:`LAW6`.
"""

from __future__ import annotations

import math

from auvsim.core.kernels import block_layout, kernel
from auvsim.vehicles.kernels6 import rhs6_kernel
from auvsim.vehicles.model6 import MAX_PITCH

__all__ = ["LAW6", "integrate6", "linear_feedback"]

#: The law's block: feed-forward force, 6 x 12 gains (row by row), reference state and its rate.
LAW6 = block_layout(tau0=6, K=72, x_ref=12, x_ref_rate=12)
_TAU0, _K, _XREF, _XRATE = LAW6["tau0"], LAW6["K"], LAW6["x_ref"], LAW6["x_ref_rate"]


@kernel
def linear_feedback(q, t, x, tau, e):
    """``tau = tau0 + K (x_ref + rate t - x)`` into ``tau[0:6]``, the heading error wrapped to [-pi, pi).

    ``e`` is scratch for the 12 errors.
    """
    for j in range(12):
        e[j] = q[_XREF + j] + q[_XRATE + j] * t - x[j]
    e[5] = (e[5] + math.pi) % (2.0 * math.pi) - math.pi
    for i in range(6):
        s = q[_TAU0 + i]
        for j in range(12):
            s += q[_K + 12 * i + j] * e[j]
        tau[i] = s


@kernel
def _record(records, row, t, X, tau):
    """Row ``[t, X, tau]`` at ``records[row]``; returns the next row."""
    records[row, 0] = t
    for i in range(12):
        records[row, 1 + i] = X[i]
    for i in range(6):
        records[row, 13 + i] = tau[i]
    return row + 1


@kernel
def _stop(status, q, n, dt, record_every, X, tau, e, records, row):
    """Record the last accepted state (time ``n dt``) unless it is recorded already; ``(status, n, rows)``."""
    if n % record_every != 0:
        linear_feedback(q, n * dt, X, tau, e)
        row = _record(records, row, n * dt, X, tau)
    return status, n, row


@kernel
def _stage_status(X, k1, dt):
    """Status of a stage beyond the pitch limit: 1 when the pitch rate takes the state there within the
    step anyway (a real approach to the singularity), 3 when only the step's extrapolation does."""
    if abs(X[4]) + abs(k1[4]) * dt >= MAX_PITCH:
        return 1
    return 3


@kernel
def integrate6(p, q, Vc, x0, dt, n_steps, record_every, records, limits, w):
    """RK4 from ``x0`` for ``n_steps``; every ``record_every`` steps, and after the last, a row ``[t, x, tau]``.

    ``w`` is scratch: 12 x 6 for the state and the stages, 6 for tau, 12 for the law's errors, then
    the model's work slots.
    Returns ``(status, steps, rows)``: status 0 done, 1 pitch singular, 2 outside ``limits``, 3 a stage
    of a step singular (the step too large); the rows of ``records`` written.
    """
    X = w[0:12]
    S = w[12:24]
    k1 = w[24:36]
    k2 = w[36:48]
    k3 = w[48:60]
    k4 = w[60:72]
    tau = w[72:78]
    e = w[78:90]
    scratch = w[90:]
    for i in range(12):
        X[i] = x0[i]
    linear_feedback(q, 0.0, X, tau, e)
    row = _record(records, 0, 0.0, X, tau)
    for n in range(n_steps):
        t = n * dt
        linear_feedback(q, t, X, tau, e)
        if rhs6_kernel(p, X, tau, Vc, k1, scratch) != 0:
            return _stop(1, q, n, dt, record_every, X, tau, e, records, row)
        for i in range(12):
            S[i] = X[i] + 0.5 * dt * k1[i]
        linear_feedback(q, t + 0.5 * dt, S, tau, e)
        if rhs6_kernel(p, S, tau, Vc, k2, scratch) != 0:
            return _stop(_stage_status(X, k1, dt), q, n, dt, record_every, X, tau, e, records, row)
        for i in range(12):
            S[i] = X[i] + 0.5 * dt * k2[i]
        linear_feedback(q, t + 0.5 * dt, S, tau, e)
        if rhs6_kernel(p, S, tau, Vc, k3, scratch) != 0:
            return _stop(_stage_status(X, k1, dt), q, n, dt, record_every, X, tau, e, records, row)
        for i in range(12):
            S[i] = X[i] + dt * k3[i]
        linear_feedback(q, t + dt, S, tau, e)
        if rhs6_kernel(p, S, tau, Vc, k4, scratch) != 0:
            return _stop(_stage_status(X, k1, dt), q, n, dt, record_every, X, tau, e, records, row)
        for i in range(12):
            X[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        for i in range(12):
            if not abs(X[i]) <= limits[i]:
                return 2, n + 1, row
        if (n + 1) % record_every == 0 or n + 1 == n_steps:
            linear_feedback(q, t + dt, X, tau, e)
            row = _record(records, row, (n + 1) * dt, X, tau)
    return 0, n_steps, row
