"""The 6-DOF closed loop as kernels: RK4 on the model kernel under a law of :data:`~auvsim.simulation.laws6.LAWS6`.

:func:`integrate6` is what both engines of :mod:`auvsim.simulation.six_dof` run: the reference engine
calls it as plain Python, the compiled engine (:mod:`auvsim.simulation.engine6`) compiles it.  The
law (linear state feedback, or path following with its own states) is dispatched by its kind.

Without actuators the law's output is the force on the body.  With actuators
(:data:`auvsim.actuators.BODY_ACTUATORS`, at most :data:`MAX_ACTUATORS6`) it is a demand: each fin
and propeller turns it into its command (``<kind>_allocate``, exact inversion on the row it
serves), the thrusters share what they leave, the demand less the fins' and propellers' force once
settled, by least squares within their limits
(:func:`auvsim.actuators.allocation.allocate_thrusters`); or the law commands the actuators
directly (its output ``j`` is actuator ``j``'s command); the actuators' states follow their
commands, and the force on the body is what the actuators make from their states.  The state is
then ``[x (12), actuator states]``; the dispatch to each kind's kernels is generated from the
registry.  A law's states follow the actuators' in the state, ``[x (12), actuator states, law
states]``, integrated by the same steps; between steps the law may update them (a waypoint switch)
or end the run as complete (status 4).  Every record keeps the demand beside the force achieved,
so that saturation shows, and the law's states and outputs.
"""

from __future__ import annotations


from auvsim.actuators.allocation import MAX_THRUSTERS, SCRATCH, allocate_thrusters
from auvsim.actuators.registry import BODY_ACTUATORS
from auvsim.actuators.thruster import Thruster
from auvsim.control.path_following6 import relative_surge
from auvsim.core.kernels import block_layout, dispatcher, kernel, outlined
from auvsim.simulation.laws6 import (LAW6, MAX_LAW_OUTPUTS6, MAX_LAW_STATES6, law_demand, law_rates, law_step,
                                     linear_feedback)
from auvsim.vehicles.kernels6 import rhs6_kernel
from auvsim.vehicles.model6 import MAX_PITCH

__all__ = ["LAW6", "integrate6", "linear_feedback", "MAX_ACTUATORS6", "N_STATE6", "ACTUATOR_KINDS6",
           "ACTUATOR_DISPATCH_SOURCES6", "record_width", "WORK_HEAD6", "STATUS_COMPLETE6", "SCRATCH6", "WORK_LAYOUT6"]

#: Most actuators of one run, and the longest state (body, actuators, law).
MAX_ACTUATORS6 = 8
N_STATE6 = 12 + MAX_ACTUATORS6 + MAX_LAW_STATES6
if MAX_ACTUATORS6 > MAX_THRUSTERS:  # the allocation's scratch holds one slot per actuator
    raise RuntimeError("MAX_ACTUATORS6 exceeds the allocation's MAX_THRUSTERS: its scratch would overrun")
#: Scratch slots of the law (its 12 errors) and of the thrusters' allocation, which share them.
SCRATCH6 = max(12, SCRATCH["size"])
#: The work array of :func:`integrate6`: the state and the stages, the force, the demand, the scratch, the
#: commands, the shortfall and the law's outputs; the model's own work slots follow (from WORK_HEAD6).
WORK_LAYOUT6 = block_layout(X=N_STATE6, S=N_STATE6, k1=N_STATE6, k2=N_STATE6, k3=N_STATE6, k4=N_STATE6, tau=6, d=6,
                            e=SCRATCH6, c=MAX_ACTUATORS6, short=6, g=MAX_LAW_OUTPUTS6)
WORK_HEAD6 = WORK_LAYOUT6["size"]
_W_TAU, _W_D, _W_E, _W_C, _W_SHORT, _W_G = (WORK_LAYOUT6[k] for k in ("tau", "d", "e", "c", "short", "g"))
#: The status of a run that the law ended as complete (its path's last waypoint reached).
STATUS_COMPLETE6 = 4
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


def record_width(n_actuators: int, n_law_states: int = 0, n_law_outputs: int = 0) -> int:
    """Columns of a record row: ``t``, 12 states, 6 forces achieved, 6 demanded, each actuator's state, each
    command, the law's states and its outputs."""
    return 25 + 2 * n_actuators + n_law_states + n_law_outputs


@kernel
def _evaluate(q, pa, ia, Vc, t, X, tau, d, c, e, g):
    """The law's demand at ``(t, X)`` into ``d`` (its outputs into ``g``); with actuators their commands into ``c``;
    the force into ``tau``.

    ``ia[2 + 2 n]`` is 1 when the law commands the actuators directly: ``c[j] = d[j]``;
    ``ia[3 + 2 n]`` is the law's kind, ``ia[4 + 2 n]`` its number of states.
    """
    na = ia[0]
    law_demand(ia[3 + 2 * na], q, Vc, t, X, 12 + na, d, e, g)
    if na == 0:
        for i in range(6):
            tau[i] = d[i]
        return
    u_r = relative_surge(X, Vc)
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
def _evaluate_for_record(q, pa, ia, Vc, t, X, tau, d, c, e, g):
    """:func:`_evaluate`, as a function of its own: the stages inline theirs, the records call this one."""
    _evaluate(q, pa, ia, Vc, t, X, tau, d, c, e, g)


