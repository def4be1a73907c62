"""``TrackingEnv``: trajectory tracking with the 4-DOF model as a Gymnasium environment.

One step holds the agent's force for one control period and integrates the
plant (Eq. 10-14, with the scenario's disturbance and a random current) with
classic RK4 at the scenario's ``dt``.

Observation (float32, 13 entries, :data:`OBSERVATION_NAMES`)
    ``e_x_body, e_y_body`` horizontal position error ``R(psi)^T (p - p_d)`` [m];
    ``e_z`` depth error [m]; ``eps_u, eps_v`` horizontal velocity error
    ``(u, v) - R(psi)^T p_d'`` [m/s]; ``eps_w = w - z_d'`` [m/s]; the body
    velocities ``u, v, w`` [m/s] and ``r`` [rad/s]; the heading terms
    ``sin(psi - psi_d), cos(psi - psi_d)`` and ``r - psi_d'`` [rad/s].  Every
    entry is clipped to the observation space, whose bounds lie outside the
    envelope of non-terminal states.
Action (float32, one entry per actuated DOF, model order)
    In ``[-1, 1]``, scaled by the actuator limit of its DOF: the scenario's
    ``tau_max`` where finite, else :data:`DEFAULT_TAU_MAX` (100 N for u, v, w;
    20 N m for r).  Values outside ``[-1, 1]`` are clipped.
Reward (per step)
    ``-(w_position |e_p| + w_heading |e_psi| + w_effort mean(a^2))`` with
    ``e_p`` the error of the commanded position outputs (x-y, plus z when
    heave is actuated) [m], ``e_psi`` the wrapped heading error when yaw is
    actuated (else 0) [rad] and ``a`` the clipped action; ``w_divergence`` is
    subtracted once when the episode ends by divergence.  Weights:
    :class:`RewardWeights`.
Episode end
    ``terminated`` when ``|e_p|`` exceeds ``max_position_error``, a body
    velocity exceeds ``max_speed``, or the state leaves the simulator's
    envelope; ``truncated`` at ``time_limit``.
Reset
    ``reset(seed=...)`` draws the initial state around the scenario's ``x0``
    (a horizontal offset uniform in a disc of radius ``position_spread``, a
    depth offset when heave is actuated, a heading offset in
    ``+-heading_spread``, body velocities in ``+-velocity_spread``) and a
    constant current of speed uniform in ``[0, current_speed]`` and uniform
    direction; the scenario's disturbance is realised from the same seed.
    ``options={"x0": [...]}`` sets the initial state instead.

Execution path
    The plant is stepped on the compiled path
    (:class:`auvsim.simulation.compiled.HeldStepper`: every substep of a step in one Numba
    call) when every part of it has a compiled form, else by :func:`_rk4_held` on
    :meth:`auvsim.simulation.closed_loop.ClosedLoop.plant_rhs` (the NumPy reference path).
    A compiled path that cannot be built raises
    :class:`~auvsim.core.errors.KernelBuildError`.  Both give the same states to round-off (the
    kernel calls the C library's elementary functions, NumPy its own, SIMD on a
    CPU with AVX-512), and one path gives bit-identical episodes for the same
    seed and actions on one machine.  The scenario's ``path`` chooses:
    ``"auto"`` (default) the compiled path when the plant has a compiled form,
    ``"reference"`` always NumPy, ``"compiled"`` the compiled path or a
    :class:`~auvsim.core.errors.ConfigError`.  :attr:`TrackingEnv.path` says which
    one the environment uses.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from types import MappingProxyType
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from auvsim.core.config import as_float, as_vector, check_keys
from auvsim.control import CallableController
from auvsim.environment.currents import ConstantCurrent, NoCurrent
from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim.simulation.limits import MAX_STEPS
from auvsim.simulation.scenario import Scenario
from auvsim.simulation.scenario_file import load_scenario
from auvsim.simulation.closed_loop import ClosedLoop, ReferenceTable, divergence_message
from auvsim.simulation.simulator import compiled_engine
from auvsim.vehicles.state import DOF_INDEX, NU

__all__ = ["TrackingEnv", "RewardWeights", "OBSERVATION_NAMES", "DEFAULT_TAU_MAX", "DEFAULT_SCENARIO"]

#: Scenario used when none is given (the plant, reference and timing; its controller is not used).
DEFAULT_SCENARIO = "lqr-circle"
#: Actuator limit per DOF when the scenario gives none [N, N, N, N m].
DEFAULT_TAU_MAX = MappingProxyType({"u": 100.0, "v": 100.0, "w": 100.0, "r": 20.0})
#: Names of the observation entries, in order.
OBSERVATION_NAMES = (
    "e_x_body", "e_y_body", "e_z", "eps_u", "eps_v", "eps_w",
    "u", "v", "w", "r", "sin_e_psi", "cos_e_psi", "eps_r",
)
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the per-step reward, all >= 0.

    Attributes
    ----------
    position : float
        Per metre of commanded-position error [1/m]; default 1.
    heading : float
        Per radian of heading error, when yaw is actuated [1/rad]; default 0.5.
    effort : float
        Per unit of the mean squared normalised action; default 0.1.
    divergence : float
        Subtracted once when the episode ends by divergence; default 100.
    """

    position: float = 1.0
    heading: float = 0.5
    effort: float = 0.1
    divergence: float = 100.0

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, as_float(getattr(self, f.name), f"reward_weights.{f.name}", nonneg=True))


