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

The kernels allocate nothing: they work in the scratch block :data:`SCRATCH` they are given, and
solve each face's normal equations (symmetric and positive definite, ``eps`` on the diagonal) by a
Cholesky factorisation in place (:func:`cholesky_solve`, checked against :func:`numpy.linalg.solve`).
That is what lets the compiled 6-DOF engine run without Numba's reference-counted runtime, which
otherwise took 60 % of its time (docs/six_dof.md).
"""

from __future__ import annotations

import math

import numpy as np

from auvsim.actuators.thruster import THRUSTER, Thruster
from auvsim.actuators.registry import MAX_BODY_ACTUATORS
from auvsim.core.kernels import block_layout, kernel, outlined

__all__ = ["ALLOCATION", "SCRATCH", "allocate_thrusters", "allocation_block", "cholesky_solve", "REGULARISATION",
           "MAX_SWEEPS", "TOLERANCE"]

#: The allocation block: the weight of each row, eps, then the rows of ``pinv(W B) W``, 6 per thruster.
ALLOCATION = block_layout(weight=6, eps=1)
_W, _EPS, _P = ALLOCATION["weight"], ALLOCATION["eps"], ALLOCATION["size"]
_T_LO, _T_HI, _T_COL = THRUSTER["min_thrust"], THRUSTER["max_thrust"], THRUSTER["column"]
#: Tikhonov term of the allocation, relative to the largest squared (weighted) column: small against any
#: column's own term, large enough against rounding that parallel thrusters leave each face's normal
#: matrix positive definite whatever the thrusters' lever arms.
REGULARISATION = 1e-10
#: Most sweeps of coordinate descent, and the change of any thrust (relative to its range) that ends them.
MAX_SWEEPS = 200
TOLERANCE = 1e-14
#: Most steps of the active-set finish (each lowers the objective; 8 thrusters need far fewer).
MAX_ACTIVE_SET_STEPS = 64
#: Most thrusters of one set: as many as a vehicle may carry actuators.
MAX_THRUSTERS = MAX_BODY_ACTUATORS
#: The scratch block of the allocation kernels: residuals, the face's demand, normal matrix and right-hand
#: side, its solution, the free and held thrusters (their indices, as floats), the gradient.
SCRATCH = block_layout(res=6, r0=6, H=MAX_THRUSTERS * MAX_THRUSTERS, g=MAX_THRUSTERS, u=MAX_THRUSTERS,
                       free=MAX_THRUSTERS, held=MAX_THRUSTERS, grad=6)
_S_RES, _S_R0, _S_H, _S_G, _S_U, _S_FREE, _S_HELD, _S_GRAD = (SCRATCH[k] for k in ("res", "r0", "H", "g", "u", "free",
                                                                                 "held", "grad"))


@kernel
def cholesky_solve(s, h, g, u, n):
    """Solve ``H x = g`` for the symmetric positive definite ``n x n`` matrix ``H = s[h:h + n*n]`` (row by row) and
    ``g = s[g:g + n]`` into ``s[u:u + n]``; ``H`` is overwritten by its Cholesky factor.  Returns 1 when ``H`` is not
    positive definite (a pivot not above zero), else 0."""
    for j in range(n):
        d = s[h + n * j + j]
        for k in range(j):
            d -= s[h + n * j + k] * s[h + n * j + k]
        if not d > 0.0:
            return 1
        d = math.sqrt(d)
        s[h + n * j + j] = d
        for i in range(j + 1, n):
            v = s[h + n * i + j]
            for k in range(j):
                v -= s[h + n * i + k] * s[h + n * j + k]
            s[h + n * i + j] = v / d
    for i in range(n):  # L y = g
        v = s[g + i]
        for k in range(i):
            v -= s[h + n * i + k] * s[u + k]
        s[u + i] = v / s[h + n * i + i]
    for i in range(n - 1, -1, -1):  # L^T x = y
        v = s[u + i]
        for k in range(i + 1, n):
            v -= s[h + n * k + i] * s[u + k]
        s[u + i] = v / s[h + n * i + i]
    return 0


@outlined  # called only with thrusters; inlined, it slows every run's stages
@kernel
def allocate_thrusters(pa, ia, demand, c, s, kind):
    """The thrusts of the actuators of kind ``kind`` into ``c`` (module docstring); the sweeps taken (0: none).

    ``ia = [n, kind_0, offset_0, ..., allocation offset]``; ``s`` is scratch of :data:`SCRATCH` slots.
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
    _residual(pa, ia, demand, c, kind, s, _S_RES)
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
                num += wb * (s[_S_RES + i] - b * c[j])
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
                    s[_S_RES + i] += pa[o + _T_COL + i] * delta
                c[j] = new
                step = abs(delta) / (hi - lo)
                if step > change:
                    change = step
        if change < TOLERANCE:
            sweeps = sweep + 1
            break
    _polish(pa, ia, demand, c, kind, off, eps, s)
    return sweeps


@kernel
def _residual(pa, ia, demand, c, kind, out, at):
    """``out[at:at + 6] = B c - demand``: what the thrusts ``c`` make beyond the demand, on each of the 6 rows."""
    for i in range(6):
        out[at + i] = -demand[i]
    for j in range(ia[0]):
        if ia[1 + 2 * j] == kind:
            o = ia[2 + 2 * j]
            for i in range(6):
                out[at + i] += pa[o + _T_COL + i] * c[j]


