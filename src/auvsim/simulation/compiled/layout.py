"""The memory layout of the compiled engine: the offsets of the packed arrays ``fb`` and ``ib``.

What is packed where
--------------------
Everything the kernels read is in two flat arrays: ``fb`` (float64) and
``ib`` (int64), laid out by the ``F_*`` and ``I_*`` offsets below.  Variable
length data (disturbance sinusoids, current samples, waypoint spline, heading
table, LQR gain matrix) follow the fixed part of ``fb`` at offsets stored in
``ib``; a law with a kernel reads its own blocks ``p`` (in ``fb``) and ``q``
(after the fixed part of ``ib``), laid out by its module.  Trajectory and controller kinds are small integers (``TRAJ_*``,
``CTRL_*``) that :mod:`auvsim.simulation.compiled.pack` maps from the Python registries.
:mod:`~auvsim.simulation.compiled.pack` writes this layout and the kernels
(:mod:`~auvsim.simulation.compiled.paths`, :mod:`~auvsim.simulation.compiled.control`,
:mod:`~auvsim.simulation.compiled.plant`, :mod:`~auvsim.simulation.compiled.integrate`)
read it; Numba compiles the offsets in as constants.
"""

from __future__ import annotations

#: Vehicle parameters read by :func:`auvsim.vehicles.model.coriolis_damping_terms`, in packed order.
VEHICLE_KEYS = ("m", "xg", "yg", "X_udot", "X_wdot", "Y_vdot", "Y_rdot", "X_u", "X_uu",
                "Y_v", "Y_vv", "Z_0", "Z_w", "Z_ww", "N_r", "N_rr")

# -- integer layout (ib) --------------------------------------------------------------------
I_N = 0            # number of steps N
I_EVERY = 1        # record every k-th step
I_SAMPLED = 2      # 1 for sampled (zero-order hold) control
I_HOLD = 3         # steps per control period
I_NX = 4           # 8 + number of controller states
I_NACT = 5         # number of actuated DOF
I_NUN = 6          # number of unactuated DOF
I_IDX1 = 7         # 4 slots: actuated DOF indices
I_IDX2 = 11        # 4 slots: unactuated DOF indices
I_TRAJ = 15        # trajectory kind (TRAJ_*)
I_CTRL = 16        # controller kind (CTRL_*)
I_HORIZ = 17       # x-y tracked
I_DEPTH = 18       # z tracked
I_HEADING = 19     # psi tracked
I_IU = 20          # positions of u, v, w, r in the actuated vector (-1 if absent)
I_IV = 21
I_IW = 22
I_IR = 23
I_SAT = 24         # 1 when some actuated DOF has a finite limit
I_DIST = 25        # 1 when a disturbance force is added
I_DIST_K = 26      # number of sinusoids per DOF
I_OFF_DIST = 27    # fb offset of amplitude, frequency, phase (each K x 4, row major)
I_CUR = 28         # CUR_NONE, CUR_CONSTANT or CUR_GRID
I_CUR_N = 29       # number of current samples
I_OFF_CUR = 30     # fb offset of speed (n) then direction (n)
I_WP_K = 31        # waypoint spline pieces K
I_OFF_WP = 32      # fb offset of breaks (K+1), coefficients (K x 6 x 3), first and last point (3 + 3)
I_HEAD_N = 33      # waypoint heading table length
I_OFF_HEAD = 34    # fb offset of heading times (n) then values (n)
I_TRACKED = 35     # 4 slots: 1 when output x, y, z, psi is tracked
I_OFF_GAIN_MATRIX = 39  # fb offset of the LQR gain K (n_act x 2 n_act, row major)
I_OFF_LAW_F = 40   # fb offset of a kernel law's float block p
I_OFF_LAW_I = 41   # ib offset of its integer block q (after I_SIZE)
I_OFF_PATH_F = 42  # fb offset of a path kernel's float block p
I_OFF_PATH_I = 43  # ib offset of its integer block q (after I_SIZE)
I_SIZE = 44

# -- float layout (fb) ----------------------------------------------------------------------
F_DT = 0           # dt [s]
F_H2 = 1           # 0.5 * dt [s]
F_DT6 = 2          # dt / 6 [s]
F_PERIOD = 3       # control period [s] (sampled)
F_STILL = 4        # SPEED_EPS ** 2 [m^2/s^2]
F_LIMIT = 5        # 8 divergence limits
F_PLANT = 13       # 16 plant parameters (VEHICLE_KEYS)
F_MINV = 29        # 16: inverse of the plant's M, row major
F_MODEL = 45       # 16 parameters of the controller's model
F_MBAR = 61        # 9: M_bar (n_act x n_act), row major
F_K = 70           # 4: M12 M22^-1 (n_act x n_unact), row major
F_GAIN = 74        # 8 controller gains
F_TAU_MAX = 82     # 4: actuator limits, actuated order
F_DIST_OFF = 86    # 4: disturbance offset
F_CUR = 90         # step, Vc (2), Vc_dot (2) of a constant current
F_SIZE = 95

TRAJ_WAYPOINTS = 3
#: Trajectory kinds from this one on are the paths with a kernel, in the order of
#: :data:`auvsim.simulation.compiled.paths.PATH_KERNELS`.
TRAJ_KERNEL = 4
CTRL_COMPUTED_TORQUE, CTRL_SLIDING_MODE, CTRL_LQR = 0, 1, 3
#: Controller kinds from this one on are the laws with a kernel, in the order of
#: :data:`auvsim.simulation.compiled.control.LAW_KERNELS`.
CTRL_KERNEL = 4
CUR_NONE, CUR_CONSTANT, CUR_GRID = 0, 1, 2
#: Spline order of a waypoint path (quintic).
WP_ORDER = 6
#: Work-array slots: 12 state entries.
NX_MAX = 12
