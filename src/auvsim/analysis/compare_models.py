"""How far the 4-DOF truncation drifts from the 6-DOF model under the same closed loop.

Both models of one 6-DOF vehicle run the same scenario with the same control law, each on its own
state: the 6-DOF model (:meth:`auvsim.simulation.scenario6.Scenario6.run`, RK4 on the compiled
engine) and its truncation (:class:`auvsim.vehicles.reduction6.Truncation`, roll and pitch held at
zero, integrated by DOP853 to 1e-10).  The law is the scenario's autopilot
(:class:`~auvsim.simulation.scenario6.Autopilot6`), evaluated by the same kernel for both models: it
commands ideal generalised forces, surge ``X`` (drag fed forward), heave ``Z`` (net buoyancy fed
forward), yaw ``N`` and, on the 6-DOF model, a pitch moment ``M`` that holds ``theta`` near zero, the
constraint the truncation assumes (REMUS 100 is open-loop unstable in pitch and yaw at cruise).  The
truncated model receives the rows ``X, Y, Z, N`` of the same force.  Roll is left free: the
truncation's error in roll is part of what is measured.

Manoeuvres for a vehicle (:data:`MANOEUVRES`): ``straight`` (1.5 m/s due north), ``turn`` (a steady
turn at ``turn_rate``) and ``depth`` (a change of ``depth_change`` metres while running straight);
or any 6-DOF scenario with an autopilot.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from auvsim.core.config import as_float
from auvsim.core.errors import ConfigError, ConfigTypeError, unknown_name
from auvsim.simulation.integrate6 import linear_feedback
from auvsim.simulation.scenario6 import Autopilot6, Scenario6, is_scenario6, load_scenario6
from auvsim.vehicles.body6 import Vehicle6, load_vehicle6
from auvsim.vehicles.reduction6 import PaperReduction, Truncation

__all__ = ["compare_models", "manoeuvre_scenario", "ModelComparison", "MANOEUVRES", "MAX_DURATION", "DRIFT_NAMES",
           "DT"]

#: Longest comparison of a manoeuvre [s], and its RK4 step [s].
MAX_DURATION = 3600.0
DT = 0.01
#: Manoeuvre -> (heading rate [rad/s] factor of turn_rate, depth step factor of depth_change).
MANOEUVRES = MappingProxyType({"straight": (0.0, 0.0), "turn": (1.0, 0.0), "depth": (0.0, 1.0)})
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


def manoeuvre_scenario(vehicle: Vehicle6 | str = "remus100", manoeuvre: str = "turn", duration: float = 120.0,
                       speed: float = 1.5, turn_rate: float = 0.05, depth_change: float = 10.0,
                       dt_out: float = 0.5, gains: Mapping[str, float] | None = None) -> Scenario6:
    """The 6-DOF scenario of one of :data:`MANOEUVRES` for ``vehicle`` (RK4 at 0.01 s, output every ``dt_out``)."""
    v6 = vehicle if isinstance(vehicle, Vehicle6) else load_vehicle6(vehicle)
    if manoeuvre not in MANOEUVRES:
        raise unknown_name("manoeuvre", str(manoeuvre), MANOEUVRES)
    duration = as_float(duration, "duration", positive=True)
    if duration > MAX_DURATION:
        raise ConfigError(f"duration must be at most {MAX_DURATION:g} s, got {duration:g}", field="duration")
    dt_out = as_float(dt_out, "dt_out", positive=True)
    if dt_out > duration:
        raise ConfigError(f"dt_out = {dt_out:g} s is longer than the run ({duration:g} s)", field="dt_out")
    if dt_out < DT:
        raise ConfigError(f"dt_out must be at least the step, {DT:g} s, got {dt_out:g}", field="dt_out")
    speed = as_float(speed, "speed", positive=True, max_abs=20.0)
    rate_factor, depth_factor = MANOEUVRES[manoeuvre]
    r_d = rate_factor * as_float(turn_rate, "turn_rate", max_abs=1.0)
    z_d = depth_factor * as_float(depth_change, "depth_change", max_abs=1000.0)
    if gains is not None and not isinstance(gains, Mapping):
        raise ConfigTypeError("gains must be a mapping of gain names to values", field="gains")
    autopilot = Autopilot6(speed=speed, heading_rate=r_d, depth=z_d,
                           gains={} if gains is None else {k: v for k, v in gains.items()})
    x0 = np.zeros(12)
    x0[6] = speed
    return Scenario6(vehicle=v6, x0=x0, duration=duration, dt=DT, record_every=max(1, int(round(dt_out / DT))),
                     autopilot=autopilot, name=manoeuvre, description=f"{v6.name}: {manoeuvre}")


def compare_models(target: Scenario6 | Vehicle6 | str = "remus100", manoeuvre: str = "turn", **options) -> ModelComparison:
    """Run the 6-DOF model and its truncation through one scenario (module docstring).

    Parameters
    ----------
    target : Scenario6, Vehicle6 or str
        A 6-DOF scenario (object, preset or file) with an autopilot, or a 6-DOF vehicle (object or
        preset), which is then run through ``manoeuvre``.
    manoeuvre : str
        For a vehicle: one of :data:`MANOEUVRES`.
    **options
        For a vehicle: ``duration``, ``speed``, ``turn_rate``, ``depth_change``, ``dt_out``, ``gains``
        of :func:`manoeuvre_scenario`.
    """
    if isinstance(target, Scenario6) or (isinstance(target, (str, Path)) and is_scenario6(target)):
        if options:
            name = sorted(options)[0]
            raise ConfigError(f"{name} is an option of a vehicle's manoeuvres; a scenario sets its own", field=name)
        scenario = target if isinstance(target, Scenario6) else load_scenario6(target)
        if scenario.duration > MAX_DURATION:
            raise ConfigError(f"duration must be at most {MAX_DURATION:g} s, got {scenario.duration:g}",
                              field="duration")
    else:
        scenario = manoeuvre_scenario(target, manoeuvre, **options)
    if scenario.autopilot is None:
        raise ConfigError(f"scenario '{scenario.name}' has no autopilot: the two models need a closed loop to "
                          "compare (REMUS 100 is open-loop unstable)", field="autopilot")
    v6 = scenario.vehicle
    law = scenario.autopilot.law(v6).pack()
    trunc, paper = Truncation(v6), PaperReduction(v6)
    run6 = scenario.run()

    def force(t, x8):
        x12 = np.zeros(12)
        x12[[0, 1, 2, 5, 6, 7, 8, 11]] = x8
        tau = np.zeros(6)
        linear_feedback(law, t, x12, tau, np.zeros(12))  # the same kernel as the 6-DOF run's
        return tau[[0, 1, 2, 5]]

    x4_0 = np.asarray(scenario.x0)[[0, 1, 2, 5, 6, 7, 8, 11]]
    if run6.t.size > 1:
        s4 = solve_ivp(lambda t, x: trunc.rhs(t, x, force(t, x), scenario.current), (0.0, run6.t[-1]), x4_0,
                       method="DOP853", rtol=1e-10, atol=1e-10, t_eval=run6.t)
        t4, y4, status4, message4 = np.asarray(s4.t), np.asarray(s4.y), s4.status, s4.message
    else:  # the 6-DOF run stopped at its first step: compare the start alone
        t4, y4, status4, message4 = run6.t, x4_0[:, None], 0, ""
    n = min(run6.t.size, t4.size)
    x6, x4 = run6.x[:n], y4[:, :n].T
    success = bool(run6.success and status4 == 0)
    message = "both models ran to the end" if success else (
        f"the 6-DOF model: {run6.message}" if not run6.success else f"the truncated model: {message4}")
    drift = MappingProxyType({
        "position": np.linalg.norm(x6[:, :3] - x4[:, :3], axis=1),
        "heading": _wrap(x6[:, 5] - x4[:, 3]),
        "u": x6[:, 6] - x4[:, 4], "v": x6[:, 7] - x4[:, 5], "w": x6[:, 8] - x4[:, 6], "r": x6[:, 11] - x4[:, 7],
        "roll": x6[:, 3], "pitch": x6[:, 4]})
    rates = np.array([paper.rates(t, x, force(t, x), scenario.current) for t, x in zip(run6.t[:n], x4)]).reshape(n, 2)
    return ModelComparison(vehicle=v6.name, manoeuvre=scenario.name, t=run6.t[:n], x6=x6, x4=x4, drift=drift,
                           paper_rates=rates, success=success, message=message)
