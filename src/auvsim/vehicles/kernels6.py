"""The 6-DOF model as a scalar kernel: the one definition both 6-DOF engines run.

:func:`rhs6_kernel` computes ``x_dot`` of :mod:`auvsim.vehicles.model6` from a flat parameter block
(:func:`pack_model6`) with scalar arithmetic and loops only, so that the reference engine runs it as
plain Python and the compiled engine compiles it (:func:`auvsim.core.kernels.compiled`).  The
matrix form in :mod:`auvsim.vehicles.model6` stays the readable statement of the model and the
independent answer the tests compare this kernel with.

Parameter block (:data:`MODEL6`): ``M`` and ``M^-1`` row by row, ``W``, ``B``, ``r_g``, ``r_b``, the
number of hydrodynamic terms, then :data:`TERM_SIZE` numbers per term: row, coefficient, and
:data:`MAX_FACTORS` pairs (velocity index, power), the index -1 where a factor is unused.
"""

from __future__ import annotations

import math

import numpy as np

from auvsim.core.kernels import block_layout, kernel
from auvsim.vehicles.body6 import MAX_COEFFICIENTS, MAX_MONOMIAL_LETTERS
from auvsim.vehicles.model6 import MAX_PITCH, Model6

__all__ = ["MODEL6", "TERM_SIZE", "MAX_FACTORS", "WORK6", "pack_model6", "rhs6_kernel"]

#: Most factors of one monomial (each letter of the name at most once).
MAX_FACTORS = MAX_MONOMIAL_LETTERS
#: Numbers per hydrodynamic term in the block.
TERM_SIZE = 2 + 2 * MAX_FACTORS
MODEL6 = block_layout(M=36, M_inv=36, W=1, B=1, r_g=3, r_b=3, n_terms=1)
#: Scratch slots :func:`rhs6_kernel` needs in its work array.
WORK6 = 24
# the offsets as plain ints, which the compiled kernel reads as constants
_M, _M_INV, _W, _B, _R_G, _R_B, _N_TERMS, _TERMS = (MODEL6[k] for k in ("M", "M_inv", "W", "B", "r_g", "r_b",
                                                                        "n_terms", "size"))


def pack_model6(model: Model6) -> np.ndarray:
    """The flat parameter block of ``model`` (see the module docstring)."""
    v = model.vehicle
    terms = model.terms
    if len(terms) > MAX_COEFFICIENTS:  # Vehicle6 refuses more; kept as a bound for the allocation below
        raise ValueError(f"at most {MAX_COEFFICIENTS} terms, got {len(terms)}")
    p = np.zeros(MODEL6["size"] + TERM_SIZE * len(terms))
    p[MODEL6["M"]:MODEL6["M"] + 36] = model.M.ravel()
    p[MODEL6["M_inv"]:MODEL6["M_inv"] + 36] = model.M_inv.ravel()
    p[MODEL6["W"]], p[MODEL6["B"]] = v.W, v.B
    p[MODEL6["r_g"]:MODEL6["r_g"] + 3] = v.r_g
    p[MODEL6["r_b"]:MODEL6["r_b"] + 3] = v.r_b
    p[MODEL6["n_terms"]] = len(terms)
    for i, (row, factors, value) in enumerate(terms):
        o = MODEL6["size"] + TERM_SIZE * i
        p[o], p[o + 1] = row, value
        p[o + 2:o + TERM_SIZE] = -1.0
        for j, (k, power) in enumerate(factors):
            p[o + 2 + 2 * j], p[o + 3 + 2 * j] = k, power
    return p


