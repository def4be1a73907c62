"""The memory layout of the compiled engine: the packed arrays ``fb`` (float64) and ``ib`` (int64).

What is packed where
--------------------
Everything the kernels read is in two flat arrays, laid out by the ``F_*`` and
``I_*`` offsets below.  They are declared by the size of each field
(:func:`auvsim.core.kernels.block_layout`), never numbered by hand.  Data of
variable length follow the fixed part of each array, at offsets stored in
``ib``: in ``fb`` the disturbance sinusoids, the current samples, the
waypoint spline and heading table, and the float blocks ``p`` of the
trajectory's path kernel and of the control law's kernel; in ``ib`` their
integer blocks ``q``.  Those blocks are laid out by the components' own
modules.  :mod:`~auvsim.simulation.compiled.pack` writes this layout and the
engine's modules (:mod:`~auvsim.simulation.compiled.paths`,
:mod:`~auvsim.simulation.compiled.control`,
:mod:`~auvsim.simulation.compiled.plant`,
:mod:`~auvsim.simulation.compiled.integrate`) read it; Numba compiles the
offsets in as constants.
"""

from __future__ import annotations

from auvsim.core.kernels import block_layout
from auvsim.vehicles.model import MODEL_KEYS

#: Vehicle parameters read by :func:`auvsim.vehicles.model.coriolis_damping_terms`, in packed order.
VEHICLE_KEYS = MODEL_KEYS

#: The fixed part of ``ib``.
INTS = block_layout(
    n=1,           # number of steps N
    every=1,       # record every k-th step
    sampled=1,     # 1 for sampled (zero-order hold) control
    hold=1,        # steps per control period
    nx=1,          # 8 + number of controller states
    nact=1,        # number of actuated DOF
    idx1=4,        # actuated DOF indices
    traj=1,        # trajectory kind: TRAJ_WAYPOINTS, or TRAJ_KERNEL + i for a path kernel
    ctrl=1,        # controller kind: i for LAW_KERNELS[i]
    heading=1,     # 1 when the reference's heading is needed (yaw actuated)
    sat=1,         # 1 when some actuated DOF has a finite limit (the actuators run)
    act=1,         # actuator kind: i for ACTUATOR_KINDS[i]
    off_act_f=1,   # fb offset of the actuators' float block p
    off_act_i=1,   # ib offset of their integer block q
    dist=1,        # 1 when a disturbance force is added
    dist_k=1,      # number of sinusoids per DOF
    off_dist=1,    # fb offset of amplitude, frequency, phase (each K x 4, row major)
    cur=1,         # CUR_NONE, CUR_CONSTANT or CUR_GRID
    cur_n=1,       # number of current samples
    off_cur=1,     # fb offset of speed (n) then direction (n)
    wp_k=1,        # waypoint spline pieces K
    off_wp=1,      # fb offset of breaks (K+1), coefficients (K x 6 x 3), first and last point (3 + 3)
    head_n=1,      # waypoint heading table length
    off_head=1,    # fb offset of heading times (n) then values (n)
    off_law_f=1,   # fb offset of the control law's float block p
    off_law_i=1,   # ib offset of its integer block q
    off_path_f=1,  # fb offset of the path kernel's float block p
    off_path_i=1,  # ib offset of its integer block q
)
#: The fixed part of ``fb``.
FLOATS = block_layout(
    dt=1,          # dt [s]
    h2=1,          # 0.5 * dt [s]
    dt6=1,         # dt / 6 [s]
    period=1,      # control period [s] (sampled)
    still=1,       # SPEED_EPS ** 2 [m^2/s^2]
    limit=8,       # divergence limits of the 8 states
    plant=len(MODEL_KEYS),  # plant parameters (VEHICLE_KEYS)
    minv=16,       # inverse of the plant's M, row major
    dist_off=4,    # disturbance offset
    cur=5,         # step, Vc (2), Vc_dot (2) of a constant current
)

I_N, I_EVERY, I_SAMPLED, I_HOLD, I_NX, I_NACT, I_IDX1 = (
    INTS[k] for k in ("n", "every", "sampled", "hold", "nx", "nact", "idx1"))
I_TRAJ, I_CTRL, I_HEADING, I_SAT = (INTS[k] for k in ("traj", "ctrl", "heading", "sat"))
I_ACT, I_OFF_ACT_F, I_OFF_ACT_I = (INTS[k] for k in ("act", "off_act_f", "off_act_i"))
I_DIST, I_DIST_K, I_OFF_DIST = (INTS[k] for k in ("dist", "dist_k", "off_dist"))
I_CUR, I_CUR_N, I_OFF_CUR = (INTS[k] for k in ("cur", "cur_n", "off_cur"))
I_WP_K, I_OFF_WP, I_HEAD_N, I_OFF_HEAD = (INTS[k] for k in ("wp_k", "off_wp", "head_n", "off_head"))
I_OFF_LAW_F, I_OFF_LAW_I, I_OFF_PATH_F, I_OFF_PATH_I = (
    INTS[k] for k in ("off_law_f", "off_law_i", "off_path_f", "off_path_i"))
I_SIZE = INTS["size"]

F_DT, F_H2, F_DT6, F_PERIOD, F_STILL, F_LIMIT = (FLOATS[k] for k in ("dt", "h2", "dt6", "period", "still", "limit"))
F_PLANT, F_MINV, F_DIST_OFF, F_CUR = (FLOATS[k] for k in ("plant", "minv", "dist_off", "cur"))
F_SIZE = FLOATS["size"]

TRAJ_WAYPOINTS = 0
#: Trajectory kinds from this one on are the paths with a kernel, in the order of
#: :data:`auvsim.simulation.compiled.paths.PATH_KERNELS`.
TRAJ_KERNEL = 1
CUR_NONE, CUR_CONSTANT, CUR_GRID = 0, 1, 2
#: Spline order of a waypoint path (quintic).
WP_ORDER = 6
#: Work-array slots: 12 state entries.
NX_MAX = 12
