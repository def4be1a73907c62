"""Shared kernels of the position-tracking laws (computed torque, sliding mode, PID, LQR).

The laws form the output errors (:func:`tracking_errors`), command a desired
earth-frame acceleration per tracked output, map it to body accelerations of
the actuated DOF (:func:`realised_accelerations`), then to forces through
Eq. (18), ``tau_a = M_bar a + C1_bar nu1 + C2_bar nu2``
(:func:`model_force_kernel`).  They are kernels (:mod:`auvsim.core.kernels`):
both engines run them, at every integrator stage.
"""

from __future__ import annotations

import math

from auvsim.core.kernels import block_layout, kernel
from auvsim.vehicles.model import MODEL_KEYS, coriolis_damping_terms, model_params
from auvsim.vehicles.partition import Partition
from auvsim.control.base import W_COS, W_SIN, TrackedOutputs

__all__ = ["OUTPUTS", "pack_outputs", "tracking_errors", "MODEL", "MODEL_INDEX", "pack_model",
           "realised_accelerations", "model_force_kernel"]

_TWO_PI = 2.0 * math.pi


#: Integer block of the tracking laws' kernels: ``tracked`` (4 flags: x, y, z, psi),
#: ``column`` (4: where the force acting on that output goes in the actuated vector,
#: u for x, v for y, w for z, r for psi; -1 when not tracked) and ``n_act``.
OUTPUTS = block_layout(tracked=4, column=4, n_act=1)
_TRACKED, _COLUMN = OUTPUTS["tracked"], OUTPUTS["column"]


def pack_outputs(out: TrackedOutputs, n_actuated: int) -> tuple[int, ...]:
    """The :data:`OUTPUTS` block of a split's tracked outputs."""
    iu, iv = out.uv_index if out.horizontal else (-1, -1)
    tracked = (out.horizontal, out.horizontal, out.depth, out.heading)
    column = (iu, iv, -1 if out.w_index is None else out.w_index, -1 if out.r_index is None else out.r_index)
    return (*(int(b) for b in tracked), *column, n_actuated)


@kernel
def tracking_errors(q, x, ref, w):
    """Output errors ``e = y - y_d`` into ``w[0:4]`` and their rates into ``w[4:8]`` (x, y, z, psi).

    Only the outputs flagged in ``q``'s :data:`OUTPUTS` block are written; the
    x-y rates are the earth-frame velocity ``J11 nu1``, the heading error is
    wrapped to ``[-pi, pi)``.
    """
    if q[_TRACKED]:
        c = w[W_COS]
        s = w[W_SIN]
        w[0] = x[0] - ref[0]
        w[1] = x[1] - ref[1]
        w[4] = (c * x[4] - s * x[5]) - ref[4]
        w[5] = (s * x[4] + c * x[5]) - ref[5]
    if q[_TRACKED + 2]:
        w[2] = x[2] - ref[2]
        w[6] = x[6] - ref[6]
    if q[_TRACKED + 3]:
        w[3] = (x[3] - ref[3] + math.pi) % _TWO_PI - math.pi
        w[7] = x[7] - ref[7]


#: Float block of the model-based laws' shared part: the controller model's parameters (``MODEL_KEYS``),
#: ``M_bar`` (n_act x n_act, row major, room for 3 x 3) and ``K = M12 M22^-1`` (n_act x n_unact, room for 4).
MODEL = block_layout(model=len(MODEL_KEYS), m_bar=9, k=4)
#: Integer block of the model-based laws: :data:`OUTPUTS`, then the actuated and unactuated DOF
#: indices (4 each, -1 padded) and the number of unactuated DOF.
MODEL_INDEX = block_layout(outputs=OUTPUTS["size"], idx1=4, idx2=4, n_un=1)
_MP, _MB, _MK = MODEL["model"], MODEL["m_bar"], MODEL["k"]
_NACT = OUTPUTS["n_act"]
_I1, _I2, _NUN = MODEL_INDEX["idx1"], MODEL_INDEX["idx2"], MODEL_INDEX["n_un"]


def _padded(values, size: int, fill):
    values = list(values)
    return values + [fill] * (size - len(values))


def pack_model(partition: Partition, out: TrackedOutputs) -> tuple[list[float], list[int]]:
    """The :data:`MODEL` and :data:`MODEL_INDEX` blocks of a controller's model and split."""
    v = partition.vehicle
    floats = [float(getattr(v, k)) for k in MODEL_KEYS]
    floats += _padded(partition.M_bar.ravel().tolist(), 9, 0.0) + _padded(partition.K.ravel().tolist(), 4, 0.0)
    n_act = len(partition.idx1)
    ints = [*pack_outputs(out, n_act), *_padded(partition.idx1_list, 4, -1), *_padded(partition.idx2_list, 4, -1),
            len(partition.idx2_list)]
    return floats, ints


@kernel
def realised_accelerations(q, x, w, oy, oa):
    """Body accelerations ``w[oa:oa + n_act]`` that realise the output accelerations ``w[oy:oy + 4]``.

    ``J11^T p'' - r S nu1`` for x-y (from ``p' = J11 nu1`` and ``J11' = r J11 S``), the output's
    acceleration itself for depth and heading.
    """
    if q[_TRACKED]:
        c = w[W_COS]
        s = w[W_SIN]
        px = w[oy]
        py = w[oy + 1]
        r = x[7]
        w[oa + q[_COLUMN]] = c * px + s * py + r * x[5]
        w[oa + q[_COLUMN + 1]] = -s * px + c * py - r * x[4]
    if q[_TRACKED + 2]:
        w[oa + q[_COLUMN + 2]] = w[oy + 2]
    if q[_TRACKED + 3]:
        w[oa + q[_COLUMN + 3]] = w[oy + 3]


@kernel
def model_force_kernel(p, o, q, u0, v0, w0, r0, w, oa, tau):
    """``tau_a = M_bar a + n1 - M12 M22^-1 n2`` (Eq. 18) into ``tau``.

    ``n = (C + D) nu`` of the model packed at ``p[o:]`` (:data:`MODEL`) at
    ``nu = (u0, v0, w0, r0)``, ``a = w[oa:oa + n_act]``.
    """
    n = coriolis_damping_terms(model_params(p, o + _MP), u0, v0, w0, r0)
    nact = q[_NACT]
    nun = q[_NUN]
    for i in range(nact):
        force = n[q[_I1 + i]]
        for jj in range(nun):
            force -= p[o + _MK + i * nun + jj] * n[q[_I2 + jj]]
        for jj in range(nact):
            force += p[o + _MB + i * nact + jj] * w[oa + jj]
        tau[i] = force
