"""The 6-DOF closed loop as kernels: RK4 on the model kernel under a linear state-feedback law.

:func:`integrate6` is what both engines of :mod:`auvsim.simulation.six_dof` run: the reference engine
calls it as plain Python, the compiled engine (:mod:`auvsim.simulation.engine6`) compiles it.  The
law's parameter block is :data:`LAW6`.

Without actuators the law's output is the force on the body.  With actuators
(:data:`auvsim.actuators.BODY_ACTUATORS`, at most :data:`MAX_ACTUATORS6`) it is a demand: each fin
and propeller turns it into its command (``<kind>_allocate``, exact inversion on the row it
serves), the thrusters share what they leave, the demand less the fins' and propellers' force once
settled, by least squares within their limits
(:func:`auvsim.actuators.allocation.allocate_thrusters`); or the law commands the actuators
directly (its output ``j`` is actuator ``j``'s command); the actuators' states follow their
commands, and the force on the body is what the actuators make from their states.  The state is
then ``[x (12), actuator states]``; the dispatch to each kind's kernels is generated from the
registry.  Every record keeps the demand beside the force achieved, so that saturation shows.
"""

from __future__ import annotations

import math

from auvsim.actuators.allocation import allocate_thrusters
from auvsim.actuators.registry import BODY_ACTUATORS
from auvsim.actuators.thruster import Thruster
from auvsim.core.kernels import block_layout, dispatcher, kernel, outlined
from auvsim.vehicles.kernels6 import rhs6_kernel
from auvsim.vehicles.model6 import MAX_PITCH

__all__ = ["LAW6", "integrate6", "linear_feedback", "MAX_ACTUATORS6", "N_STATE6", "ACTUATOR_KINDS6",
           "ACTUATOR_DISPATCH_SOURCES6", "record_width", "WORK_HEAD6"]

#: Most actuators of one run, and the longest state (body and actuators).
MAX_ACTUATORS6 = 8
N_STATE6 = 12 + MAX_ACTUATORS6
#: Scratch slots of :func:`integrate6` before the model's own work slots.
WORK_HEAD6 = 6 * N_STATE6 + 24 + MAX_ACTUATORS6
#: The kinds of :data:`~auvsim.actuators.BODY_ACTUATORS` in registry order: kind ``i`` is ``ACTUATOR_KINDS6[i]``.
ACTUATOR_KINDS6: tuple[type, ...] = tuple(BODY_ACTUATORS.values())
_THRUSTER = ACTUATOR_KINDS6.index(Thruster)
_allocate, _SRC_ALLOCATE = dispatcher(tuple(cls.allocate_kernel for cls in ACTUATOR_KINDS6), "p, o, demand, u_r",
                                      "allocate_dispatch", default=0.0)
_rate, _SRC_RATE = dispatcher(tuple(cls.rate_kernel for cls in ACTUATOR_KINDS6), "p, o, s, c", "rate_dispatch",
                              default=0.0)
_forces, _SRC_FORCES = dispatcher(tuple(cls.forces_kernel for cls in ACTUATOR_KINDS6), "p, o, s, u_r, tau",
                                  "forces_dispatch")
_steady, _SRC_STEADY = dispatcher(tuple(cls.steady_kernel for cls in ACTUATOR_KINDS6), "p, o, c", "steady_dispatch",
                                  default=0.0)
_allocate, _rate, _forces, _steady = kernel(_allocate), kernel(_rate), kernel(_forces), kernel(_steady)
#: The generated dispatch sources, for the compiled engine's cache stamp.
ACTUATOR_DISPATCH_SOURCES6 = (_SRC_ALLOCATE, _SRC_RATE, _SRC_FORCES, _SRC_STEADY)


def record_width(n_actuators: int) -> int:
    """Columns of a record row: ``t``, 12 states, 6 forces achieved, 6 demanded, each actuator's state, each command."""
    return 25 + 2 * n_actuators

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
def _evaluate(q, pa, ia, Vc, t, X, tau, d, c, e):
    """The law's demand at ``(t, X)`` into ``d``; with actuators their commands into ``c``; the force into ``tau``.

    ``ia[2 + 2 n]`` is 1 when the law commands the actuators directly: ``c[j] = d[j]``.
    """
    linear_feedback(q, t, X, d, e)
    na = ia[0]
    if na == 0:
        for i in range(6):
            tau[i] = d[i]
        return
    # relative surge speed: u - (R^T V_c)[0], R's first column from the Euler angles
    cth = math.cos(X[4])
    u_r = X[6] - (math.cos(X[5]) * cth * Vc[0] + math.sin(X[5]) * cth * Vc[1] - math.sin(X[4]) * Vc[2])
    if ia[2 + 2 * na] == 1:
        for j in range(na):
            c[j] = d[j]
    else:
        for j in range(na):
            c[j] = _allocate(ia[1 + 2 * j], pa, ia[2 + 2 * j], d, u_r)
        if ia[1 + 2 * na] >= 0:
            # the thrusters make what the fins and propellers will not: the demand less their force
            # once settled at their commands
            for i in range(6):
                tau[i] = 0.0
            for j in range(na):
                kind = ia[1 + 2 * j]
                if kind != _THRUSTER:
                    _forces(kind, pa, ia[2 + 2 * j], _steady(kind, pa, ia[2 + 2 * j], c[j]), u_r, tau)
            for i in range(6):
                tau[i] = d[i] - tau[i]
            allocate_thrusters(pa, ia, tau, c, e, _THRUSTER)
    for i in range(6):
        tau[i] = 0.0
    for j in range(na):
        _forces(ia[1 + 2 * j], pa, ia[2 + 2 * j], X[12 + j], u_r, tau)


