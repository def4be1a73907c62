"""Allocation of a demanded generalised force to a set of thrusters: least squares within limits.

The thrusts ``u`` of a set of thrusters with columns ``B`` (:class:`~auvsim.actuators.thruster.Thruster`)
are the solution of the box-constrained least-squares problem

    minimise  sum_i w_i ((B u)_i - d_i)^2 + eps |u|^2   subject to  min_thrust <= u <= max_thrust,

with ``d`` the demand less what the fins and propellers make once settled at their commands
(they are allocated first, by exact inversion, each on a row of its own) and ``w_i`` 1 on the
rows the thrusters touch, 0 on the others.  So the thrusters also make up what a saturated fin
falls short of, and take out its side force.  Inside
the limits the thrusters make the demand exactly (up to ``eps``), and a redundant set shares it in
the least-norm way; outside, they make the nearest feasible force, which the run records beside the
demand, so that saturation shows.

The compiled engine cannot call SciPy, so the kernel :func:`allocate_thrusters` solves it in two
steps.  First the unconstrained least-norm solution ``u = pinv(W B) W d``, with the pseudo-inverse
computed once by NumPy when the run is packed: when it lies within the limits it is the answer.
Otherwise cyclic coordinate descent from that solution clipped to the limits, which converges to
the minimiser of this strictly convex problem (``eps``, :data:`REGULARISATION`, makes it strictly
convex when the set is redundant), as a warm start for an exact finish by the primal active-set
method (:func:`_polish`): the thrusts at a limit are held, the others solved for exactly, and the
set of held thrusts changed until the minimiser is reached.  The descent alone converges slowly
for nearly parallel thrusters near a limit; the finish makes the answer exact there too.  The tests compare both steps with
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
MAX_SWEEPS = 200
TOLERANCE = 1e-14
#: Most steps of the active-set finish (each lowers the objective; 8 thrusters need far fewer).
MAX_ACTIVE_SET_STEPS = 64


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
    _residual(pa, ia, demand, c, kind, res)
    sweeps = MAX_SWEEPS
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
            sweeps = sweep + 1
            break
    _polish(pa, ia, demand, c, kind, off, eps)
    return sweeps


@kernel
def _residual(pa, ia, demand, c, kind, out):
    """``out = B c - demand``: what the thrusts ``c`` make beyond the demand, on each of the 6 rows."""
    for i in range(6):
        out[i] = -demand[i]
    for j in range(ia[0]):
        if ia[1 + 2 * j] == kind:
            o = ia[2 + 2 * j]
            for i in range(6):
                out[i] += pa[o + _T_COL + i] * c[j]


@kernel
def _face_solution(pa, ia, demand, c, kind, off, eps, free, nf):
    """The least-squares thrusts of the ``nf`` thrusters ``free`` with the others held where ``c`` has them."""
    na = ia[0]
    r0 = np.zeros(6)  # the demand less the held thrusts
    for i in range(6):
        r0[i] = demand[i]
    for j in range(na):
        if ia[1 + 2 * j] == kind:
            held = True
            for a in range(nf):
                if free[a] == j:
                    held = False
            if held:
                o = ia[2 + 2 * j]
                for i in range(6):
                    r0[i] -= pa[o + _T_COL + i] * c[j]
    H = np.zeros((nf, nf))
    g = np.zeros(nf)
    for a in range(nf):
        oa = ia[2 + 2 * free[a]]
        for i in range(6):
            g[a] += pa[off + _W + i] * pa[oa + _T_COL + i] * r0[i]
        for b in range(nf):
            ob = ia[2 + 2 * free[b]]
            h = eps if a == b else 0.0
            for i in range(6):
                h += pa[off + _W + i] * pa[oa + _T_COL + i] * pa[ob + _T_COL + i]
            H[a, b] = h
    return np.linalg.solve(H, g)


@kernel
def _polish(pa, ia, demand, c, kind, off, eps):
    """Finish exactly by the primal active-set method for a box-constrained convex quadratic, from ``c``.

    A thrust at a limit is held there; the others are solved for exactly on that face.  When that
    solution leaves the limits, the thrusts move toward it as far as the limits allow and the one
    that stops them is held.  When it does not, a held thrust whose gradient points into the box is
    released.  Each step lowers the objective, so it ends, at the minimiser, within
    :data:`MAX_ACTIVE_SET_STEPS` steps for any set of at most 8 thrusters.  Returns the steps taken.
    """
    na = ia[0]
    free = np.zeros(na, dtype=np.int64)
    held = np.zeros(na, dtype=np.int64)
    for j in range(na):
        if ia[1 + 2 * j] == kind:
            o = ia[2 + 2 * j]
            held[j] = 0 if pa[o + _T_LO] < c[j] < pa[o + _T_HI] else 1
    grad = np.zeros(6)
    for step in range(MAX_ACTIVE_SET_STEPS):
        nf = 0
        for j in range(na):
            if ia[1 + 2 * j] == kind and held[j] == 0:
                free[nf] = j
                nf += 1
        if nf > 0:
            u = _face_solution(pa, ia, demand, c, kind, off, eps, free, nf)
            alpha = 1.0
            block = -1
            for a in range(nf):
                j = free[a]
                o = ia[2 + 2 * j]
                if u[a] > pa[o + _T_HI]:
                    t = (pa[o + _T_HI] - c[j]) / (u[a] - c[j])
                    if t < alpha:
                        alpha, block = t, a
                elif u[a] < pa[o + _T_LO]:
                    t = (pa[o + _T_LO] - c[j]) / (u[a] - c[j])
                    if t < alpha:
                        alpha, block = t, a
            for a in range(nf):
                c[free[a]] += alpha * (u[a] - c[free[a]])
            if block >= 0:  # the blocking thrust is held at its limit
                o = ia[2 + 2 * free[block]]
                c[free[block]] = pa[o + _T_HI] if u[block] > pa[o + _T_HI] else pa[o + _T_LO]
                held[free[block]] = 1
                continue
        # optimal on this face: release the held thrust whose gradient most points into the box
        _residual(pa, ia, demand, c, kind, grad)
        worst = 0.0
        release = -1
        for j in range(na):
            if ia[1 + 2 * j] == kind and held[j] == 1:
                o = ia[2 + 2 * j]
                gj = eps * c[j]
                for i in range(6):
                    gj += pa[off + _W + i] * pa[o + _T_COL + i] * grad[i]
                # at the upper limit the objective falls inward when gj > 0; at the lower when gj < 0
                into = gj if c[j] >= pa[o + _T_HI] else -gj
                scale = 1e-12 * (1.0 + abs(gj))
                if into > worst + scale:
                    worst, release = into, j
        if release < 0:
            return step + 1
        held[release] = 0
    return MAX_ACTIVE_SET_STEPS


def allocation_block(actuators) -> np.ndarray:
    """The allocation block of ``actuators``: weight 1 on the rows the thrusters touch."""
    thrusters = [a for a in actuators if isinstance(a, Thruster)]
    B = np.column_stack([a.column for a in thrusters])
    weight = (np.abs(B).max(axis=1) > 0.0).astype(float)
    P = np.linalg.pinv(weight[:, None] * B, rcond=1e-12) * weight[None, :]
    return np.concatenate([weight, [REGULARISATION], P.ravel()])
