"""Fossen's 6-DOF model of a marine craft (Fossen 2011, *Handbook of Marine Craft Hydrodynamics and
Motion Control*, ch. 2-8; Prestero 2001, ch. 3).

State ``x = [eta, nu]`` (:data:`STATE6_NAMES`): ``eta = [x, y, z, phi, theta, psi]`` (earth-fixed
NED position [m] and zyx Euler angles [rad]) and ``nu = [u, v, w, p, q, r]`` (body linear [m/s]
and angular [rad/s] velocity).  With a current of constant earth-fixed velocity ``V_c`` the
relative velocity is ``nu_r = nu - [R(Theta)^T V_c, 0, 0, 0]`` and

    ``M nu_r_dot + C(nu_r) nu_r - F_h(nu_r) + g(eta) = tau``,   ``eta_dot = J(eta) nu``,

where

- ``M = M_RB + M_A``, the rigid-body inertia about the origin (Fossen Sec. 3.3) plus the added
  mass, symmetric;
- ``C(nu) = C_of(M, nu)`` in the skew-symmetric form of Kirchhoff's equations (Fossen Sec. 3.3 and
  6.3), ``C_of(M, nu) nu = [nu2 x p1, nu2 x p2 + nu1 x p1]`` with the momenta
  ``p1 = M11 nu1 + M12 nu2``, ``p2 = M21 nu1 + M22 nu2``;  it covers the rigid body and the
  added mass at once (C is linear in M), so no added-mass Coriolis coefficient is entered;
- ``F_h(nu_r) = sum of coefficient * monomial`` (``-D(nu_r) nu_r`` with the lift terms);
- ``g(eta)`` the restoring forces of weight ``W`` at ``r_g`` and buoyancy ``B`` at ``r_b``
  (Fossen Sec. 4.1).

The zyx Euler angles are singular at ``theta = +-90 deg``: :func:`J` refuses a pitch beyond
:data:`MAX_PITCH`.  Every function here is pure: it reads its arguments and returns new arrays.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from auvsim.core.config import as_array
from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim.vehicles.body6 import DOF6, Vehicle6, _added_mass_entry, parse_coefficient

__all__ = [
    "ETA6_NAMES",
    "NU6_NAMES",
    "STATE6_NAMES",
    "STATE6_INDEX",
    "N_STATES6",
    "MAX_PITCH",
    "Model6",
    "model6",
    "skew",
    "M_RB",
    "M_A",
    "coriolis",
    "hydrodynamic_forces",
    "restoring_forces",
    "J",
    "rhs6",
    "kinetic_energy",
    "potential_energy",
]

#: Earth-fixed pose, body velocity and the full 12-state layout.
ETA6_NAMES: tuple[str, ...] = ("x", "y", "z", "phi", "theta", "psi")
NU6_NAMES: tuple[str, ...] = DOF6
STATE6_NAMES: tuple[str, ...] = ETA6_NAMES + NU6_NAMES
STATE6_INDEX = {name: i for i, name in enumerate(STATE6_NAMES)}
N_STATES6 = len(STATE6_NAMES)
#: Largest pitch |theta| [rad] the zyx Euler angles are used at (89 deg; 1/cos(theta) is then 57).
MAX_PITCH = math.radians(89.0)


def skew(a) -> np.ndarray:
    """The skew-symmetric matrix ``S(a)`` with ``S(a) b = a x b``."""
    a1, a2, a3 = a
    return np.array([[0.0, -a3, a2], [a3, 0.0, -a1], [-a2, a1, 0.0]])


def M_RB(v: Vehicle6) -> np.ndarray:
    """Rigid-body inertia matrix about the body origin (Fossen Sec. 3.3) [kg, kg m, kg m^2]."""
    S = skew(v.r_g)
    out = np.zeros((6, 6))
    out[:3, :3] = v.m * np.eye(3)
    out[:3, 3:] = -v.m * S
    out[3:, :3] = v.m * S
    out[3:, 3:] = np.array(v.inertia)
    return out


def M_A(v: Vehicle6) -> np.ndarray:
    """Added-mass matrix, ``M_A[i, j] = -<row i>_<velocity j>dot`` (SNAME signs) [kg, kg m, kg m^2]."""
    out = np.zeros((6, 6))
    for name, value in v.added_mass.items():
        i, j = _added_mass_entry(name)
        out[i, j] = -value
    return out


def coriolis(M: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """``C(nu)`` of a symmetric inertia ``M`` in the Kirchhoff form (Fossen Sec. 3.3), skew-symmetric.

    Parameters
    ----------
    M : ndarray, shape (6, 6)
        Symmetric inertia (``M_RB``, ``M_A`` or their sum).
    nu : ndarray, shape (6,)
        Body velocity ``[u, v, w, p, q, r]``.
    """
    p1 = M[:3, :3] @ nu[:3] + M[:3, 3:] @ nu[3:]
    p2 = M[3:, :3] @ nu[:3] + M[3:, 3:] @ nu[3:]
    out = np.zeros((6, 6))
    out[:3, 3:] = -skew(p1)
    out[3:, :3] = -skew(p1)
    out[3:, 3:] = -skew(p2)
    return out


class _Term(NamedTuple):
    row: int
    factors: tuple[tuple[int, int], ...]
    value: float


def _terms(v: Vehicle6) -> tuple[_Term, ...]:
    return tuple(_Term(*parse_coefficient(name), value) for name, value in v.hydrodynamics.items())


def hydrodynamic_forces(terms, nu_r: np.ndarray) -> np.ndarray:
    """``F_h(nu_r)``: the sum of every coefficient times its monomial in ``nu_r`` [N, N m]."""
    out = np.zeros(6)
    for row, factors, value in terms:
        term = value
        for k, power in factors:
            x = nu_r[k]
            term *= x if power == 1 else x * abs(x) if power == 2 else x * x
        out[row] += term
    return out


def restoring_forces(v: Vehicle6, phi: float, theta: float) -> np.ndarray:
    """``g(eta)`` of weight ``W`` at ``r_g`` and buoyancy ``B`` at ``r_b`` (Fossen Sec. 4.1) [N, N m]."""
    W, B = v.W, v.B
    (xg, yg, zg), (xb, yb, zb) = v.r_g, v.r_b
    sphi, cphi, sth, cth = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
    return np.array([
        (W - B) * sth,
        -(W - B) * cth * sphi,
        -(W - B) * cth * cphi,
        -(yg * W - yb * B) * cth * cphi + (zg * W - zb * B) * cth * sphi,
        (zg * W - zb * B) * sth + (xg * W - xb * B) * cth * cphi,
        -(xg * W - xb * B) * cth * sphi - (yg * W - yb * B) * sth,
    ])


def J(eta: np.ndarray) -> np.ndarray:
    """Kinematics ``eta_dot = J(eta) nu`` with zyx Euler angles (Fossen Sec. 2.2).

    Raises
    ------
    ConfigError
        When ``|theta|`` exceeds :data:`MAX_PITCH`, where the Euler angles become singular.
    """
    phi, theta, psi = eta[3], eta[4], eta[5]
    if not abs(theta) <= MAX_PITCH:
        raise ConfigError(f"pitch theta = {math.degrees(theta):.3f} deg is beyond +-{math.degrees(MAX_PITCH):g} deg, "
                          "where the zyx Euler angles are singular (gimbal lock)", field="theta")
    cphi, sphi, cth, sth, cpsi, spsi = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                        math.cos(psi), math.sin(psi))
    R = np.array([
        [cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth],
        [spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi],
        [-sth, cth * sphi, cth * cphi],
    ])
    T = np.array([[1.0, sphi * sth / cth, cphi * sth / cth], [0.0, cphi, -sphi], [0.0, sphi / cth, cphi / cth]])
    out = np.zeros((6, 6))
    out[:3, :3] = R
    out[3:, 3:] = T
    return out


class Model6(NamedTuple):
    """What :func:`rhs6` needs of a :class:`Vehicle6`, computed once: ``M``, its inverse and the terms."""

    vehicle: Vehicle6
    M: np.ndarray
    M_inv: np.ndarray
    terms: tuple


def model6(v: Vehicle6) -> Model6:
    """The matrices and terms of ``v``; refuses a total inertia ``M`` that is not symmetric positive definite."""
    if not isinstance(v, Vehicle6):
        raise ConfigTypeError(f"vehicle must be a Vehicle6 (auvsim.load_vehicle6), got {type(v).__name__}",
                              field="vehicle")
    M = M_RB(v) + M_A(v)
    if not np.allclose(M, M.T, rtol=0.0, atol=1e-12 * max(1.0, np.abs(M).max())):
        i, j = np.unravel_index(np.argmax(np.abs(M - M.T)), M.shape)
        raise ConfigError(f"vehicle '{v.name}': M = M_RB + M_A is not symmetric: M[{i}][{j}] = {M[i, j]:g} but "
                          f"M[{j}][{i}] = {M[j, i]:g}; check the added-mass derivatives", field="added_mass")
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise ConfigError(f"vehicle '{v.name}': M = M_RB + M_A is not positive definite (eigenvalues "
                          f"{np.round(np.linalg.eigvalsh(M), 6).tolist()})", field="added_mass") from None
    return Model6(v, M, np.linalg.inv(M), _terms(v))


def rhs6(t: float, x, tau, model: Model6, current=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Right-hand side ``x_dot`` of the 6-DOF model (module docstring); pure.

    Parameters
    ----------
    t : float
        Time [s] (the model is autonomous; kept for the ``rhs(t, x, u, params)`` form).
    x : array_like, shape (12,)
        ``[eta, nu]``.
    tau : array_like, shape (6,)
        Control and environmental forces and moments on the body [N, N m].
    model : Model6
        From :func:`model6`.
    current : array_like, shape (3,)
        Constant earth-fixed (NED) current velocity ``V_c`` [m/s].
    """
    if not isinstance(model, Model6):
        raise ConfigTypeError(f"model must be a Model6 (auvsim.model6(vehicle)), got {type(model).__name__}",
                              field="model")
    x = as_array(x, "x", (12,), finite=False)
    tau = as_array(tau, "tau", (6,), finite=False)
    V_c = as_array(current, "current", (3,))
    eta, nu = x[:6], x[6:]
    Jm = J(eta)
    nu_c = np.concatenate([Jm[:3, :3].T @ V_c, np.zeros(3)])
    nu_r = nu - nu_c
    force = (tau - coriolis(model.M, nu_r) @ nu_r + hydrodynamic_forces(model.terms, nu_r)
             - restoring_forces(model.vehicle, eta[3], eta[4]))
    nu_r_dot = model.M_inv @ force
    # d/dt (R^T V_c) = -S(omega) R^T V_c for a constant V_c
    nu_c_dot = np.concatenate([-np.cross(nu[3:], nu_c[:3]), np.zeros(3)])
    return np.concatenate([Jm @ nu, nu_r_dot + nu_c_dot])


def kinetic_energy(model: Model6, nu) -> float:
    """``nu' M nu / 2`` [J]: conserved without damping, restoring and forces."""
    nu = np.asarray(nu, dtype=float)
    return 0.5 * float(nu @ model.M @ nu)


def potential_energy(v: Vehicle6, eta) -> float:
    """Potential of ``g(eta)`` [J]: ``-(W - B) z`` plus the righting energy of the two centres.

    ``g = dV/d eta`` in the sense ``J(eta)^T dV/d eta = g(eta)``: with ``z`` down, weight lowers the
    potential as the body sinks, and the moment of ``W r_g - B r_b`` lowers it as that vector turns
    toward ``+z`` of the earth.
    """
    z, phi, theta = eta[2], eta[3], eta[4]
    wr = np.asarray(v.r_g) * v.W - np.asarray(v.r_b) * v.B
    # third row of R(Theta): the earth-fixed down component of a body vector
    down = np.array([-math.sin(theta), math.cos(theta) * math.sin(phi), math.cos(theta) * math.cos(phi)])
    return -(v.W - v.B) * z - float(down @ wr)
