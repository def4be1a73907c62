"""Consistency report for a 6-DOF vehicle (``auvsim check remus100``).

The properties the 6-DOF model of :mod:`auvsim.vehicles.model6` relies on, each measured:
``M = M_RB + M_A`` symmetric and positive definite; ``C(nu)`` skew-symmetric over the velocity
envelope; each damping coefficient dissipative, and the power of all hydrodynamic forces (lift
and cross terms included) over the envelope; static stability (centre of gravity below the centre
of buoyancy); net buoyancy; and the open-loop eigenvalues at rest and at a cruise speed.  The report
is the same :class:`~auvsim.analysis.check.CheckReport` as for a 4-DOF vehicle.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np

from auvsim.analysis.check import CheckReport, Finding
from auvsim.core.config import as_float, check_keys
from auvsim.core.errors import ConfigError
from auvsim.vehicles.body6 import DOF6, Vehicle6, load_vehicle6, parse_coefficient
from auvsim.vehicles.model6 import M_A, M_RB, Model6, coriolis, hydrodynamic_forces, model6, restoring_forces, rhs6

__all__ = ["check_vehicle6", "DEFAULT_ENVELOPE6", "NET_BUOYANCY_SHARE"]

#: Envelope of the damping and skew-symmetry checks: surge 0..u [m/s] (a torpedo's lift terms hold
#: going forward), |v|, |w| [m/s] and |p|, |q|, |r| [rad/s].
DEFAULT_ENVELOPE6 = MappingProxyType({"u": 2.0, "v": 1.0, "w": 1.0, "p": 1.0, "q": 1.0, "r": 1.0})
#: Net buoyancy |B - W| / W above which the report says so (a few per cent is a design margin).
NET_BUOYANCY_SHARE = 0.05
#: Random velocity samples (fixed seed) besides the envelope's corners and axes.
_N_SAMPLES = 2000
_SEED = 20011
_SYM_RTOL = 1e-12


def _g(x: float) -> str:
    return f"{x:.4g}"


def _c(z: complex) -> str:
    return _g(z.real) if z.imag == 0 else f"{_g(z.real)}{'+' if z.imag > 0 else '-'}{_g(abs(z.imag))}j"


def _samples(envelope: Mapping[str, float]) -> np.ndarray:
    """Velocities inside the envelope: its corners, its half-axes and random points (fixed seed)."""
    hi = np.array([envelope[d] for d in DOF6])
    lo = np.where(np.arange(6) == 0, 0.0, -hi)
    corners = np.array(list(itertools.product(*zip(lo, hi))))
    axes = np.vstack([np.diag(hi), np.diag(lo)])
    random = lo + (hi - lo) * np.random.default_rng(_SEED).random((_N_SAMPLES, 6))
    return np.vstack([corners, axes, random])


def _check_mass(v: Vehicle6) -> tuple[list[Finding], np.ndarray]:
    M = M_RB(v) + M_A(v)
    asym = float(np.abs(M - M.T).max())
    scale = float(np.abs(M).max())
    out = [Finding("M_symmetric", "ok" if asym <= _SYM_RTOL * scale else "warning",
                   f"M = M_RB + M_A is {'symmetric' if asym <= _SYM_RTOL * scale else 'not symmetric'}: "
                   f"max |M - M^T| = {_g(asym)}", {"max_asymmetry": asym})]
    lam = np.linalg.eigvalsh(0.5 * (M + M.T))
    out.append(Finding("M_positive_definite", "ok" if lam.min() > 0 else "warning",
                       f"M is {'positive definite' if lam.min() > 0 else 'not positive definite'}: eigenvalues "
                       f"{', '.join(_g(x) for x in lam)}", {"eigenvalues": lam}))
    return out, M


def _check_coriolis(M: np.ndarray, samples: np.ndarray) -> Finding:
    worst = max(float(np.abs(C + C.T).max()) for C in (coriolis(M, nu) for nu in samples))
    ok = worst <= _SYM_RTOL * max(1.0, float(np.abs(M).max()))
    # The Kirchhoff form is skew-symmetric for any M by construction: this checks the implementation.
    return Finding("C_skew_symmetric", "ok" if ok else "warning",
                   f"C(nu) is {'skew-symmetric' if ok else 'not skew-symmetric'} over {len(samples)} velocities "
                   f"of the envelope (it is by construction, for any M): max |C + C^T| = {_g(worst)}",
                   {"max_symmetric_part": worst})


def _check_damping(v: Vehicle6, model: Model6 | None, samples: np.ndarray) -> list[Finding]:
    """Pure damping terms (a row's own velocity only) must be negative; the power of all terms is reported."""
    bad = []
    for name, value in v.hydrodynamics.items():
        row, factors = parse_coefficient(name)
        if len(factors) == 1 and factors[0][0] == row and value > 0:
            bad.append(f"{name} = {_g(value)}")
    out = [Finding("D_terms_dissipative", "warning" if bad else "ok",
                   ("damping coefficients that feed energy in (positive in SNAME signs): " + ", ".join(bad)) if bad
                   else "every damping coefficient of a row's own velocity (X_u, Y_vv, N_rr, ...) is negative",
                   {"positive": bad})]
    terms = model.terms if model is not None else ()
    if not terms:
        return out
    power = np.array([float(nu @ hydrodynamic_forces(terms, nu)) for nu in samples])
    k = int(np.argmax(power))
    share = float(np.mean(power > 1e-12))
    if share == 0.0:
        out.append(Finding("D_power", "ok", f"the hydrodynamic forces dissipate energy at all {len(samples)} sampled "
                           "velocities of the envelope", {"max_power": float(power.max()), "share_positive": 0.0}))
    else:
        at = ", ".join(f"{d} = {_g(x)}" for d, x in zip(DOF6, samples[k]))
        out.append(Finding("D_power", "info", f"the lift and cross terms put energy in at {100 * share:.3g} % of the "
                           f"sampled velocities; most, {_g(power[k])} W, at {at}",
                           {"max_power": float(power[k]), "at": samples[k], "share_positive": share}))
    return out


def _model_or_none(v: Vehicle6) -> Model6 | None:
    """The model of ``v``, or None when its M is not symmetric positive definite (reported by _check_mass)."""
    try:
        return model6(v)
    except ConfigError:
        return None


def _check_hydrostatics(v: Vehicle6) -> list[Finding]:
    (xg, yg, zg), (xb, yb, zb) = v.r_g, v.r_b
    bg = zg - zb
    righting = zg * v.W - zb * v.B  # the restoring moment per radian of small roll or pitch (g of model6)
    values = {"BG": bg, "righting_moment": righting}
    if v.W == 0 and v.B == 0:
        stab = Finding("static_stability", "info", "no weight or buoyancy given: no restoring moment", values)
    elif righting > 0:
        stab = Finding("static_stability", "ok", f"righting moment {_g(righting)} N m per rad of small roll or pitch "
                       f"(the centre of gravity {_g(bg)} m below the centre of buoyancy)", values)
    else:
        stab = Finding("static_stability", "warning", f"no righting moment in roll and pitch: z_g W - z_b B = "
                       f"{_g(righting)} N m (the centre of gravity {_g(bg)} m below the centre of buoyancy)", values)
    net = v.B - v.W
    share = abs(net) / v.W if v.W > 0 else math.inf
    kind = "positively" if net > 0 else "negatively" if net < 0 else "neutrally"
    buoy = Finding("net_buoyancy", "ok" if share <= NET_BUOYANCY_SHARE else "info",
                   f"{kind} buoyant: B - W = {_g(net)} N ({100 * share:.3g} % of W)"
                   + ("" if share <= NET_BUOYANCY_SHARE else f", more than {100 * NET_BUOYANCY_SHARE:g} %"),
                   {"net_buoyancy": net, "share": share if math.isfinite(share) else None})
    trim = [] if (xg, yg) == (xb, yb) else [Finding(
        "trim", "info", f"the centres are not on one vertical (x_g - x_b = {_g(xg - xb)} m, y_g - y_b = {_g(yg - yb)} m): "
        "the vehicle trims in pitch or roll at rest", {"dx": xg - xb, "dy": yg - yb})]
    return [stab, buoy, *trim]


def _jacobian(model: Model6, x0: np.ndarray, tau0: np.ndarray) -> np.ndarray:
    h = 1e-8  # the quadratic terms' x|x| has slope h at 0 by central differences: keep that below 1e-8
    return np.array([(rhs6(0.0, x0 + e, tau0, model) - rhs6(0.0, x0 - e, tau0, model)) / (2 * h)
                     for e in np.eye(12) * h]).T


def _open_loop(model: Model6, code: str, u0: float) -> Finding:
    """Eigenvalues of the linearisation about a straight level run at ``u0`` held by the trim force."""
    nu0 = np.array([u0, 0, 0, 0, 0, 0], dtype=float)
    tau0 = coriolis(model.M, nu0) @ nu0 - hydrodynamic_forces(model.terms, nu0) + restoring_forces(model.vehicle, 0, 0)
    x0 = np.r_[np.zeros(6), nu0]
    A = _jacobian(model, x0, tau0)
    keep = [3, 4, 6, 7, 8, 9, 10, 11]  # phi, theta and the velocities: x, y, z, psi are kinematic zeros
    lam = np.linalg.eigvals(A[np.ix_(keep, keep)]).astype(complex)
    # real parts at the level of the differences' error (1e-8) are zero: at rest the damping is quadratic
    lam.real[np.abs(lam.real) < 1e-6 * max(1.0, np.abs(lam).max())] = 0.0
    lam = lam[np.lexsort((lam.imag, lam.real))]
    unstable = lam[lam.real > 0]
    where = "at rest" if u0 == 0 else f"at a straight level run u = {_g(u0)} m/s"
    listed = ", ".join(_c(z) for z in lam)
    values = {"surge_speed": u0, "trim_force": tau0, "eigenvalues": lam, "unstable_eigenvalues": unstable,
              "max_real_part": float(lam.real.max())}
    if unstable.size == 0:
        state = ("marginally stable (eigenvalues on the imaginary axis: no linear damping)"
                 if np.any(lam.real == 0) else "stable")
        return Finding(code, "ok", f"open-loop linearisation {where} is {state}: eigenvalues {listed} 1/s "
                       "plus 4 kinematic zeros", values)
    return Finding(code, "info", f"open-loop linearisation {where} is unstable: {', '.join(_c(z) for z in unstable)} "
                   f"1/s; all: {listed} 1/s plus 4 kinematic zeros", values)


def check_vehicle6(v: Vehicle6 | str, envelope: Mapping[str, float] | None = None,
                   surge_speed: float = 1.5) -> CheckReport:
    """Measure the properties the 6-DOF model relies on (module docstring).

    Parameters
    ----------
    v : Vehicle6 or str
        A 6-DOF vehicle, or a 6-DOF preset name / file path.
    envelope : mapping, optional
        Max speeds by DOF name; missing keys keep :data:`DEFAULT_ENVELOPE6`.
    surge_speed : float
        Cruise speed of the second linearisation [m/s] (1.5, REMUS 100's cruise, by default).

    Returns
    -------
    CheckReport
        Findings ``M_symmetric``, ``M_positive_definite``, ``C_skew_symmetric``,
        ``D_terms_dissipative``, ``D_power``, ``static_stability``, ``net_buoyancy``, (``trim``),
        ``open_loop_rest``, ``open_loop_cruise``.
    """
    vehicle = v if isinstance(v, Vehicle6) else load_vehicle6(v)
    env = dict(DEFAULT_ENVELOPE6)
    if envelope is not None:
        check_keys(envelope, DOF6, "envelope")
        env.update({d: as_float(s, f"envelope.{d}", positive=True, max_abs=1e3) for d, s in envelope.items()})
    u0 = as_float(surge_speed, "surge_speed", nonneg=True, max_abs=1e3)
    samples = _samples(env)
    findings, M = _check_mass(vehicle)
    findings.append(_check_coriolis(M, samples))
    model = _model_or_none(vehicle)
    findings += _check_damping(vehicle, model, samples)
    findings += _check_hydrostatics(vehicle)
    if model is not None:
        findings += [_open_loop(model, "open_loop_rest", 0.0), _open_loop(model, "open_loop_cruise", u0)]
    return CheckReport(vehicle=vehicle.name, actuated=(), envelope=env, surge_speed=u0, findings=tuple(findings))