def _weights(value) -> RewardWeights:
    if value is None:
        return RewardWeights()
    if isinstance(value, RewardWeights):
        return value
    if isinstance(value, Mapping):
        check_keys(value, [f.name for f in fields(RewardWeights)], "reward_weights")
        return RewardWeights(**value)
    raise ConfigTypeError(f"reward_weights must be a RewardWeights or a table, got {value!r}",
                          field="reward_weights")


def _agent_acts(t, eta, nu, ref):
    """The environment's stand-in controller: the agent acts, so it is never called."""
    raise RuntimeError("TrackingEnv's stand-in controller was called: the agent's action is the force")


def _step_path(s: Scenario):
    """``("compiled", HeldStepper)`` or ``("reference", None)`` for the scenario's ``path``.

    Raises
    ------
    ConfigError
        ``path = "compiled"`` when the compiled engine cannot step this plant.
    KernelBuildError
        When the compiled engine is needed and cannot be built.
    """
    if s.path == "reference":
        return "reference", None
    compiled = compiled_engine()
    from auvsim.simulation.compiled.pack import plant_supports

    reason = plant_supports(s)
    if reason is None:
        return "compiled", compiled.HeldStepper
    if s.path == "compiled":
        raise ConfigError(f"path = 'compiled' but the environment cannot step on it: {reason}", field="path")
    return "reference", None


def _rk4_held(f, t: float, x: np.ndarray, tau_a: np.ndarray, dt: float, n: int) -> np.ndarray:
    """``n`` classic RK4 steps of ``x' = f(t, x, tau_a)`` with ``tau_a`` held."""
    h2 = 0.5 * dt
    for k in range(n):
        tk = t + k * dt
        try:
            k1 = f(tk, x, tau_a)
            k2 = f(tk + h2, x + h2 * k1, tau_a)
            k3 = f(tk + h2, x + h2 * k2, tau_a)
            k4 = f(tk + dt, x + dt * k3, tau_a)
        except ValueError:  # math.cos of an infinite stage state: the plant overflowed (diverged)
            return np.full_like(x, np.nan)
        x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def _action(action) -> np.ndarray:
    """The action as a flat float array clipped to [-1, 1]; NaN, infinite, complex or non-numbers refused."""
    try:
        a = np.asarray(action)
        ok = a.dtype.kind in "iuf"
    except (TypeError, ValueError):  # ragged
        ok = False
    if not ok:
        raise ConfigTypeError(f"action must be real numbers, got {action!r}", field="action")
    a = a.astype(float).reshape(-1)
    if not np.isfinite(a).all():
        raise ConfigError(f"action must be finite, got {a.tolist()}", field="action")
    return np.clip(a, -1.0, 1.0)