@kernel
def rhs6_kernel(p, x, tau, Vc, out, w):
    """``x_dot`` of the 6-DOF model into ``out[0:12]``; ``w`` is scratch of :data:`WORK6` slots.

    Returns 0, or 1 when ``|theta|`` exceeds :data:`~auvsim.vehicles.model6.MAX_PITCH` (``out`` is
    then not written: the Euler angles are singular there).
    """
    phi = x[3]
    theta = x[4]
    psi = x[5]
    if not abs(theta) <= MAX_PITCH:
        return 1
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    cth = math.cos(theta)
    sth = math.sin(theta)
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    # R(Theta) into w[0:9], row by row
    w[0] = cpsi * cth
    w[1] = -spsi * cphi + cpsi * sth * sphi
    w[2] = spsi * sphi + cpsi * cphi * sth
    w[3] = spsi * cth
    w[4] = cpsi * cphi + sphi * sth * spsi
    w[5] = -cpsi * sphi + sth * spsi * cphi
    w[6] = -sth
    w[7] = cth * sphi
    w[8] = cth * cphi
    # nu_c = R^T V_c into w[9:12]; nu_r into w[12:18]
    for i in range(3):
        w[9 + i] = w[i] * Vc[0] + w[3 + i] * Vc[1] + w[6 + i] * Vc[2]
    for i in range(6):
        w[12 + i] = x[6 + i] - (w[9 + i] if i < 3 else 0.0)
    # momenta p1 = (M nu_r)[0:3], p2 = (M nu_r)[3:6] into w[18:24]
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += p[_M + 6 * i + j] * w[12 + j]
        w[18 + i] = s
    ur, vr, wr, pr, qr, rr = w[12], w[13], w[14], w[15], w[16], w[17]
    p1x, p1y, p1z, p2x, p2y, p2z = w[18], w[19], w[20], w[21], w[22], w[23]
    # force = tau - C(nu_r) nu_r, with C nu = [nu2 x p1, nu2 x p2 + nu1 x p1]
    f0 = tau[0] - (qr * p1z - rr * p1y)
    f1 = tau[1] - (rr * p1x - pr * p1z)
    f2 = tau[2] - (pr * p1y - qr * p1x)
    f3 = tau[3] - (qr * p2z - rr * p2y + vr * p1z - wr * p1y)
    f4 = tau[4] - (rr * p2x - pr * p2z + wr * p1x - ur * p1z)
    f5 = tau[5] - (pr * p2y - qr * p2x + ur * p1y - vr * p1x)
    # restoring forces g(eta), subtracted
    W = p[_W]
    B = p[_B]
    xg, yg, zg = p[_R_G], p[_R_G + 1], p[_R_G + 2]
    xb, yb, zb = p[_R_B], p[_R_B + 1], p[_R_B + 2]
    f0 -= (W - B) * sth
    f1 -= -(W - B) * cth * sphi
    f2 -= -(W - B) * cth * cphi
    f3 -= -(yg * W - yb * B) * cth * cphi + (zg * W - zb * B) * cth * sphi
    f4 -= (zg * W - zb * B) * sth + (xg * W - xb * B) * cth * cphi
    f5 -= -(xg * W - xb * B) * cth * sphi - (yg * W - yb * B) * sth
    # hydrodynamic terms: coefficient times monomial in nu_r, added to their row; f into w[0:6]
    # (R is no longer needed: the kinematics below recompute what they use)
    w[0], w[1], w[2], w[3], w[4], w[5] = f0, f1, f2, f3, f4, f5
    n_terms = int(p[_N_TERMS])
    o = _TERMS
    for t in range(n_terms):
        term = p[o + 1]
        for j in range(MAX_FACTORS):
            k = int(p[o + 2 + 2 * j])
            if k < 0:  # the factors are packed first, the unused slots after them
                break
            a = w[12 + k]
            power = p[o + 3 + 2 * j]
            term *= a if power == 1.0 else a * abs(a) if power == 2.0 else a * a
        w[int(p[o])] += term
        o += TERM_SIZE
    # nu_dot = M^-1 f + nu_c_dot, nu_c_dot = -omega x nu_c for a constant V_c
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += p[_M_INV + 6 * i + j] * w[j]
        out[6 + i] = s
    pp, qq, rq = x[9], x[10], x[11]
    out[6] += -(qq * w[11] - rq * w[10])
    out[7] += -(rq * w[9] - pp * w[11])
    out[8] += -(pp * w[10] - qq * w[9])
    # kinematics eta_dot = J(eta) nu
    u, v, ww = x[6], x[7], x[8]
    out[0] = cpsi * cth * u + (-spsi * cphi + cpsi * sth * sphi) * v + (spsi * sphi + cpsi * cphi * sth) * ww
    out[1] = spsi * cth * u + (cpsi * cphi + sphi * sth * spsi) * v + (-cpsi * sphi + sth * spsi * cphi) * ww
    out[2] = -sth * u + cth * sphi * v + cth * cphi * ww
    out[3] = pp + (sphi * qq + cphi * rq) * sth / cth
    out[4] = cphi * qq - sphi * rq
    out[5] = (sphi * qq + cphi * rq) / cth
    return 0