@outlined  # called from three places where a sample is recorded: compiled once, not three times
@kernel
def _evaluate_for_record(q, pa, ia, Vc, t, X, tau, d, c, e):
    """:func:`_evaluate`, as a function of its own: the stages inline theirs, the records call this one."""
    _evaluate(q, pa, ia, Vc, t, X, tau, d, c, e)


@kernel
def _derivative(p, q, pa, ia, Vc, t, X, out, tau, d, c, e, scratch):
    """``out = x_dot`` of body and actuators at ``(t, X)``; the model's status (1: pitch singular)."""
    _evaluate(q, pa, ia, Vc, t, X, tau, d, c, e)
    for j in range(ia[0]):
        out[12 + j] = _rate(ia[1 + 2 * j], pa, ia[2 + 2 * j], X[12 + j], c[j])
    return rhs6_kernel(p, X, tau, Vc, out, scratch)


@kernel
def _record(records, row, t, X, tau, d, c, na):
    """Row ``[t, X[0:12], tau, demand, actuator states, commands]`` at ``records[row]``; returns the next row."""
    records[row, 0] = t
    for i in range(12):
        records[row, 1 + i] = X[i]
    for i in range(6):
        records[row, 13 + i] = tau[i]
        records[row, 19 + i] = d[i]
    for j in range(na):
        records[row, 25 + j] = X[12 + j]
        records[row, 25 + na + j] = c[j]
    return row + 1


@kernel
def _stop(status, q, pa, ia, Vc, n, dt, record_every, X, tau, d, c, e, records, row):
    """Record the last accepted state (time ``n dt``) unless it is recorded already; ``(status, n, rows)``."""
    if n % record_every != 0:
        _evaluate_for_record(q, pa, ia, Vc, n * dt, X, tau, d, c, e)
        row = _record(records, row, n * dt, X, tau, d, c, ia[0])
    return status, n, row


@kernel
def _stage_status(X, k1, dt):
    """Status of a stage beyond the pitch limit: 1 when the pitch rate takes the state there within the
    step anyway (a real approach to the singularity), 3 when only the step's extrapolation does."""
    if abs(X[4]) + abs(k1[4]) * dt >= MAX_PITCH:
        return 1
    return 3


@kernel
def integrate6(p, q, pa, ia, Vc, x0, dt, n_steps, record_every, records, limits, w):
    """RK4 from ``x0`` for ``n_steps``; every ``record_every`` steps, and after the last, a record row.

    ``pa``/``ia`` are the actuators' float block and ``[n, kind_0, offset_0, ..., allocation offset
    (-1 without thrusters), 1 for direct commands else 0]``; ``x0`` holds the 12 body states and then the actuator states.  ``w``
    is scratch: 6 blocks of :data:`N_STATE6` for the state and the stages, 6 for tau, 6 for the
    demand, 12 for the law's errors, :data:`MAX_ACTUATORS6` for the commands, then the model's work
    slots (:data:`WORK_HEAD6` before them).
    Returns ``(status, steps, rows)``: status 0 done, 1 pitch singular, 2 outside ``limits``, 3 a stage
    of a step singular (the step too large); the rows of ``records`` written.
    """
    m = N_STATE6
    X = w[0:m]
    S = w[m:2 * m]
    k1 = w[2 * m:3 * m]
    k2 = w[3 * m:4 * m]
    k3 = w[4 * m:5 * m]
    k4 = w[5 * m:6 * m]
    tau = w[6 * m:6 * m + 6]
    d = w[6 * m + 6:6 * m + 12]
    e = w[6 * m + 12:6 * m + 24]
    c = w[6 * m + 24:6 * m + 24 + MAX_ACTUATORS6]
    scratch = w[WORK_HEAD6:]
    na = ia[0]
    ns = 12 + na
    for i in range(ns):
        X[i] = x0[i]
    _evaluate_for_record(q, pa, ia, Vc, 0.0, X, tau, d, c, e)
    row = _record(records, 0, 0.0, X, tau, d, c, na)
    for n in range(n_steps):
        t = n * dt
        # the four stages in one loop, so that the compiled engine inlines the model once, not four times
        for st in range(4):
            if st == 0:
                for i in range(ns):
                    S[i] = X[i]
                ts = t
            elif st == 1:
                for i in range(ns):
                    S[i] = X[i] + 0.5 * dt * k1[i]
                ts = t + 0.5 * dt
            elif st == 2:
                for i in range(ns):
                    S[i] = X[i] + 0.5 * dt * k2[i]
                ts = t + 0.5 * dt
            else:
                for i in range(ns):
                    S[i] = X[i] + dt * k3[i]
                ts = t + dt
            k = w[(2 + st) * m:(3 + st) * m]
            if _derivative(p, q, pa, ia, Vc, ts, S, k, tau, d, c, e, scratch) != 0:
                status = 1 if st == 0 else _stage_status(X, k1, dt)
                return _stop(status, q, pa, ia, Vc, n, dt, record_every, X, tau, d, c, e, records, row)
        for i in range(ns):
            X[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        for i in range(12):
            if not abs(X[i]) <= limits[i]:
                return 2, n + 1, row
        if (n + 1) % record_every == 0 or n + 1 == n_steps:
            _evaluate_for_record(q, pa, ia, Vc, t + dt, X, tau, d, c, e)
            row = _record(records, row, (n + 1) * dt, X, tau, d, c, na)
    return 0, n_steps, row
