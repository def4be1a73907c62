"""``PathFollowingEnv6``: a 6-DOF torpedo following a path of waypoints, as a Gymnasium environment.

The agent commands the vehicle's own actuators (for REMUS 100 the propeller's shaft speed, the rudder
and the stern planes); one step holds its commands for one control period while the 6-DOF model,
the actuators' lags and limits and the scenario's current are integrated with RK4 at the scenario's
``dt`` on the compiled engine (:func:`auvsim.simulation.six_dof.simulate6` with ``commands="direct"``).
The path, the vehicle, its actuators, the current and the start come from a 6-DOF scenario with a
``[guidance]`` table (default ``remus-line-los``); its guidance law is not used: the agent is the law.

Observation (float32, :attr:`PathFollowingEnv6.observation_names`)
    the cross-track error ``y_e`` and the vertical error ``z_e`` of the leg being followed [m]; the
    heading error to the leg, ``sin`` and ``cos`` of ``psi - pi_h``; roll and pitch [rad]; the body
    velocities ``u, v, w`` [m/s] and ``p, q, r`` [rad/s]; each actuator's state scaled to [-1, 1]
    by its limits.  Clipped to the observation space.
Action (float32, one per actuator)
    In ``[-1, 1]``, mapped linearly onto the actuator's limits (a fin's angle, a shaft speed).
Reward (per step)
    ``-(|y_e| + |z_e|) / lookahead - 0.5 |psi - pi_h| - 0.1 mean(a^2)``; 100 more is subtracted when
    the episode ends by leaving the corridor or diverging.
Episode end
    ``terminated`` when the last waypoint is reached (``info["complete"]``), ``|y_e|`` or ``|z_e|``
    exceeds ``max_track_error``, or the run diverges; ``truncated`` at ``time_limit``.
Reset
    ``reset(seed=...)`` starts at the scenario's ``x0`` with a cross-track offset uniform in
    ``+-position_spread`` and a heading offset uniform in ``+-heading_spread``, the actuators at
    the commands the scenario's own law would give there.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from auvsim.core.config import as_float
from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim.guidance.los import leg_errors, next_leg
from auvsim.simulation.laws6 import LinearFeedback6
from auvsim.simulation.scenario6 import Scenario6, load_scenario6, start_commands
from auvsim.simulation.six_dof import simulate6
from auvsim.vehicles.model6 import model6

__all__ = ["PathFollowingEnv6", "DEFAULT_SCENARIO6", "BODY_OBSERVATIONS6"]

DEFAULT_SCENARIO6 = "remus-line-los"
#: The observation entries before the actuators' states.
BODY_OBSERVATIONS6 = ("cross_track_error", "vertical_track_error", "sin_heading_error", "cos_heading_error",
                      "phi", "theta", "u", "v", "w", "p", "q", "r")
_DIVERGED = 100.0


class PathFollowingEnv6(gym.Env):
    """A 6-DOF torpedo's actuators as the agent's actions, its path's errors as the observation (module docstring).

    Parameters
    ----------
    scenario : Scenario6 or str or Path
        A 6-DOF scenario with a ``[guidance]`` table and actuators.
    control_period : float
        Seconds per step, a whole multiple of the scenario's ``dt``.
    time_limit : float, optional
        Episode length [s] (default the scenario's duration).
    position_spread, heading_spread : float
        Half-widths of the random cross-track [m] and heading [rad] offsets at reset.
    max_track_error : float
        Cross-track or vertical error that ends the episode [m].
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: Scenario6 | str | Path = DEFAULT_SCENARIO6, *, control_period: float = 0.1,
                 time_limit: float | None = None, position_spread: float = 2.0, heading_spread: float = 0.2,
                 max_track_error: float = 50.0) -> None:
        super().__init__()
        s = scenario if isinstance(scenario, Scenario6) else load_scenario6(scenario)
        if s.guidance is None:
            raise ConfigError(f"scenario '{s.name}' has no [guidance] table: the environment needs its path",
                              field="scenario")
        if s.actuation != "vehicle":
            s = s.replace(actuation="vehicle")  # the agent commands the vehicle's own actuators
        self.scenario = s
        self.actuators = s.actuators()
        self.control_period = as_float(control_period, "control_period", positive=True)
        ratio = self.control_period / s.dt
        if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
            raise ConfigError(f"control_period ({self.control_period} s) must be a whole multiple of the "
                              f"scenario's dt ({s.dt} s)", field="control_period")
        self.substeps = int(round(ratio))
        self.time_limit = s.duration if time_limit is None else as_float(time_limit, "time_limit", positive=True)
        if self.control_period > self.time_limit:
            raise ConfigError(f"control_period ({self.control_period:g} s) must not exceed the time limit "
                              f"({self.time_limit:g} s)", field="control_period")
        self.max_steps = max(1, int(round(self.time_limit / self.control_period)))
        self.position_spread = as_float(position_spread, "position_spread", nonneg=True, max_abs=1e4)
        self.heading_spread = as_float(heading_spread, "heading_spread", nonneg=True, max_abs=math.pi)
        self.max_track_error = as_float(max_track_error, "max_track_error", positive=True, max_abs=1e6)
        self._vehicle = s.trimmed_vehicle()
        self._model = model6(self._vehicle)
        self._path = s.guidance.path.pack()
        self._lo = np.array([a.bounds[0] for a in self.actuators])
        self._hi = np.array([a.bounds[1] for a in self.actuators])
        self.observation_names = BODY_OBSERVATIONS6 + tuple(a.name for a in self.actuators)
        e, vel = self.max_track_error, 20.0
        high = np.array([e, e, 1.0, 1.0, math.pi, math.pi / 2, vel, vel, vel, vel, vel, vel]
                        + [1.0] * len(self.actuators), dtype=np.float32)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(len(self.actuators),), dtype=np.float32)
        self._x = np.zeros(12)
        self._a = np.zeros(len(self.actuators))
        self._leg = 0
        self._steps = 0
        self._ready = False

    @property
    def t(self) -> float:
        return self._steps * self.control_period

    def _errors(self):
        x_e, y_e, z_e, pi_h, pi_v, length, z_path = leg_errors(self._path, 0, self._leg, *self._x[:3])
        e_psi = (self._x[5] - pi_h + math.pi) % (2.0 * math.pi) - math.pi
        return y_e, z_e, e_psi

    def _observation(self):
        y_e, z_e, e_psi = self._errors()
        x = self._x
        scaled = 2.0 * (self._a - self._lo) / (self._hi - self._lo) - 1.0
        obs = np.array([y_e, z_e, math.sin(e_psi), math.cos(e_psi), x[3], x[4], *x[6:12], *scaled])
        return np.clip(obs.astype(np.float32), self.observation_space.low, self.observation_space.high), (y_e, z_e,
                                                                                                           e_psi)

    def _info(self, errors, complete=False, diverged=False, commands=None):
        y_e, z_e, e_psi = errors
        return {"t": self.t, "leg": self._leg, "cross_track_error": y_e, "vertical_track_error": z_e,
                "heading_error": e_psi, "complete": complete, "diverged": diverged,
                "commands": None if commands is None else commands.copy()}

    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
            raise ConfigTypeError(f"seed must be None or an integer >= 0, got {seed!r}", field="seed")
        if options:
            raise ConfigError(f"options: PathFollowingEnv6 takes no reset options, got {sorted(options)}",
                              field="options")
        super().reset(seed=None if seed is None else int(seed))
        s = self.scenario
        x0 = list(s.x0)
        _, _, _, pi_h, _, _, _ = leg_errors(self._path, 0, 0, x0[0], x0[1], x0[2])
        offset = float(self.np_random.uniform(-self.position_spread, self.position_spread))
        x0[0] -= offset * math.sin(pi_h)  # across the first leg
        x0[1] += offset * math.cos(pi_h)
        x0[5] += float(self.np_random.uniform(-self.heading_spread, self.heading_spread))
        x = s.replace(x0=x0).start()  # moving with the water when the scenario says so
        self._x = x
        self._a = start_commands(s.law(self._vehicle), self.actuators, x, s.current, self._vehicle)
        self._leg = 0
        self._steps = 0
        self._ready = True
        obs, errors = self._observation()
        return obs, self._info(errors)

    def step(self, action):
        if not self._ready:
            raise RuntimeError("call reset() before step()")
        a = np.clip(np.asarray(action, dtype=float).reshape(-1), -1.0, 1.0)
        if a.shape != self.action_space.shape:
            raise ConfigError(f"action must have {self.action_space.shape[0]} entries (one per actuator: "
                              f"{', '.join(a.name for a in self.actuators)}), got {a.size}", field="action")
        if not np.all(np.isfinite(a)):
            raise ConfigError("action must be finite", field="action")
        commands = self._lo + 0.5 * (a + 1.0) * (self._hi - self._lo)
        tau0 = np.zeros(6)
        tau0[:len(commands)] = commands  # with direct commands, output j is actuator j's command
        run = simulate6(self._model, self._x, self.control_period, self.scenario.dt, LinearFeedback6(tau0=tau0),
                        current=self.scenario.current, record_every=self.substeps, actuators=self.actuators,
                        a0=self._a, commands="direct")
        self._steps += 1
        diverged = not run.success
        self._x = run.x[-1].copy()
        self._a = np.clip(run.actuator_states[-1], self._lo, self._hi)
        k = next_leg(self._path, 0, self._leg, self._x[0], self._x[1])
        complete = k < 0
        if not complete:
            self._leg = k
        obs, errors = self._observation()
        y_e, z_e, e_psi = errors
        diverged = diverged or max(abs(y_e), abs(z_e)) > self.max_track_error
        reward = -((abs(y_e) + abs(z_e)) / self.scenario.guidance.lookahead + 0.5 * abs(e_psi)
                   + 0.1 * float(np.mean(a * a)))
        if diverged:
            reward -= _DIVERGED
        terminated = diverged or complete
        truncated = not terminated and self._steps >= self.max_steps
        return obs, float(reward), bool(terminated), bool(truncated), self._info(errors, complete, diverged, commands)
