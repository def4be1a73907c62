"""4-DOF views of a 6-DOF vehicle: plain truncation (``p = q = phi = theta = 0``) and the paper's rates.

Holding roll and pitch at zero and dropping the roll and pitch equations (the constraint takes their
moments) leaves the surge, sway, heave and yaw rows of the 6-DOF model on ``nu = [u, v, w, r]``.
Written out, those rows are exactly the paper's 4-DOF model of Eq. (10)-(14) (``docs/six_dof.md``):
the Kirchhoff form of ``C`` restricted to ``p = q = 0`` is the paper's ``C(nu)`` of Eq. (13), the
rows and columns (u, v, w, r) of ``M_RB + M_A`` are its ``M`` of Eq. (12), and its damping of
Eq. (14) is the coefficients ``X_u, X_uu, Y_v, Y_vv, Z_w, Z_ww, N_r, N_rr`` with ``Z_0`` as
``Z_uu``.  The paper's model has no restoring force, so the truncation equals it for a neutrally
buoyant vehicle.

:class:`Truncation` runs the truncated model of any 6-DOF vehicle (lift and cross terms included);
:func:`to_vehicle4` gives the 4-DOF :class:`~auvsim.vehicles.parameters.Vehicle` that the rest of
auvsim uses, when the 4-DOF format can hold every term that survives; :func:`vehicle6_from_vehicle4`
describes a 4-DOF vehicle as a 6-DOF one, given its roll and pitch inertias.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from auvsim.core.config import as_array, as_float
from auvsim.core.errors import ConfigError, ConfigTypeError, SingularMatrixError
from auvsim.vehicles.body6 import Vehicle6, _added_mass_entry, parse_coefficient
from auvsim.vehicles.model6 import M_A, M_RB, coriolis, hydrodynamic_forces
from auvsim.vehicles.parameters import Vehicle, as_vehicle
from auvsim.vehicles.partition import COND_LIMIT
from auvsim.vehicles.rigid_body import roll_pitch_coefficients, roll_pitch_rates

__all__ = ["Truncation", "PaperReduction", "to_vehicle4", "vehicle6_from_vehicle4", "TRUNCATED_DOF",
           "STANDARD_GRAVITY", "RATES_RCOND", "RATES_RCOND_MIN"]

#: Indices of ``u, v, w, r`` in the 6-DOF velocity (and of ``x, y, z, psi`` in the 6-DOF pose).
TRUNCATED_DOF = (0, 1, 2, 5)
#: Relative determinant of Eq. (7) below which :meth:`PaperReduction.rates` calls the rates undefined.
RATES_RCOND = 1e-6
#: Smallest ``rcond`` accepted: below it roll_pitch_rates itself refuses the system (1 / COND_LIMIT).
RATES_RCOND_MIN = 1.0 / COND_LIMIT
#: Acceleration of gravity [m/s^2] for the weight of a 4-DOF vehicle described in 6 DOF.
STANDARD_GRAVITY = 9.80665
#: 4-DOF damping parameter (paper signs) of each 6-DOF coefficient (SNAME signs) it corresponds to.
_DAMPING_OF = {"X_u": "X_u", "X_uu": "X_uu", "Y_v": "Y_v", "Y_vv": "Y_vv", "Z_w": "Z_w", "Z_ww": "Z_ww",
               "Z_uu": "Z_0", "N_r": "N_r", "N_rr": "N_rr"}
_ADDED_4 = ("X_udot", "X_wdot", "Y_vdot", "Y_rdot", "Z_udot", "Z_wdot", "N_vdot", "N_rdot")


def _survives(row: int, factors) -> bool:
    """A term that the truncation keeps: a surge, sway, heave or yaw row and no p or q in its monomial."""
    return row in TRUNCATED_DOF and all(k in TRUNCATED_DOF for k, _ in factors)


@dataclass(frozen=True, eq=False)
class Truncation:
    """The truncated 4-DOF model of a 6-DOF vehicle, ``x = [x, y, z, psi, u, v, w, r]``.

    Its ``M`` is rows and columns (u, v, w, r) of ``M_RB + M_A`` (not required to be symmetric, so that
    the paper's printed numbers can be run); it must be invertible.
    """

    vehicle: Vehicle6
    M: np.ndarray = field(init=False, repr=False)
    M_inv: np.ndarray = field(init=False, repr=False)
    terms: tuple = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.vehicle, Vehicle6):
            raise ConfigTypeError(f"vehicle must be a Vehicle6, got {type(self.vehicle).__name__}", field="vehicle")
        M6 = M_RB(self.vehicle) + M_A(self.vehicle)
        M = M6[np.ix_(TRUNCATED_DOF, TRUNCATED_DOF)]
        try:
            M_inv = np.linalg.inv(M)
        except np.linalg.LinAlgError:
            raise SingularMatrixError(f"the truncated mass matrix of vehicle {self.vehicle.name!r} is singular") from None
        terms = tuple((row, factors, value) for name, value in self.vehicle.hydrodynamics.items()
                      for row, factors in [parse_coefficient(name)] if _survives(row, factors))
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "M_inv", M_inv)
        object.__setattr__(self, "terms", terms)
        object.__setattr__(self, "_M6", M6)

    def rhs(self, t: float, x, tau, current=(0.0, 0.0, 0.0)) -> np.ndarray:
        """``x_dot`` of the truncated model; ``tau = [X, Y, Z, N]``, ``current`` earth-fixed [m/s]; pure."""
        x = as_array(x, "x", (8,), finite=False)
        tau = as_array(tau, "tau", (4,), finite=False)
        V_c = as_array(current, "current", (3,))
        psi, nu4 = x[3], x[4:]
        c, s = np.cos(psi), np.sin(psi)
        nu_c = np.array([c * V_c[0] + s * V_c[1], -s * V_c[0] + c * V_c[1], V_c[2], 0.0])
        nu_r = nu4 - nu_c
        nu6 = np.zeros(6)
        nu6[list(TRUNCATED_DOF)] = nu_r
        rows = list(TRUNCATED_DOF)
        W, B = self.vehicle.W, self.vehicle.B
        force = (tau - (coriolis(self._M6, nu6) @ nu6)[rows] + hydrodynamic_forces(self.terms, nu6)[rows]
                 - np.array([0.0, 0.0, -(W - B), 0.0]))
        r = nu4[3]
        nu_c_dot = np.array([r * nu_c[1], -r * nu_c[0], 0.0, 0.0])
        eta_dot = np.array([c * nu4[0] - s * nu4[1], s * nu4[0] + c * nu4[1], nu4[2], r])
        return np.concatenate([eta_dot, self.M_inv @ force + nu_c_dot])


@dataclass(frozen=True, eq=False)
class PaperReduction:
    """The paper's reduction: the truncated model, with roll and pitch rates ``p, q`` from Eq. (5)-(8).

    The paper's 4-DOF equations (10)-(14) carry no ``p`` or ``q``; it derives the constant rates that
    make the rigid-body roll and pitch moments of Eq. (2) vanish (with ``p_dot = q_dot = 0``) from the
    velocities and accelerations.  So its dynamics are the truncation's (:meth:`rhs`), and
    :meth:`rates` gives the rates it implies.  Feeding them back into the surge, sway, heave and yaw
    rows does not settle for REMUS 100 (the rates then grow without bound), which is why they are a
    by-product here, as in the paper.  Where Eq. (7) is singular (at rest; for a body with
    ``Iyy = Izz`` and its centre of gravity on the vertical through the origin, whenever ``w = 0``) the
    rates are undefined and :meth:`rates` returns NaN; so it does where Eq. (7) is nearly singular.
    """

    vehicle: Vehicle6
    truncation: Truncation = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "truncation", Truncation(self.vehicle))
        v = self.vehicle
        zero = dict.fromkeys(_ADDED_4 + tuple(_DAMPING_OF.values()), 0.0)
        object.__setattr__(self, "_rigid", Vehicle(m=v.m, xg=v.r_g[0], yg=v.r_g[1], zg=v.r_g[2], Iz=v.Izz,
                                                   Ixx=v.Ixx, Iyy=v.Iyy, name=v.name, **zero))

    def rhs(self, t: float, x, tau, current=(0.0, 0.0, 0.0)) -> np.ndarray:
        """The truncation's ``x_dot`` (the paper's Eq. 10-14 have no ``p`` or ``q``)."""
        return self.truncation.rhs(t, x, tau, current)

    def rates(self, t: float, x, tau, current=(0.0, 0.0, 0.0), rcond: float = RATES_RCOND) -> tuple[float, float]:
        """``(p, q)`` [rad/s] of Eq. (7) at this state and force.

        NaN where Eq. (7) is singular or nearly so: where its determinant ``t1 h2 - h1 t2`` is below
        ``rcond`` times the square of its largest coefficient, round-off decides the rates.
        """
        rcond = as_float(rcond, "rcond", positive=True)
        if rcond < RATES_RCOND_MIN:
            raise ConfigError(f"rcond must be at least {RATES_RCOND_MIN:g}, the threshold of Eq. (7)'s own "
                              f"singularity check, got {rcond:g}", field="rcond")
        x = np.asarray(x, dtype=float)
        nu_dot = self.truncation.rhs(t, x, tau, current)[4:]
        t1, h1, _, t2, h2, _ = roll_pitch_coefficients(self._rigid, x[4:], nu_dot)
        scale = max(abs(t1), abs(h1), abs(t2), abs(h2))
        if scale == 0.0 or abs(t1 * h2 - h1 * t2) <= rcond * scale * scale:
            return math.nan, math.nan
        return roll_pitch_rates(self._rigid, x[4:], nu_dot)


def to_vehicle4(v: Vehicle6, name: str | None = None) -> Vehicle:
    """The 4-DOF :class:`Vehicle` (paper signs) of the truncation of ``v``.

    Raises
    ------
    ConfigError
        When a term that survives the truncation has no place in the 4-DOF format (``Y_uv``,
        ``N_ur``, an added-mass entry such as ``X_vdot``), naming them, or when ``v`` is not
        neutrally buoyant (the 4-DOF model has no restoring force).
    """
    if not isinstance(v, Vehicle6):
        raise ConfigTypeError(f"vehicle must be a Vehicle6, got {type(v).__name__}", field="vehicle")
    for section, table, known in (("hydrodynamics", v.hydrodynamics, _DAMPING_OF), ("added_mass", v.added_mass, _ADDED_4)):
        entry = parse_coefficient if section == "hydrodynamics" else _added_mass_entry
        missing = [n for n in table if n not in known and (
            _survives(*entry(n)) if section == "hydrodynamics" else all(k in TRUNCATED_DOF for k in entry(n)))]
        if missing:
            raise ConfigError(f"vehicle '{v.name}': the 4-DOF vehicle format has no {', '.join(missing)}; the "
                              "truncated model keeps them (auvsim.vehicles.reduction6.Truncation)", field=section)
    if v.W != v.B:
        raise ConfigError(f"vehicle '{v.name}' is not neutrally buoyant (B - W = {v.B - v.W:g} N): the 4-DOF model "
                          "has no restoring force to carry it", field="B")
    (xg, yg, zg), inertia = v.r_g, v.inertia
    damping = {k4: -v.hydrodynamics.get(k6, 0.0) for k6, k4 in _DAMPING_OF.items()}
    added = {k: -v.added_mass.get(k, 0.0) for k in _ADDED_4}
    return Vehicle(m=v.m, xg=xg, yg=yg, zg=zg, Iz=inertia[2][2], Ixx=inertia[0][0], Iyy=inertia[1][1],
                   name=name or v.name, description=v.description, **added, **damping)


def vehicle6_from_vehicle4(v4: Vehicle, W: float | None = None, B: float | None = None,
                           r_b=(0.0, 0.0, 0.0)) -> Vehicle6:
    """A 6-DOF description of a 4-DOF vehicle (which must have ``Ixx`` and ``Iyy``).

    ``W`` and ``B`` default to ``m g`` (neutral, :data:`STANDARD_GRAVITY`); the inertia tensor is
    ``diag(Ixx, Iyy, Iz)``.  :func:`to_vehicle4` of the result gives ``v4`` back.
    """
    v4 = as_vehicle(v4, "vehicle")
    missing = [k for k in ("Ixx", "Iyy") if getattr(v4, k) is None]
    if missing:
        raise ConfigError(f"vehicle '{v4.name}' has no {' and '.join(missing)}: a 6-DOF description needs the roll "
                          "and pitch inertias [kg m^2]", field=missing[0])
    weight = v4.m * STANDARD_GRAVITY if W is None else as_float(W, "W", nonneg=True)
    buoyancy = weight if B is None else as_float(B, "B", nonneg=True)
    hydro = {k6: -getattr(v4, k4) for k6, k4 in _DAMPING_OF.items()}
    added = {k: -getattr(v4, k) for k in _ADDED_4}
    return Vehicle6(m=v4.m, r_g=(v4.xg, v4.yg, v4.zg), r_b=r_b,
                    inertia=((v4.Ixx, 0.0, 0.0), (0.0, v4.Iyy, 0.0), (0.0, 0.0, v4.Iz)),
                    W=weight, B=buoyancy, added_mass=added, hydrodynamics=hydro, name=v4.name,
                    description=v4.description)
