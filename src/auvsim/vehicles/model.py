"""The 4-DOF AUV model of Eq. (10)-(14).

``eta_dot = J(psi) nu`` and ``M nu_dot + C(nu) nu + D(nu) nu = tau`` with
``eta = [x, y, z, psi]`` and ``nu = [u, v, w, r]``.  All functions are pure:
they read a :class:`~auvsim.vehicles.parameters.Vehicle` and arrays and return new arrays.

Ocean currents enter through the relative velocity ``nu_r = nu - nu_c``: the
hydrodynamic terms act on ``nu_r`` (``M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r
= tau``), which is exact for an irrotational current that is constant in the
earth frame because the paper's rigid-body Coriolis matrix depends on ``r``
only (Fossen 2011, Property 8.1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from collections import namedtuple

from auvsim.core.config import as_array
from auvsim.core.errors import SingularMatrixError
from auvsim.core.kernels import kernel
from auvsim.vehicles.parameters import Vehicle, as_vehicle

__all__ = [
    "rotation_matrix",
    "mass_matrix",
    "coriolis_matrix",
    "damping_matrix",
    "coriolis_damping_forces",
    "coriolis_damping_terms",
    "nu_dot",
    "rhs",
    "current_in_body",
    "current_terms",
    "Plant",
]


def _vector(value, field: str, n: int) -> np.ndarray:
    """Entry-point check of a vector argument: ``n`` real numbers (non-finite ones pass through)."""
    return as_array(value, field, (n,), finite=False)


def _scalar(value, field: str) -> float:
    """Entry-point check of a scalar argument: a real number (non-finite passes through)."""
    return float(as_array(value, field, (), finite=False))


def _solve(M: np.ndarray, b: np.ndarray | None, v: Vehicle) -> np.ndarray:
    """``M^-1 b`` (``M^-1`` when ``b`` is None), or a :class:`SingularMatrixError` naming the vehicle."""
    try:
        return np.linalg.inv(M) if b is None else np.linalg.solve(M, b)
    except np.linalg.LinAlgError:
        raise SingularMatrixError(f"the mass matrix M of vehicle {v.name!r} is singular: the model has no "
                                  "accelerations (check the rigid-body and added-mass parameters)") from None


def _floats(a) -> list[float]:
    """A vector as a list of Python floats (cheap scalar arithmetic in the hot path)."""
    return a.tolist() if isinstance(a, np.ndarray) else [float(b) for b in a]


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
    psi = _scalar(psi, "psi")
    c, s = np.cos(psi), np.sin(psi)
    return np.array(
        [[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    )


def mass_matrix(v: Vehicle) -> np.ndarray:
    """M = M_RB + M_A of Eq. (12), 4x4 [kg, kg m, kg m^2], paper convention.

    Rows and columns are (u, v, w, r).  With the paper's numbers this matrix
    is neither symmetric nor positive definite (see ``docs/model.md``).
    """
    v = as_vehicle(v)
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
    v = as_vehicle(v)
    u, vv, w, r = _vector(nu, "nu", 4)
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
    v = as_vehicle(v)
    u, vv, w, r = _vector(nu, "nu", 4)
    D = np.zeros((4, 4))
    D[0, 0] = v.X_u + v.X_uu * abs(u)
    D[1, 1] = v.Y_v + v.Y_vv * abs(vv)
    D[2, 0] = v.Z_0 * abs(u)
    D[2, 2] = v.Z_w + v.Z_ww * abs(w)
    D[3, 3] = v.N_r + v.N_rr * abs(r)
    return D


def coriolis_damping_forces(v: Vehicle, nu) -> np.ndarray:
    """``(C(nu) + D(nu)) nu`` of Eq. (13)-(14) written out component by component [N, N, N, N m]."""
    u, vv, w, r = _vector(nu, "nu", 4).tolist()
    return np.array(coriolis_damping_terms(as_vehicle(v), u, vv, w, r))


#: The vehicle parameters that :func:`coriolis_damping_terms` reads, in the order of a packed block.
MODEL_KEYS = ("m", "xg", "yg", "X_udot", "X_wdot", "Y_vdot", "Y_rdot", "X_u", "X_uu",
              "Y_v", "Y_vv", "Z_0", "Z_w", "Z_ww", "N_r", "N_rr")
#: Those parameters as a named tuple, which the kernels pass where the reference engine passes a Vehicle.
ModelParams = namedtuple("ModelParams", MODEL_KEYS)


@kernel
def model_params(p, o):
    """The :data:`MODEL_KEYS` packed at ``p[o:o + 16]`` as a :data:`ModelParams`."""
    return ModelParams(p[o], p[o + 1], p[o + 2], p[o + 3], p[o + 4], p[o + 5], p[o + 6], p[o + 7],
                       p[o + 8], p[o + 9], p[o + 10], p[o + 11], p[o + 12], p[o + 13], p[o + 14], p[o + 15])


@kernel
def coriolis_damping_terms(v: Vehicle, u: float, vv: float, w: float, r: float) -> tuple[float, ...]:
    """``(C(nu) + D(nu)) nu`` as a tuple of Python floats (the simulator's hot path).

    Same formula as :func:`coriolis_damping_forces`, without array overhead.
    """
    m = v.m
    a1 = v.X_udot * u + v.X_wdot * w
    a2 = v.Y_vdot * vv + v.Y_rdot * r
    c14 = -m * v.xg * r - a2
    c24 = -m * v.yg * r + a1
    return (
        -m * r * vv + c14 * r + (v.X_u + v.X_uu * abs(u)) * u,
        m * r * u + c24 * r + (v.Y_v + v.Y_vv * abs(vv)) * vv,
        v.Z_0 * abs(u) * u + (v.Z_w + v.Z_ww * abs(w)) * w,
        -c14 * u - c24 * vv + (v.N_r + v.N_rr * abs(r)) * r,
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
    tau = _vector(tau, "tau", 4)
    return _solve(mass_matrix(v), tau - coriolis_damping_forces(v, nu), v)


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
    psi, r = _scalar(psi, "psi"), _scalar(r, "r")
    (Vc_x, Vc_y), (Vc_dot_x, Vc_dot_y) = _vector(Vc, "Vc", 2).tolist(), _vector(Vc_dot, "Vc_dot", 2).tolist()
    uc, vc, duc, dvc = current_terms(np.cos(psi), np.sin(psi), r, Vc_x, Vc_y, Vc_dot_x, Vc_dot_y)
    return np.array([uc, vc, 0.0, 0.0]), np.array([duc, dvc, 0.0, 0.0])


@kernel
def current_terms(c: float, s: float, r: float, Vc_x: float, Vc_y: float, Vc_dot_x: float,
                  Vc_dot_y: float) -> tuple[float, float, float, float]:
    """``(u_c, v_c, u_c', v_c')`` of :func:`current_in_body` from ``c, s = cos psi, sin psi`` (scalars, the hot path).

    Parameters
    ----------
    c, s : float
        Cosine and sine of the heading.
    r : float
        Yaw rate [rad/s].
    Vc_x, Vc_y, Vc_dot_x, Vc_dot_y : float
        Earth-frame current [m/s] and its rate [m/s^2].
    """
    uc = c * Vc_x + s * Vc_y
    vc = -s * Vc_x + c * Vc_y
    return uc, vc, c * Vc_dot_x + s * Vc_dot_y + r * vc, -s * Vc_dot_x + c * Vc_dot_y - r * uc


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

    Raises
    ------
    ConfigError
        For an argument of the wrong type or shape, named (``v``, ``x``, ``tau``...).
    """
    t = _scalar(t, "t")
    x, tau = _vector(x, "x", 8), _vector(tau, "tau", 4)
    Vc, Vc_dot = tuple(_vector(Vc, "Vc", 2).tolist()), tuple(_vector(Vc_dot, "Vc_dot", 2).tolist())
    return Plant(as_vehicle(v)).rhs(t, x, tau, Vc, Vc_dot)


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
        as_vehicle(self.vehicle, "vehicle")
        M = mass_matrix(self.vehicle)
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "M_inv", _solve(M, None, self.vehicle))
        object.__setattr__(self, "_M_inv_rows", tuple(tuple(float(a) for a in row) for row in self.M_inv))

    def rhs(self, t: float, x, tau, Vc=(0.0, 0.0), Vc_dot=(0.0, 0.0)) -> np.ndarray:
        """See :func:`rhs`."""
        _, _, _, psi, u, vv, w, r = _floats(x)
        c, s = math.cos(psi), math.sin(psi)
        ur, vr = u, vv
        duc = dvc = 0.0
        if Vc[0] != 0.0 or Vc[1] != 0.0 or Vc_dot[0] != 0.0 or Vc_dot[1] != 0.0:
            uc, vc, duc, dvc = current_terms(c, s, r, Vc[0], Vc[1], Vc_dot[0], Vc_dot[1])
            ur, vr = u - uc, vv - vc
        f = coriolis_damping_terms(self.vehicle, ur, vr, w, r)
        t0, t1, t2, t3 = _floats(tau)
        g0, g1, g2, g3 = t0 - f[0], t1 - f[1], t2 - f[2], t3 - f[3]
        m0, m1, m2, m3 = self._M_inv_rows
        a0 = m0[0] * g0 + m0[1] * g1 + m0[2] * g2 + m0[3] * g3
        a1 = m1[0] * g0 + m1[1] * g1 + m1[2] * g2 + m1[3] * g3
        a2 = m2[0] * g0 + m2[1] * g1 + m2[2] * g2 + m2[3] * g3
        a3 = m3[0] * g0 + m3[1] * g1 + m3[2] * g2 + m3[3] * g3
        return np.array([c * u - s * vv, s * u + c * vv, w, r, a0 + duc, a1 + dvc, a2, a3])

