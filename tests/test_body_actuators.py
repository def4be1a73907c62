"""Fins and propellers on a 6-DOF body (auvsim.actuators.body): their kernels against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from auvsim.actuators import BODY_ACTUATORS, Fin, Propeller, Thruster
from auvsim.actuators.body import fin_forces, fin_rate, propeller_forces, propeller_rate
from auvsim.core.errors import ConfigError
from auvsim.vehicles.body6 import load_vehicle6
from auvsim.vehicles.model6 import model6, rhs6
from auvsim.simulation.integrate6 import SCRATCH6

REMUS100_ACTUATORS = load_vehicle6("remus100").actuators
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
    (lambda: Fin("rud", forces={"Q": 1.0}, max_angle=0.2, max_rate=1.0, time_constant=0.1), "actuators.rud.forces.Q"),
    (lambda: Fin("rud", forces={}, max_angle=0.2, max_rate=1.0, time_constant=0.1), "actuators.rud.forces"),
    (lambda: Fin("rud", forces={"N": 1.0}, max_angle=0.0, max_rate=1.0, time_constant=0.1), "actuators.rud.max_angle"),
    (lambda: Fin("rud", forces={"N": "x"}, max_angle=0.2, max_rate=1.0, time_constant=0.1), "actuators.rud.forces.N"),
    (lambda: Propeller("shaft", k_T=1.0, k_Q=0.0, max_speed=10.0, time_constant=0.0), "actuators.shaft.time_constant"),
    (lambda: Propeller("shaft", k_T=float("nan"), k_Q=0.0, max_speed=10.0, time_constant=0.1), "actuators.shaft.k_T"),
])
def test_bad_actuator_fields_are_named(build, field):
    with pytest.raises(ConfigError) as info:
        build()
    assert info.value.field == field


def test_the_registry_holds_every_kind_with_its_kernels():
    assert set(BODY_ACTUATORS) == {"fin", "propeller", "thruster"}
    assert BODY_ACTUATORS["fin"].rate_kernel is fin_rate and BODY_ACTUATORS["propeller"].forces_kernel is propeller_forces


# -- in the 6-DOF engine ----------------------------------------------------------------------
def _evaluate(demand, u, states):
    """Commands and force of REMUS 100's actuators for a demand, at surge speed u and the given states."""
    from auvsim.simulation.integrate6 import _evaluate as evaluate
    from auvsim.simulation.six_dof import _pack_actuators

    pa, ia, _ = _pack_actuators(REMUS100_ACTUATORS)
    q = np.zeros(102)
    q[:6] = demand  # a law of only feed-forward: the demand itself
    X = np.zeros(28)
    X[6], X[12:15] = u, states
    tau, c = np.zeros(6), np.zeros(8)
    evaluate(q, pa, ia, np.zeros(3), 0.0, X, tau, np.zeros(6), c, np.zeros(SCRATCH6), np.zeros(8))
    return c[:3], tau


def test_allocation_then_the_actuators_give_the_demand_inside_the_limits_and_the_nearest_outside():
    demand = np.array([3.0, 0.0, 0.0, 0.0, 1.2, -0.8])
    c, _ = _evaluate(demand, 1.5, np.zeros(3))
    _, tau = _evaluate(demand, 1.5, c)  # each actuator at its command: the steady state of its lag
    assert tau[0] == pytest.approx(3.0) and tau[4] == pytest.approx(1.2) and tau[5] == pytest.approx(-0.8)
    assert tau[1] == pytest.approx(9.64 / -6.15 * -0.8) and tau[3] == pytest.approx(PROPELLER.k_Q / PROPELLER.k_T * 3.0)
    big = np.array([3.0, 0.0, 0.0, 0.0, 0.0, -50.0])  # beyond the rudder at 15 deg
    c, _ = _evaluate(big, 1.5, np.zeros(3))
    steady = [c[0], RUDDER.max_angle * np.sign(c[1]), 0.0]  # where the rudder's rate kernel takes it
    _, tau = _evaluate(big, 1.5, steady)
    assert c[1] > RUDDER.max_angle  # the demand needs 3.6 rad: the nearest the rudder can do is its limit
    assert tau[5] == pytest.approx(-6.15 * 2.25 * RUDDER.max_angle)
    c, _ = _evaluate(demand, 0.0, np.zeros(3))
    assert c[1] == 0.0 and c[2] == 0.0  # at rest no fin is asked for anything


def test_remus_steered_by_its_rudder_and_stern_planes_turns_on_both_engines():
    import auvsim
    from auvsim.simulation.scenario6 import Autopilot6

    v = load_vehicle6("remus100").replace(B=299.0)
    law = Autopilot6(speed=1.5, heading_rate=0.05).law(v)
    x0, a0 = np.r_[np.zeros(6), 1.5, np.zeros(5)], [math.sqrt(3.86 / PROPELLER.k_T), 0.0, 0.0]
    r = auvsim.simulate6(model6(v), x0, 120.0, 0.01, law, actuators=REMUS100_ACTUATORS, a0=a0, record_every=50)
    assert r.success and r.actuators == ("propeller", "rudder", "stern_planes")
    assert r.x[-1, 11] == pytest.approx(0.05, abs=1e-3) and abs(r.x[-1, 4]) < 0.01
    assert np.abs(r.actuator_states[:, 1]).max() < RUDDER.max_angle and r.commands.shape == (r.t.size, 3)
    assert math.degrees(r.actuator_states[-1, 1]) == pytest.approx(2.45, abs=0.05)  # docs/six_dof.md
    ref = auvsim.simulate6(model6(v), x0, 3.0, 0.01, law, actuators=REMUS100_ACTUATORS, a0=a0, record_every=50,
                           path="reference")
    fast = auvsim.simulate6(model6(v), x0, 3.0, 0.01, law, actuators=REMUS100_ACTUATORS, a0=a0, record_every=50)
    np.testing.assert_allclose(fast.x, ref.x, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fast.actuator_states, ref.actuator_states, rtol=1e-9, atol=1e-9)


