"""Fins and propellers on a 6-DOF body (auvsim.actuators.body): their kernels against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from auvsim.actuators import BODY_ACTUATORS, REMUS100_ACTUATORS, Fin, Propeller
from auvsim.actuators.body import fin_forces, fin_rate, propeller_forces, propeller_rate
from auvsim.core.errors import ConfigError
from auvsim.vehicles.body6 import load_vehicle6
from auvsim.vehicles.model6 import model6, rhs6

PROPELLER, RUDDER, STERN = REMUS100_ACTUATORS


def _fin_run(fin, command, duration, dt=1e-4):
    """The fin's angle under a constant command, by RK4 on its rate kernel with a fine step."""
    p, delta, out = fin.pack(), 0.0, []
    for _ in range(int(round(duration / dt))):
        k1 = fin_rate(p, 0, delta, command)
        k2 = fin_rate(p, 0, delta + 0.5 * dt * k1, command)
        k3 = fin_rate(p, 0, delta + 0.5 * dt * k2, command)
        k4 = fin_rate(p, 0, delta + dt * k3, command)
        delta += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(delta)
    return np.array(out)


def test_a_fin_step_ramps_at_its_rate_limit_then_lags():
    """Step to 0.2 rad with a 0.1 s lag and a 0.5 rad/s limit: the lag would start at 2 rad/s, so the fin
    ramps at 0.5 rad/s until delta = 0.2 - 0.5 * 0.1 = 0.15 (t = 0.3 s), then closes in exponentially."""
    fin = Fin("f", forces={"N": -6.15}, max_angle=0.3, max_rate=0.5, time_constant=0.1)
    dt = 1e-4
    delta = _fin_run(fin, 0.2, 1.0, dt)
    t = dt * np.arange(1, delta.size + 1)
    t1 = 0.15 / 0.5
    expected = np.where(t <= t1, 0.5 * t, 0.2 - 0.05 * np.exp(-(t - t1) / 0.1))
    np.testing.assert_allclose(delta, expected, atol=1e-6)


def test_a_small_step_is_a_first_order_lag_and_a_large_one_stops_at_the_limit():
    fin = Fin("f", forces={"N": -6.15}, max_angle=0.26, max_rate=1.0, time_constant=0.1)
    delta = _fin_run(fin, 0.05, 0.5)  # 0.5 rad/s at the start: below the rate limit
    t = 1e-4 * np.arange(1, delta.size + 1)
    np.testing.assert_allclose(delta, 0.05 * (1 - np.exp(-t / 0.1)), atol=1e-9)
    assert _fin_run(fin, 2.0, 3.0)[-1] == pytest.approx(0.26, abs=1e-9)


def test_a_fin_makes_no_force_at_rest_and_the_sname_force_when_moving():
    tau = np.zeros(6)
    fin_forces(RUDDER.pack(), 0, math.radians(15.0), 0.0, tau)
    assert np.all(tau == 0.0)
    fin_forces(RUDDER.pack(), 0, 0.1, 1.5, tau)
    np.testing.assert_allclose(tau, [0, 9.64 * 2.25 * 0.1, 0, 0, 0, -6.15 * 2.25 * 0.1], rtol=1e-15)
    tau = np.zeros(6)
    fin_forces(STERN.pack(), 0, 0.1, -1.5, tau)  # going astern the force turns with the flow
    np.testing.assert_allclose(tau, [0, 0, 9.64 * 2.25 * 0.1, 0, 6.15 * 2.25 * 0.1, 0], rtol=1e-15)


def test_the_remus_propeller_fit_gives_the_thesis_cruise_thrust_and_torque_at_one_shaft_speed():
    n = math.sqrt(3.86 / PROPELLER.k_T)
    tau = np.zeros(6)
    propeller_forces(PROPELLER.pack(), 0, n, 1.5, tau)
    assert tau[0] == pytest.approx(3.86) and tau[3] == pytest.approx(-0.543, abs=0.01)
    assert n * 60 / (2 * math.pi) == pytest.approx(1497, abs=1)
    assert propeller_rate(PROPELLER.pack(), 0, 0.0, 1e6) == pytest.approx(PROPELLER.max_speed / 0.5)


def test_remus_at_a_constant_shaft_speed_reaches_the_root_of_thrust_equals_drag():
    """Centre of gravity at the origin and neutral, so nothing else moves: the shaft lags to n, the surge
    speed settles where k_T n|n| = -X_uu u|u|, and the torque spins the body until K_pp p|p| cancels it."""
    v = load_vehicle6("remus100").replace(B=299.0, W=299.0, r_g=(0.0, 0.0, 0.0))
    model, p, n_cmd = model6(v), PROPELLER.pack(), 120.0

    def f(t, y):
        tau = np.zeros(6)
        propeller_forces(p, 0, y[12], y[6], tau)
        return np.r_[rhs6(t, y[:12], tau, model), propeller_rate(p, 0, y[12], n_cmd)]

    sol = solve_ivp(f, (0, 200), np.zeros(13), method="DOP853", rtol=1e-10, atol=1e-10)
    assert sol.y[12, -1] == pytest.approx(n_cmd, rel=1e-9)
    assert sol.y[6, -1] == pytest.approx(math.sqrt(PROPELLER.k_T * n_cmd**2 / 1.62), rel=1e-6)
    assert sol.y[9, -1] == pytest.approx(-math.sqrt(abs(PROPELLER.k_Q) * n_cmd**2 / 0.130), rel=1e-6)


@pytest.mark.parametrize("build, field", [
    (lambda: Fin("r", forces={"Q": 1.0}, max_angle=0.2, max_rate=1.0, time_constant=0.1), "actuators.r.forces.Q"),
    (lambda: Fin("r", forces={}, max_angle=0.2, max_rate=1.0, time_constant=0.1), "actuators.r.forces"),
    (lambda: Fin("r", forces={"N": 1.0}, max_angle=0.0, max_rate=1.0, time_constant=0.1), "actuators.r.max_angle"),
    (lambda: Fin("r", forces={"N": "x"}, max_angle=0.2, max_rate=1.0, time_constant=0.1), "actuators.r.forces.N"),
    (lambda: Propeller("p", k_T=1.0, k_Q=0.0, max_speed=10.0, time_constant=0.0), "actuators.p.time_constant"),
    (lambda: Propeller("p", k_T=float("nan"), k_Q=0.0, max_speed=10.0, time_constant=0.1), "actuators.p.k_T"),
])
def test_bad_actuator_fields_are_named(build, field):
    with pytest.raises(ConfigError) as info:
        build()
    assert info.value.field == field


def test_the_registry_holds_every_kind_with_its_kernels():
    assert set(BODY_ACTUATORS) == {"fin", "propeller"}
    assert BODY_ACTUATORS["fin"].rate_kernel is fin_rate and BODY_ACTUATORS["propeller"].forces_kernel is propeller_forces
