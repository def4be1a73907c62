"""The 4-DOF AUV model of Eq. (10)-(14).

``eta_dot = J(psi) nu`` and ``M nu_dot + C(nu) nu + D(nu) nu = tau`` with
``eta = [x, y, z, psi]`` and ``nu = [u, v, w, r]``.  All functions are pure:
they read a :class:`~auvsim.vehicle.Vehicle` and arrays and return new arrays.

Ocean currents enter through the relative velocity ``nu_r = nu - nu_c``: the
hydrodynamic terms act on ``nu_r`` (``M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r
= tau``), which is exact for an irrotational current that is constant in the
earth frame because the paper's rigid-body Coriolis matrix depends on ``r``
only (Fossen 2011, Property 8.1).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .vehicle import Vehicle

__all__ = [
    "rotation_matrix",
    "mass_matrix",
    "coriolis_matrix",
    "damping_matrix",
    "coriolis_damping_forces",
    "nu_dot",
    "rhs",
    "current_in_body",
    "Plant",
]


def rotation_matrix(psi: float) -> np.ndarray:
    """J(eta) of Eq. (11): body-to-earth transformation, a rotation about z.

    Parameters
    ----------
    psi : float
        Heading [rad].

    Returns
    -------
    ndarray, shape (4, 4)
        ``[[cos, -sin, 0, 0], [sin, cos, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]``.
    """
    c, s = np.cos(psi), np.sin(psi)
    return np.array(
        [[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    )


def mass_matrix(v: Vehicle) -> np.ndarray:
    """M = M_RB + M_A of Eq. (12), 4x4 [kg, kg m, kg m^2], paper convention.

    Rows and columns are (u, v, w, r).  With the paper's numbers this matrix
    is neither symmetric nor positive definite (see ``docs/model.md``).
    """
    m = v.m
    return np.array(
        [
            [m + v.X_udot, 0.0, v.X_wdot, -m * v.yg],
            [0.0, m + v.Y_vdot, 0.0, v.Y_rdot + m * v.xg],
            [v.Z_udot, 0.0, m + v.Z_wdot, 0.0],
            [-m * v.yg, m * v.xg + v.N_vdot, 0.0, v.Iz + v.N_rdot],
        ]
    )


def coriolis_matrix(v: Vehicle, nu) -> np.ndarray:
    """C(nu) of Eq. (13), 4x4: rigid-body plus added-mass Coriolis-centripetal terms.

    With ``a1 = X_udot u + X_wdot w`` and ``a2 = Y_vdot v + Y_rdot r``.  The
    printed text calls it symmetric; the printed matrix is skew-symmetric,
    ``C = -C^T``, for every parameter set, which is what energy conservation
    needs.
    """
    u, vv, w, r = np.asarray(nu, dtype=float)
    m = v.m
    a1 = v.X_udot * u + v.X_wdot * w
    a2 = v.Y_vdot * vv + v.Y_rdot * r
    c14 = -m * v.xg * r - a2
    c24 = -m * v.yg * r + a1
    return np.array(
        [
            [0.0, -m * r, 0.0, c14],
            [m * r, 0.0, 0.0, c24],
            [0.0, 0.0, 0.0, 0.0],
            [-c14, -c24, 0.0, 0.0],
        ]
    )


def damping_matrix(v: Vehicle, nu) -> np.ndarray:
    """D(nu) of Eq. (14), 4x4, paper convention (enters with a plus sign).

    The fourth diagonal is the yaw damping ``N_r + N_rr |r|`` of the MATLAB
    listing; the printed equation's roll term ``K_p + K_p|p| |p|`` is a misprint.
    """
    u, vv, w, r = np.asarray(nu, dtype=float)
    D = np.zeros((4, 4))
    D[0, 0] = v.X_u + v.X_uu * abs(u)
    D[1, 1] = v.Y_v + v.Y_vv * abs(vv)
    D[2, 0] = v.Z_0 * abs(u)
    D[2, 2] = v.Z_w + v.Z_ww * abs(w)
    D[3, 3] = v.N_r + v.N_rr * abs(r)
    return D


def coriolis_damping_forces(v: Vehicle, nu) -> np.ndarray:
    """``(C(nu) + D(nu)) nu`` written out component by component [N, N, N, N m]."""
    u, vv, w, r = np.asarray(nu, dtype=float)
    m = v.m
    a1 = v.X_udot * u + v.X_wdot * w
    a2 = v.Y_vdot * vv + v.Y_rdot * r
    c14 = -m * v.xg * r - a2
    c24 = -m * v.yg * r + a1
    return np.array(
        [
            -m * r * vv + c14 * r + (v.X_u + v.X_uu * abs(u)) * u,
            m * r * u + c24 * r + (v.Y_v + v.Y_vv * abs(vv)) * vv,
            v.Z_0 * abs(u) * u + (v.Z_w + v.Z_ww * abs(w)) * w,
            -c14 * u - c24 * vv + (v.N_r + v.N_rr * abs(r)) * r,
        ]
    )


def nu_dot(v: Vehicle, nu, tau) -> np.ndarray:
    """Body accelerations from ``M nu_dot = tau - (C(nu) + D(nu)) nu`` (Eq. 10).

    Parameters
    ----------
    v : Vehicle
    nu : array_like, shape (4,)
        ``[u, v, w, r]`` [m/s, rad/s].
    tau : array_like, shape (4,)
        Generalised forces ``[X, Y, Z, N]`` [N, N m] on all four DOF.
    """
    tau = np.asarray(tau, dtype=float)
    return np.linalg.solve(mass_matrix(v), tau - coriolis_damping_forces(v, nu))


def current_in_body(psi: float, r: float, Vc, Vc_dot=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame current velocity ``nu_c`` and its time derivative.

    Parameters
    ----------
    psi, r : float
        Heading [rad] and yaw rate [rad/s].
    Vc, Vc_dot : array_like, shape (2,)
        Horizontal earth-frame current velocity [m/s] and its rate [m/s^2].

    Returns
    -------
    nu_c, nu_c_dot : ndarray, shape (4,)
        ``nu_c = [R(psi)^T Vc, 0, 0]``; ``nu_c_dot = r [v_c, -u_c, 0, 0] + [R^T Vc_dot, 0, 0]``.
    """
    c, s = np.cos(psi), np.sin(psi)
    uc = c * Vc[0] + s * Vc[1]
    vc = -s * Vc[0] + c * Vc[1]
    duc = c * Vc_dot[0] + s * Vc_dot[1] + r * vc
    dvc = -s * Vc_dot[0] + c * Vc_dot[1] - r * uc
    return np.array([uc, vc, 0.0, 0.0]), np.array([duc, dvc, 0.0, 0.0])


def rhs(t: float, x, tau, v: Vehicle, Vc=(0.0, 0.0), Vc_dot=(0.0, 0.0)) -> np.ndarray:
    """State derivative of the open-loop plant, ``x_dot = f(t, x, tau)``.

    Parameters
    ----------
    t : float
        Time [s] (the model is time invariant; kept for the solver signature).
    x : array_like, shape (8,)
        ``[x, y, z, psi, u, v, w, r]``.
    tau : array_like, shape (4,)
        Generalised force on every DOF, zero on unactuated rows.
    v : Vehicle
    Vc, Vc_dot : array_like, shape (2,), optional
        Earth-frame horizontal current and its rate.

    Returns
    -------
    ndarray, shape (8,)
        ``[J(psi) nu, nu_r_dot + nu_c_dot]``; ``x`` is not modified.
    """
    return Plant(v).rhs(t, x, tau, Vc, Vc_dot)


@dataclass(frozen=True)
class Plant:
    """The model of one vehicle with its constant mass matrix factorised once.

    ``Plant(v).rhs`` equals :func:`rhs` and is what the simulator calls on
    every stage.
    """

    vehicle: Vehicle
    M: np.ndarray = field(init=False, repr=False)
    M_inv: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        M = mass_matrix(self.vehicle)
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "M_inv", np.linalg.inv(M))

    def rhs(self, t: float, x, tau, Vc=(0.0, 0.0), Vc_dot=(0.0, 0.0)) -> np.ndarray:
        """See :func:`rhs`."""
        x = np.asarray(x, dtype=float)
        psi = x[3]
        nu = x[4:8]
        c, s = np.cos(psi), np.sin(psi)
        if Vc[0] == 0.0 and Vc[1] == 0.0 and Vc_dot[0] == 0.0 and Vc_dot[1] == 0.0:
            nu_r = nu
            nu_c_dot = 0.0
        else:
            nu_c, nu_c_dot = current_in_body(psi, x[7], Vc, Vc_dot)
            nu_r = nu - nu_c
        out = np.empty(8)
        out[0] = c * nu[0] - s * nu[1]
        out[1] = s * nu[0] + c * nu[1]
        out[2] = nu[2]
        out[3] = nu[3]
        out[4:8] = self.M_inv @ (np.asarray(tau, dtype=float) - coriolis_damping_forces(self.vehicle, nu_r))
        out[4:8] += nu_c_dot
        return out