class TrackingEnv(gym.Env):
    """Track a scenario's reference with normalised actuated forces (see the module notes).

    Parameters
    ----------
    scenario : Scenario, str or Path, optional
        Plant, split, reference, ``x0``, ``dt``, ``duration``, ``tau_max``,
        disturbance and current; default :data:`DEFAULT_SCENARIO`.  Its
        controller is not used.
    vehicle, trajectory, actuated : optional
        Override the scenario's (a preset name or Vehicle; a Trajectory or
        ``{kind = ...}`` table; a list of DOF names).
    control_period : float, optional
        Time of one step [s], a whole multiple of the scenario's ``dt``; default 0.1.
    time_limit : float, optional
        Episode length [s]; default the scenario's ``duration``.
    position_spread, heading_spread, velocity_spread : float, optional
        Initial-state spread [m], [rad], [m/s and rad/s]; defaults 1, 0.5, 0.1.
    current_speed : float or None, optional
        Largest speed of the random constant current [m/s], default 0.1; 0 for
        still water; None keeps the scenario's current.
    max_position_error : float, optional
        Termination threshold on the commanded-position error [m]; default 20.
    max_speed : float, optional
        Termination threshold on every body velocity [m/s, rad/s]; default 10.
    reward_weights : RewardWeights or mapping, optional
    render_mode : None or "rgb_array"

    Attributes
    ----------
    path : str
        ``"compiled"`` or ``"reference"``: how :meth:`step` integrates the
        plant (chosen from the scenario's ``path``, see the module notes).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: Scenario | str | Path = DEFAULT_SCENARIO,
        *,
        vehicle=None,
        trajectory=None,
        actuated=None,
        control_period: float = 0.1,
        time_limit: float | None = None,
        position_spread: float = 1.0,
        heading_spread: float = 0.5,
        velocity_spread: float = 0.1,
        current_speed: float | None = 0.1,
        max_position_error: float = 20.0,
        max_speed: float = 10.0,
        reward_weights: RewardWeights | Mapping[str, float] | None = None,
        render_mode: str | None = None,
    ) -> None:
        super().__init__()
        s = load_scenario(scenario)
        changes = {k: v for k, v in (("vehicle", vehicle), ("trajectory", trajectory), ("actuated", actuated))
                   if v is not None}
        # the scenario's controller is not used (the agent's action is the force): a callable that is never
        # called stands in for it, since it accepts every actuation split (a built-in law needs its own)
        self.scenario = s.replace(controller=CallableController(_agent_acts), **changes)
        s = self.scenario
        self.time_limit = s.duration if time_limit is None else as_float(time_limit, "time_limit", positive=True)
        self.control_period = as_float(control_period, "control_period", positive=True)
        if self.control_period > self.time_limit:
            raise ConfigError(f"control_period ({self.control_period:g} s) must not exceed the time limit "
                              f"({self.time_limit:g} s)", field="control_period")
        ratio = self.control_period / s.dt
        if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
            raise ConfigError(f"control_period ({self.control_period} s) must be a whole multiple of "
                              f"the scenario's dt ({s.dt} s)", field="control_period")
        self.substeps = int(round(ratio))
        self.max_steps = max(1, int(round(self.time_limit / self.control_period)))
        # every episode's scenario covers the time limit (a random current is realised over it); it
        # stores no history, so it records sparsely.  Built once here, so that a time limit the
        # simulator cannot cover (too many steps, a reference leaving the envelope) is refused now.
        try:
            self._episode = s.replace(duration=max(s.duration, self.time_limit), record_every=MAX_STEPS)
        except ConfigError as exc:
            raise type(exc)(f"time_limit ({self.time_limit:g} s): {exc}", field="time_limit") from None
        self.position_spread = as_float(position_spread, "position_spread", nonneg=True)
        self.heading_spread = as_float(heading_spread, "heading_spread", nonneg=True)
        self.velocity_spread = as_float(velocity_spread, "velocity_spread", nonneg=True)
        self.current_speed = None if current_speed is None else as_float(current_speed, "current_speed", nonneg=True)
        self.max_position_error = as_float(max_position_error, "max_position_error", positive=True)
        self.max_speed = as_float(max_speed, "max_speed", positive=True)
        self.reward_weights = _weights(reward_weights)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode must be None or one of {self.metadata['render_modes']}, "
                              f"got {render_mode!r}", field="render_mode")
        self.render_mode = render_mode
        # the scenario's current matters only when it is kept; otherwise episodes draw a built-in one
        kept = s if self.current_speed is None else s.replace(current=NoCurrent())
        self.path, self._stepper_class = _step_path(kept)

        self.actuated = s.actuated
        self.tau_max = np.array([s.tau_max[DOF_INDEX[d]] if math.isfinite(s.tau_max[DOF_INDEX[d]])
                                 else DEFAULT_TAU_MAX[d] for d in self.actuated])
        self.position_columns = [0, 1] + ([2] if "w" in self.actuated else [])
        self.action_space = spaces.Box(-1.0, 1.0, shape=(len(self.actuated),), dtype=np.float32)
        e, vel = self.max_position_error, self.max_speed
        high = np.array([e, e, e, 2 * vel, 2 * vel, 2 * vel, vel, vel, vel, vel, 1.0, 1.0, 2 * vel],
                        dtype=np.float32)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self._loop: ClosedLoop | None = None
        # the reference at every step time k * control_period, evaluated in vectorised blocks
        self._reference = ReferenceTable(s.trajectory, 2.0 * self.control_period)
        self._stepper = None
        self._x = np.zeros(8)
        self._steps = 0
        self._path: list[tuple[float, float]] = []
        self._figure = None

    # -- helpers ------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Time since the reset [s]."""
        return self._steps * self.control_period

    @property
    def state(self) -> np.ndarray:
        """A copy of the vehicle state ``[x, y, z, psi, u, v, w, r]``."""
        return self._x.copy()

    def _draw_initial_state(self) -> np.ndarray:
        rng = self.np_random
        x = np.array(self.scenario.x0, dtype=float)
        radius = self.position_spread * math.sqrt(rng.uniform())
        angle = rng.uniform(-math.pi, math.pi)
        x[0] += radius * math.cos(angle)
        x[1] += radius * math.sin(angle)
        dz = rng.uniform(-self.position_spread, self.position_spread)
        if "w" in self.actuated:
            x[2] += dz
        x[3] += rng.uniform(-self.heading_spread, self.heading_spread)
        x[NU] += rng.uniform(-self.velocity_spread, self.velocity_spread, size=4)
        return x

    def _errors(self, step: int, x: np.ndarray):
        """Observation entries, position error and heading error at ``t = step * control_period``."""
        eta_d, eta_d_dot, _ = self._reference.at(step)
        c, s = math.cos(x[3]), math.sin(x[3])
        ex, ey = x[0] - eta_d[0], x[1] - eta_d[1]
        u_d, v_d = c * eta_d_dot[0] + s * eta_d_dot[1], -s * eta_d_dot[0] + c * eta_d_dot[1]
        e_psi = float((x[3] - eta_d[3] + math.pi) % _TWO_PI - math.pi)
        obs = np.array([
            c * ex + s * ey, -s * ex + c * ey, x[2] - eta_d[2],
            x[4] - u_d, x[5] - v_d, x[6] - eta_d_dot[2],
            x[4], x[5], x[6], x[7], math.sin(e_psi), math.cos(e_psi), x[7] - eta_d_dot[3],
        ])
        position_error = float(np.linalg.norm(x[self.position_columns] - eta_d[self.position_columns]))
        return obs, position_error, e_psi

    def _observation(self, obs: np.ndarray) -> np.ndarray:
        return np.clip(obs.astype(np.float32), self.observation_space.low, self.observation_space.high)

    def _info(self, position_error: float, e_psi: float, tau_a: np.ndarray, diverged: bool) -> dict[str, Any]:
        return {"t": self.t, "position_error": position_error, "heading_error": e_psi,
                "tau": tau_a.copy(), "diverged": diverged}

    # -- Gymnasium API --------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
            raise ConfigTypeError(f"seed must be None or an integer >= 0, got {seed!r}", field="seed")
        if options is not None and not isinstance(options, Mapping):
            raise ConfigTypeError(f"options must be None or a mapping such as {{'x0': [...]}}, got {options!r}",
                                  field="options")
        super().reset(seed=None if seed is None else int(seed))
        options = dict(options or {})
        unknown = set(options) - {"x0"}
        if unknown:
            raise ConfigError(f"options: unknown reset option(s) {sorted(unknown)}; the only one is 'x0'",
                              field="options")
        x0 = self._draw_initial_state()
        if "x0" in options:
            x0 = np.array(as_vector(options["x0"], "options.x0", 8))
        if self.current_speed is None:
            current = self.scenario.current
        elif self.current_speed == 0.0:
            current = NoCurrent()
        else:
            current = ConstantCurrent(speed=float(self.np_random.uniform(0.0, self.current_speed)),
                                      direction=float(self.np_random.uniform(-math.pi, math.pi)))
        try:
            episode = self._episode.replace(x0=tuple(x0), current=current,
                                            seed=int(self.np_random.integers(0, 2**31 - 1)))
        except ConfigError as exc:  # a start outside the envelope
            prefix = "options." if "x0" in options else "the drawn initial state: "
            raise type(exc)(f"{prefix}{exc}", field=f"options.{exc.field}" if "x0" in options else exc.field) \
                from None
        self._loop = ClosedLoop.from_scenario(episode)
        self._stepper = None if self._stepper_class is None else self._stepper_class.from_loop(self._loop)
        self._x = x0
        self._steps = 0
        self._path = [(float(x0[0]), float(x0[1]))]
        obs, position_error, e_psi = self._errors(0, x0)
        return self._observation(obs), self._info(position_error, e_psi, np.zeros(len(self.actuated)), False)

    def step(self, action):
        if self._loop is None:
            raise RuntimeError("call reset() before step()")
        a = _action(action)
        if a.shape != self.action_space.shape:
            raise ConfigError(f"action must have {self.action_space.shape[0]} entries (one per actuated DOF "
                              f"{list(self.actuated)}), got {a.size}", field="action")
        tau_a = a * self.tau_max
        if self._stepper is not None:
            x = self._stepper.step(self._x, tau_a, self.t, self.scenario.dt, self.substeps)
        else:
            x = _rk4_held(self._loop.plant_rhs, self.t, self._x, tau_a, self.scenario.dt, self.substeps)
        self._steps += 1
        diverged = divergence_message(self.t, x) is not None
        if not diverged:
            self._x = x
            self._path.append((float(x[0]), float(x[1])))
        obs, position_error, e_psi = self._errors(self._steps, self._x)
        diverged = (diverged or position_error > self.max_position_error
                    or float(np.max(np.abs(self._x[NU]))) > self.max_speed)
        w = self.reward_weights
        heading = abs(e_psi) if "r" in self.actuated else 0.0
        reward = -(w.position * position_error + w.heading * heading + w.effort * float(np.mean(a * a)))
        if diverged:
            reward -= w.divergence
        truncated = not diverged and self._steps >= self.max_steps
        return (self._observation(obs), float(reward), bool(diverged), bool(truncated),
                self._info(position_error, e_psi, tau_a, diverged))

    def render(self):
        """A chart view of the path, the reference and the vehicle as an ``(H, W, 3)`` uint8 array.

        Axes as in :func:`auvsim.io.plotting.plot_trajectory_2d`: north ``x`` up,
        east ``y`` right, equal aspect.  It shows the reference over the whole
        episode (black dashed), the vehicle's path since the reset (red), the
        vehicle as a triangle pointing along its heading (``psi`` from north
        towards east, so ``psi = pi/2`` points right), and the reference point
        now (black dot).  None unless ``render_mode == "rgb_array"``.
        """
        if self.render_mode != "rgb_array":
            return None
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.patches import Polygon

        from auvsim.io.plotting import AUV_STYLE, DESIRED_STYLE
        from auvsim.vehicles.state import STATE_LABELS

        if self._figure is None:
            self._figure = Figure(figsize=(4.0, 4.0), dpi=100)
            FigureCanvasAgg(self._figure)
        fig = self._figure
        fig.clear()
        ax = fig.add_axes((0.17, 0.11, 0.79, 0.83))
        tr = self.scenario.trajectory
        times = np.linspace(0.0, self.time_limit, 400)
        ref = tr.evaluate(times)[0]
        now = tr.evaluate(self.t)[0]
        path = np.array(self._path) if self._path else self._x[None, :2]
        ax.plot(ref[:, 1], ref[:, 0], **DESIRED_STYLE)
        ax.plot(path[:, 1], path[:, 0], **AUV_STYLE)
        ax.plot([now[1]], [now[0]], "o", color="black", markersize=4)
        north, east, psi = self._x[0], self._x[1], self._x[3]
        span = max(float(np.ptp(ref[:, :2], axis=0).max()), float(np.ptp(path, axis=0).max()), 1.0)
        size = 0.04 * span
        c, s = math.cos(psi), math.sin(psi)
        body = [(2.0, 0.0), (-1.0, 0.8), (-1.0, -0.8)]  # (forward, starboard): a triangle along the heading
        # forward f and starboard b are north f c - b s and east f s + b c; drawn as (east, north)
        corners = [(east + size * (s * f + c * b), north + size * (c * f - s * b)) for f, b in body]
        ax.add_patch(Polygon(corners, closed=True, color=AUV_STYLE["color"]))
        ax.set_xlabel(STATE_LABELS["y"])
        ax.set_ylabel(STATE_LABELS["x"])
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"t = {self.t:.1f} s", fontsize=9)
        ax.grid(True)
        fig.canvas.draw()
        return np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()

    def close(self) -> None:
        self._figure = None
