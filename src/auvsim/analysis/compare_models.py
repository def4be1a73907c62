"""How far the 4-DOF truncation drifts from the 6-DOF model under the same closed loop.

Both models of one 6-DOF vehicle run the same manoeuvre with the same control law, each on its own
state: the 6-DOF model (:func:`auvsim.vehicles.model6.rhs6`) and its truncation
(:class:`auvsim.vehicles.reduction6.Truncation`, roll and pitch held at zero).  The law commands
ideal generalised forces: surge ``X`` (drag feed-forward plus a proportional term on ``u``), yaw
``N`` (heading and yaw-rate feedback), heave ``Z`` (depth and heave-rate feedback), and on the
6-DOF model a pitch moment ``M`` that holds ``theta`` near zero, the constraint the truncation
assumes (REMUS 100 is open-loop unstable in pitch and yaw at cruise, so neither could run straight
without it).  Roll is left free: the truncation's error in roll is part of what is measured.

Manoeuvres (:data:`MANOEUVRES`): ``straight`` (1.5 m/s due north), ``turn`` (a steady turn at
``turn_rate``) and ``depth`` (a change of ``depth_change`` metres while running straight).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from auvsim.core.config import as_float, check_keys
from auvsim.core.errors import ConfigError, unknown_name
from auvsim.vehicles.body6 import Vehicle6, load_vehicle6
from auvsim.vehicles.model6 import MAX_PITCH, model6, rhs6
from auvsim.vehicles.reduction6 import PaperReduction, Truncation

__all__ = ["compare_models", "ModelComparison", "MANOEUVRES", "GAINS", "MAX_DURATION", "DRIFT_NAMES", "PITCH_STOP"]

#: Longest comparison [s] (each model is integrated by DOP853 to 1e-9).
MAX_DURATION = 3600.0
#: Feedback gains of the shared law: surge [N s/m], heading [N m/rad, N m s/rad], depth [N/m, N s/m],
#: pitch hold [N m/rad, N m s/rad].
#: The pitch hold must beat the Munk moment of REMUS 100 at cruise, about 54 N m per radian of angle
#: of attack, and the heading loop its yaw instability (+1.0 1/s).
GAINS = MappingProxyType({"k_u": 20.0, "k_psi": 100.0, "k_r": 40.0, "k_z": 30.0, "k_w": 40.0,
                          "k_theta": 300.0, "k_q": 60.0})
#: Manoeuvre -> (heading rate [rad/s] factor of turn_rate, depth step factor of depth_change).
MANOEUVRES = MappingProxyType({"straight": (0.0, 0.0), "turn": (1.0, 0.0), "depth": (0.0, 1.0)})
#: Pitch [rad] at which a 6-DOF run is stopped as diverged (80 deg: short of the Euler angles' 89 deg limit,
#: so that no stage of the step that crosses it reaches that limit).
PITCH_STOP = math.radians(80.0)
#: The drift signals of a comparison, with units.
DRIFT_NAMES = MappingProxyType({"position": "m", "heading": "rad", "u": "m/s", "v": "m/s", "w": "m/s",
                                "r": "rad/s", "roll": "rad", "pitch": "rad"})


@dataclass(frozen=True, eq=False)
class ModelComparison:
    """The two runs and their drift apart.

    Attributes
    ----------
    vehicle, manoeuvre : str
    t : ndarray, shape (n,)
        Output times [s].
    x6 : ndarray, shape (n, 12)
        6-DOF states ``[x, y, z, phi, theta, psi, u, v, w, p, q, r]``.
    x4 : ndarray, shape (n, 8)
        Truncated states ``[x, y, z, psi, u, v, w, r]``.
    drift : Mapping[str, ndarray]
        :data:`DRIFT_NAMES`: distance between the positions, heading difference (wrapped), speed and
        yaw-rate differences, and the 6-DOF roll and pitch that the truncation holds at zero.
    paper_rates : ndarray, shape (n, 2)
        The roll and pitch rates ``(p, q)`` that the paper's Eq. (5)-(8) imply along the truncated run
        [rad/s], NaN where Eq. (7) is singular.
    success : bool
    message : str
    """

    vehicle: str
    manoeuvre: str
    t: np.ndarray
    x6: np.ndarray
    x4: np.ndarray
    drift: Any
    paper_rates: np.ndarray
    success: bool
    message: str

    def final(self) -> dict[str, float]:
        """The drift at the last time, by name."""
        return {k: float(v[-1]) for k, v in self.drift.items()}

    def paper_summary(self) -> dict[str, float]:
        """Share of times where Eq. (7) defines the paper's rates, their largest magnitudes, and the 6-DOF's."""
        defined = np.isfinite(self.paper_rates[:, 0])
        top = np.abs(self.paper_rates[defined]).max(axis=0) if defined.any() else np.array([math.nan, math.nan])
        return {"defined_share": float(defined.mean()), "paper_p_max": float(top[0]), "paper_q_max": float(top[1]),
                "p_max": float(np.abs(self.x6[:, 9]).max()), "q_max": float(np.abs(self.x6[:, 10]).max())}

    def worst(self) -> dict[str, float]:
        """The largest magnitude of each drift over the run."""
        return {k: float(np.max(np.abs(v))) for k, v in self.drift.items()}


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def _law(g, t, psi, r, u, z, w, u_d, r_d, z_d, X_ff):
    """Surge, heave and yaw commands of the shared law with gains ``g`` (each model reads its own state)."""
    X = X_ff + g["k_u"] * (u_d - u)
    Z = g["k_z"] * (z_d - z) - g["k_w"] * w
    N = g["k_psi"] * _wrap(r_d * t - psi) - g["k_r"] * (r - r_d)
    return X, Z, N


def compare_models(vehicle: Vehicle6 | str = "remus100", manoeuvre: str = "turn", duration: float = 120.0,
                   speed: float = 1.5, turn_rate: float = 0.05, depth_change: float = 10.0,
                   dt_out: float = 0.5, gains: Mapping[str, float] | None = None) -> ModelComparison:
    """Run the 6-DOF model and its truncation through one manoeuvre (module docstring).

    Parameters
    ----------
    vehicle : Vehicle6 or str
        A 6-DOF vehicle or preset name.
    manoeuvre : str
        One of :data:`MANOEUVRES`.
    duration : float
        Length of the runs [s], at most :data:`MAX_DURATION`.
    speed, turn_rate, depth_change : float
        Surge speed [m/s], heading rate of the turn [rad/s], depth step [m].
    dt_out : float
        Output spacing [s].
    gains : mapping, optional
        Gains to change from :data:`GAINS`.
    """
    v6 = vehicle if isinstance(vehicle, Vehicle6) else load_vehicle6(vehicle)
    if manoeuvre not in MANOEUVRES:
        raise unknown_name("manoeuvre", str(manoeuvre), MANOEUVRES)
    duration = as_float(duration, "duration", positive=True)
    if duration > MAX_DURATION:
        raise ConfigError(f"duration must be at most {MAX_DURATION:g} s, got {duration:g}", field="duration")
    dt_out = as_float(dt_out, "dt_out", positive=True)
    if dt_out > duration:
        raise ConfigError(f"dt_out = {dt_out:g} s is longer than the run ({duration:g} s)", field="dt_out")
    if duration / dt_out > 1e6:
        raise ConfigError(f"dt_out = {dt_out:g} s gives more than 10^6 output times", field="dt_out")
    speed = as_float(speed, "speed", positive=True, max_abs=20.0)
    rate_factor, depth_factor = MANOEUVRES[manoeuvre]
    r_d = rate_factor * as_float(turn_rate, "turn_rate", max_abs=1.0)
    z_d = depth_factor * as_float(depth_change, "depth_change", max_abs=1000.0)
    model, trunc, paper = model6(v6), Truncation(v6), PaperReduction(v6)
    X_ff = -sum(c for name, c in v6.hydrodynamics.items() if name == "X_uu") * speed * speed \
        - v6.hydrodynamics.get("X_u", 0.0) * speed
    g = dict(GAINS)
    if gains is not None:
        check_keys(gains, GAINS, "gains")
        g.update({k: as_float(x, f"gains.{k}", nonneg=True) for k, x in gains.items()})

    def f6(t, x):
        if not abs(x[4]) < MAX_PITCH:  # a stage beyond the event: reject the step rather than raise
            return np.full(12, np.nan)
        X, Z, N = _law(g, t, x[5], x[11], x[6], x[2], x[8], speed, r_d, z_d, X_ff)
        Mq = -g["k_theta"] * x[4] - g["k_q"] * x[10]
        return rhs6(t, x, [X, 0.0, Z, 0.0, Mq, N], model)

    def f4(t, x):
        X, Z, N = _law(g, t, x[3], x[7], x[4], x[2], x[6], speed, r_d, z_d, X_ff)
        return trunc.rhs(t, x, [X, 0.0, Z, N])

    def pitch_limit(t, x):
        return PITCH_STOP - abs(x[4])
    pitch_limit.terminal = True

    t_eval = np.linspace(0.0, duration, int(round(duration / dt_out)) + 1)
    x6_0 = np.zeros(12)
    x6_0[6] = speed
    x4_0 = np.zeros(8)
    x4_0[4] = speed
    s6 = solve_ivp(f6, (0.0, duration), x6_0, method="DOP853", rtol=1e-9, atol=1e-9, t_eval=t_eval,
                   events=pitch_limit)
    s4 = solve_ivp(f4, (0.0, duration), x4_0, method="DOP853", rtol=1e-9, atol=1e-9, t_eval=t_eval)
    n = min(s6.t.size, s4.t.size)
    x6, x4 = s6.y[:, :n].T, s4.y[:, :n].T
    success = bool(s6.status == 0 and s4.status == 0)
    message = "both models ran to the end" if success else (
        f"stopped at t = {s6.t[n - 1]:.4g} s: " + (s6.message if s6.status != 0 else s4.message))
    if s6.status == 1:
        message = (f"the 6-DOF model reached {math.degrees(PITCH_STOP):g} deg of pitch at t = {s6.t_events[0][0]:.4g} s "
                   "(diverged; the pitch hold is too weak)")
    drift = MappingProxyType({
        "position": np.linalg.norm(x6[:, :3] - x4[:, :3], axis=1),
        "heading": _wrap(x6[:, 5] - x4[:, 3]),
        "u": x6[:, 6] - x4[:, 4], "v": x6[:, 7] - x4[:, 5], "w": x6[:, 8] - x4[:, 6], "r": x6[:, 11] - x4[:, 7],
        "roll": x6[:, 3], "pitch": x6[:, 4]})
    rates = np.array([paper.rates(t, x, [X, 0.0, Z, N])
                      for t, x in zip(s4.t[:n], x4)
                      for X, Z, N in [_law(g, t, x[3], x[7], x[4], x[2], x[6], speed, r_d, z_d, X_ff)]]).reshape(n, 2)
    return ModelComparison(vehicle=v6.name, manoeuvre=manoeuvre, t=s6.t[:n], x6=x6, x4=x4, drift=drift,
                           paper_rates=rates, success=success, message=message)
