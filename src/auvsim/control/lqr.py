"""LQR tracking on the linearisation of the model about the reference's trim.

Design (done once, when the law is built)
-----------------------------------------
1. *Trim.*  The reference's steady motion at t = 0: the vehicle moving along
   the path tangent at the reference's horizontal speed ``U``, with the
   reference's dive rate and yaw rate.  Only the actuated DOF are held at
   that motion; the unactuated ones are at rest::

       nu0 = [U, 0, z_d', psi_d']  with unactuated entries set to 0,
       tau0 = (C(nu0) + D(nu0)) nu0                         (linearize.trim, Eq. 10)

   For a line this is the exact steady surge.  For a circle with yaw actuated
   it is the exact steady turn; with yaw unactuated a steady turn at the
   reference's rate does not exist (the yaw moment it needs is not
   available), and the trim is the straight run at the same speed.
2. *Linearisation.*  :func:`auvsim.vehicles.linearize` about ``(x0, tau0)`` gives the
   8-state ``A, B``; its block on the actuated velocities,
   ``A11 = -M_bar^-1 N_bar(nu0)`` and ``B1 = M_bar^-1`` (Eq. 18-19, the
   Schur complement), is the velocity-error dynamics with the unactuated
   velocities held.
3. *Error model.*  One output error per actuated DOF, ``e``: the horizontal
   position error in the body frame (u, v), the depth error (w), the wrapped
   heading error (r); and the velocity errors ``eps = nu1 - nu1_ref`` with
   ``nu1_ref`` the reference velocity in the body frame.  Linearised about
   zero error, ``e' = W e + eps`` and ``eps' = A11 eps + B1 dtau``, where
   ``W = -r0 S`` on the (u, v) pair is the turn of the body frame at the trim
   yaw rate ``r0``.
4. *Gain.*  ``K = R^-1 B^T P`` with ``P`` from the continuous algebraic
   Riccati equation (:func:`scipy.linalg.solve_continuous_are`), so the law
   needs SciPy only, not python-control.

Law (at every call)
-------------------
``tau_a = tau_ff - K [e; eps]``, where ``tau_ff = M_bar a_ref + C1_bar nu1_ref
+ C2_bar nu2`` (Eq. 18) is the force that makes the actuated DOF follow the
reference exactly from zero error: ``a_ref`` is the reference acceleration in
the body frame, and the Coriolis and damping forces are evaluated at the
reference velocity on the actuated DOF and the measured velocity on the
unactuated ones.  At the design trim ``tau_ff`` equals the actuated entries of
``tau0`` when that trim is an equilibrium (:attr:`LQRDesign.trim_is_equilibrium`).
The heading (when yaw is not actuated) and the unactuated
velocities enter only through ``tau_ff`` and the body frame: they are not
stabilised by this law, exactly as with computed torque.

Limits
------
The gain is fixed: it is optimal for the linearisation at the trim of t = 0
and only robust elsewhere.  A reference whose speed changes a lot (waypoint
paths start and end at rest) moves the damping away from the design point;
the feedforward still uses the exact model, so the effect is a change of
the closed-loop poles, not of the equilibrium.  With yaw unactuated the
heading drifts as the unactuated dynamics let it; only the actuated outputs
are regulated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from auvsim.core.config import as_float
from auvsim.core.errors import ConfigError
from auvsim.core.kernels import block_layout, kernel
from auvsim.vehicles.linearize import Linearization, linearize, trim
from auvsim.vehicles.partition import normalize_actuated
from auvsim.vehicles.state import DOF, DOF_INDEX, ETA, NU
from auvsim.vehicles.parameters import Vehicle, load_vehicle
from auvsim.control.base import (
    MAX_GAIN, W_COS, W_SIN, ControlContext, ControllerConfig, KernelLaw, LawInputs, tracked_outputs,
)
from auvsim.control.tracking import MODEL, OUTPUTS, model_force_kernel, pack_model, tracking_errors

__all__ = ["LQR", "LQRDesign", "lqr_design", "trim_velocity", "lqr_law", "PARAMS"]

_TWO_PI = 2.0 * math.pi
#: Name of the output error and velocity error of each actuated DOF, for :attr:`LQRDesign.state_names`.
#: The weights of :class:`LQR`, in the order of its fields.
_WEIGHTS = ("q_position", "q_heading", "q_velocity", "q_yaw_rate", "r_force", "r_moment")
_ERROR_NAMES = {"u": ("e_u", "eps_u"), "v": ("e_v", "eps_v"), "w": ("e_z", "eps_w"), "r": ("e_psi", "eps_r")}


def trim_velocity(trajectory, actuated: tuple[str, ...]) -> np.ndarray:
    """The trim velocity ``nu0`` [m/s, rad/s] of a reference for an actuated split.

    ``[U, 0, z_d'(0), psi_d'(0)]`` with ``U = |(x_d'(0), y_d'(0))|`` the
    horizontal speed at t = 0, and every unactuated entry set to 0; all zeros
    when ``trajectory`` is None.
    """
    nu0 = np.zeros(len(DOF))
    if trajectory is None:
        return nu0
    _, eta_dot, _ = trajectory.evaluate(0.0)
    motion = np.array([math.hypot(eta_dot[0], eta_dot[1]), 0.0, eta_dot[2], eta_dot[3]])
    for d in actuated:
        nu0[DOF_INDEX[d]] = motion[DOF_INDEX[d]]
    return nu0


@dataclass(frozen=True)
class LQRDesign:
    """The LQR design of one split about one trim.

    Attributes
    ----------
    actuated : tuple of str
        Actuated DOF in model order; the error state has two entries per DOF.
    nu0 : ndarray, shape (4,)
        Trim velocity [m/s, rad/s] (:func:`trim_velocity`).
    tau0 : ndarray, shape (4,)
        ``(C(nu0) + D(nu0)) nu0`` [N, N m]; nonzero unactuated entries are a
        force the vehicle cannot make, so that trim is not an equilibrium.
    linearization : Linearization
        The 8-state linearisation of the plant about the trim.
    A, B : ndarray, shapes (2n, 2n) and (2n, n)
        Error model ``[e; eps]' = A [e; eps] + B dtau`` [1/s, per kg or kg m^2].
    Q, R : ndarray
        Weights of the cost ``integral(x^T Q x + dtau^T R dtau) dt``.
    K : ndarray, shape (n, 2n)
        Gain [N/m, N s/m, N m/rad, N m s/rad ...].
    P : ndarray, shape (2n, 2n)
        Solution of the Riccati equation.
    state_names : tuple of str
        ``e_u, e_v, e_z, e_psi`` (those of the split) then ``eps_u ... eps_r``.
    closed_loop_eigenvalues : ndarray of complex
        Eigenvalues of ``A - B K`` [1/s], sorted by real part.
    """

    actuated: tuple[str, ...]
    nu0: np.ndarray
    tau0: np.ndarray
    linearization: Linearization
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    K: np.ndarray
    P: np.ndarray
    state_names: tuple[str, ...]
    closed_loop_eigenvalues: np.ndarray

    @property
    def trim_is_equilibrium(self) -> bool:
        """True when the trim needs no force on the unactuated DOF (to round-off)."""
        un = [DOF_INDEX[d] for d in DOF if d not in self.actuated]
        scale = max(1.0, float(np.abs(self.tau0).max()))
        return bool(np.all(np.abs(self.tau0[un]) <= 1e-9 * scale))


def _readonly(a) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


def lqr_design(vehicle: Vehicle | str, actuated, trajectory=None, config: "LQR | None" = None) -> LQRDesign:
    """Linearise about the reference's trim and solve the LQR problem (see the module notes).

    Parameters
    ----------
    vehicle : Vehicle or str
        The controller's model (or a preset name / parameter-file path).
    actuated : iterable of str
        The split; both or neither of u and v (:func:`tracked_outputs`).
    trajectory : Trajectory, optional
        The reference; None designs about rest.
    config : LQR, optional
        Weights; default ``LQR()``.

    Returns
    -------
    LQRDesign

    Raises
    ------
    ConfigError
        For a split with only one of u and v, or bad weights.
    """
    config = LQR() if config is None else config
    vehicle = load_vehicle(vehicle)
    acts = normalize_actuated(actuated)
    out = tracked_outputs(acts, LQR.name)
    nu0 = trim_velocity(trajectory, acts)
    tau0 = trim(vehicle, nu0)
    x0 = np.zeros(8)
    if trajectory is not None:
        x0[ETA] = trajectory.evaluate(0.0)[0]
    x0[NU] = nu0
    lin = linearize(vehicle, acts, x0, tau0)
    n = len(acts)
    rows = [4 + DOF_INDEX[d] for d in acts]
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, n:] = lin.A[np.ix_(rows, rows)]
    if out.horizontal:
        iu, iv = out.uv_index
        r0 = nu0[3]
        A[iu, iv], A[iv, iu] = r0, -r0  # -r0 S: the body frame turns at the trim yaw rate
    B = np.zeros((2 * n, n))
    B[n:] = lin.B[rows]
    q_out = {"u": config.q_position, "v": config.q_position, "w": config.q_position, "r": config.q_heading}
    q_vel = {"u": config.q_velocity, "v": config.q_velocity, "w": config.q_velocity, "r": config.q_yaw_rate}
    Q = np.diag([q_out[d] for d in acts] + [q_vel[d] for d in acts])
    R = np.diag([config.r_moment if d == "r" else config.r_force for d in acts])
    from scipy.linalg import solve_continuous_are  # imported here: slow, and only the design needs it

    try:
        with np.errstate(all="ignore"):
            P = solve_continuous_are(A, B, Q, R)
            K = np.linalg.solve(R, B.T @ P)
        if not (np.all(np.isfinite(P)) and np.all(np.isfinite(K))):
            raise ValueError("the solution is not finite")
    except (ValueError, np.linalg.LinAlgError) as exc:  # LinAlgError is a ValueError; named for the reader
        weights = ", ".join(f"{k} = {getattr(config, k):g}" for k in _WEIGHTS)
        raise ConfigError(f"controller: the LQR design has no solution for these weights ({weights}): {exc}; "
                          "bring the weights closer together", field="controller") from None
    eig = np.linalg.eigvals(A - B @ K)
    names = tuple(_ERROR_NAMES[d][0] for d in acts) + tuple(_ERROR_NAMES[d][1] for d in acts)
    return LQRDesign(
        actuated=acts, nu0=_readonly(nu0), tau0=_readonly(tau0), linearization=lin, A=_readonly(A),
        B=_readonly(B), Q=_readonly(Q), R=_readonly(R), K=_readonly(K), P=_readonly(P), state_names=names,
        closed_loop_eigenvalues=_readonly(eig[np.argsort(eig.real, kind="stable")]),
    )


#: Float block of :func:`lqr_law`: the model (:data:`~auvsim.control.tracking.MODEL`), then the gain
#: matrix ``K`` (n_act x 2 n_act, row major, room for 3 x 6).
PARAMS = block_layout(model=MODEL["size"], gain=18)
_G = PARAMS["gain"]
_TRACKED, _COLUMN, _NACT = OUTPUTS["tracked"], OUTPUTS["column"], OUTPUTS["n_act"]


@kernel
def lqr_law(p, q, t, x, ref, tau, z_dot, w):
    """LQR: ``tau_a = tau_ff - K [e; eps]``.

    ``w[8:8 + 2 n]`` the error state in the design's order (position errors,
    x-y in the body frame, then velocity errors against the reference velocity
    in the body frame), ``w[14:14 + n]`` the reference body accelerations
    (the frame turning at the measured yaw rate), ``w[20:24]`` the velocity
    ``nu_ref`` of the feedforward: the reference's on the tracked DOF, the
    measured one elsewhere.  The feedforward is the model's force of Eq. (18)
    at ``nu_ref``.
    """
    tracking_errors(q, x, ref, w)
    nact = q[_NACT]
    w[20] = x[4]
    w[21] = x[5]
    w[22] = x[6]
    w[23] = x[7]
    if q[_TRACKED]:
        c = w[W_COS]
        s = w[W_SIN]
        iu = q[_COLUMN]
        iv = q[_COLUMN + 1]
        ex = w[0]
        ey = w[1]
        dx = ref[4]
        dy = ref[5]
        w[8 + iu] = c * ex + s * ey
        w[8 + iv] = -s * ex + c * ey
        w[20] = c * dx + s * dy
        w[21] = -s * dx + c * dy
        w[8 + nact + iu] = x[4] - w[20]
        w[8 + nact + iv] = x[5] - w[21]
        px = ref[8]
        py = ref[9]
        w[14 + iu] = c * px + s * py + x[7] * w[21]
        w[14 + iv] = -s * px + c * py - x[7] * w[20]
    for row in range(2, 4):  # depth (w) and heading (r): the output is the integral of the velocity
        if q[_TRACKED + row]:
            col = q[_COLUMN + row]
            w[20 + row] = ref[4 + row]
            w[8 + col] = w[row]
            w[8 + nact + col] = x[4 + row] - w[20 + row]
            w[14 + col] = ref[8 + row]
    model_force_kernel(p, 0, q, w[20], w[21], w[22], w[23], w, 14, tau)
    nx = 2 * nact
    for i in range(nact):  # a sum from 0 in order, as Python's sum of floats
        acc = 0.0
        for jj in range(nx):
            acc = acc + p[_G + i * nx + jj] * w[8 + jj]
        tau[i] = tau[i] - acc


@dataclass(frozen=True)
class LQR(ControllerConfig):
    """Linear-quadratic regulator on the linearisation about the reference's trim.

    See the module notes of :mod:`auvsim.control.lqr` for the design.  The
    cost is ``integral(x^T Q x + dtau^T R dtau) dt`` with ``x = [e; eps]``;
    Bryson's rule sets a weight to 1 / (largest acceptable value)^2.

    Attributes
    ----------
    q_position : float
        Weight on the position errors (horizontal in the body frame, and depth)
        [1/m^2], > 0; default 1.
    q_heading : float
        Weight on the heading error (yaw actuated) [1/rad^2], > 0; default 1.
    q_velocity : float
        Weight on the surge, sway and heave velocity errors [s^2/m^2], >= 0; default 1.
    q_yaw_rate : float
        Weight on the yaw-rate error [s^2/rad^2], >= 0; default 1.
    r_force : float
        Weight on the surge, sway and heave forces [1/N^2], > 0; default 1e-3
        (about 1 rad/s of closed-loop bandwidth on the vu2023 vehicles,
        like the computed-torque defaults).
    r_moment : float
        Weight on the yaw moment [1/(N m)^2], > 0; default 1e-2.
    """

    name: ClassVar[str] = "lqr"
    q_position: float = 1.0
    q_heading: float = 1.0
    q_velocity: float = 1.0
    q_yaw_rate: float = 1.0
    r_force: float = 1e-3
    r_moment: float = 1e-2

    def __post_init__(self) -> None:
        for key in _WEIGHTS:
            value = as_float(getattr(self, key), f"controller.{key}", max_abs=MAX_GAIN,
                             **({"nonneg": True} if key in ("q_velocity", "q_yaw_rate") else {"positive": True}))
            object.__setattr__(self, key, value)

    kernel = staticmethod(lqr_law)

    def kernel_inputs(self, ctx: ControlContext) -> LawInputs:
        """The model and the gain matrix of the design about the context's trajectory (:data:`PARAMS`)."""
        return self._inputs(ctx, lqr_design(ctx.vehicle, ctx.actuated, ctx.trajectory, self))

    def _inputs(self, ctx: ControlContext, design: "LQRDesign") -> LawInputs:
        floats, ints = pack_model(ctx.partition, tracked_outputs(ctx.actuated, self.name))
        gain = design.K.ravel().tolist()
        return LawInputs((*floats, *gain, *[0.0] * (18 - len(gain))), tuple(ints), 0)

    def build(self, ctx: ControlContext) -> KernelLaw:
        """The law of :func:`lqr_law`, carrying its design as ``law.design``."""
        design = lqr_design(ctx.vehicle, ctx.actuated, ctx.trajectory, self)
        law = KernelLaw(lqr_law, self._inputs(ctx, design), len(ctx.actuated), self.name)
        law.design = design
        return law