@outlined  # only laws with states need it: compiled once, not inlined into the stages
@kernel
def _shortfall(pa, ia, Vc, X, d, c, short):
    """``short = d -`` the force of the actuators once settled at their commands ``c`` (zero without actuators)."""
    na = ia[0]
    for i in range(6):
        short[i] = 0.0
    if na == 0:
        return
    u_r = relative_surge(X, Vc)
    for j in range(na):
        kind = ia[1 + 2 * j]
        _forces(kind, pa, ia[2 + 2 * j], _steady(kind, pa, ia[2 + 2 * j], c[j]), u_r, short)
    for i in range(6):
        short[i] = d[i] - short[i]


@kernel
def _derivative(p, q, pa, ia, Vc, t, X, out, tau, d, c, e, g, short, scratch):
    """``out = x_dot`` of body, actuators and law at ``(t, X)``; the model's status (1: pitch singular)."""
    _evaluate(q, pa, ia, Vc, t, X, tau, d, c, e, g)
    na = ia[0]
    for j in range(na):
        out[12 + j] = _rate(ia[1 + 2 * j], pa, ia[2 + 2 * j], X[12 + j], c[j])
    if ia[4 + 2 * na] > 0:
        _shortfall(pa, ia, Vc, X, d, c, short)
        law_rates(ia[3 + 2 * na], q, Vc, t, X, 12 + na, d, short, g, out)
    return rhs6_kernel(p, X, tau, Vc, out, scratch)


@kernel
def _record(records, row, t, X, tau, d, c, g, ia):
    """Row ``[t, X[0:12], tau, demand, actuator states, commands, law states, law outputs]`` at ``records[row]``;
    returns the next row."""
    na = ia[0]
    nl = ia[4 + 2 * na]
    records[row, 0] = t
    for i in range(12):
        records[row, 1 + i] = X[i]
    for i in range(6):
        records[row, 13 + i] = tau[i]
        records[row, 19 + i] = d[i]
    for j in range(na):
        records[row, 25 + j] = X[12 + j]
        records[row, 25 + na + j] = c[j]
    for j in range(nl):
        records[row, 25 + 2 * na + j] = X[12 + na + j]
    for j in range(ia[5 + 2 * na]):
        records[row, 25 + 2 * na + nl + j] = g[j]
    return row + 1


@kernel
def _stop(status, q, pa, ia, Vc, n, dt, record_every, X, tau, d, c, e, g, records, row):
    """Record the last accepted state (time ``n dt``) unless it is recorded already; ``(status, n, rows)``."""
    if n % record_every != 0:
        _evaluate_for_record(q, pa, ia, Vc, n * dt, X, tau, d, c, e, g)
        row = _record(records, row, n * dt, X, tau, d, c, g, ia)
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
    (-1 without thrusters), 1 for direct commands else 0, law kind, law states, law outputs]``; ``x0``
    holds the 12 body states, the actuator states and the law's states.  ``w`` is scratch laid out by
    :data:`WORK_LAYOUT6` (the state and the stages, the force, the demand, the scratch of the law and
    the allocation, the commands, the shortfall, the law's outputs), then the model's work slots
    (:data:`WORK_HEAD6` before them).
    Returns ``(status, steps, rows)``: status 0 done, 1 pitch singular, 2 outside ``limits``, 3 a stage
    of a step singular (the step too large), 4 (:data:`STATUS_COMPLETE6`) ended by the law as
    complete; the rows of ``records`` written.
    """
    m = N_STATE6
    X = w[0:m]
    S = w[m:2 * m]
    k1 = w[2 * m:3 * m]
    k2 = w[3 * m:4 * m]
    k3 = w[4 * m:5 * m]
    k4 = w[5 * m:6 * m]
    tau = w[_W_TAU:_W_D]
    d = w[_W_D:_W_E]
    e = w[_W_E:_W_C]
    c = w[_W_C:_W_SHORT]
    short = w[_W_SHORT:_W_G]
    g = w[_W_G:WORK_HEAD6]
    scratch = w[WORK_HEAD6:]
    na = ia[0]
    kind = ia[3 + 2 * na]
    ns = 12 + na + ia[4 + 2 * na]
    for i in range(ns):
        X[i] = x0[i]
    _evaluate_for_record(q, pa, ia, Vc, 0.0, X, tau, d, c, e, g)
    row = _record(records, 0, 0.0, X, tau, d, c, g, ia)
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
            if _derivative(p, q, pa, ia, Vc, ts, S, k, tau, d, c, e, g, short, scratch) != 0:
                status = 1 if st == 0 else _stage_status(X, k1, dt)
                return _stop(status, q, pa, ia, Vc, n, dt, record_every, X, tau, d, c, e, g, records, row)
        for i in range(ns):
            X[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        for i in range(12):
            if not abs(X[i]) <= limits[i]:
                return 2, n + 1, row
        done = law_step(kind, q, X, 12 + na) != 0
        if done or (n + 1) % record_every == 0 or n + 1 == n_steps:
            _evaluate_for_record(q, pa, ia, Vc, t + dt, X, tau, d, c, e, g)
            row = _record(records, row, (n + 1) * dt, X, tau, d, c, g, ia)
            if done:
                return STATUS_COMPLETE6, n + 1, row
    return 0, n_steps, row
