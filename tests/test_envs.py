"""``auvsim.envs.TrackingEnv`` against Gymnasium's own checker and independent integrations."""

import dataclasses
import math
import re
import sys
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from agreement import FLOAT32_STEP, SIGNAL_RTOL, assert_signal_agrees, scale  # noqa: E402
from auvsim import ConfigError, ConfigTypeError, load_scenario, rhs  # noqa: E402
from auvsim.core.errors import KernelBuildError  # noqa: E402
from auvsim.environment.currents import ConstantCurrent  # noqa: E402
from auvsim.environment.disturbances import ConstantDisturbance  # noqa: E402
from auvsim.envs import DEFAULT_TAU_MAX, ENV_ID, OBSERVATION_NAMES, RewardWeights, TrackingEnv  # noqa: E402
from auvsim.envs.tracking import _rk4_held  # noqa: E402
from auvsim.simulation.closed_loop import ClosedLoop  # noqa: E402

QUIET = dict(position_spread=0.0, heading_spread=0.0, velocity_spread=0.0, current_speed=0.0)


def test_importing_auvsim_envs_registers_the_environment():
    env = gymnasium.make(ENV_ID, time_limit=2.0)
    assert ENV_ID == "auvsim/Tracking-v0"
    assert isinstance(env.unwrapped, TrackingEnv)
    assert env.unwrapped.time_limit == 2.0
    env.close()


@pytest.mark.parametrize("kwargs", [{}, {"render_mode": "rgb_array"}], ids=["plain", "rgb_array"])
def test_gymnasium_check_env_passes_without_warnings(kwargs):
    env = gymnasium.make(ENV_ID, time_limit=5.0, **kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_spaces_follow_the_split():
    env = TrackingEnv("paper-circle-3d", time_limit=1.0)
    assert env.action_space.shape == (3,) and env.action_space.dtype == np.float32
    assert (env.action_space.low == -1).all() and (env.action_space.high == 1).all()
    assert env.observation_space.shape == (len(OBSERVATION_NAMES),) == (13,)
    assert env.observation_space.dtype == np.float32
    assert np.isfinite(env.observation_space.high).all()


def test_same_seed_gives_identical_episodes_and_another_seed_does_not():
    def episode(seed):
        env = TrackingEnv(time_limit=3.0)
        env.action_space.seed(7)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(20):
            obs, reward, *_ = env.step(env.action_space.sample())
            out.append(np.r_[obs, reward])
        return np.concatenate(out)

    a, b = episode(11), episode(11)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, episode(12))


def test_reset_draws_within_the_spreads_around_the_scenario_x0():
    env = TrackingEnv(position_spread=2.0, heading_spread=0.3, velocity_spread=0.05, time_limit=1.0)
    x0 = np.array(load_scenario("lqr-circle").x0)
    states = []
    for seed in range(40):
        env.reset(seed=seed)
        states.append(env.state)
    d = np.array(states) - x0
    assert np.hypot(d[:, 0], d[:, 1]).max() <= 2.0 and np.hypot(d[:, 0], d[:, 1]).max() > 1.0
    assert (d[:, 2] == 0).all()  # heave is not actuated: depth is not perturbed
    assert np.abs(d[:, 3]).max() <= 0.3 and np.abs(d[:, 4:]).max() <= 0.05
    assert len({tuple(s) for s in states}) == 40


def test_observation_at_the_preset_initial_state():
    # lqr-circle: at rest at (11, 0) heading 0, while the reference is at (10, 0) moving +y at 0.5 m/s
    # with heading pi/2 and yaw rate 0.05 rad/s
    obs, info = TrackingEnv(**QUIET).reset(seed=0)
    expected = dict(zip(OBSERVATION_NAMES, [1.0, 0.0, 0.0, 0.0, -0.5, 0.0, 0, 0, 0, 0, -1.0, 0.0, -0.05]))
    np.testing.assert_allclose(obs, [expected[n] for n in OBSERVATION_NAMES], atol=1e-6)
    assert info["position_error"] == pytest.approx(1.0)


