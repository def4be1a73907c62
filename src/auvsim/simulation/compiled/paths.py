"""The references in the compiled engine: the desired pose and its derivatives at one time.

:func:`_reference` writes row ``row`` of the reference array ``R``: ``eta_d``
[0:4], ``eta_d'`` [4:8], ``eta_d''`` [8:12] and the horizontal jerk [12:14].
A trajectory kind whose path is a kernel (the circle and helix, the figure
eight, the line, the sine) is compiled from that kernel, the function the
reference engine runs, through a dispatch generated from the registry
:data:`auvsim.guidance.trajectories.TRAJECTORIES`; so is the tangent heading.
The waypoint spline is still written here a second time (:func:`_waypoints`, a
quintic piecewise polynomial evaluated as :class:`scipy.interpolate.PPoly`
does), to become a kernel too.
"""

from __future__ import annotations

import math

from numba import njit

from auvsim.core.kernels import compiled, dispatcher, kernel_closure
from auvsim.guidance.trajectories import TRAJECTORIES
from auvsim.guidance.trajectories.base import tangent_heading
from auvsim.simulation.compiled.layout import (
    F_STILL, I_HEADING, I_HEAD_N, I_OFF_HEAD, I_OFF_PATH_F, I_OFF_PATH_I, I_OFF_WP, I_TRAJ, I_WP_K,
    TRAJ_KERNEL, WP_ORDER,
)

_inline = njit(inline="always")

#: The trajectory classes of :data:`auvsim.guidance.trajectories.TRAJECTORIES` whose path is a kernel,
#: in registry order: kind ``TRAJ_KERNEL + i`` runs ``PATH_KERNELS[i].kernel``.
PATH_KERNELS: tuple[type, ...] = tuple(cls for cls in TRAJECTORIES.values() if cls.kernel is not None)
#: Every kernel the references compile, for the cache's dependency stamp.
PATH_KERNEL_FUNCTIONS = tuple(kernel_closure([tangent_heading, *(cls.kernel for cls in PATH_KERNELS)]))
_path_dispatch, PATH_DISPATCH_SOURCE = dispatcher(tuple(compiled(cls.kernel) for cls in PATH_KERNELS),
                                                  "p, q, t, ref", "path_dispatch", default=0.0)
_paths = _inline(_path_dispatch)
_tangent_heading = compiled(tangent_heading)

_TWO_PI = 2.0 * math.pi


# -- reference trajectory: row j of R holds eta_d [0:4], eta_d' [4:8], eta_d'' [8:12], jerk [12:14]
@_inline
def _find_interval(x, o, n, xval):
    """Index i with x[o+i] <= xval < x[o+i+1] for x[o] <= xval; n - 2 from x[o+n-1] on."""
    if xval >= x[o + n - 1]:
        return n - 2
    lo, hi = 0, n - 2
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if xval < x[o + mid]:
            hi = mid - 1
        else:
            lo = mid
    return lo


@_inline
def _poly_derivative(fb, oc, s, dx):
    """``dx``-th derivative of sum_k c_k s**k, the c_k highest power first at fb[oc::3].

    Summed from the lowest power up with the falling-factorial prefactor
    applied last, as :class:`scipy.interpolate.PPoly` evaluates it.
    """
    res = 0.0
    z = 1.0
    for kp in range(WP_ORDER):
        if kp < dx:
            continue
        prefactor = 1.0
        for k in range(kp, kp - dx, -1):
            prefactor *= k
        res = res + fb[oc + 3 * (WP_ORDER - 1 - kp)] * z * prefactor
        if kp < WP_ORDER - 1:
            z *= s
    return res


@_inline
def _interp(fb, o, n, x):
    """``numpy.interp(x, fb[o:o+n], fb[o+n:o+2n])``."""
    ov = o + n
    if x < fb[o]:
        return fb[ov]
    if x >= fb[o + n - 1]:
        return fb[ov + n - 1]
    j = _find_interval(fb, o, n, x)
    if x == fb[o + j]:
        return fb[ov + j]
    slope = (fb[ov + j + 1] - fb[ov + j]) / (fb[o + j + 1] - fb[o + j])
    return slope * (x - fb[o + j]) + fb[ov + j]


@_inline
def _waypoints(fb, ib, t, R, row):
    """Quintic waypoint spline at ``t``, holding the end points outside its span."""
    K = ib[I_WP_K]
    o = ib[I_OFF_WP]
    oc = o + K + 1
    tc = min(max(t, fb[o]), fb[o + K])
    i = _find_interval(fb, o, K + 1, tc)
    s = tc - fb[o + i]
    for j in range(3):
        base = oc + i * WP_ORDER * 3 + j
        for dx in range(4):
            value = _poly_derivative(fb, base, s, dx)
            if dx < 3:
                R[row, 4 * dx + j] = value
            elif j < 2:
                R[row, 12 + j] = value
    if t < fb[o] or t > fb[o + K]:
        op = oc + K * WP_ORDER * 3 + (0 if t < fb[o] else 3)
        for j in range(3):
            R[row, j] = fb[op + j]
            R[row, 4 + j] = 0.0
            R[row, 8 + j] = 0.0
        R[row, 12] = 0.0
        R[row, 13] = 0.0


@_inline
def _reference(fb, ib, t, R, row):
    """Desired pose and derivatives at ``t`` into row ``row`` of R.

    A path with a kernel (kind ``TRAJ_KERNEL`` on) runs it on its own blocks;
    the waypoint spline is evaluated here.  The heading (columns 3, 7, 11) is
    computed only when the controller tracks it, by the kernel
    :func:`auvsim.guidance.trajectories.base.tangent_heading`.
    """
    kind = ib[I_TRAJ]
    if kind >= TRAJ_KERNEL:
        heading = _paths(kind - TRAJ_KERNEL, fb[ib[I_OFF_PATH_F]:], ib[ib[I_OFF_PATH_I]:], t, R[row])
    else:
        _waypoints(fb, ib, t, R, row)
        heading = _interp(fb, ib[I_OFF_HEAD], ib[I_HEAD_N], t) if ib[I_HEADING] else 0.0
    if ib[I_HEADING]:
        _tangent_heading(R[row], heading, fb[F_STILL])