@kernel
def _face_solution(pa, ia, demand, c, kind, off, eps, s, nf):
    """The least-squares thrusts of the ``nf`` thrusters ``s[_S_FREE:]`` with the others held where ``c`` has
    them, into ``s[_S_U:_S_U + nf]``; 1 when the face's normal matrix is not positive definite to rounding (the
    answer is then not written), else 0."""
    na = ia[0]
    for i in range(6):  # the demand less the held thrusts
        s[_S_R0 + i] = demand[i]
    for j in range(na):
        if ia[1 + 2 * j] == kind:
            held = True
            for a in range(nf):
                if int(s[_S_FREE + a]) == j:
                    held = False
            if held:
                o = ia[2 + 2 * j]
                for i in range(6):
                    s[_S_R0 + i] -= pa[o + _T_COL + i] * c[j]
    for a in range(nf):
        oa = ia[2 + 2 * int(s[_S_FREE + a])]
        ga = 0.0
        for i in range(6):
            ga += pa[off + _W + i] * pa[oa + _T_COL + i] * s[_S_R0 + i]
        s[_S_G + a] = ga
        for b in range(nf):
            ob = ia[2 + 2 * int(s[_S_FREE + b])]
            h = eps if a == b else 0.0
            for i in range(6):
                h += pa[off + _W + i] * pa[oa + _T_COL + i] * pa[ob + _T_COL + i]
            s[_S_H + nf * a + b] = h
    return cholesky_solve(s, _S_H, _S_G, _S_U, nf)


@kernel
def _polish(pa, ia, demand, c, kind, off, eps, s):
    """Finish exactly by the primal active-set method for a box-constrained convex quadratic, from ``c``.

    A thrust at a limit is held there; the others are solved for exactly on that face.  When that
    solution leaves the limits, the thrusts move toward it as far as the limits allow and the one
    that stops them is held.  When it does not, a held thrust whose gradient points into the box is
    released.  Each step lowers the objective, so it ends, at the minimiser, within
    :data:`MAX_ACTIVE_SET_STEPS` steps for any set of at most 8 thrusters.  Returns the steps taken, or -1
    when a face could not be solved (its normal matrix singular to rounding): ``c`` then keeps the last
    feasible thrusts, each step having lowered the objective.
    """
    na = ia[0]
    for j in range(na):
        s[_S_HELD + j] = 0.0
        if ia[1 + 2 * j] == kind:
            o = ia[2 + 2 * j]
            s[_S_HELD + j] = 0.0 if pa[o + _T_LO] < c[j] < pa[o + _T_HI] else 1.0
    for step in range(MAX_ACTIVE_SET_STEPS):
        nf = 0
        for j in range(na):
            if ia[1 + 2 * j] == kind and s[_S_HELD + j] == 0.0:
                s[_S_FREE + nf] = float(j)
                nf += 1
        if nf > 0:
            if _face_solution(pa, ia, demand, c, kind, off, eps, s, nf) != 0:
                return -1  # keep what the descent and the steps so far found: within the limits, never worse
            alpha = 1.0
            block = -1
            for a in range(nf):
                j = int(s[_S_FREE + a])
                o = ia[2 + 2 * j]
                ua = s[_S_U + a]
                if ua > pa[o + _T_HI]:
                    t = (pa[o + _T_HI] - c[j]) / (ua - c[j])
                    if t < alpha:
                        alpha, block = t, a
                elif ua < pa[o + _T_LO]:
                    t = (pa[o + _T_LO] - c[j]) / (ua - c[j])
                    if t < alpha:
                        alpha, block = t, a
            for a in range(nf):
                j = int(s[_S_FREE + a])
                c[j] += alpha * (s[_S_U + a] - c[j])
            if block >= 0:  # the blocking thrust is held at its limit
                j = int(s[_S_FREE + block])
                o = ia[2 + 2 * j]
                c[j] = pa[o + _T_HI] if s[_S_U + block] > pa[o + _T_HI] else pa[o + _T_LO]
                s[_S_HELD + j] = 1.0
                continue
        # optimal on this face: release the held thrust whose gradient most points into the box
        _residual(pa, ia, demand, c, kind, s, _S_GRAD)
        worst = 0.0
        release = -1
        for j in range(na):
            if ia[1 + 2 * j] == kind and s[_S_HELD + j] == 1.0:
                o = ia[2 + 2 * j]
                gj = eps * c[j]
                for i in range(6):
                    gj += pa[off + _W + i] * pa[o + _T_COL + i] * s[_S_GRAD + i]
                # at the upper limit the objective falls inward when gj > 0; at the lower when gj < 0
                into = gj if c[j] >= pa[o + _T_HI] else -gj
                scale = 1e-12 * (1.0 + abs(gj))
                if into > worst + scale:
                    worst, release = into, j
        if release < 0:
            return step + 1
        s[_S_HELD + release] = 0.0
    return MAX_ACTIVE_SET_STEPS


def allocation_block(actuators) -> np.ndarray:
    """The allocation block of ``actuators``: weight 1 on the rows the thrusters touch."""
    thrusters = [a for a in actuators if isinstance(a, Thruster)]
    B = np.column_stack([a.column for a in thrusters])
    weight = (np.abs(B).max(axis=1) > 0.0).astype(float)
    P = np.linalg.pinv(weight[:, None] * B, rcond=1e-12) * weight[None, :]
    eps = REGULARISATION * max(1.0, float((weight[:, None] * B * B).sum(axis=0).max()))
    return np.concatenate([weight, [eps], P.ravel()])