def test_the_engine_reaches_the_root_of_thrust_equals_drag_through_the_propeller():
    import auvsim

    v = load_vehicle6("remus100").replace(B=299.0, r_g=(0.0, 0.0, 0.0))
    law = auvsim.LinearFeedback6(tau0=(3.86, 0, 0, 0, 0, 0))  # a constant demand: the shaft speed of 3.86 N
    r = auvsim.simulate6(model6(v), np.zeros(12), 200.0, 0.01, law, actuators=(PROPELLER,), record_every=100)
    assert r.actuator_states[-1, 0] == pytest.approx(math.sqrt(3.86 / PROPELLER.k_T), rel=1e-9)
    assert r.x[-1, 6] == pytest.approx(math.sqrt(3.86 / 1.62), rel=1e-6) and r.tau[-1, 0] == pytest.approx(3.86)


RUDDER2 = Fin("rudder2", forces={"Y": 4.82, "N": -3.07}, max_angle=0.26, max_rate=0.5, time_constant=0.1)
FAST = Propeller("fast", k_T=1e-4, k_Q=0.0, max_speed=100.0, time_constant=0.003)


@pytest.mark.parametrize("actuators, a0, dt, field", [
    ((PROPELLER,) * 9, None, 0.01, "actuators"), (("rudder",), None, 0.01, "actuators"),
    ((RUDDER, RUDDER), None, 0.01, "actuators"), ((RUDDER, RUDDER2), None, 0.01, "actuators"),
    ((RUDDER,), [0.0, 0.0], 0.01, "a0"), ((RUDDER,), [3.0], 0.01, "a0"), ("propeller", None, 0.01, "actuators"),
    ((FAST,), None, 0.01, "dt"),
])
def test_bad_actuator_sets_are_named(actuators, a0, dt, field):
    """Among them: two fins serving one row (each would be allocated the whole demand), a start beyond
    the limit, and a lag faster than the step (RK4 would be unstable on it)."""
    import auvsim

    with pytest.raises(ConfigError) as info:
        auvsim.simulate6(model6(load_vehicle6("remus100")), np.zeros(12), 1.0, dt, actuators=actuators, a0=a0)
    assert info.value.field == field


def test_a_fin_without_a_coefficient_and_an_actuator_without_a_name_are_refused():
    with pytest.raises(ConfigError) as info:
        Fin("rud", forces={"N": 0.0}, max_angle=0.2, max_rate=1.0, time_constant=0.1)
    assert info.value.field == "actuators.rud.forces"
    for name in (None, "", ["a"]):
        with pytest.raises(ConfigError):
            Propeller(name, k_T=1e-4, k_Q=0.0, max_speed=100.0, time_constant=0.1)


def test_the_metrics_say_how_often_each_actuator_was_saturated_or_rate_limited():
    """A hard turn (0.3 rad/s at 1.5 m/s) asks the rudder for more than 15 deg at the start; a gentle one
    never saturates it, and its shaft never passes its limit."""
    import auvsim
    from auvsim.analysis.actuation6 import actuator_metrics
    from auvsim.simulation.scenario6 import Autopilot6

    v = load_vehicle6("remus100").replace(B=299.0)
    x0, a0 = np.r_[np.zeros(6), 1.5, np.zeros(5)], [math.sqrt(3.86 / PROPELLER.k_T), 0.0, 0.0]

    def run(rate):
        law = Autopilot6(speed=1.5, heading_rate=rate).law(v)
        return auvsim.simulate6(model6(v), x0, 30.0, 0.01, law, actuators=REMUS100_ACTUATORS, a0=a0)

    gentle, hard = (actuator_metrics(run(r), REMUS100_ACTUATORS) for r in (0.05, 0.3))
    assert gentle["rudder"]["saturation_fraction"] == 0.0 and gentle["propeller"]["saturation_fraction"] == 0.0
    assert 0.0 < gentle["rudder"]["rate_limited_fraction"] < 0.1  # the first tenths of a second
    assert hard["rudder"]["saturation_fraction"] > 0.5
    assert hard["rudder"]["max_abs_state"] == pytest.approx(RUDDER.max_angle, rel=1e-6)
    assert gentle["propeller"]["rate_limited_fraction"] == 0.0
    with pytest.raises(ConfigError) as info:
        actuator_metrics(auvsim.simulate6(model6(v), x0, 1.0), REMUS100_ACTUATORS)
    assert info.value.field == "actuators"
