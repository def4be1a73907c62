"""Consistency report for a vehicle: the properties that Eq. (12)-(21) rely on.

The paper states ``M = M^T > 0``, ``C(nu)`` skew-symmetric (printed as
"symmetric"), ``D(nu) > 0`` (Eq. 14), and that ``M22`` and ``M_bar`` are
positive definite (Eq. 16, 19).  :func:`check_vehicle` measures each of these
for one vehicle and one actuated split, and adds the open-loop eigenvalues of
the linearised plant at rest and at a steady surge speed.  Every finding is
``"ok"``, ``"info"`` (an unstable open-loop mode: a fact about the dynamics, not
a broken property) or ``"warning"``, and carries the numbers it was judged on.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from auvsim.core.config import as_float, as_vector, check_keys
from auvsim.core.errors import ConfigError, ConfigTypeError, SingularMatrixError
from auvsim.vehicles.linearize import linearize
from auvsim.vehicles.model import coriolis_matrix, damping_matrix, mass_matrix
from auvsim.vehicles.partition import COND_LIMIT, normalize_actuated
from auvsim.simulation.limits import DIVERGENCE_LIMITS
from auvsim.vehicles.state import DOF, DOF_INDEX, NU, STATE_UNITS, TAU_NAMES
from auvsim.vehicles.parameters import Vehicle, load_vehicle

__all__ = ["check_vehicle", "CheckReport", "Finding", "SEVERITIES", "DEFAULT_ENVELOPE"]

#: Allowed severities of a finding, mildest first.
SEVERITIES: tuple[str, ...] = ("ok", "info", "warning")

#: Default velocity envelope for the damping check: max |u|, |v|, |w| [m/s], |r| [rad/s].
DEFAULT_ENVELOPE = MappingProxyType({"u": 2.0, "v": 1.0, "w": 1.0, "r": 1.0})

#: The paper numbers matrix entries by 6-DOF index (m26 is row v, column r).
_PAPER_INDEX = MappingProxyType({"u": "1", "v": "2", "w": "3", "r": "6"})

#: Diagonal damping terms of Eq. (14): name -> (linear coefficient, quadratic coefficient, DOF).
_DAMPING_TERMS = MappingProxyType(
    {
        "d11": ("X_u", "X_uu", "u"),
        "d22": ("Y_v", "Y_vv", "v"),
        "d33": ("Z_w", "Z_ww", "w"),
        "d66": ("N_r", "N_rr", "r"),
    }
)

#: Relative tolerance for "symmetric" and "skew-symmetric".
_SYM_RTOL = 1e-12
#: Number of velocity samples (besides the envelope corners) for the skew-symmetry check.
_N_SAMPLES = 64


def _freeze(value: Any) -> Any:
    """Plain, immutable, JSON-ready values: floats, complex as (re, im), tuples, mappings."""
    if isinstance(value, Mapping):
        return MappingProxyType({str(k): _freeze(v) for k, v in value.items()})
    if isinstance(value, np.ndarray):
        return tuple(_freeze(x) for x in value.tolist())
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(x) for x in value)
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (complex, np.complexfloating)):
        return (float(value.real), float(value.imag))
    if isinstance(value, (float, np.floating)):
        return float(value)
    return value


def _thaw(value: Any) -> Any:
    """Back to lists and dicts for JSON; a non-finite float (a singular matrix's condition number) becomes None."""
    if isinstance(value, Mapping):
        return {k: _thaw(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [_thaw(x) for x in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


@dataclass(frozen=True)
class Finding:
    """One measured property.

    Attributes
    ----------
    code : str
        Stable identifier, e.g. ``"M_symmetric"`` or ``"D_d22"``.
    severity : str
        ``"ok"``, ``"info"`` or ``"warning"``.
    message : str
        One sentence that names the property and the numbers.
    values : Mapping
        The measured numbers (JSON-ready; complex numbers as ``(re, im)``).
    """

    code: str
    severity: str
    message: str
    values: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.severity, str) or self.severity not in SEVERITIES:
            raise ConfigError(
                f"severity must be one of {SEVERITIES}, got {self.severity!r}", field="severity"
            )
        object.__setattr__(self, "values", _freeze(dict(self.values)))

    def to_dict(self) -> dict[str, Any]:
        """``{"code", "severity", "message", "values"}`` with plain lists and dicts."""
        return {"code": self.code, "severity": self.severity, "message": self.message,
                "values": _thaw(self.values)}


@dataclass(frozen=True)
class CheckReport:
    """The result of :func:`check_vehicle`.

    Attributes
    ----------
    vehicle : str
        Vehicle name.
    actuated : tuple of str
        The actuated DOF of the split that was checked.
    envelope : Mapping
        Max ``|u|, |v|, |w|`` [m/s] and ``|r|`` [rad/s] of the damping check.
    surge_speed : float
        Speed of the second linearisation [m/s].
    findings : tuple of Finding
    """

    vehicle: str
    actuated: tuple[str, ...]
    envelope: Mapping[str, float]
    surge_speed: float
    findings: tuple[Finding, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "envelope", MappingProxyType(dict(self.envelope)))
        object.__setattr__(self, "findings", tuple(self.findings))
        object.__setattr__(self, "actuated", tuple(self.actuated))

    @property
    def warnings(self) -> tuple[Finding, ...]:
        """The findings with severity ``"warning"``."""
        return tuple(f for f in self.findings if f.severity == "warning")

    @property
    def ok(self) -> bool:
        """True when no finding is a warning."""
        return not self.warnings

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable summary with every finding."""
        return {
            "vehicle": self.vehicle,
            "actuated": list(self.actuated),
            "envelope": dict(self.envelope),
            "surge_speed": self.surge_speed,
            "ok": self.ok,
            "n_warnings": len(self.warnings),
            "findings": [f.to_dict() for f in self.findings],
        }

    def format(self) -> str:
        """The report as readable text, one line per finding."""
        env = ", ".join(f"|{d}| <= {_g(s)} {STATE_UNITS.get(d, 'rad/s')}" for d, s in self.envelope.items())
        split = f"actuated {', '.join(self.actuated)}" if self.actuated else "6-DOF"
        lines = [
            f"vehicle {self.vehicle}: {split}; "
            f"damping envelope {env}; surge speed {_g(self.surge_speed)} m/s",
        ]
        width = max(len(f.code) for f in self.findings)
        for f in self.findings:
            tag = {"warning": "WARNING", "info": "info"}.get(f.severity, "ok")
            lines.append(f"  {tag:<7}  {f.code:<{width}}  {f.message}")
        n_warn = len(self.warnings)
        n_info = sum(f.severity == "info" for f in self.findings)
        lines.append(
            f"{n_warn} warning{'s' if n_warn != 1 else ''}, {n_info} info, "
            f"{len(self.findings) - n_warn - n_info} ok"
        )
        return "\n".join(lines)


def _g(x: float) -> str:
    """Four significant digits."""
    return f"{x:.4g}"


def _c(z: complex) -> str:
    z = complex(z)
    if z.imag == 0:
        return _g(z.real)
    return f"{_g(z.real)}{'+' if z.imag > 0 else '-'}{_g(abs(z.imag))}j"


def _entry(row: str, col: str) -> str:
    return f"m{_PAPER_INDEX[row]}{_PAPER_INDEX[col]}"


# -- individual checks ------------------------------------------------------------------


@dataclass(frozen=True)
class _Context:
    v: Vehicle
    M: np.ndarray
    actuated: tuple[str, ...]
    envelope: Mapping[str, float]
    surge_speed: float


def _check_symmetry(ctx: _Context) -> list[Finding]:
    """M = M^T (Eq. 14): the worst asymmetric pair by paper index."""
    M = ctx.M
    tol = _SYM_RTOL * max(1.0, np.abs(M).max())
    pairs = []
    for i, j in itertools.combinations(range(4), 2):
        diff = abs(M[i, j] - M[j, i])
        if diff > tol:
            pairs.append((diff, _entry(DOF[i], DOF[j]), M[i, j], _entry(DOF[j], DOF[i]), M[j, i]))
    pairs.sort(key=lambda p: -p[0])
    listed = [{"pair": [a, b], "values": [x, y], "difference": d} for d, a, x, b, y in pairs]
    if not pairs:
        return [Finding("M_symmetric", "ok", "M is symmetric (Eq. 14 claims M = M^T)",
                        {"max_abs_difference": float(np.abs(M - M.T).max())})]
    d, a, x, b, y = pairs[0]
    others = "; also " + ", ".join(f"{p[1]} = {_g(p[2])} vs {p[3]} = {_g(p[4])}" for p in pairs[1:]) \
        if len(pairs) > 1 else ""
    return [Finding(
        "M_symmetric", "warning",
        f"M is not symmetric (Eq. 14 claims M = M^T): worst pair {a} = {_g(x)} vs {b} = {_g(y)} "
        f"(difference {_g(d)}){others}",
        {"max_abs_difference": d, "worst_pair": [a, b], "worst_values": [x, y], "asymmetric_pairs": listed},
    )]


def _definiteness(code: str, name: str, A: np.ndarray, dofs: tuple[str, ...], claim: str) -> Finding:
    """x^T A x > 0 for all x != 0, i.e. the symmetric part of A is positive definite."""
    sym_min = float(np.linalg.eigvalsh(0.5 * (A + A.T)).min())
    eig = np.linalg.eigvals(A).astype(complex)
    eig = eig[np.argsort(eig.real)]
    negative_diag = {_entry(d, d): float(A[k, k]) for k, d in enumerate(dofs) if A[k, k] <= 0}
    values = {"min_eigenvalue_symmetric_part": sym_min, "eigenvalues": eig,
              "min_real_eigenvalue": float(eig.real.min()), "nonpositive_diagonal": negative_diag}
    where = f"{name} ({', '.join(dofs)})"
    if sym_min > 0:
        return Finding(code, "ok", f"{where} is positive definite ({claim}): smallest eigenvalue of "
                       f"its symmetric part {_g(sym_min)}", values)
    diag = "; " + ", ".join(f"{k} = {_g(x)}" for k, x in negative_diag.items()) if negative_diag else ""
    smallest = "smallest eigenvalue" if np.all(eig.imag == 0) else "smallest real part of an eigenvalue"
    return Finding(code, "warning", f"{where} is not positive definite ({claim}): {smallest} "
                   f"{_g(eig.real.min())}, of its symmetric part {_g(sym_min)}{diag}", values)


def _invertibility(code: str, name: str, A: np.ndarray, dofs: tuple[str, ...], role: str) -> Finding:
    cond = float(np.linalg.cond(A))
    values = {"condition_number": cond, "determinant": float(np.linalg.det(A))}
    where = f"{name} ({', '.join(dofs)})"
    if np.isfinite(cond) and cond <= COND_LIMIT:
        return Finding(code, "ok", f"{where} is invertible (condition number {_g(cond)}), {role}", values)
    return Finding(code, "warning", f"{where} is singular (condition number {_g(cond)}): {role} "
                   "cannot be formed", values)


def _check_mass(ctx: _Context) -> list[Finding]:
    """M > 0 (Eq. 14) and, for the split, M22 and M_bar invertible and > 0 (Eq. 16, 19)."""
    findings = [_definiteness("M_positive_definite", "M", ctx.M, DOF, "Eq. 14 claims M > 0")]
    act = ctx.actuated
    unact = tuple(d for d in DOF if d not in act)
    i1 = [DOF_INDEX[d] for d in act]
    i2 = [DOF_INDEX[d] for d in unact]
    M22 = ctx.M[np.ix_(i2, i2)]
    inv22 = _invertibility("M22_invertible", "M22", M22, unact, "needed for nu2_dot in Eq. (16)")
    findings += [inv22, _definiteness("M22_positive_definite", "M22", M22, unact,
                                      "Eq. 16 assumes M22 > 0")]
    if inv22.severity == "warning":
        msg = "M_bar (Eq. 18) is not computed because M22 is singular"
        return findings + [Finding("M_bar_invertible", "warning", msg),
                           Finding("M_bar_positive_definite", "warning", msg)]
    M_bar = ctx.M[np.ix_(i1, i1)] - ctx.M[np.ix_(i1, i2)] @ np.linalg.solve(M22, ctx.M[np.ix_(i2, i1)])
    return findings + [
        _invertibility("M_bar_invertible", "M_bar", M_bar, act, "needed for nu1_dot in Eq. (19)"),
        _definiteness("M_bar_positive_definite", "M_bar", M_bar, act, "Eq. 19 assumes M_bar > 0"),
    ]


def _damping_term(v: Vehicle, term: str, smax: float) -> Finding:
    """One diagonal term ``a + b |s|`` of D (Eq. 14) over ``|s| <= smax``: where is it <= 0?"""
    lin, quad, dof = _DAMPING_TERMS[term]
    a, b = getattr(v, lin), getattr(v, quad)
    unit = STATE_UNITS[dof]
    formula = f"{term} = {lin} + {quad}|{dof}|"
    threshold = -a / b if b != 0 else None          # where a + b s changes sign
    ends = {0.0: a, smax: a + b * smax}
    s_min = min(ends, key=ends.get)
    if b == 0:
        bad = (0.0, smax) if a <= 0 else None
    elif b > 0:
        bad = (0.0, min(threshold, smax)) if a <= 0 else None
    else:
        bad = (max(threshold, 0.0), smax) if threshold <= smax else None
    values = {"term": term, "formula": f"{lin} + {quad}|{dof}|", lin: a, quad: b,
              "min": ends[s_min], "at": s_min, "envelope": smax,
              "sign_change_at": threshold, "nonpositive_for": bad}
    if bad is None:
        beyond = (f"; it would turn negative for |{dof}| > {_g(threshold)} {unit}"
                  if threshold is not None and threshold > 0 and b < 0 else "")
        return Finding(f"D_{term}", "ok", f"{formula} > 0 for |{dof}| <= {_g(smax)} {unit} "
                       f"(min {_g(ends[s_min])} at |{dof}| = {_g(s_min)}){beyond}", values)
    if bad == (0.0, 0.0):
        return Finding(f"D_{term}", "warning", f"{formula} = 0 at {dof} = 0 ({lin} = 0): D(nu) is only "
                       "positive semi-definite there", values)
    if bad[0] <= 0.0 and bad[1] >= smax:
        where = f"for every |{dof}| <= {_g(smax)} {unit} ({lin} = {_g(a)})"
    elif bad[0] <= 0.0:
        where = f"for |{dof}| < {_g(bad[1])} {unit} ({lin} = {_g(a)})"
    else:
        where = f"for |{dof}| > {_g(bad[0])} {unit}"
    return Finding(f"D_{term}", "warning", f"{formula} < 0 {where}: D(nu) is not positive "
                   f"(min {_g(ends[s_min])} at |{dof}| = {_g(s_min)})", values)


def _check_damping(ctx: _Context) -> list[Finding]:
    """D(nu) > 0 (Eq. 14) over the envelope, overall and term by term.

    ``D`` depends on ``|u|, |v|, |w|, |r|`` affinely, and the smallest
    eigenvalue of a symmetric matrix is concave in the matrix, so over the
    box of the envelope the minimum of the smallest eigenvalue of
    ``(D + D^T)/2`` is attained at one of its 16 corners: checking the
    corners is exact.
    """
    env = ctx.envelope
    best = None
    for corner in itertools.product(*[(0.0, env[d]) for d in DOF]):
        D = damping_matrix(ctx.v, corner)
        lam = float(np.linalg.eigvalsh(0.5 * (D + D.T)).min())
        if best is None or lam < best[0]:
            best = (lam, corner)
    lam, corner = best
    at = dict(zip(DOF, corner))
    at_text = ", ".join(f"|{d}| = {_g(s)}" for d, s in at.items())
    values = {"min_eigenvalue_symmetric_part": lam, "at": at}
    sev, verb = ("ok", "is") if lam > 0 else ("warning", "is not")
    overall = Finding("D_positive", sev, f"D(nu) {verb} positive over the envelope (Eq. 14 claims D > 0): "
                      f"smallest eigenvalue of (D + D^T)/2 is {_g(lam)} at {at_text}", values)
    return [overall] + [_damping_term(ctx.v, term, env[dof]) for term, (_, _, dof) in _DAMPING_TERMS.items()]


def _check_coriolis(ctx: _Context) -> list[Finding]:
    """C(nu) = -C(nu)^T (Eq. 13, printed as "C = C^T"), over sample velocities in the envelope."""
    scale = np.array([ctx.envelope[d] for d in DOF])
    rng = np.random.default_rng(0)
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=4))) * scale
    samples = np.vstack([corners, rng.uniform(-1.0, 1.0, size=(_N_SAMPLES, 4)) * scale])
    worst, size = 0.0, 0.0
    for nu in samples:
        C = coriolis_matrix(ctx.v, nu)
        worst = max(worst, float(np.abs(C + C.T).max()))
        size = max(size, float(np.abs(C).max()))
    values = {"n_samples": len(samples), "max_abs_C_plus_CT": worst, "max_abs_C": size}
    if worst <= _SYM_RTOL * max(1.0, size):
        return [Finding("C_skew_symmetric", "ok", f"C(nu) is skew-symmetric at {len(samples)} sample "
                        f"velocities (max |C + C^T| = {_g(worst)}; the text's 'C = C^T' is a misprint)", values)]
    return [Finding("C_skew_symmetric", "warning", f"C(nu) is not skew-symmetric: max |C + C^T| = "
                    f"{_g(worst)} over {len(samples)} sample velocities (max |C| = {_g(size)})", values)]


def _open_loop(ctx: _Context, code: str, u0: float) -> Finding:
    """Eigenvalues of the open-loop linearisation at ``nu0 = [u0, 0, 0, 0]`` (Eq. 10-14)."""
    where = "at rest" if u0 == 0 else f"at steady surge u = {_g(u0)} m/s"
    try:
        lin = linearize(ctx.v, ctx.actuated, [0, 0, 0, 0, u0, 0, 0, 0])
    except SingularMatrixError as exc:
        return Finding(code, "warning", f"open-loop linearisation {where} not computed: {exc}")
    # A is block upper-triangular: eig(A) = four kinematic zeros + eig of the velocity block.
    lam = np.linalg.eigvals(lin.A[NU, NU]).astype(complex)
    lam = lam[np.lexsort((lam.imag, lam.real))]
    unstable = lam[lam.real > _SYM_RTOL * max(1.0, np.abs(lam).max())]
    tau0 = {n: float(t) for n, t in zip(TAU_NAMES, lin.tau0)}
    unact_force = {n: t for d, (n, t) in zip(DOF, tau0.items()) if d not in lin.actuated and t != 0}
    values = {"surge_speed": u0, "trim_force": tau0, "velocity_eigenvalues": lam,
              "eigenvalues": lin.eigenvalues, "max_real_part": float(lam.real.max()),
              "unstable_eigenvalues": unstable}
    listed = ", ".join(_c(z) for z in lam)
    trim = "" if u0 == 0 else f" (trim X = {_g(tau0['X'])} N)"
    note = ("; holding this speed also needs " + ", ".join(f"{n} = {_g(t)}" for n, t in unact_force.items())
            + " on unactuated DOF") if unact_force else ""
    if unstable.size == 0:
        return Finding(code, "ok", f"open-loop linearisation {where}{trim} is stable: eigenvalues "
                       f"{listed} 1/s plus 4 kinematic zeros{note}", values)
    # An unstable open-loop mode is a property of the dynamics (many ships are straight-line
    # unstable), not an inconsistency of the model: reported as information, never a warning.
    return Finding(code, "info", f"open-loop linearisation {where}{trim} is unstable: "
                   f"{unstable.size} eigenvalue{'s' if unstable.size > 1 else ''} with positive real part "
                   f"({', '.join(_c(z) for z in unstable)} 1/s); all: {listed} 1/s plus 4 kinematic zeros"
                   f"{note}", values)


def _check_open_loop(ctx: _Context) -> list[Finding]:
    return [_open_loop(ctx, "open_loop_rest", 0.0), _open_loop(ctx, "open_loop_surge", ctx.surge_speed)]


#: The checks, in report order; each maps a context to its findings.
_CHECKS = (_check_symmetry, _check_mass, _check_damping, _check_coriolis, _check_open_loop)


def _envelope(envelope: Mapping[str, float] | Iterable[float] | None) -> dict[str, float]:
    if envelope is None:
        return dict(DEFAULT_ENVELOPE)
    if isinstance(envelope, Mapping):
        check_keys(envelope, DOF, "envelope")
        out = dict(DEFAULT_ENVELOPE)
        out.update({d: _speed(envelope[d], f"envelope.{d}", d) for d in envelope})
        return out
    if isinstance(envelope, (str, bytes)) or not isinstance(envelope, Iterable):
        raise ConfigTypeError(
            f"envelope must be a mapping of {DOF} to max speeds or 4 numbers, got {envelope!r}",
            field="envelope",
        )
    values = as_vector(envelope, "envelope", 4)
    for d, s in zip(DOF, values):
        _speed(s, f"envelope.{d}", d)
    return dict(zip(DOF, values))


def _speed(value: Any, field: str, dof: str, *, nonneg: bool = True) -> float:
    """A speed of ``dof`` within the simulator's envelope (:data:`auvsim.simulation.limits.DIVERGENCE_LIMITS`)."""
    value = as_float(value, field, nonneg=nonneg)
    limit = DIVERGENCE_LIMITS[dof]
    if abs(value) > limit:
        raise ConfigError(f"{field} = {value:g} {STATE_UNITS[dof]} is outside the simulator's envelope "
                          f"(|{dof}| <= {limit:g} {STATE_UNITS[dof]})", field=field)
    return value


def check_vehicle(
    v: Vehicle | str,
    actuated: Iterable[str] | str = ("u", "v"),
    envelope: Mapping[str, float] | Iterable[float] | None = None,
    surge_speed: float = 1.0,
) -> CheckReport:
    """Measure the properties the paper claims for its model (Eq. 12-21).

    Parameters
    ----------
    v : Vehicle or str
        A vehicle, or a preset name / parameter-file path.
    actuated : iterable of str or str, optional
        The actuated DOF of the split to check (``"u,v"`` also works).
    envelope : mapping or sequence of 4 floats, optional
        Max ``|u|, |v|, |w|`` [m/s] and ``|r|`` [rad/s] over which ``D(nu) > 0`` is
        checked; missing keys keep :data:`DEFAULT_ENVELOPE` (2, 1, 1, 1).
    surge_speed : float, optional
        Speed of the second open-loop linearisation [m/s].

    Returns
    -------
    CheckReport
        Findings, in this order: ``M_symmetric``, ``M_positive_definite``,
        ``M22_invertible``, ``M22_positive_definite``, ``M_bar_invertible``,
        ``M_bar_positive_definite``, ``D_positive``, ``D_d11``, ``D_d22``,
        ``D_d33``, ``D_d66``, ``C_skew_symmetric``, ``open_loop_rest``,
        ``open_loop_surge``.

    Raises
    ------
    ConfigError
        For an unknown vehicle, a bad ``actuated``, ``envelope`` or ``surge_speed`` (the speeds
        must lie inside the simulator's envelope, 1000 m/s and 1000 rad/s).
    """
    vehicle = load_vehicle(v)
    ctx = _Context(
        v=vehicle,
        M=mass_matrix(vehicle),
        actuated=normalize_actuated(actuated),
        envelope=_envelope(envelope),
        surge_speed=_speed(surge_speed, "surge_speed", "u", nonneg=False),
    )
    with np.errstate(all="ignore"):  # a singular block's condition number is inf: reported, not warned
        findings = [f for check in _CHECKS for f in check(ctx)]
    return CheckReport(vehicle=vehicle.name, actuated=ctx.actuated, envelope=ctx.envelope,
                       surge_speed=ctx.surge_speed, findings=tuple(findings))
