"""Allocation of a demanded generalised force to a set of thrusters: least squares within limits.

The thrusts ``u`` of a set of thrusters with columns ``B`` (:class:`~auvsim.actuators.thruster.Thruster`)
are the solution of the box-constrained least-squares problem

    minimise  sum_i w_i ((B u)_i - d_i)^2 + eps |u|^2   subject to  min_thrust <= u <= max_thrust,

with ``d`` the demand and ``w_i`` 1 on the rows the thrusters touch, 0 on the others.  (Fins
and propellers are allocated by exact inversion, each on a row of its own, which no thruster may
touch.)  Inside
the limits the thrusters make the demand exactly (up to ``eps``), and a redundant set shares it in
the least-norm way; outside, they make the nearest feasible force, which the run records beside the
demand, so that saturation shows.

The compiled engine cannot call SciPy, so the kernel :func:`allocate_thrusters` solves it in two
steps.  First the unconstrained least-norm solution ``u = pinv(W B) W d``, with the pseudo-inverse
computed once by NumPy when the run is packed: when it lies within the limits it is the answer.
Otherwise cyclic coordinate descent from that solution clipped to the limits, which converges to
the minimiser of this strictly convex problem (``eps``, :data:`REGULARISATION`, makes it strictly
convex when the set is redundant); the force it makes is unique, the split of a redundant set
near a limit need not be the least-norm one.  The tests compare both steps with
:func:`scipy.optimize.lsq_linear`.
"""

from __future__ import annotations

import numpy as np

from auvsim.actuators.thruster import THRUSTER, Thruster
from auvsim.core.kernels import block_layout, kernel, outlined

__all__ = ["ALLOCATION", "allocate_thrusters", "allocation_block", "REGULARISATION", "MAX_SWEEPS", "TOLERANCE"]

#: The allocation block: the weight of each row, eps, then the rows of ``pinv(W B) W``, 6 per thruster.
ALLOCATION = block_layout(weight=6, eps=1)
_W, _EPS, _P = ALLOCATION["weight"], ALLOCATION["eps"], ALLOCATION["size"]
_T_LO, _T_HI, _T_COL = THRUSTER["min_thrust"], THRUSTER["max_thrust"], THRUSTER["column"]
#: Tikhonov term of the allocation [1/N^2 relative to a unit column]: small against any row's weight.
REGULARISATION = 1e-10
#: Most sweeps of coordinate descent, and the change of any thrust (relative to its range) that ends them.
MAX_SWEEPS = 1000
TOLERANCE = 1e-14


@outlined  # called only with thrusters; inlined, it slows every run's stages
@kernel
def allocate_thrusters(pa, ia, demand, c, res, kind):
    """The thrusts of the actuators of kind ``kind`` into ``c`` (module docstring); the sweeps taken (0: none).

    ``ia = [n, kind_0, offset_0, ..., allocation offset]``; ``res`` is scratch for the 6 residuals.
    """
    na = ia[0]
    off = ia[1 + 2 * na]
    eps = pa[off + _EPS]
    # the least-norm solution; within the limits it is the answer
    inside = True
    k = 0
    for j in range(na):
        if ia[1 + 2 * j] == kind:
            o = ia[2 + 2 * j]
            u = 0.0
            for i in range(6):
                u += pa[off + _P + 6 * k + i] * demand[i]
            if u > pa[o + _T_HI]:
                u = pa[o + _T_HI]
                inside = False
            if u < pa[o + _T_LO]:
                u = pa[o + _T_LO]
                inside = False
            c[j] = u
            k += 1
    if inside:
        return 0
    for i in range(6):
        res[i] = -demand[i]
    for j in range(na):
        if ia[1 + 2 * j] == kind:
            o = ia[2 + 2 * j]
            for i in range(6):
                res[i] += pa[o + _T_COL + i] * c[j]
    for sweep in range(MAX_SWEEPS):
        change = 0.0
        for j in range(na):
            if ia[1 + 2 * j] != kind:
                continue
            o = ia[2 + 2 * j]
            num = 0.0
            den = eps
            for i in range(6):
                b = pa[o + _T_COL + i]
                wb = pa[off + _W + i] * b
                num += wb * (res[i] - b * c[j])
                den += wb * b
            new = -num / den
            lo = pa[o + _T_LO]
            hi = pa[o + _T_HI]
            if new > hi:
                new = hi
            if new < lo:
                new = lo
            delta = new - c[j]
            if delta != 0.0:
                for i in range(6):
                    res[i] += pa[o + _T_COL + i] * delta
                c[j] = new
                step = abs(delta) / (hi - lo)
                if step > change:
                    change = step
        if change < TOLERANCE:
            return sweep + 1
    return MAX_SWEEPS


def allocation_block(actuators) -> np.ndarray:
    """The allocation block of ``actuators``: weight 1 on the rows the thrusters touch.

    (A thruster may not touch a row a fin or a propeller serves: :mod:`auvsim.simulation.six_dof`
    refuses that set, since the fin would be allocated the row's whole demand.)
    """
    thrusters = [a for a in actuators if isinstance(a, Thruster)]
    B = np.column_stack([a.column for a in thrusters])
    weight = (np.abs(B).max(axis=1) > 0.0).astype(float)
    P = np.linalg.pinv(weight[:, None] * B, rcond=1e-12) * weight[None, :]
    return np.concatenate([weight, [REGULARISATION], P.ravel()])