def test_step_integrates_the_plant_with_the_force_held(consistent):
    env = TrackingEnv(**QUIET, control_period=0.2)
    env.reset(seed=0, options={"x0": [11.0, 0.0, 0.0, 0.3, 0.2, -0.1, 0.0, 0.01]})
    x_start = env.state
    action = np.array([0.5, -0.25], dtype=np.float32)
    _, _, terminated, truncated, info = env.step(action)
    np.testing.assert_allclose(info["tau"], [50.0, -25.0])
    sol = solve_ivp(lambda t, x: rhs(t, x, [50.0, -25.0, 0.0, 0.0], consistent), (0.0, 0.2), x_start,
                    method="DOP853", rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(env.state, sol.y[:, -1], atol=1e-9)
    assert info["t"] == pytest.approx(0.2) and not terminated and not truncated


def test_actions_are_clipped_and_scaled_by_the_limits():
    env = TrackingEnv(**QUIET, time_limit=1.0)
    env.reset(seed=0)
    assert env.step(np.array([3.0, -1.0]))[4]["tau"].tolist() == [DEFAULT_TAU_MAX["u"], -DEFAULT_TAU_MAX["v"]]
    limited = load_scenario("lqr-line").replace(tau_max={"u": 30.0}, actuated=["u", "v", "r"])
    env = TrackingEnv(limited, **QUIET, time_limit=1.0)
    env.reset(seed=0)
    assert env.step(np.array([1.0, 1.0, -1.0]))[4]["tau"].tolist() == [30.0, 100.0, -20.0]


def test_reward_is_minus_weighted_error_and_effort():
    env = TrackingEnv(**QUIET, reward_weights={"position": 2.0, "effort": 0.5}, time_limit=1.0)
    env.reset(seed=0)
    action = np.array([0.2, -0.6])
    _, reward, *_ = env.step(action)
    eta_d = env.scenario.trajectory.evaluate(0.1)[0]
    error = math.hypot(env.state[0] - eta_d[0], env.state[1] - eta_d[1])
    assert reward == pytest.approx(-(2.0 * error + 0.5 * np.mean(action**2)), rel=1e-6)
    silent = TrackingEnv(**QUIET, reward_weights=RewardWeights(position=0.0, effort=0.0), time_limit=1.0)
    silent.reset(seed=0)
    assert silent.step(action)[1] == 0.0


def test_episode_terminates_on_divergence_and_truncates_at_the_time_limit():
    env = TrackingEnv(**QUIET, max_position_error=0.5)
    env.reset(seed=0)  # starts 1 m off the reference
    _, reward, terminated, truncated, info = env.step(np.zeros(2))
    assert terminated and not truncated and info["diverged"] and reward < -100.0
    env = TrackingEnv(**QUIET, time_limit=0.3)
    env.reset(seed=0)
    ends = [env.step(np.zeros(2))[2:4] for _ in range(3)]
    assert ends == [(False, False), (False, False), (False, True)]


def test_rgb_array_render_shows_path_reference_and_vehicle():
    env = TrackingEnv(**QUIET, render_mode="rgb_array", time_limit=20.0)
    env.reset(seed=0)
    for _ in range(30):
        env.step(np.array([0.3, 0.3]))
    image = env.render()
    assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3
    red = (image[:, :, 0] > 200) & (image[:, :, 1] < 60) & (image[:, :, 2] < 60)
    black = image.max(axis=2) < 60
    assert red.sum() > 50 and black.sum() > 50
    assert TrackingEnv(time_limit=1.0).render() is None


@pytest.mark.parametrize("psi", [0.0, math.pi / 2, math.pi / 6, -2.5])
def test_render_is_a_chart_north_up_east_right_with_the_vehicle_along_its_heading(psi):
    env = TrackingEnv(**QUIET, render_mode="rgb_array", time_limit=20.0)
    north, east = 3.0, -2.0
    env.reset(seed=0, options={"x0": [north, east, 0.0, psi, 0.0, 0.0, 0.0, 0.0]})
    env.render()
    (ax,) = env._figure.axes
    assert ax.get_xlabel() == "east y [m]" and ax.get_ylabel() == "north x [m]" and ax.get_aspect() == 1.0
    assert not ax.xaxis_inverted() and not ax.yaxis_inverted()
    ref, path, now = ax.get_lines()
    times = np.linspace(0.0, 20.0, 400)
    expected = env.scenario.trajectory.evaluate(times)[0]
    assert np.array_equal(ref.get_xdata(), expected[:, 1]) and np.array_equal(ref.get_ydata(), expected[:, 0])
    assert (path.get_xdata()[0], path.get_ydata()[0]) == (east, north)
    (triangle,) = ax.patches
    corners = triangle.get_xy()[:3]  # (east, north) of the tip and the two rear corners
    tip = corners[0] - corners[1:].mean(axis=0)
    # psi is measured from north towards east: the tip points (east, north) = (sin psi, cos psi)
    assert np.allclose(tip / np.linalg.norm(tip), [math.sin(psi), math.cos(psi)], rtol=0, atol=1e-12)
    # the starboard rear corner lies to the right of the heading (clockwise from it on a chart)
    starboard = corners[1] - corners[1:].mean(axis=0)
    assert tip[0] * starboard[1] - tip[1] * starboard[0] < 0


@pytest.mark.parametrize("kwargs,field", [
    ({"control_period": 0.015}, "control_period"),
    ({"position_spread": -1.0}, "position_spread"),
    ({"max_position_error": 0.0}, "max_position_error"),
    ({"reward_weights": {"positon": 1.0}}, "reward_weights.positon"),
    ({"reward_weights": {"effort": -1.0}}, "reward_weights.effort"),
    ({"render_mode": "human"}, "render_mode"),
])
def test_bad_settings_name_their_field(kwargs, field):
    with pytest.raises(ConfigError, match=field) as info:
        TrackingEnv(**kwargs)
    assert info.value.field == field


def test_bad_action_and_reset_option_are_refused():
    env = TrackingEnv(time_limit=1.0)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    with pytest.raises(ConfigError, match="action must have 2 entries"):
        env.step(np.zeros(3))
    with pytest.raises(ConfigError, match="options"):
        env.reset(options={"start": 1})


# -- execution path: the compiled stepper against the NumPy one ---------------------------------------
HeldStepper = pytest.importorskip("auvsim.simulation.compiled").HeldStepper
GRID_CURRENT = {"kind": "gauss-markov", "speed": 0.3, "speed_std": 0.1, "direction_std": 0.5, "step": 0.7}
EPISODES = {
    "random force, drawn constant current": dict(
        scenario=load_scenario("lqr-circle").replace(disturbance={"kind": "random", "std": 3.0}), kwargs={}),
    "sinusoid force, gauss-markov current on a grid": dict(
        scenario=load_scenario("lqr-circle").replace(disturbance={"kind": "sinusoid"}, current=GRID_CURRENT),
        kwargs=dict(current_speed=None)),
    "heading actuated, line, both": dict(
        scenario=load_scenario("lqr-line").replace(actuated=("u", "v", "r"), disturbance={"kind": "random"},
                                                   current=GRID_CURRENT),
        kwargs=dict(current_speed=None, control_period=0.05)),
}


def _episode(env, seed):
    """Every state, observation and reward of one episode under seeded random actions."""
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    states, observations, rewards = [env.state], [obs], []
    while True:
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        states.append(env.state)
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            return np.array(states), np.array(observations), np.array(rewards)


def assert_episodes_agree(a, b, weights):
    """Two episodes (states, observations, rewards) of the compiled and the reference stepper agree.

    The paths differ by an ulp now and then (``tests/agreement.py``), so: states to
    SIGNAL_RTOL of max |state|; observations, float32 casts of float64 values, to that plus
    one float32 rounding step; rewards to what the state tolerance lets them move,
    ``(sqrt(3) w_position + w_heading) d_state`` (a position error is 1-Lipschitz in up to
    3 coordinates, a wrapped heading error in psi).  The episodes must have the same length.
    """
    states, observations, rewards = zip(a, b)
    assert_signal_agrees(*states, "state")
    assert_signal_agrees(*observations, "observation", rtol=SIGNAL_RTOL + FLOAT32_STEP)
    assert rewards[0].shape == rewards[1].shape
    d_state = SIGNAL_RTOL * scale(states[1])
    np.testing.assert_allclose(rewards[0], rewards[1], rtol=0,
                               atol=(math.sqrt(3) * weights.position + weights.heading) * d_state)


@pytest.mark.parametrize("case", EPISODES)
def test_compiled_and_reference_steps_agree_over_an_episode(case):
    s, kwargs = EPISODES[case]["scenario"], EPISODES[case]["kwargs"]
    fast = TrackingEnv(s, time_limit=8.0, **kwargs)
    slow = TrackingEnv(s.replace(path="reference"), time_limit=8.0, **kwargs)
    assert (fast.path, slow.path) == ("compiled", "reference")
    a, b = _episode(fast, 3), _episode(slow, 3)
    assert len(a[2]) == fast.max_steps  # a whole episode, to truncation
    assert np.ptp(a[0][:, 0]) > 1.0  # the vehicle moved
    assert_episodes_agree(a, b, fast.reward_weights)


def test_held_stepper_agrees_with_rk4_on_plant_rhs_with_disturbance_and_grid_current():
    s = load_scenario("lqr-line").replace(actuated=("u", "v", "w"), disturbance={"kind": "random", "std": 2.0},
                                          current=GRID_CURRENT, seed=4, duration=30.0)
    loop = ClosedLoop.from_scenario(s)
    assert loop.current.speed.size > 2 and loop.disturbance.amplitude.shape[0] > 1
    stepper = HeldStepper.from_scenario(s)
    rng = np.random.default_rng(1)
    x_fast = x_ref = np.array([0.5, 1.0, -0.5, 0.2, 0.3, -0.1, 0.05, 0.02])
    for k in range(40):  # 0.37 s per call: calls start between the current's samples
        tau = rng.uniform(-40.0, 40.0, size=3)
        x_in, x_copy = x_fast, x_fast.copy()
        x_fast = stepper.step(x_in, tau, 0.37 * k, 0.0185, 20)
        np.testing.assert_array_equal(x_in, x_copy)  # the input is not modified
        x_ref = _rk4_held(loop.plant_rhs, 0.37 * k, x_ref, tau, 0.0185, 20)
        assert_signal_agrees(x_fast, x_ref, f"state after call {k}")
    assert np.abs(x_fast - x_copy).max() > 0.1
    same = stepper.step(x_fast, tau, 1.0, 0.01, 0)  # no step: the state itself, in a new array
    assert same is not x_fast
    np.testing.assert_array_equal(same, x_fast)


def test_a_compiled_engine_that_cannot_be_built_is_loud_and_the_reference_steps_agree(monkeypatch):
    """A broken compiled engine is never hidden behind the reference steps: the env refuses to
    start and names it; asked for path = 'reference', it steps as the compiled one did."""
    env = TrackingEnv(time_limit=2.0)
    compiled = _episode(env, 5)
    monkeypatch.setitem(sys.modules, "auvsim.simulation.compiled", None)  # as when the kernel cannot load
    with pytest.raises(KernelBuildError, match=r"auvsim\.simulation\.compiled\) could not be built") as info:
        TrackingEnv(time_limit=2.0)
    assert info.value.component == "auvsim.simulation.compiled"
    env = TrackingEnv(load_scenario("lqr-circle").replace(path="reference"), time_limit=2.0)
    assert env.path == "reference"
    assert_episodes_agree(compiled, _episode(env, 5), env.reward_weights)


@dataclasses.dataclass(frozen=True)
class _MyPush(ConstantDisturbance):
    """A user-defined disturbance: the kernel does not know its code."""


@dataclasses.dataclass(frozen=True)
class _MyCurrent(ConstantCurrent):
    """A user-defined current: the kernel does not know its code."""


def test_a_plant_the_kernel_cannot_step_uses_the_reference_path():
    s = load_scenario("lqr-circle").replace(disturbance=_MyPush(force=(1.0, 0.0, 0.0, 0.0)))
    env = TrackingEnv(s, time_limit=1.0)
    assert env.path == "reference"
    env.reset(seed=0)
    assert not env.step(np.zeros(2))[2]
    with pytest.raises(ConfigError, match="disturbance _MyPush has no compiled implementation") as info:
        TrackingEnv(s.replace(path="compiled"))
    assert info.value.field == "path"
    with pytest.raises(ConfigError, match="disturbance _MyPush") as info:
        HeldStepper.from_scenario(s)
    assert info.value.field == "path"
    # a scenario's current counts only when the episodes keep it (current_speed=None)
    s = load_scenario("lqr-circle").replace(current=_MyCurrent())
    assert TrackingEnv(s).path == "compiled"
    assert TrackingEnv(s, current_speed=None).path == "reference"


@pytest.mark.parametrize("field,value,error", [
    ("x", np.zeros(7), ConfigError),
    ("tau_a", np.zeros(3), ConfigError),
    ("t0", "now", TypeError),
    ("dt", 0.0, ConfigError),
    ("dt", float("nan"), ConfigError),
    ("n_sub", -1, ConfigError),
    ("n_sub", 2.5, TypeError),
])
def test_held_stepper_refuses_bad_arguments_by_name(field, value, error):
    stepper = HeldStepper.from_scenario("lqr-circle")
    call = {"x": np.zeros(8), "tau_a": np.zeros(2), "t0": 0.0, "dt": 0.01, "n_sub": 10, field: value}
    with pytest.raises(error, match=field) as info:
        stepper.step(**call)
    assert info.value.field == field


# -- bad input (issue 14, items 15 and 16) ---------------------------------------------------------
@pytest.mark.parametrize("action, error, fragment", [
    ([np.nan, 0.0], ConfigError, "action must be finite, got [nan, 0.0]"),
    ([np.inf, 0.0], ConfigError, "action must be finite"),
    (np.array([0.5 + 1j, 0.0]), ConfigTypeError, "action must be real numbers"),
    (["left", "right"], ConfigTypeError, "action must be real numbers"),
    (None, ConfigTypeError, "action must be real numbers"),
])
def test_non_finite_or_non_real_actions_are_refused(action, error, fragment):
    env = TrackingEnv(time_limit=1.0)
    env.reset(seed=0)
    state = env.state
    with pytest.raises(error) as info:
        env.step(action)
    assert fragment in str(info.value) and info.value.field == "action"
    np.testing.assert_array_equal(env.state, state)  # nothing was integrated


@pytest.mark.parametrize("kwargs, field, fragment", [
    ({"control_period": 1e300}, "control_period", "must not exceed the time limit"),
    ({"time_limit": 1e300}, "time_limit", "integration steps, more than the limit"),
    # a 0.5 m/s line leaves the envelope (|x| <= 1e6 m) after 2e6 s
    ({"scenario": "lqr-line", "time_limit": 5e6}, "time_limit", "beyond the simulator's envelope (1e+06 m)"),
])
def test_a_step_or_episode_the_simulator_cannot_cover_is_refused_at_construction(kwargs, field, fragment):
    with pytest.raises(ConfigError, match=re.escape(fragment)) as info:
        TrackingEnv(**kwargs)
    assert info.value.field == field


@pytest.mark.parametrize("kwargs, field, error", [
    ({"options": "x0"}, "options", ConfigTypeError),
    ({"options": ["x0"]}, "options", ConfigTypeError),
    ({"seed": "7"}, "seed", ConfigTypeError),
    ({"seed": -1}, "seed", ConfigTypeError),
    ({"options": {"x0": [0, 0, 0, 0, 1e9, 0, 0, 0]}}, "options.x0.u", ConfigError),
    ({"options": {"x0": [0, 0, 0]}}, "options.x0", ConfigError),
])
def test_reset_refuses_bad_arguments_by_name(kwargs, field, error):
    env = TrackingEnv(time_limit=1.0)
    with pytest.raises(error) as info:
        env.reset(**kwargs)
    assert info.value.field == field


# -- any actuation split, and the 6-DOF torpedo's path-following environment (issue 13) ------------------
@pytest.mark.parametrize("split", [("u", "r"), ("u",), ("r",), ("u", "w", "r"), ("v", "w")])
def test_every_actuation_split_resets_steps_and_passes_check_env(split):
    env = gymnasium.make(ENV_ID, actuated=split, time_limit=2.0).unwrapped  # ("u", "r") crashed at reset
    obs, _ = env.reset(seed=1)
    assert env.action_space.shape == (len(split),) and obs.shape == (13,)
    a = np.full(len(split), 0.5, dtype=np.float32)
    _, _, _, _, info = env.step(a)
    np.testing.assert_allclose(info["tau"], 0.5 * env.tau_max)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    assert [str(w.message) for w in caught] == []


def test_the_torpedo_environment_passes_check_env_and_steps_its_actuators():
    from auvsim.envs import ENV_ID6, PathFollowingEnv6
    from auvsim.simulation.six_dof import LinearFeedback6, simulate6
    from auvsim.vehicles.model6 import model6

    env = gymnasium.make(ENV_ID6, time_limit=20.0).unwrapped
    assert isinstance(env, PathFollowingEnv6)
    assert env.observation_names[:2] == ("cross_track_error", "vertical_track_error")
    assert env.observation_names[-3:] == ("propeller", "rudder", "stern_planes")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    assert [str(w.message) for w in caught] == []
    obs, info = env.reset(seed=4)
    assert abs(obs[0]) <= env.position_spread and info["leg"] == 0
    x0, a0 = env._x.copy(), env._a.copy()
    action = np.array([1.0, -1.0, 0.0], dtype=np.float32)  # full shaft speed, full rudder one way, planes centred
    obs, reward, terminated, truncated, info = env.step(action)
    lo, hi = env._lo, env._hi
    np.testing.assert_allclose(info["commands"], [hi[0], lo[1], 0.5 * (lo[2] + hi[2])])
    # one step is the 6-DOF run with those commands held: the same run, made directly
    s = env.scenario
    direct = simulate6(model6(s.trimmed_vehicle()), x0, 0.1, s.dt, LinearFeedback6(tau0=(*info["commands"], 0, 0, 0)),
                       current=s.current, actuators=s.actuators(), a0=a0, commands="direct")
    np.testing.assert_array_equal(env._x, direct.x[-1])
    assert obs[0] == pytest.approx(info["cross_track_error"], rel=1e-6) and not terminated
    assert reward < 0 and obs[-2] < obs[-1]  # the rudder is on its way to -1 of its range


def test_the_torpedo_environment_is_reproducible_and_refuses_bad_input():
    from auvsim.envs import PathFollowingEnv6

    def episode(seed):
        env = PathFollowingEnv6(time_limit=3.0)
        env.action_space.seed(3)
        out = [env.reset(seed=seed)[0]]
        for _ in range(10):
            out.append(env.step(env.action_space.sample())[0])
        return np.array(out)

    np.testing.assert_array_equal(episode(5), episode(5))
    assert not np.array_equal(episode(5), episode(6))
    env = PathFollowingEnv6(time_limit=3.0)
    with pytest.raises(RuntimeError):
        env.step(np.zeros(3))
    env.reset(seed=0)
    with pytest.raises(ConfigError) as info:
        env.step(np.zeros(2))
    assert info.value.field == "action"
    with pytest.raises(ConfigError) as info:
        PathFollowingEnv6("remus-turn")
    assert info.value.field == "scenario"
    with pytest.raises(ConfigError) as info:
        PathFollowingEnv6(control_period=0.015)
    assert info.value.field == "control_period"
