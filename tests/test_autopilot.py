"""The heading autopilot: a law written once, as a kernel, run by both engines.

Independent answers: the closed loop against a DOP853 run of the matrix form of
the model with the law written here in NumPy; the equilibrium under a constant
disturbance moment (the integral cancels it); anti-windup against no
anti-windup; the error paths.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from auvsim import ConfigError, load_scenario, load_vehicle, simulate
from auvsim.control import CONTROLLERS, HeadingAutopilot
from auvsim.simulation.compiled.pack import supports
from auvsim.vehicles.model import rhs as model_rhs

HEADING = 0.5  # rad, the line's heading
SPEED = 1.0    # m/s


def _line_scenario(actuated=("u", "r"), **changes):
    base = load_scenario("paper-circle-2d").replace(
        vehicle="vu2023-consistent", actuated=actuated, controller=HeadingAutopilot(),
        trajectory={"kind": "line", "start": [0.0, 0.0, 0.0], "heading": HEADING, "speed": SPEED},
        x0=(0.0,) * 8, duration=60.0)
    return base.replace(**changes)


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def _dop853_closed_loop(s, cfg: HeadingAutopilot):
    """The autopilot on the line, written again in NumPy, on the matrix-form model, by DOP853."""
    vehicle = load_vehicle("vu2023-consistent")
    act = s.actuated
    gains_u, gains_psi = (cfg.kp_u, cfg.ki_u), (cfg.kp_psi, cfg.ki_psi, cfg.kd_psi)

    def f(t, X):
        x, z = X[:8], X[8:]
        tau = np.zeros(4)
        zdot = []
        k = 0
        if "u" in act:
            e = x[4] - SPEED
            tau[0] = -(gains_u[0] * e + gains_u[1] * z[k])
            zdot.append(e)
            k += 1
        e = _wrap(x[3] - HEADING)
        tau[3] = -(gains_psi[0] * e + gains_psi[1] * z[k] + gains_psi[2] * x[7])
        zdot.append(e)
        return np.concatenate([model_rhs(t, x, tau, vehicle), zdot])

    n_z = 1 + ("u" in act)
    t_eval = np.arange(0, s.duration + s.dt / 2, s.dt)
    sol = solve_ivp(f, (0.0, s.duration), np.zeros(8 + n_z), method="DOP853", rtol=1e-11, atol=1e-12,
                    t_eval=t_eval)
    assert sol.success
    return sol.y[:8].T


@pytest.mark.parametrize("actuated", [("r",), ("u", "r")])
@pytest.mark.parametrize("path", ["reference", "compiled"])
def test_closed_loop_matches_an_independent_dop853_run(actuated, path):
    s = _line_scenario(actuated, path=path)
    r = simulate(s)
    assert r.success and (path != "compiled" or "compiled" in r.message)
    want = _dop853_closed_loop(s, s.controller)
    got = np.hstack([r.eta, r.nu])
    scale = np.maximum(np.abs(want).max(axis=0), 1e-3)
    assert np.max(np.abs(got - want) / scale) < 1e-6  # RK4 at 0.01 s against DOP853 at 1e-11 (7e-7 seen)


def test_heading_and_speed_converge_on_the_line():
    """Speed settles fast; the heading error decays with the vehicle's slow sway mode (Munk moment of v)."""
    r = simulate(_line_scenario(duration=200.0))
    error = np.abs(_wrap(r.eta[:, 3] - HEADING))
    assert error[-1] < 1e-3 and error[-1] < 0.5 * error[10000]  # still shrinking from t = 100 s to 200 s
    assert abs(r.nu[-1, 0] - SPEED) < 1e-6


def test_integral_cancels_a_constant_disturbance_moment():
    """At equilibrium (r = 0, psi = psi_d) the yaw moment is exactly minus the disturbance's."""
    d_r = 0.8  # N m
    s = _line_scenario(("r",), duration=300.0, disturbance={"kind": "constant", "force": [0.0, 0.0, 0.0, d_r]})
    r = simulate(s)
    assert abs(_wrap(r.eta[-1, 3] - HEADING)) < 1e-5
    assert r.tau[-1, 3] == pytest.approx(-d_r, rel=1e-4)


def _overshoot(r):
    return float(np.max(r.eta[:, 3]) - HEADING)


def test_anti_windup_limits_the_overshoot_of_a_saturated_turn():
    """A 1.5 rad turn with the yaw moment limited to 0.5 N m: back-calculation overshoots less."""
    cfg = HeadingAutopilot(ki_psi=2.0)
    base = _line_scenario(("r",), duration=120.0, tau_max=(math.inf, math.inf, math.inf, 0.5),
                          trajectory={"kind": "line", "start": [0.0, 0.0, 0.0], "heading": 1.5, "speed": 1.0})
    with_aw = simulate(base.replace(controller=cfg))
    without = simulate(base.replace(controller=HeadingAutopilot(ki_psi=2.0, t_track=1e12)))
    assert with_aw.metrics["saturation_fraction"] > 0.0
    assert np.all(np.abs(with_aw.tau[:, 3]) <= 0.5)
    over_aw = float(np.max(with_aw.eta[:, 3]) - 1.5)
    over_no = float(np.max(without.eta[:, 3]) - 1.5)
    assert over_aw < 0.5 * over_no


@pytest.mark.parametrize("actuated", [("r",), ("u", "r"), ("u", "v", "r"), ("u", "w", "r")])
def test_both_engines_agree_for_every_split_with_yaw(actuated):
    s = _line_scenario(actuated, duration=30.0, trajectory={"kind": "line", "start": [0.0, 0.0, 2.0],
                                                             "heading": HEADING, "speed": SPEED, "dive_rate": 0.05})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no fallback
        a = simulate(s.replace(path="compiled"))
    b = simulate(s.replace(path="reference"))
    assert a.success and b.success
    for name in ("eta", "nu", "tau"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.max(np.abs(x - y)) <= 1e-9 * max(1.0, np.max(np.abs(y)))


def test_sway_and_untracked_forces_are_zero():
    r = simulate(_line_scenario(("u", "v", "r"), duration=10.0))
    assert np.all(r.tau[:, 1] == 0.0) and np.any(r.tau[:, 3] != 0.0)


def test_needs_yaw_actuated():
    with pytest.raises(ConfigError, match="needs r actuated") as err:
        simulate(_line_scenario(("u", "v")))
    assert err.value.field == "actuated"


@pytest.mark.parametrize("key", ["kp_psi", "ki_psi", "kd_psi", "kp_u", "ki_u", "kp_z", "ki_z", "kd_z", "t_track"])
def test_gains_must_be_positive_and_named(key):
    with pytest.raises(ConfigError, match=f"controller.{key}"):
        HeadingAutopilot(**{key: -1.0})


def test_registered_and_compiled_by_its_registry_entry_alone():
    assert CONTROLLERS["heading-autopilot"] is HeadingAutopilot
    assert supports(_line_scenario()) is None
