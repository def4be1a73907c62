"""The plant kernels: Eq. (10)-(14) with the disturbance force and the ocean current, compiled.

:func:`_plant` writes the derivative of the stage state ``S[4]`` with the held
actuated force, the disturbance (offset plus sinusoids), and the current
(constant, or interpolated by :func:`_current`) through the relative velocity.
The Coriolis-damping force ``(C + D) nu`` and the current's body-frame terms are
the reference path's scalar functions (:func:`auvsim.vehicles.model.coriolis_damping_terms`,
:func:`auvsim.vehicles.model.current_terms`) compiled here, the vehicle given as a
named tuple of its parameters (:func:`_vehicle`).
"""

from __future__ import annotations

import math

from numba import njit

from auvsim.simulation.compiled.layout import (
    CUR_CONSTANT, CUR_NONE, F_CUR, F_DIST_OFF, F_MINV, I_CUR, I_CUR_N, I_DIST, I_DIST_K, I_IDX1, I_NACT,
    I_OFF_CUR, I_OFF_DIST,
)
from auvsim.core.kernels import compiled
from auvsim.vehicles.model import ModelParams, coriolis_damping_terms, current_terms


_inline = njit(inline="always")

_cd_terms = compiled(coriolis_damping_terms)
_current_terms = compiled(current_terms)


@_inline
def _vehicle(fb, o):
    return ModelParams(fb[o], fb[o + 1], fb[o + 2], fb[o + 3], fb[o + 4], fb[o + 5], fb[o + 6],
                         fb[o + 7], fb[o + 8], fb[o + 9], fb[o + 10], fb[o + 11], fb[o + 12],
                         fb[o + 13], fb[o + 14], fb[o + 15])


# -- plant: derivative of the stage state S[4] into S[out, 0:8] ------------------------------
@_inline
def _current(fb, ib, t, W):
    """Earth-frame current W[36:38] and its rate W[38:40] at ``t``, linear between samples."""
    n = ib[I_CUR_N]
    o = ib[I_OFF_CUR]
    step = fb[F_CUR]
    k = min(max(int(t / step), 0), n - 2)
    f = t / step - k
    ds = (fb[o + k + 1] - fb[o + k]) / step
    dd = (fb[o + n + k + 1] - fb[o + n + k]) / step
    sp = fb[o + k] + f * (fb[o + k + 1] - fb[o + k])
    d = fb[o + n + k] + f * (fb[o + n + k + 1] - fb[o + n + k])
    c, sn = math.cos(d), math.sin(d)
    W[36] = sp * c
    W[37] = sp * sn
    W[38] = ds * c - sp * sn * dd
    W[39] = ds * sn + sp * c * dd


@_inline
def _plant(fb, ib, plant, t, S, c, s, U, u, W, out):
    """Eq. (10)-(14) with the held force U[u, 0:4], the disturbance, and the current via nu_r."""
    uu, vv, w, r = S[4, 4], S[4, 5], S[4, 6], S[4, 7]
    ur, vr = uu, vv
    duc = dvc = 0.0
    cur = ib[I_CUR]
    if cur != CUR_NONE:
        if cur == CUR_CONSTANT:
            for i in range(4):
                W[36 + i] = fb[F_CUR + 1 + i]
        else:
            _current(fb, ib, t, W)
        if W[36] != 0.0 or W[37] != 0.0 or W[38] != 0.0 or W[39] != 0.0:
            uc, vc, duc, dvc = _current_terms(c, s, r, W[36], W[37], W[38], W[39])
            ur, vr = uu - uc, vv - vc
    for i in range(4):
        W[32 + i] = 0.0
    for i in range(ib[I_NACT]):
        W[32 + ib[I_IDX1 + i]] = U[u, i]
    if ib[I_DIST]:
        K = ib[I_DIST_K]
        o = ib[I_OFF_DIST]
        for i in range(4):
            d = fb[F_DIST_OFF + i]
            if K > 0:
                acc = fb[o + i] * math.sin(fb[o + 4 * K + i] * t + fb[o + 8 * K + i])
                for jj in range(1, K):
                    q = 4 * jj + i
                    acc = acc + fb[o + q] * math.sin(fb[o + 4 * K + q] * t + fb[o + 8 * K + q])
                d = d + acc
            W[32 + i] = W[32 + i] + d
    f = _cd_terms(plant, ur, vr, w, r)
    g0, g1, g2, g3 = W[32] - f[0], W[33] - f[1], W[34] - f[2], W[35] - f[3]
    m = F_MINV
    S[out, 0] = c * uu - s * vv
    S[out, 1] = s * uu + c * vv
    S[out, 2] = w
    S[out, 3] = r
    S[out, 4] = fb[m] * g0 + fb[m + 1] * g1 + fb[m + 2] * g2 + fb[m + 3] * g3 + duc
    S[out, 5] = fb[m + 4] * g0 + fb[m + 5] * g1 + fb[m + 6] * g2 + fb[m + 7] * g3 + dvc
    S[out, 6] = fb[m + 8] * g0 + fb[m + 9] * g1 + fb[m + 10] * g2 + fb[m + 11] * g3
    S[out, 7] = fb[m + 12] * g0 + fb[m + 13] * g1 + fb[m + 14] * g2 + fb[m + 15] * g3
