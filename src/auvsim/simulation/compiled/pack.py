"""Turn a :class:`~auvsim.simulation.scenario.Scenario` into the flat arrays the kernel reads.

The closed loop is assembled exactly as the reference path assembles it
(:meth:`auvsim.simulation.closed_loop.ClosedLoop.from_scenario`: the plant's inverse mass
matrix, the controller's model and split, the realised disturbance and
current from the run's seed), then flattened into ``fb`` (float64) and ``ib``
(int64) with the layout of :mod:`auvsim.simulation.compiled.layout`.  Trajectories and
controllers become integer kinds through the registries below, keyed by the
built-in classes; anything else is not supported (see :func:`supports`).
:func:`pack_plant` packs the plant alone (vehicle, split, disturbance,
current), for :func:`auvsim.simulation.compiled.integrate.advance_held`.

Products of constants that the reference path forms in Python before
multiplying an array (``-R * omega**2`` ...) are formed here the same way, so
that the kernel repeats the reference's arithmetic operation for operation.
The elementary functions are not the same code: the kernel calls the C
library's, the reference path NumPy's, which on a CPU with AVX-512 are SIMD
versions (``arctan2`` among them) that differ by an ulp now and then, so the
two paths agree to round-off (at most 6e-14 of a signal's size measured on
400 s runs), not bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from auvsim.environment.currents import CURRENTS
from auvsim.environment.disturbances import DISTURBANCES
from auvsim.core.errors import ConfigError
from auvsim.simulation.scenario import Scenario
from auvsim.simulation.closed_loop import DIVERGENCE_LIMITS, ClosedLoop, record_indices, reference_only
from auvsim.vehicles.state import STATE_NAMES
from auvsim.guidance.trajectories import SPEED_EPS, WaypointTrajectory
from auvsim.simulation.compiled import layout as K
from auvsim.simulation.compiled.actuation import ACTUATOR_KINDS
from auvsim.simulation.compiled.control import LAW_KERNELS
from auvsim.simulation.compiled.paths import PATH_KERNELS

__all__ = ["Packed", "pack", "pack_plant", "supports", "plant_supports", "TRAJECTORY_KINDS"]


def _waypoints(tr: WaypointTrajectory) -> tuple[list[float], list[np.ndarray]]:
    """Segments: break times [s], spline coefficients, first and last point [m], heading table."""
    breaks, coeffs = tr.piecewise_polynomial()
    if coeffs.shape[1] != K.WP_ORDER:  # pragma: no cover - the spline is quintic by construction
        raise ValueError(f"waypoint spline of order {coeffs.shape[1]}, the kernel evaluates order {K.WP_ORDER}")
    # The heading table picks the 2 pi branch of the tangent heading (WaypointTrajectory._build_heading_table).
    return [], [breaks, coeffs.ravel(), np.asarray(tr.points[0]), np.asarray(tr.points[-1]),
                tr._heading_times, tr._heading_values]


#: Registry: built-in trajectory class without a path kernel -> (kernel kind, packer returning fixed
#: scalars and segments).  A kind whose path is a kernel needs no entry: it is in
#: :data:`~auvsim.simulation.compiled.paths.PATH_KERNELS`, from the trajectory registry.
TRAJECTORY_KINDS: dict[type, tuple[int, Callable]] = {
    WaypointTrajectory: (K.TRAJ_WAYPOINTS, _waypoints),
}

_BUILT_IN = {
    "disturbance": tuple(DISTURBANCES.values()),
    "current": tuple(CURRENTS.values()),
}


def plant_supports(scenario: Scenario) -> str | None:
    """``None`` when :func:`pack_plant` can pack the plant of ``scenario``, else the reason it cannot.

    The plant's kernel code knows the built-in disturbances and currents only
    (a user-defined subclass may realise itself differently).
    """
    for name, classes in _BUILT_IN.items():
        part = getattr(scenario, name)
        if type(part) not in classes:
            return f"the {name} {type(part).__name__} has no compiled implementation"
    return None


def supports(scenario: Scenario) -> str | None:
    """``None`` when the compiled kernel can run ``scenario``, else the reason it cannot.

    The kernel runs the fixed-step RK4 integrator (continuous or sampled
    control) with the controllers of :data:`CONTROLLER_KINDS` (computed
    torque, sliding mode, PID, LQR), the built-in trajectories, disturbances
    and currents.  A Python callable, a class the kernel has no code for (a
    user-defined subclass, or a newer built-in), or an adaptive integrator
    needs the reference path.
    """
    s = scenario
    reason = reference_only(s)
    if reason is not None:
        return reason
    if type(s.controller) not in LAW_KERNELS:
        return f"the controller {type(s.controller).__name__} has no compiled implementation"
    if type(s.trajectory) not in TRAJECTORY_KINDS and type(s.trajectory) not in PATH_KERNELS:
        return f"the trajectory {type(s.trajectory).__name__} has no compiled implementation"
    return plant_supports(s)


@dataclass(frozen=True)
class Packed:
    """A scenario as the kernel's input.

    Attributes
    ----------
    fb, ib : ndarray
        Float64 and int64 parameter arrays (layout in :mod:`auvsim.simulation.compiled.layout`).
    x0 : ndarray, shape (12,)
        Initial ``[x, z]``, padded with zeros.
    n_x : int
        8 plus the number of controller states.
    n_rec : int
        Number of recorded samples of a complete run.
    """

    fb: np.ndarray
    ib: np.ndarray
    x0: np.ndarray
    n_x: int
    n_rec: int


def _segments(tail: list[float], segments: list[np.ndarray]) -> list[int]:
    """Append arrays to ``tail`` (the part of ``fb`` after its fixed :data:`F_SIZE` entries)
    and return their offsets in ``fb``."""
    offsets = []
    for seg in segments:
        offsets.append(K.F_SIZE + len(tail))
        tail.extend(np.asarray(seg, dtype=float).ravel().tolist())
    return offsets


def _pack_plant(loop: ClosedLoop) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """The plant's part of the layout: fixed ``fb`` and ``ib`` with the plant's entries, and the tail.

    Sets the vehicle, the inverse mass matrix and the actuated indices, and
    appends the realised disturbance and current to the tail.
    """
    s = loop.scenario
    ib = np.zeros(K.I_SIZE, dtype=np.int64)
    fb = np.zeros(K.F_SIZE)
    tail: list[float] = []
    n_act = len(loop.idx1)
    ib[K.I_NACT] = n_act
    ib[K.I_IDX1:K.I_IDX1 + n_act] = loop.idx1
    fb[K.F_PLANT:K.F_PLANT + 16] = [getattr(s.vehicle, k) for k in K.VEHICLE_KEYS]
    fb[K.F_MINV:K.F_MINV + 16] = loop.plant.M_inv.ravel()
    dist = loop.disturbance
    if dist is not None:
        ib[K.I_DIST] = 1
        ib[K.I_DIST_K] = dist.amplitude.shape[0]
        fb[K.F_DIST_OFF:K.F_DIST_OFF + 4] = dist.offset
        ib[K.I_OFF_DIST] = _segments(tail, [dist.amplitude, dist.frequency, dist.phase])[0]
    cur = loop.current
    if cur is not None and cur.speed.shape[0] == 1:
        ib[K.I_CUR] = K.CUR_CONSTANT
        Vc, Vc_dot = cur.velocity(0.0)
        fb[K.F_CUR + 1:K.F_CUR + 5] = [*Vc.tolist(), *Vc_dot.tolist()]
    elif cur is not None:
        ib[K.I_CUR] = K.CUR_GRID
        ib[K.I_CUR_N] = cur.speed.shape[0]
        fb[K.F_CUR] = cur.step
        ib[K.I_OFF_CUR] = _segments(tail, [cur.speed, cur.direction])[0]
    return fb, ib, tail


def pack_plant(loop: ClosedLoop) -> tuple[np.ndarray, np.ndarray]:
    """The plant of an assembled closed loop as the input of :func:`auvsim.simulation.compiled.integrate.advance_held`.

    Parameters
    ----------
    loop : ClosedLoop
        Its plant, actuated split, realised disturbance and current are packed;
        its controller and reference are not.

    Returns
    -------
    fb, ib : ndarray
        Float64 and int64 arrays in the layout of :mod:`auvsim.simulation.compiled.layout`.

    Raises
    ------
    ConfigError
        When :func:`plant_supports` rejects the loop's scenario (field ``path``).
    """
    reason = plant_supports(loop.scenario)
    if reason is not None:
        raise ConfigError(f"the compiled path cannot step this plant: {reason}", field="path")
    fb, ib, tail = _pack_plant(loop)
    return np.concatenate([fb, tail]), ib


def pack(scenario: Scenario) -> Packed:
    """Assemble the closed loop of ``scenario`` and flatten it for :func:`auvsim.simulation.compiled.integrate.advance`.

    Raises
    ------
    ConfigError
        As the reference path does for the same scenario (a split a
        controller cannot track, a singular partition...).
    """
    s = scenario
    loop = ClosedLoop.from_scenario(s)
    cfg = s.controller
    law = loop.law
    nz = loop.n_controller_states
    nx = 8 + nz
    sampled = s.control == "sampled"

    fb, ib, tail = _pack_plant(loop)
    n_steps = s.n_steps
    ib[K.I_N] = n_steps
    ib[K.I_EVERY] = s.record_every
    ib[K.I_SAMPLED] = sampled
    ib[K.I_HOLD] = int(round(s.control_period / s.dt)) if sampled else 1
    ib[K.I_NX] = nx
    ib_tail: list[int] = []
    tr = s.trajectory
    if type(tr) in PATH_KERNELS:  # the path's own blocks
        ib[K.I_TRAJ] = K.TRAJ_KERNEL + PATH_KERNELS.index(type(tr))
        path_p, path_q = tr.kernel_inputs()
        ib[K.I_OFF_PATH_F] = _segments(tail, [np.asarray(path_p, dtype=float)])[0]
        ib[K.I_OFF_PATH_I] = K.I_SIZE + len(ib_tail)
        ib_tail.extend(int(v) for v in path_q)
    else:
        ib[K.I_TRAJ], traj_packer = TRAJECTORY_KINDS[type(tr)]
    # the law's own blocks; the reference's heading when yaw is actuated
    ib[K.I_CTRL] = LAW_KERNELS.index(type(cfg))
    ib[K.I_HEADING] = "r" in s.actuated
    ib[K.I_OFF_LAW_F] = _segments(tail, [np.asarray(law.p, dtype=float)])[0]
    ib[K.I_OFF_LAW_I] = K.I_SIZE + len(ib_tail)
    ib_tail.extend(law.q)
    ib[K.I_SAT] = loop.saturates
    ib[K.I_ACT] = ACTUATOR_KINDS.index(type(loop.actuators))
    act_p, act_q = loop.actuators.kernel_inputs()
    ib[K.I_OFF_ACT_F] = _segments(tail, [np.asarray(act_p, dtype=float)])[0]
    ib[K.I_OFF_ACT_I] = K.I_SIZE + len(ib_tail)
    ib_tail.extend(int(v) for v in act_q)

    fb[K.F_DT], fb[K.F_H2], fb[K.F_DT6] = s.dt, 0.5 * s.dt, s.dt / 6.0
    fb[K.F_PERIOD] = s.control_period if sampled else s.dt
    fb[K.F_STILL] = SPEED_EPS * SPEED_EPS
    fb[K.F_LIMIT:K.F_LIMIT + 8] = [DIVERGENCE_LIMITS[n] for n in STATE_NAMES]
    if ib[K.I_TRAJ] == K.TRAJ_WAYPOINTS:
        _, traj_segments = traj_packer(tr)
        breaks, _, _, _, head_t, _ = traj_segments
        offsets = _segments(tail, traj_segments)
        ib[K.I_WP_K], ib[K.I_OFF_WP] = breaks.size - 1, offsets[0]
        ib[K.I_HEAD_N], ib[K.I_OFF_HEAD] = head_t.size, offsets[4]

    x0 = np.zeros(K.NX_MAX)
    x0[:nx] = np.concatenate([np.asarray(s.x0, dtype=float), loop.law.initial_state()])
    n_rec = record_indices(n_steps, s.record_every).size
    return Packed(np.concatenate([fb, tail]), np.concatenate([ib, np.asarray(ib_tail, dtype=np.int64)]),
                  x0, nx, n_rec)
